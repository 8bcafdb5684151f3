"""What a person looks at: the meshcat viewer and every matplotlib figure.

* the meshcat viewer: :mod:`~delta_pin.viz.scene` (the delta scene), :mod:`~delta_pin.viz.frame_sampling`,
  :mod:`~delta_pin.viz.staging`, :mod:`~delta_pin.viz.legend`, :mod:`~delta_pin.viz.html_export`
  (self-contained HTML), :mod:`~delta_pin.viz.meshcat_server` (the loopback live server) and
  :mod:`~delta_pin.viz.meshcat_import`;
* :mod:`~delta_pin.viz.plots` — torque and replay-error figures;
* :mod:`~delta_pin.viz.workspace_plots`, :mod:`~delta_pin.viz.cycle_plots` — the workspace and cycle figures;
* :mod:`~delta_pin.viz.validation` — the validation run's figures and output files.

May import every library layer below it; nothing but :mod:`delta_pin.commands` imports it.
"""
