"""The validation's closed-loop control section: four controllers on trajectories 1 and 5 and the default cycle.

Each (reference, plant) pair is one task (:func:`control_case`) for the validation's worker pool, all
four controllers of :mod:`delta_pin.sim.servo` on the same MuJoCo plant at 1 kHz, 20 Hz bandwidth,
ζ = 1, 20-bit encoders, with the example motor's envelope:

* **nominal**: the plant is the controller's model (lumped, the motion's payload, the robot's own friction: none on the
  thesis robot);
* **mismatch** (:data:`MISMATCH`): plant ``adams``, +0.5 kg payload, friction 0.5 N·m·s/rad and 2 N·m.

The references: thesis trajectories 1 (fast) and 5 (slow) where the run includes them, and the
default cycle (the benchmark pick and place, minimum time with the example motor, played at 0.9 of
its speed) always. The section's runs use a plant step of :data:`CONTROL_TIMESTEP` (one MuJoCo step
per tick), not the replays' 1e-4 s: a 1 kHz tick then costs one ``mj_step``; what that costs in
accuracy is measured in the same run, on trajectory 1 with the mismatch at :data:`FINE_TIMESTEP`
(:attr:`ControlSection.step_accuracy`).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from functools import lru_cache

import numpy as np

from ..export.mjcf import DEFAULT_TIMESTEP
from ..motion import Motion
from ..params import DeltaParams
from ..sim.sampled_loop import PlantSpec

CONTROL_TRAJECTORIES = (1, 5)
"""Thesis trajectories of the section (those the run includes)."""
CYCLE = "cycle"
"""The reference name of the default cycle."""
CYCLE_PICK, CYCLE_PLACE = (-0.1525, 0.0, -0.6), (0.1525, 0.0, -0.6)
"""The default cycle's pick and place [m] (``delta-pin control --cycle``'s defaults)."""
CYCLE_RATE_FRACTION = 0.9
"""The default cycle is played at this fraction of its minimum-time speed."""
CONTROL_TIMESTEP = 1e-3
"""The section's plant step [s]: one MuJoCo RK4 step per 1 kHz tick."""
FINE_TIMESTEP = DEFAULT_TIMESTEP
"""The fine plant step [s] the section's accuracy is measured against (the replays' 1e-4 s)."""
MISMATCH = PlantSpec(mass_model="adams", payload_error=0.5, viscous=0.5, coulomb=2.0)
"""The plant of the mismatch runs: the ADAMS mass layout, 0.5 kg more payload, friction 0.5 N·m·s/rad and 2 N·m."""
NOMINAL_TRACKING_BOUND = 5e-5
"""[m] The issue's bound on computed-torque's and pd-feedforward's max error on trajectory 1, nominal plant."""
MISMATCH_TRACKING_BOUND = 5e-4
"""[m] The issue's bound on computed-torque's max error on trajectory 1 with the mismatch."""


@dataclass(frozen=True)
class ControlTrace:
    """What the figures need of one run (SI): tick times (K + 1,), platform error (K + 1,) [m], applied torques
    (K, 3) [N·m], where clipped (K, 3), and the reference's end [s]."""

    t: np.ndarray
    error: np.ndarray
    tau: np.ndarray
    saturated: np.ndarray
    duration: float


@dataclass(frozen=True)
class ControlCase:
    """The four controllers on one reference and plant.

    Attributes:
        reference: ``"1"``, ``"5"`` or ``"cycle"``; label: a human name of it; mismatch: the plant of
        :data:`MISMATCH` (else the controller's model); timestep: the plant step [s];
        summaries: controller → :meth:`~delta_pin.sim.sampled_loop.ControlRun.summary`; traces: controller → its
        :class:`ControlTrace`.
    """

    reference: str
    label: str
    mismatch: bool
    timestep: float
    summaries: dict[str, dict]
    traces: dict[str, ControlTrace]


@lru_cache(maxsize=1)
def default_cycle(params: DeltaParams) -> Motion:
    """The default cycle at :data:`CYCLE_RATE_FRACTION` of its minimum-time speed (kept for the process's next task)."""
    from ..cycle.planner import plan_cycle
    from ..cycle.task import CycleTask
    from ..motor import MotorParams
    from ..sim.time_scaled import TimeScaled

    cycle = plan_cycle(params, MotorParams.example(), CycleTask(CYCLE_PICK, CYCLE_PLACE))
    return TimeScaled(cycle, CYCLE_RATE_FRACTION)


def reference_motion(reference: str, params: DeltaParams) -> tuple[Motion, str]:
    """The motion of ``reference`` (a thesis trajectory number or :data:`CYCLE`) and its label; the robot carries
    the example motor's reflected rotor inertia."""
    from ..motor import MotorParams
    from ..straight_line import builtin_trajectory

    if reference == CYCLE:
        return default_cycle(params), "default cycle"
    return builtin_trajectory(int(reference), MotorParams.example().apply_to(params)), f"trajectory {reference}"


def control_case(reference: str, mismatch: bool, params: DeltaParams | None = None,
                 timestep: float = CONTROL_TIMESTEP) -> ControlCase:
    """All four controllers on ``reference`` (``"1"``, ``"5"``, ``"cycle"``), the nominal or the mismatched plant."""
    from ..motor import MotorParams
    from ..sim.control_run import ControlOptions, run_control

    params = DeltaParams() if params is None else params
    motion, label = reference_motion(reference, params)
    plant = MISMATCH if mismatch else PlantSpec()
    runs = run_control(motion, "all", MotorParams.example(),
                       ControlOptions(plant=plant, timestep=timestep, log_acceleration=False))
    return ControlCase(reference=reference, label=label, mismatch=mismatch, timestep=timestep,
                       summaries={name: r.summary() for name, r in runs.items()},
                       traces={name: ControlTrace(r.t, r.error, r.tau, r.saturated, r.duration)
                               for name, r in runs.items()})


def control_tasks(trajectories: list[int]) -> list[tuple[str, bool, float]]:
    """(reference, mismatch, timestep) of the section's tasks for a run on ``trajectories``, longest first: the
    selected ones of :data:`CONTROL_TRAJECTORIES` and the cycle, each nominal and mismatched, and trajectory 1's
    mismatch run at :data:`FINE_TIMESTEP` (the accuracy check) when 1 is selected."""
    refs = [str(n) for n in sorted(CONTROL_TRAJECTORIES, reverse=True) if n in trajectories] + [CYCLE]
    tasks = [(ref, mismatch, CONTROL_TIMESTEP) for ref in refs for mismatch in (True, False)]
    if 1 in trajectories:
        tasks.insert(0, ("1", True, FINE_TIMESTEP))
    return tasks


@dataclass
class ControlSection:
    """The section's cases, and the fine run the plant step's accuracy is measured against."""

    cases: list[ControlCase] = field(default_factory=list)
    fine: ControlCase | None = None

    def add(self, case: ControlCase) -> None:
        if case.timestep == FINE_TIMESTEP and case.timestep != CONTROL_TIMESTEP:
            self.fine = case
        else:
            self.cases.append(case)

    def case(self, reference: str, mismatch: bool) -> ControlCase | None:
        return next((c for c in self.cases if c.reference == reference and c.mismatch == mismatch), None)

    def ordered(self) -> list[ControlCase]:
        """The cases by reference (trajectories, then the cycle), nominal before mismatch."""
        order = {str(n): k for k, n in enumerate(CONTROL_TRAJECTORIES)} | {CYCLE: len(CONTROL_TRAJECTORIES)}
        return sorted(self.cases, key=lambda c: (order[c.reference], c.mismatch))

    @property
    def step_accuracy(self) -> dict[str, dict[str, float]] | None:
        """Per controller, the section's plant step against :data:`FINE_TIMESTEP` on trajectory 1 with the mismatch:
        the largest change of the platform error over the run [m] and the relative change of its maximum."""
        coarse = self.case("1", True)
        if self.fine is None or coarse is None:
            return None
        out = {}
        for name, fine in self.fine.traces.items():
            c = coarse.traces[name]
            fine_max = float(fine.error.max())
            out[name] = {"error_change_m": float(np.max(np.abs(c.error - fine.error))),
                         "max_error_rel": abs(float(c.error.max()) - fine_max) / fine_max,
                         "fine_max_error_m": fine_max}
        return out

    def summary(self) -> dict:
        """``summary.json``'s ``control``: per reference, plant and controller the run's figures; the setting and the
        plant step's accuracy."""
        from ..sim.control_run import DEFAULT_HOLD_S, DEFAULT_RATE_HZ
        from ..sim.sampled_loop import ENCODER_BITS
        from ..sim.servo import DEFAULT_BANDWIDTH_HZ, DEFAULT_DAMPING

        cases: dict[str, dict] = {}
        for c in self.ordered():
            key = c.reference if c.reference == CYCLE else f"trajectory_{c.reference}"
            cases.setdefault(key, {})["mismatch" if c.mismatch else "nominal"] = c.summaries
        return {"rate_hz": DEFAULT_RATE_HZ, "bandwidth_hz": DEFAULT_BANDWIDTH_HZ, "damping": DEFAULT_DAMPING,
                "encoder_bits": ENCODER_BITS, "hold_s": DEFAULT_HOLD_S, "plant_step_s": CONTROL_TIMESTEP,
                "fine_plant_step_s": FINE_TIMESTEP, "mismatch": dataclasses.asdict(MISMATCH),
                "cycle_rate_fraction": CYCLE_RATE_FRACTION,
                "step_accuracy": self.step_accuracy, "cases": cases}
