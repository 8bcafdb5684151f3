"""Pick-and-place cycles and motor sizing.

* :mod:`.path` — PH-quintic pick-and-place paths (G2, vertical ends) and the thesis-style corner path;
* :mod:`.motor` — motor parameters (TOML), the torque–speed envelope, sizing metrics;
* :mod:`.coefficients` — τ = a(s)·s̈ + b(s)·ṡ² + c(s) along a path from the inverse dynamics;
* :mod:`.limits` — the envelope at the arms and platform caps;
* :mod:`.timelaw` — time laws on an arc-length grid;
* :mod:`.timing` — minimum-time timing (exact forward/backward phase-plane passes);
* :mod:`.jerk`, :mod:`.jerklaw` — jerk- and torque-rate-limited minimum time (collocation, CasADi + IPOPT)
  and its law (s̈ piecewise linear in time);
* :mod:`.energy` — the time–energy trade-off J_κ = ∫(κ + (1 − κ)u²) dt (tridiagonal barrier method);
* :mod:`.plan` — the cycle pick → place → pick, objectives, Pareto front, metrics;
* :mod:`.lspb` — the thesis-style LSPB timing of the corner path (the baseline);
* :mod:`.steps` — STEP/DIR pulse schedules of a timed motion for stepper drives;
* :mod:`.plots` — torque–speed plane, Pareto front and cycle figures.
"""

from ..motor import MotorParams
from .coefficients import PathDynamics, path_dynamics
from .energy import kappa_timing, weighted_timing
from .jerk import JerkLimited, jerk_limited_time
from .jerklaw import JerkLaw
from .limits import Limits
from .path import PHQuintic, PlanarPath, check_in_workspace, corner_path, pick_place_path
from .planner import Cycle, CycleTask, Leg, ParetoPoint, SolverOptions, pareto_front, plan_cycle
from .sizing import MotorMetrics, motor_metrics
from .steps import PulseSchedule, pulse_schedule
from .timelaw import TimeLaw
from .timing import MinimumTime, minimum_time, time_optimal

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
    "PlanarPath",
    "PulseSchedule",
    "SolverOptions",
    "TimeLaw",
    "check_in_workspace",
    "corner_path",
    "jerk_limited_time",
    "kappa_timing",
    "minimum_time",
    "motor_metrics",
    "pareto_front",
    "path_dynamics",
    "pick_place_path",
    "plan_cycle",
    "pulse_schedule",
    "time_optimal",
    "weighted_timing",
]
