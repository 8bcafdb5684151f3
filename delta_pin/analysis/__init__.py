"""Studies of a robot: workspace, the validation run, the comparison with ADAMS.

* :mod:`~delta_pin.analysis.workspace` — the discretization method, counts, the whole analysis and its cost;
* :mod:`~delta_pin.analysis.volume` — the effective workspace's volume (Cartesian cells);
* :mod:`~delta_pin.analysis.inscribed` — the largest usable cylinder and square box;
* :mod:`~delta_pin.analysis.chunked` — the chunks, the executor that runs them, progress;
* :mod:`~delta_pin.analysis.adams` — the thesis's ADAMS torques in the smooth region;
* :mod:`~delta_pin.analysis.validate` — the validation run and its ``summary.json``;
* :mod:`~delta_pin.analysis.report` — its ``report.md``.

Imports the core, :mod:`delta_pin.dynamics`, :mod:`delta_pin.sim` and :mod:`delta_pin.export`.
"""
