"""The CSV of ``delta-pin cycle -o``: the timed cycle on a uniform time grid, one row a sample."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

from .._budget import Budget
from .._outputs import Outputs
from .._writers import write_csv

if TYPE_CHECKING:
    from ...cycle.solution import Cycle

CSV_COLUMNS = ("t_s", "x_m", "y_m", "z_m", "vx_m_s", "vy_m_s", "vz_m_s", "ax_m_s2", "ay_m_s2", "az_m_s2",
               "motor1_rad", "motor2_rad", "motor3_rad", "motor1_rad_s", "motor2_rad_s", "motor3_rad_s",
               "motor1_rad_s2", "motor2_rad_s2", "motor3_rad_s2", "tau1_Nm", "tau2_Nm", "tau3_Nm")
"""Columns of the CSV, the unit in each name: time [s]; platform position [m], velocity [m/s] and
acceleration [m/s²]; motor (arm) angle θ of legs 1–3 [rad], its rate [rad/s] and acceleration
[rad/s²]; motor torques at the arms [N·m]."""

SAMPLE_BYTES = 1_500
"""Memory per sample of the CSV [bytes]: its 22 columns, the joint motion and torques it is computed from."""


def write_cycle_csv(outputs: Outputs, csv: Any, cycle: Cycle, dt: float, budget: Budget, update: Any) -> None:
    """Write ``cycle`` sampled every ``dt`` [s] (:meth:`Cycle.sample`) to the declared output ``csv`` of ``outputs``
    (:data:`CSV_COLUMNS`), after checking the samples against ``budget``."""
    import numpy as np

    from ...cycle.cost import BASE_BYTES
    from ...motion import check_step, uniform_count

    step = check_step(dt, cycle.cycle_time, "cycle")  # one rule with torques: dt at most the duration
    samples = uniform_count(cycle.cycle_time, step, include=len(cycle.legs))
    budget.check(f"the cycle's CSV ({cycle.cycle_time:.4g} s at dt = {step:g} s)", samples=samples,
                 memory_bytes=samples * SAMPLE_BYTES + BASE_BYTES, advice="a larger --dt")
    data = cycle.sample(step)
    assert data.tau is not None  # a cycle's samples carry its torques
    table = np.hstack([data.t[:, None], data.p, data.v, data.a, data.theta, data.theta_dot, data.theta_ddot,
                       data.tau])
    outputs.write(csv, lambda path: write_csv(path, CSV_COLUMNS, table))
