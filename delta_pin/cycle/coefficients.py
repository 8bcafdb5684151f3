"""Torque coefficients along a path: τ(s, ṡ, s̈) = a(s)·s̈ + b(s)·ṡ² + c(s), exactly.

Along a path p(s) (s the arc length, |p′| = 1) a platform motion is v = p′·ṡ and a = p′·s̈ + p″·ṡ².
Inverse dynamics is affine in the accelerations and quadratic in the velocities (no friction), so

    c = τ(p, 0, 0),   a = τ(p, 0, p′) − c,   b = τ(p, p′, p″) − c,

three batched inverse-dynamics calls on a grid — the structured Pinocchio solver by default, or
Method A (``method="lagrange"``) — and the motor speeds are θ̇ = θ′(s)·ṡ with θ′ the motor rates
of the unit-speed motion.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from ..dynamics.dispatch import torques
from ..errors import InvalidParametersError, as_count, as_float_array
from ..kinematics import joint_motion
from ..params import DeltaParams
from .path import PlanarPath

#: Default number of grid points along a path.
DEFAULT_POINTS = 1000


@dataclass(frozen=True)
class PathDynamics:
    """Torque coefficients of a path on an arc-length grid (N points, motors last).

    Attributes:
        path: the path.
        params: the robot (with reflected rotor inertia, payload) the coefficients belong to.
        s: (N,) uniform grid [m], s_0 = 0, s_{N−1} = length.
        p, dp, ddp: (N, 3) p(s) [m], p′(s) [1], p″(s) [1/m].
        a: (N, 3) [N·m·s²/m], b: (N, 3) [N·m·s²/m²], c: (N, 3) [N·m] — τ = a·s̈ + b·ṡ² + c.
        dtheta: (N, 3) θ′(s) [rad/m] — motor speeds θ̇ = θ′·ṡ.
        kappa: (N,) |p″| [1/m].
        mass_model, method: the inverse dynamics used.
    """

    path: PlanarPath
    params: DeltaParams
    s: np.ndarray
    p: np.ndarray
    dp: np.ndarray
    ddp: np.ndarray
    a: np.ndarray
    b: np.ndarray
    c: np.ndarray
    dtheta: np.ndarray
    kappa: np.ndarray
    mass_model: str = "lumped"
    method: str = "pinocchio"

    @property
    def steps(self) -> np.ndarray:
        """Δ_i = s_{i+1} − s_i [m], (N − 1,)."""
        return np.diff(self.s)

    def torque(self, sdd: npt.ArrayLike, x: npt.ArrayLike) -> np.ndarray:
        """τ = a·s̈ + b·ṡ² + c (N, 3) [N·m] for per-point s̈ [m/s²] and ṡ² [m²/s²], each (N,) or scalar."""
        sdd = np.broadcast_to(np.asarray(sdd, dtype=float), self.s.shape)[:, None]
        x = np.broadcast_to(np.asarray(x, dtype=float), self.s.shape)[:, None]
        return self.a * sdd + self.b * x + self.c

    def __len__(self) -> int:
        return len(self.s)


def path_dynamics(params: DeltaParams, path: PlanarPath, grid: int | np.ndarray = DEFAULT_POINTS, *,
                  mass_model: str = "lumped", method: str = "pinocchio") -> PathDynamics:
    """a, b, c and θ′ of ``path`` on a grid (three batched inverse-dynamics calls).

    Args:
        params: the robot as it moves (include the payload and the reflected rotor inertia:
            :meth:`MotorParams.apply_to`).
        grid: a number of uniformly spaced points, or the increasing arc lengths [m] themselves
            (from 0 to the path length; see :func:`timing_grid`).
        method, mass_model: as :func:`delta_pin.dynamics.torques` (Method A is ``"lagrange"``).
    """
    if not isinstance(grid, (list, tuple, np.ndarray)):  # a number of points
        if as_count(grid, "grid", None) < 3:
            raise InvalidParametersError(f"a path grid needs at least 3 points, got {grid}", "grid", grid)
        s = np.linspace(0.0, path.length, int(grid))
    else:
        s = as_float_array(grid, "grid")
        if s.ndim != 1 or len(s) < 3 or not np.all(np.isfinite(s)) or s[0] != 0.0 \
                or abs(s[-1] - path.length) > 1e-12 * path.length or np.any(np.diff(s) <= 0.0):
            raise InvalidParametersError("a path grid must be ≥ 3 increasing arc lengths from 0 to the path length",
                                         "grid", s)
        s = s.copy()
        s[-1] = path.length
    if any(params.viscous_friction) or any(params.coulomb_friction):
        # τ = a·s̈ + b·ṡ² + c holds for the rigid mechanism only: friction adds b_f·θ̇ + c_f·sign θ̇
        raise InvalidParametersError(
            f"the cycle planner's path dynamics τ = a·s̈ + b·ṡ² + c has no motor-friction term; plan with "
            f"viscous_friction = coulomb_friction = 0 (got {params.viscous_friction} N·m·s/rad, "
            f"{params.coulomb_friction} N·m)", "viscous_friction", params.viscous_friction)
    p, dp, ddp = path.evaluate(s)
    zero = np.zeros_like(p)
    rest = joint_motion(params, p, zero, zero)
    accel = joint_motion(params, p, zero, dp)
    moving = joint_motion(params, p, dp, ddp)
    c = torques(params, rest, method, mass_model)
    a = torques(params, accel, method, mass_model) - c
    b = torques(params, moving, method, mass_model) - c
    return PathDynamics(path=path, params=params, s=s, p=p, dp=dp, ddp=ddp, a=a, b=b, c=c,
                        dtheta=moving.theta_dot, kappa=np.linalg.norm(ddp, axis=1), mass_model=mass_model,
                        method=method)


