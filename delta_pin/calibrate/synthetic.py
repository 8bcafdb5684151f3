"""Synthetic robots and measurements: what the calibration's tests, its study and its examples run on.

* :func:`perturbed_robot`: a nominal robot with per-leg errors drawn uniformly in ±``length_error`` [m]
  on L1, L2, RA, RB and ±``angle_error`` [rad] on the azimuths and the encoder offsets.
* :func:`measure`: the positions a tracker would report for given encoder angles: the true robot's
  forward kinematics, optionally an arm **deflection**, plus Gaussian noise σ per coordinate.
* The deflection (:func:`deflection_angles`): each arm bends under the torque its motor holds, so its tip
  sits lower by d_i = −compliance·τ_i·L1 (τ < 0 holds the arm up), i.e. as if the arm angle were larger by
  Δθ_i = −compliance·τ_i, with τ the static holding torque at that pose (arm, forearms, platform and payload
  weight; the lumped model of the nominal masses). Not geometry: it changes with the pose's load, which is
  what the learned residual (:mod:`delta_pin.calibrate.residual`) is for.
"""

from __future__ import annotations

import numpy as np

from ..errors import as_real
from ..params import DeltaParams, LegGeometry
from .kinematic_model import platform_positions
from .measurements import Measurements

DEG = np.pi / 180.0


def perturbed_robot(nominal: DeltaParams, rng: np.random.Generator, *, length_error: float = 2e-3,
                    angle_error: float = 0.5 * DEG) -> DeltaParams:
    """``nominal`` with every leg's lengths, azimuth and encoder offset moved by uniform random errors.

    Args:
        length_error: the bound of the length errors [m]; angle_error: of the azimuth and offset errors [rad].
    """
    length_error, angle_error = as_real(length_error, "length_error"), as_real(angle_error, "angle_error")
    legs = []
    for leg in nominal.legs:
        dl = rng.uniform(-length_error, length_error, 4)
        da = rng.uniform(-angle_error, angle_error, 2)
        legs.append(LegGeometry(leg.L1 + dl[0], leg.L2 + dl[1], leg.RA + dl[2], leg.RB + dl[3],
                                leg.azimuth + da[0], leg.encoder_offset + da[1]))
    return nominal.with_legs(legs)


def holding_torques(params: DeltaParams, positions: np.ndarray) -> np.ndarray:
    """The static motor torques [N·m] (N, 3) that hold the platform at rest at ``positions`` (N, 3) [m]."""
    from ..dynamics.dispatch import torques
    from ..kinematics import joint_motion

    return np.asarray(torques(params, joint_motion(params, positions), "pinocchio", "lumped"))


def deflection_angles(params: DeltaParams, positions: np.ndarray, compliance: float) -> np.ndarray:
    """Δθ = −compliance·τ_hold [rad] (N, 3): the arm tips' sag under the holding torques, as arm angles.

    Args:
        params: the robot whose (nominal) masses load the arms; compliance: [rad/(N·m)], ≥ 0.
    """
    compliance = as_real(compliance, "compliance")
    return -compliance * holding_torques(params.replace(dL1=(0.0,) * 3, dL2=(0.0,) * 3, dRA=(0.0,) * 3,
                                                        dRB=(0.0,) * 3, encoder_offsets=(0.0,) * 3), positions)


def measure(truth: DeltaParams, theta_enc: np.ndarray, rng: np.random.Generator, *, noise: float = 2e-5,
            compliance: float = 0.0, sigma_column: bool = False) -> tuple[Measurements, np.ndarray]:
    """Simulated measurements of ``truth`` at encoder angles (N, 3) [rad].

    Args:
        noise: σ of the Gaussian noise on each coordinate [m]; compliance: the arms' [rad/(N·m)] (0: rigid);
        sigma_column: give the measurements their σ (a ``sigma_m`` column).

    Returns:
        the measurements (the noisy positions) and the exact positions (N, 3) [m] of the (deflected) robot.
    """
    from .legs import parameter_vector

    theta_enc = np.asarray(theta_enc, dtype=float)
    pi = parameter_vector(truth)
    exact, _ = platform_positions(pi, theta_enc)
    if compliance:
        exact, _ = platform_positions(pi, theta_enc + deflection_angles(truth, exact, compliance))
    measured = exact + rng.normal(0.0, noise, exact.shape) if noise > 0.0 else exact.copy()
    sigma = np.full(len(exact), noise) if sigma_column and noise > 0.0 else None
    return Measurements(theta_enc, measured, sigma), exact
