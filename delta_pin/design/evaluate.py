"""One design evaluated: design variables → workspace, cycle and motor metrics. Pure and picklable.

:class:`DesignProblem` holds everything fixed — the baseline robot and motor, the design space, the
required cylinder, the task (payload, rate), the dexterity floor and the planner's grids — and
:func:`evaluate_design` maps one design (name → SI value) to a :class:`DesignResult`. Both are frozen
dataclasses of plain values, so a problem and its results pickle: they go to worker processes (Dask)
unchanged, and the same design always gives the same numbers.

Steps of an evaluation:

1. the robot and motor of the design (:meth:`DesignSpace.apply`, masses following the lengths);
2. the cylinder's placement (:func:`~delta_pin.design.cylinder.place_cylinder` with the usable-point
   test: reachable, passive angles, dexterity floor); infeasible → stop, with the shortfall;
3. the robot's workspace limits set to the design's: the box lifted to the cylinder (its bounding
   box plus :data:`BOX_MARGIN_M`), the determinant thresholds off and the dexterity floor as
   ``dexterity_min`` (it replaces them) — the parameters :func:`design_params` returns and ``best.toml``
   holds;
4. the standard pick-and-place cycle (pick and place 305 mm apart along x through the axis at the
   cylinder's mid-height, 25 mm lift, PH path, the payload from pick to place) planned by
   :func:`~delta_pin.cycle.planner.plan_cycle` for minimum copper losses in the cycle time of the rate
   (default 150 picks/min: 0.4 s); the plan also gives the minimum cycle time. Slower than the rate
   (or a motor too weak to hold the load) → infeasible, with the minimum time;
5. with :attr:`DesignProblem.sustained`, the same cycle's sustained rate under the motor's thermal limits
   (:func:`~delta_pin.cycle.sustained.sustained_rate`, no dwell); a motor that overheats even holding the
   platform → infeasible (``thermal``).

Metrics: the minimum cycle time [s] and its rate, the energy per cycle [J] at the rate, the peak
and RMS torque of the energy-timed cycle over the motor's ratings (worst motor) [1], the worst
dexterity in the cylinder [1], the moving mass [kg] (3·m1 + 6·m2 + 3·m_elbow + mp + the robot's own
payload, without the picked object).
"""

from __future__ import annotations

import itertools
import math
import time
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

from ..cycle.planner import plan_cycle
from ..cycle.sustained import sustained_rate
from ..cycle.task import CycleTask, SolverOptions
from ..derived_limits import DEXTERITY_MIN
from ..errors import (
    ConvergenceError,
    InfeasibleError,
    InvalidParametersError,
    SingularConfigurationError,
    UnreachableError,
)
from ..motor import MotorParams
from ..params import DeltaParams
from .cylinder import Placement, place_cylinder, sector_of, usable
from .space import VARIABLES, DesignSpace

BOX_MARGIN_M = 0.01
"""How far the design's workspace box extends beyond the cylinder's bounding box [m]."""
ACROSS_M = 0.305
"""Pick-to-place distance of the standard cycle [m]."""
LIFT_M = 0.025
"""Lift of the standard cycle [m]."""
DESIGN_OPTIONS = SolverOptions(n_points=120, n_energy=60)
"""The planner's grids for designs: coarser than the cycle command's defaults (1000, 300), for speed;
minimum cycle time and energy come out within about 0.4 % of the fine grids' on the thesis robot
(a bias common to all designs). ``delta-pin cycle --points 120 --energy-points 60`` reproduces them."""
CAUSES = {"workspace": "workspace", "rate": "cycle rate", "holding": "holding torque", "envelope": "torque envelope",
          "thermal": "thermal limit", "planner": "planner"}
"""What each kind of :attr:`DesignResult.constraint` (before any ``:``) names; a reason starts with it."""
UNKNOWN_RATE_SHORTFALL_S = 1.0
"""The rate constraint's value when the cycle could not be planned at all [s] (ranks such designs last)."""


@dataclass(frozen=True)
class DesignProblem:
    """What stays fixed while designs vary (SI units), validated when made.

    Attributes:
        params: the baseline robot (fixed parameters, and the values of the unvaried variables).
        motor: the baseline motor (its gear ratio a variable when varied).
        space: the varied variables, their bounds and the mass scaling.
        diameter, height: the required cylinder [m] (default Ø 0.80 × 0.30).
        payload: the picked object's mass [kg] (default 1).
        picks_per_min: the required rate [1/min] (default 150: a 0.4 s cycle).
        min_dexterity: the dexterity floor σ_min/σ_max of J in the cylinder [1] (default
            :data:`~delta_pin.derived_limits.DEXTERITY_MIN`, 0.2: the workspace's own margin for a robot given by its
            geometry).
        options: the planner's grids and mass model (:data:`DESIGN_OPTIONS`).
        sustained: also find each design's sustained rate (:func:`~delta_pin.cycle.sustained.sustained_rate`: the
            shortest cycle its motors keep up indefinitely; about six energy plans more per design), as the
            ``sustained`` and ``pareto`` objectives need.

    Raises:
        InvalidParametersError: a non-positive or non-finite size, rate or payload < 0, a floor outside (0, 1], a
            cylinder too small for the standard cycle (diameter < :data:`ACROSS_M`, height < 2·:data:`LIFT_M`).
    """

    params: DeltaParams = field(default_factory=DeltaParams)
    motor: MotorParams = field(default_factory=MotorParams.example)
    space: DesignSpace = field(default_factory=DesignSpace.create)
    diameter: float = 0.80
    height: float = 0.30
    payload: float = 1.0
    picks_per_min: float = 150.0
    min_dexterity: float = DEXTERITY_MIN
    options: SolverOptions = DESIGN_OPTIONS
    sustained: bool = False

    def __post_init__(self) -> None:
        for name, unit in (("diameter", "m"), ("height", "m"), ("picks_per_min", "1/min")):
            value = _number(name, getattr(self, name))
            if not value > 0.0:
                raise InvalidParametersError(f"{name} must be > 0 {unit}, got {value:g}", name, value)
        # The standard cycle runs 305 mm across the axis at mid-height and lifts 25 mm: a cylinder that cannot hold
        # it would leave every design's cycle outside its workspace box, and a study could only answer "none".
        for name, value, floor in (("diameter", self.diameter, ACROSS_M), ("height", self.height, 2.0 * LIFT_M)):
            if value < floor:
                raise InvalidParametersError(
                    f"the Ø {self.diameter:g} × {self.height:g} m cylinder cannot hold the standard cycle (pick and "
                    f"place {ACROSS_M:g} m apart across its axis at mid-height, lifted {LIFT_M:g} m): the diameter "
                    f"must be ≥ {ACROSS_M:g} m and the height ≥ {2.0 * LIFT_M:g} m", name, value)
        if not _number("payload", self.payload) >= 0.0:
            raise InvalidParametersError(f"payload must be ≥ 0 kg, got {self.payload:g}", "payload", self.payload)
        floor = _number("min_dexterity", self.min_dexterity)
        if not 0.0 < floor <= 1.0:
            raise InvalidParametersError(f"min_dexterity must lie in (0, 1], got {floor:g}", "min_dexterity", floor)
        if not isinstance(self.sustained, bool):
            raise InvalidParametersError(f"sustained must be True or False, got {self.sustained!r}", "sustained",
                                         self.sustained)
        for name, kind in (("params", DeltaParams), ("motor", MotorParams), ("space", DesignSpace),
                           ("options", SolverOptions)):
            if not isinstance(getattr(self, name), kind):
                raise InvalidParametersError(f"{name} must be a {kind.__name__}", name, getattr(self, name))
        self._check_corners()

    def _check_corners(self) -> None:
        """Every design in the bounds must be a robot and motor the parameter classes accept, or a study could
        stop half-way. Their checks are ranges and linear inequalities in the variables (``|RA − RB| ≤ L1 +
        L2``, the legs within a factor 2 of the nominal), which hold on the whole box iff they hold at its
        corners: those are tried."""
        names = self.space.names
        for corner in itertools.product(*((b.low, b.high) for b in self.space.bounds)):
            values = dict(zip(names, corner, strict=True))
            try:
                self.robot(values)
            except InvalidParametersError as exc:
                at = ", ".join(f"{n} = {v:g}" for n, v in values.items())
                raise InvalidParametersError(f"the bounds hold designs the robot model refuses: at {at}, {exc}",
                                             exc.name, exc.value) from None

    @property
    def cycle_time(self) -> float:
        """The cycle time of the required rate [s]."""
        return 60.0 / self.picks_per_min

    def task(self, z_mid: float) -> CycleTask:
        """The standard cycle at height ``z_mid`` [m]: 305 mm along x through the axis, 25 mm lift, PH path."""
        half = 0.5 * ACROSS_M
        return CycleTask(pick=(-half, 0.0, z_mid), place=(half, 0.0, z_mid), height=LIFT_M, payload=self.payload)

    def robot(self, values: Mapping[str, float]) -> tuple[DeltaParams, MotorParams]:
        """The robot and motor of a design (masses scaled; workspace limits still the baseline's)."""
        return self.space.apply(self.params, self.motor, values)

    def baseline_values(self) -> dict[str, float]:
        """The baseline's values of the varied variables."""
        return self.space.baseline_values(self.params, self.motor)


def _number(name: str, value: object) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise InvalidParametersError(f"{name} must be a finite number, got {value!r}", name, value)
    return float(value)


@dataclass(frozen=True)
class DesignResult:
    """The metrics of one design (SI; None where not computed).

    Attributes:
        values: the design variables (name → SI value).
        feasible: the cylinder fits and the cycle makes the rate within the motor envelope.
        constraint: what made it infeasible — ``workspace:<reach|theta2|theta3|dexterity>``, ``rate``,
            ``holding`` (a motor too weak to hold the load still), ``envelope`` (no motion along the path
            inside the torque envelope) or ``planner`` — or None; reason: one sentence starting with what
            :data:`CAUSES` calls it, with the number and its limit ("" when feasible).
        energy_J: copper losses per cycle at the rate [J]; cycle_time_s: the minimum cycle time [s].
        peak_torque_ratio, rms_torque_ratio: of the energy-timed cycle, worst motor, over G·τ_peak and
            G·τ_cont [1].
        min_dexterity: the worst dexterity in the cylinder [1]; moving_mass_kg: [kg].
        z_bottom_m, z_top_m: the cylinder's placement [m].
        workspace_shortfall_m, rate_shortfall_s: the constraint values (≤ 0 holds): how much the
            cylinder is short [m], the minimum cycle time less the rate's [s].
        seconds: wall time of the steps, ``workspace`` and ``cycle`` [s].
        params, motor: the design's robot (its workspace limits the design's, :func:`design_params`) and motor.
        sustained: whether the sustained rate was asked for (:attr:`DesignProblem.sustained`);
        sustained_cycle_time_s: the sustained period [s] (None: not asked, or the design infeasible before it);
        sustained_binding: what binds it, e.g. ``"winding temperature, motor 3"``, or None.
    """

    values: dict[str, float]
    feasible: bool
    constraint: str | None
    reason: str
    energy_J: float | None
    cycle_time_s: float | None
    peak_torque_ratio: float | None
    rms_torque_ratio: float | None
    min_dexterity: float | None
    moving_mass_kg: float
    z_bottom_m: float | None
    z_top_m: float | None
    workspace_shortfall_m: float
    rate_shortfall_s: float
    seconds: dict[str, float]
    params: DeltaParams
    motor: MotorParams
    sustained: bool = False
    sustained_cycle_time_s: float | None = None
    sustained_binding: str | None = None

    @property
    def picks_per_min(self) -> float | None:
        """The rate of the minimum cycle time [1/min]."""
        return None if self.cycle_time_s is None else 60.0 / self.cycle_time_s

    @property
    def sustained_picks_per_min(self) -> float | None:
        """The sustained rate [1/min], or None."""
        return None if self.sustained_cycle_time_s is None else 60.0 / self.sustained_cycle_time_s

    def _sustained_keys(self) -> dict[str, Any]:
        """The sustained-rate keys of :meth:`summary` and :meth:`row`, when asked for (else none: an energy or
        time study's files stay as they were)."""
        if not self.sustained:
            return {}
        return {"sustained_cycle_time_s": self.sustained_cycle_time_s,
                "sustained_picks_per_min": self.sustained_picks_per_min, "sustained_binding": self.sustained_binding}

    @property
    def constraints(self) -> tuple[float, float]:
        """(workspace shortfall [m], rate shortfall [s]): the design is feasible iff both are ≤ 0."""
        return (self.workspace_shortfall_m, self.rate_shortfall_s)

    def summary(self, diameter: float, height: float) -> dict[str, Any]:
        """The JSON form of ``delta-pin design --json``'s ``best`` and ``baseline``."""
        return {**self.values, "feasible": self.feasible, "constraint": self.constraint, "reason": self.reason,
                "energy_J": self.energy_J, "cycle_time_s": self.cycle_time_s, "picks_per_min": self.picks_per_min,
                "peak_torque_ratio": self.peak_torque_ratio, "rms_torque_ratio": self.rms_torque_ratio,
                "min_dexterity": self.min_dexterity, "moving_mass_kg": self.moving_mass_kg, **self._sustained_keys(),
                "cylinder": {"diameter_m": diameter, "height_m": height, "z_bottom_m": self.z_bottom_m,
                             "z_top_m": self.z_top_m}}

    def row(self) -> dict[str, Any]:
        """One CSV row: the variables, every metric, feasible, reason (SI)."""
        return {**self.values, "energy_J": self.energy_J, "cycle_time_s": self.cycle_time_s,
                "picks_per_min": self.picks_per_min, "peak_torque_ratio": self.peak_torque_ratio,
                "rms_torque_ratio": self.rms_torque_ratio, "min_dexterity": self.min_dexterity,
                "moving_mass_kg": self.moving_mass_kg, "z_bottom_m": self.z_bottom_m, "z_top_m": self.z_top_m,
                "workspace_shortfall_m": self.workspace_shortfall_m, "rate_shortfall_s": self.rate_shortfall_s,
                **self._sustained_keys(), "feasible": self.feasible, "constraint": self.constraint or "",
                "reason": self.reason}


def design_params(params: DeltaParams, diameter: float, z_bottom: float, z_top: float,
                  min_dexterity: float = 0.0) -> DeltaParams:
    """``params`` with the design's workspace limits, all given: the box the cylinder's bounding box plus
    :data:`BOX_MARGIN_M`, the determinant thresholds 0 and the dexterity floor ``min_dexterity`` [1] (the
    floor replaces them)."""
    r = 0.5 * diameter + BOX_MARGIN_M
    return params.replace(x_min=-r, x_max=r, y_min=-r, y_max=r, z_min=z_bottom - BOX_MARGIN_M,
                          z_max=z_top + BOX_MARGIN_M, det_jx_min=0.0, det_jtheta_min=0.0, dexterity_min=min_dexterity)


def check_cylinder(problem: DesignProblem, params: DeltaParams) -> Placement:
    """The cylinder's placement for a robot (the usable-point test at the problem's dexterity floor)."""
    return place_cylinder(lambda pts: usable(params, problem.min_dexterity, pts), problem.diameter, problem.height,
                          -(params.L1 + params.L2), sector_of(params))


def evaluate_design(problem: DesignProblem, values: Mapping[str, float] | None = None) -> DesignResult:
    """Evaluate one design: ``values`` (name → SI value of every varied variable; None: the baseline's).

    Never raises for a design the robot cannot realise: an unreachable cylinder, a motor too weak or
    too slow, a planner failure all give an infeasible result with the reason.

    Raises:
        InvalidParametersError: a value missing, unknown or outside its bounds (the baseline, None, is
            not checked against the bounds), or parameters the robot model refuses.
    """
    vals = problem.baseline_values() if values is None else problem.space.check(values)
    robot, motor = problem.robot(vals)
    t0 = time.perf_counter()
    placement = check_cylinder(problem, robot)
    t1 = time.perf_counter()
    common: dict[str, Any] = {"values": {n: vals[n] for n in VARIABLES if n in vals},
                              "moving_mass_kg": robot.total_mass, "motor": motor, "sustained": problem.sustained}
    if not placement.feasible:
        return DesignResult(feasible=False, constraint=f"workspace:{placement.constraint or 'reach'}",
                            reason=f"{CAUSES['workspace']}: {placement.reason}", energy_J=None, cycle_time_s=None,
                            peak_torque_ratio=None, rms_torque_ratio=None, min_dexterity=None, z_bottom_m=None,
                            z_top_m=None, workspace_shortfall_m=placement.shortfall_m,
                            rate_shortfall_s=UNKNOWN_RATE_SHORTFALL_S, seconds={"workspace": t1 - t0, "cycle": 0.0},
                            params=robot, **common)
    assert placement.z_bottom is not None and placement.z_top is not None and placement.z_mid is not None
    prm = design_params(robot, problem.diameter, placement.z_bottom, placement.z_top, problem.min_dexterity)
    where = {"min_dexterity": placement.min_dexterity, "z_bottom_m": placement.z_bottom,
             "z_top_m": placement.z_top, "workspace_shortfall_m": 0.0, "params": prm, **common}
    required = problem.cycle_time
    try:
        cycle = plan_cycle(prm, motor, problem.task(placement.z_mid), objective="energy", cycle_time=required,
                           options=problem.options)
    except InfeasibleError as exc:
        seconds = {"workspace": t1 - t0, "cycle": time.perf_counter() - t1}
        if exc.quantity == "cycle time" and exc.available is not None:
            fastest = float(exc.available)
            return DesignResult(feasible=False, constraint="rate",
                                reason=f"{CAUSES['rate']}: the minimum cycle time {fastest:.4g} s exceeds the rate's "
                                       f"{required:.4g} s ({problem.picks_per_min:g} picks/min)",
                                energy_J=None, cycle_time_s=fastest, peak_torque_ratio=None, rms_torque_ratio=None,
                                rate_shortfall_s=fastest - required, seconds=seconds, **where)
        kind = "holding" if exc.quantity.startswith("holding torque") else "envelope"
        return DesignResult(feasible=False, constraint=kind, reason=f"{CAUSES[kind]}: {' '.join(str(exc).split())}",
                            energy_J=None, cycle_time_s=None, peak_torque_ratio=None, rms_torque_ratio=None,
                            rate_shortfall_s=UNKNOWN_RATE_SHORTFALL_S, seconds=seconds, **where)
    except (ConvergenceError, UnreachableError, SingularConfigurationError) as exc:
        seconds = {"workspace": t1 - t0, "cycle": time.perf_counter() - t1}
        return DesignResult(feasible=False, constraint="planner",
                            reason=f"{CAUSES['planner']}: {' '.join(str(exc).split())}",
                            energy_J=None, cycle_time_s=None, peak_torque_ratio=None, rms_torque_ratio=None,
                            rate_shortfall_s=UNKNOWN_RATE_SHORTFALL_S, seconds=seconds, **where)
    metrics = cycle.metrics
    assert cycle.minimum_time is not None
    sustained: dict[str, Any] = {}
    if problem.sustained:
        try:
            rate = sustained_rate(prm, motor, problem.task(placement.z_mid), options=problem.options)
        except (InfeasibleError, ConvergenceError) as exc:
            kind = "thermal" if isinstance(exc, InfeasibleError) else "planner"
            seconds = {"workspace": t1 - t0, "cycle": time.perf_counter() - t1}
            return DesignResult(feasible=False, constraint=kind,
                                reason=f"{CAUSES[kind]}: {' '.join(str(exc).split())}", energy_J=None,
                                cycle_time_s=cycle.minimum_time, peak_torque_ratio=None, rms_torque_ratio=None,
                                rate_shortfall_s=UNKNOWN_RATE_SHORTFALL_S, seconds=seconds, **where)
        sustained = {"sustained_cycle_time_s": rate.cycle_time_s,
                     "sustained_binding": f"{rate.binding_limit}, motor {rate.binding_motor}"}
    seconds = {"workspace": t1 - t0, "cycle": time.perf_counter() - t1}
    return DesignResult(feasible=True, constraint=None, reason="", energy_J=metrics.energy_J,
                        cycle_time_s=cycle.minimum_time,
                        peak_torque_ratio=float(metrics.peak_torque_Nm.max() / motor.joint_peak_torque),
                        rms_torque_ratio=float(metrics.rms_ratio.max()),
                        rate_shortfall_s=cycle.minimum_time - required, seconds=seconds, **where, **sustained)
