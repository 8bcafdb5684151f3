"""A picking line: several robots along one belt, a random product stream, a camera, and who picks what.

* :mod:`.description` — the line (belt, stream, camera, gripper, robots, simulation), frozen and checked; its TOML;
* :mod:`.stream` — the products' arrivals and lateral positions, seeded;
* :mod:`.camera` — what the robots know of each product (frames, latency, noise, the belt encoder) and how far off;
* :mod:`.durations` — each robot's table of planned pick durations, its intercept and its measured error;
* :mod:`.strategies` — which product an idle robot takes: first-come, share, look-ahead;
* :mod:`.simulate` — the discrete-event simulation;
* :mod:`.results` — throughput, missed and failed fractions, per-robot figures, the event log; the closed form;
* :mod:`.sweep` — missed fraction against arrival rate and robot count, in this process or on Dask;
* :mod:`.windings` — each robot's winding temperatures pick by pick, and which would overheat.

The figures are in :mod:`delta_pin.viz.line_plots`, the command is ``delta-pin line``.
"""

from typing import TYPE_CHECKING

from .._lazy import namespace

if TYPE_CHECKING:
    from .camera import Detections, detect, failure_probability
    from .description import Belt, Camera, Gripper, Line, Simulation, Station, Stream
    from .durations import DurationTable, TableError, build_table, build_tables, in_line_frame, table_error
    from .results import LineResult, PickRecord, RobotSummary, one_robot_missed_fraction
    from .simulate import simulate_line
    from .stream import Products, product_stream
    from .sweep import SweepPoint, line_sweep
    from .windings import RobotWindings, winding_temperatures

__getattr__, __dir__ = namespace(__name__, {
    ".camera": ("Detections", "detect", "failure_probability"),
    ".description": ("Belt", "Camera", "Gripper", "Line", "Simulation", "Station", "Stream"),
    ".durations": ("DurationTable", "TableError", "build_table", "build_tables", "in_line_frame", "table_error"),
    ".results": ("LineResult", "PickRecord", "RobotSummary", "one_robot_missed_fraction"),
    ".simulate": ("simulate_line",),
    ".stream": ("Products", "product_stream"),
    ".sweep": ("SweepPoint", "line_sweep"),
    ".windings": ("RobotWindings", "winding_temperatures"),
})

__all__ = [
    "Belt",
    "Camera",
    "Detections",
    "DurationTable",
    "Gripper",
    "Line",
    "LineResult",
    "PickRecord",
    "Products",
    "RobotSummary",
    "RobotWindings",
    "Simulation",
    "Station",
    "Stream",
    "SweepPoint",
    "TableError",
    "build_table",
    "build_tables",
    "detect",
    "failure_probability",
    "in_line_frame",
    "line_sweep",
    "one_robot_missed_fraction",
    "product_stream",
    "simulate_line",
    "table_error",
    "winding_temperatures",
]
