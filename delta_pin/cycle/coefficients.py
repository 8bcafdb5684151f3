"""Torque coefficients along a path: τ(s, ṡ, s̈) = a(s)·s̈ + b(s)·ṡ² + c(s), exactly.

Along a path p(s) (s the arc length, |p′| = 1) a platform motion is v = p′·ṡ and a = p′·s̈ + p″·ṡ².
Inverse dynamics is affine in the accelerations and quadratic in the velocities (no friction), so

    c = τ(p, 0, 0),   a = τ(p, 0, p′) − c,   b = τ(p, p′, p″) − c,

three batched inverse-dynamics calls on a grid — the structured Pinocchio solver by default, or
Method A (``method="lagrange"``) — and the motor speeds are θ̇ = θ′(s)·ṡ with θ′ the motor rates
of the unit-speed motion.

**Motor friction** (``viscous_friction`` b_f, ``coulomb_friction`` c_f) is not part of a, b, c: they are
the rigid mechanism's (computed on the robot without friction, :func:`rigid_params`). Moving forward
along the path (ṡ ≥ 0), θ̇ = θ′·ṡ, so the friction torque f = b_f·θ̇ + c_f·sign θ̇ is

    f = φ(s)·ṡ + χ(s)   (ṡ > 0),   f = 0   (ṡ = 0),   φ = b_f·θ′,  χ = c_f·sign θ′,

(:attr:`PathDynamics.viscous`, :attr:`PathDynamics.coulomb`) and the motors' torque is
τ = a·s̈ + b·ṡ² + c + f. The timing solvers fold f into each motor's torque window at its speed: the
mechanism's torque must lie in [lo(θ̇) − f, hi(θ̇) − f] (:mod:`delta_pin.cycle.timing.phase_plane`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from ..dynamics.dispatch import torques
from ..dynamics.friction import has_friction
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
        params: the robot (with reflected rotor inertia, payload, motor friction) the coefficients belong to.
        s: (N,) uniform grid [m], s_0 = 0, s_{N−1} = length.
        p, dp, ddp: (N, 3) p(s) [m], p′(s) [1], p″(s) [1/m].
        a: (N, 3) [N·m·s²/m], b: (N, 3) [N·m·s²/m²], c: (N, 3) [N·m] — τ = a·s̈ + b·ṡ² + c of the rigid
            mechanism (the friction f adds to it: :meth:`friction`).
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
        """τ = a·s̈ + b·ṡ² + c (+ the friction f, moving forward: ṡ = √x) (N, 3) [N·m] for per-point s̈ [m/s²] and
        ṡ² [m²/s²], each (N,) or scalar."""
        sdd = np.broadcast_to(np.asarray(sdd, dtype=float), self.s.shape)[:, None]
        xs = np.broadcast_to(np.asarray(x, dtype=float), self.s.shape)
        tau = self.a * sdd + self.b * xs[:, None] + self.c
        return tau + self.friction(xs) if self.has_friction else tau

    @property
    def has_friction(self) -> bool:
        """Whether the motors of :attr:`params` have friction (the timing then folds it into the windows)."""
        return has_friction(self.params)

    @property
    def viscous(self) -> np.ndarray:
        """φ = b_f·θ′ (N, 3) [N·m·s/m]: the viscous friction torque per unit path speed ṡ."""
        return np.asarray(self.params.viscous_friction) * self.dtheta

    @property
    def coulomb(self) -> np.ndarray:
        """χ = c_f·sign θ′ (N, 3) [N·m]: the Coulomb friction torque while the platform moves forward (ṡ > 0)."""
        return np.asarray(self.params.coulomb_friction) * np.sign(self.dtheta)

    def friction(self, x: npt.ArrayLike) -> np.ndarray:
        """The friction torque f = φ·ṡ + χ·sign ṡ (N, 3) [N·m] at per-point ṡ² = x ≥ 0 (ṡ = √x ≥ 0, forward).

        Raises:
            InvalidParametersError: x not a finite scalar or (N,) array of values ≥ 0.
        """
        xs = as_float_array(x, "x")
        if xs.shape not in ((), self.s.shape) or not np.all(np.isfinite(xs)) or np.any(xs < 0.0):
            raise InvalidParametersError(f"x (ṡ² [m²/s²]) must be a finite scalar or ({len(self.s)},) array ≥ 0, "
                                         f"got shape {xs.shape}", "x", x)
        r = np.sqrt(np.broadcast_to(xs, self.s.shape))[:, None]
        return self.viscous * r + self.coulomb * np.sign(r)

    def __len__(self) -> int:
        return len(self.s)


def rigid_params(params: DeltaParams) -> DeltaParams:
    """``params`` without motor friction (the same object when it has none, so caches and results are unchanged)."""
    if not has_friction(params):
        return params
    return params.replace(viscous_friction=(0.0, 0.0, 0.0), coulomb_friction=(0.0, 0.0, 0.0))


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
    # a, b, c of the rigid mechanism: friction (b_f·θ̇ + c_f·sign θ̇) is not quadratic in ṡ (module doc)
    rigid = rigid_params(params)
    p, dp, ddp = path.evaluate(s)
    zero = np.zeros_like(p)
    rest = joint_motion(rigid, p, zero, zero)
    accel = joint_motion(rigid, p, zero, dp)
    moving = joint_motion(rigid, p, dp, ddp)
    c = torques(rigid, rest, method, mass_model)
    a = torques(rigid, accel, method, mass_model) - c
    b = torques(rigid, moving, method, mass_model) - c
    return PathDynamics(path=path, params=params, s=s, p=p, dp=dp, ddp=ddp, a=a, b=b, c=c,
                        dtheta=moving.theta_dot, kappa=np.linalg.norm(ddp, axis=1), mass_model=mass_model,
                        method=method)


