"""What a person looks at: the meshcat viewer and every matplotlib figure.

* :mod:`~delta_pin.viz.viewer` — meshcat scenes, self-contained HTML and the loopback live server;
* :mod:`~delta_pin.viz.plots` — torque and replay-error figures;
* :mod:`~delta_pin.viz.workspace_plots`, :mod:`~delta_pin.viz.cycle_plots` — the workspace and cycle figures;
* :mod:`~delta_pin.viz.validation` — the validation run's figures and output files.

May import every library layer below it; nothing but :mod:`delta_pin.commands` imports it.
"""
