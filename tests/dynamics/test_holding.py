"""The holding check: gravity's torques against each motor's envelope at standstill.

| check | tolerance | reason |
|---|---|---|
| the limit sits at the static torque | 1e-9 relative either side | above rounding (1e-15), below any real change |
"""

import numpy as np
import pytest
from helpers import THESIS

from delta_pin import DeltaParams, InfeasibleError
from delta_pin.dynamics import torques
from delta_pin.dynamics.holding import check_holding
from delta_pin.kinematics import joint_motion

POINTS = np.array([[0.0, 0.0, -0.6], [-0.3, 0.0, -0.45], [0.1, 0.2, -0.7]])
BIGGER = DeltaParams(L1=0.4, L2=1.0, payload=2.0)
BIGGER_POINTS = np.array([[0.0, 0.0, -0.9], [-0.3, 0.0, -0.8], [0.1, 0.2, -1.0]])


def static_torques(params: DeltaParams, points: np.ndarray = POINTS) -> np.ndarray:
    zero = np.zeros_like(points)
    return torques(params, joint_motion(params, points, zero, zero), "pinocchio", "lumped")


@pytest.mark.parametrize(("params", "points"), [(THESIS, POINTS), (BIGGER, BIGGER_POINTS)], ids=["thesis", "bigger"])
def test_the_limit_is_the_largest_static_torque(params, points):
    need = np.abs(static_torques(params, points)).max()
    check_holding(params, points, need * (1 + 1e-9), "lumped")  # every motor's envelope just above: held
    with pytest.raises(InfeasibleError, match="too weak to hold the platform") as err:
        check_holding(params, points, need * (1 - 1e-9), "lumped")
    assert err.value.required == pytest.approx(need, rel=1e-12)
    assert err.value.unit == "N·m"


def test_the_margin_scales_the_limit_and_the_message_names_the_point():
    c = np.abs(static_torques(THESIS))
    i, k = np.unravel_index(np.argmax(c), c.shape)
    torque = np.full(3, c.max() * (1 + 1e-9) / 0.9)  # held with no margin, not with a 10 % one
    check_holding(THESIS, POINTS, torque, "lumped")
    with pytest.raises(InfeasibleError, match=rf"motor {k + 1} is too weak.* \(point {i}\)"):
        check_holding(THESIS, POINTS, torque, "lumped", margin=0.1 + 1e-6, where=lambda j: f"point {j}")


def test_one_weak_motor_is_named():
    c = np.abs(static_torques(THESIS)).max(axis=0)
    torque = c * 1.01
    torque[2] = c[2] * 0.99
    with pytest.raises(InfeasibleError, match="motor 3 is too weak"):
        check_holding(THESIS, POINTS, torque, "lumped", what=" with a test payload")
