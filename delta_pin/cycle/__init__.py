"""Pick-and-place cycles and motor sizing.

* :mod:`.path` — PH-quintic pick-and-place paths (G2, vertical ends), the thesis-style corner path, a cycle's legs;
* :mod:`.coefficients` — τ = a(s)·s̈ + b(s)·ṡ² + c(s) along a path from the inverse dynamics (and the friction);
* :mod:`.grid_laws` — the time laws on an arc-length grid (s̈ piecewise linear in s, or in time: continuous
  s̈), each a :class:`~delta_pin.time_law.PathTimeLaw`;
* :mod:`.timing` — the timings of a leg behind one signature (minimum time, energy, jerk and torque rate,
  the LSPB baseline, moving ends) and their constraints;
* :mod:`.task` — what a cycle is (:class:`CycleTask`) and how it is computed (:class:`SolverOptions`);
* :mod:`.solution` — the planned :class:`Cycle` (a Motion) and its legs, metrics, grip force, step loss;
* :mod:`.planner` — planning the cycle pick → place → pick by objective, the Pareto front;
* :mod:`.conveyor` — conveyor tracking: task and geometry, intercept, plan and highest belt speed, sweep;
* :mod:`.sizing` — the motor metrics of a cycle (peak/RMS torque, envelope margin, copper losses, step loss);
* :mod:`.thermal` — the windings' periodic steady state of a cycle repeated forever;
* :mod:`.sustained` — the sustained pick rate under the thermal limits, and its payload sweep;
* :mod:`.steps` — STEP/DIR pulse schedules of a timed motion for stepper drives.

The motor parameters are :class:`~delta_pin.motor.MotorParams` (the core); the figures are in :mod:`delta_pin.viz`.
"""

from typing import TYPE_CHECKING

from .._lazy import namespace

if TYPE_CHECKING:  # what type checkers and IDEs see; at run time, the table below says where each name lives
    from ..motor import MotorParams
    from .coefficients import PathDynamics, path_dynamics
    from .grid_laws import JerkLaw, TimeLaw
    from .path import PHQuintic, PlanarPath, check_in_workspace, corner_path, pick_place_path
    from .planner import ParetoPoint, pareto_front, plan_cycle
    from .sizing import MotorMetrics, motor_metrics
    from .solution import Cycle, Leg, QuadratureSamples
    from .steps import PulseSchedule, pulse_schedule
    from .sustained import PayloadRow, SustainedRate, payload_sweep, sustained_rate
    from .task import CycleTask, SolverOptions
    from .thermal import (
        ThermalState,
        equilibrium_temperature,
        periodic_temperature,
        temperature_run,
        thermal_state,
    )
    from .timing.constraints import Limits
    from .timing.energy import kappa_timing, weighted_timing
    from .timing.jerk import JerkLimited, jerk_limited_time
    from .timing.phase_plane import MinimumTime, minimum_time, time_optimal

__getattr__, __dir__ = namespace(__name__, {
    "..motor": ("MotorParams",),
    ".coefficients": ("PathDynamics", "path_dynamics"),
    ".grid_laws": ("JerkLaw", "TimeLaw"),
    ".path": ("PHQuintic", "PlanarPath", "check_in_workspace", "corner_path", "pick_place_path"),
    ".planner": ("ParetoPoint", "pareto_front", "plan_cycle"),
    ".sizing": ("MotorMetrics", "motor_metrics"),
    ".solution": ("Cycle", "Leg", "QuadratureSamples"),
    ".steps": ("PulseSchedule", "pulse_schedule"),
    ".sustained": ("PayloadRow", "SustainedRate", "payload_sweep", "sustained_rate"),
    ".task": ("CycleTask", "SolverOptions"),
    ".thermal": ("ThermalState", "equilibrium_temperature", "periodic_temperature", "temperature_run",
                 "thermal_state"),
    ".timing.constraints": ("Limits",),
    ".timing.energy": ("kappa_timing", "weighted_timing"),
    ".timing.jerk": ("JerkLimited", "jerk_limited_time"),
    ".timing.phase_plane": ("MinimumTime", "minimum_time", "time_optimal"),
})

__all__ = [
    "Cycle",
    "CycleTask",
    "JerkLaw",
    "JerkLimited",
    "Leg",
    "Limits",
    "MinimumTime",
    "MotorMetrics",
    "MotorParams",
    "PHQuintic",
    "ParetoPoint",
    "PathDynamics",
    "PayloadRow",
    "PlanarPath",
    "PulseSchedule",
    "QuadratureSamples",
    "SolverOptions",
    "SustainedRate",
    "ThermalState",
    "TimeLaw",
    "check_in_workspace",
    "corner_path",
    "equilibrium_temperature",
    "jerk_limited_time",
    "kappa_timing",
    "minimum_time",
    "motor_metrics",
    "pareto_front",
    "path_dynamics",
    "payload_sweep",
    "periodic_temperature",
    "pick_place_path",
    "plan_cycle",
    "pulse_schedule",
    "sustained_rate",
    "temperature_run",
    "thermal_state",
    "time_optimal",
    "weighted_timing",
]
