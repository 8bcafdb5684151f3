"""Dynamic identification: masses, rotor inertias and friction of a delta from measured motions and motor torques.

**What is identified.** The torques are linear in the standard parameters (:mod:`.regressor`); the
identified model is a mass model's family π(ξ) = π₀ + D·ξ with the free fields ξ of :mod:`.family`
(by default ``m1``, ``mp`` and each motor's rotor inertia; with ``rotor=False`` ``m1``, ``m2``, ``mp``), so
``τ = Y_c·D·ξ + Y_c·π₀ + Y_f·φ``: linear least squares in ξ and the friction φ. Either set of free fields
maps one to one onto the base parameters it moves, so the written file reproduces the identified
parameters exactly: its regressor times its standard parameters is Y·θ̂ (tested). Other splits are
equally exact (say a lighter forearm and a heavier platform); the one written keeps the fixed fields.

**Estimation.** Weighted least squares in two steps (Gautier's): an ordinary fit gives each motor's
residual RMS σ_i, then the rows of motor i are weighted by 1/σ_i and refitted. Physical consistency
enters as bounds (SciPy's ``lsq_linear``, bounded-variable least squares): masses ≥ 0, rotor inertias ≥
``rotor_min`` (0, or a motor file's reflected inertia) and friction ≥ 0; a bound that is active is
reported. The columns are scaled to unit norm first; the condition number reported is that of the
weighted, scaled regressor, and the standard errors are ``sqrt(diag(σ_w²·(AᵀA)⁻¹))`` of the weighted
problem (unconstrained; at an active bound they overstate what the bound leaves; they take the residual
for white noise, so a systematic model error, correlated over many samples, is understated by them).

**Base parameters.** :func:`delta_base_parameters` finds the full set of the delta's base parameters
(all 100 standard parameters, per leg, :mod:`.base`) on generic states; the identified model's values of
those the free fields move are reported with words, so that they can be set next to another model's
(the ADAMS model's known values).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from functools import lru_cache

import numpy as np
import scipy.optimize

from ..description import check_mass_model
from ..dynamics import delta_model
from ..errors import InvalidParametersError, as_real, check_batch
from ..kinematics import JointMotion, joint_motion
from ..motion import take
from ..params import DeltaParams
from ..workspace_limits import effective_mask
from .base import RANK_TOL, BaseParameters, base_parameters, column_rank
from .family import MEANING, UNITS, MassFamily, field_overrides, fixed_fields, free_fields, mass_family
from .regressor import FRICTION, STANDARD, closed_loop_regressor, friction_regressor

CHUNK = 2000
"""Samples whose full regressor is held at a time (about 30 MB)."""

GENERIC_SAMPLES = 200
"""Random states (position in the workspace box, velocity ±1 m/s, acceleration ±20 m/s² per axis) on
which the delta's base parameters are found: 600 rows for 100 columns, rank 37 for the thesis robot."""


def friction_values(params: DeltaParams) -> np.ndarray:
    """φ = (viscous 1–3 [N·m·s/rad], Coulomb 1–3 [N·m]) of a robot, (6,)."""
    return np.concatenate([np.asarray(params.viscous_friction, dtype=float),
                           np.asarray(params.coulomb_friction, dtype=float)])


@lru_cache(maxsize=8)
def delta_base_parameters(params: DeltaParams) -> BaseParameters:
    """The delta's base parameters (all 100 standard ones, per leg) for the geometry of ``params``.

    Found on :data:`GENERIC_SAMPLES` random states (seeded: the same every call) inside the workspace box.
    """
    rng = np.random.default_rng(20210)
    lo = np.array([params.x_min, params.y_min, params.z_min])
    hi = np.array([params.x_max, params.y_max, params.z_max])
    points = lo + (hi - lo) * rng.uniform(0.05, 0.95, size=(8 * GENERIC_SAMPLES, 3))
    points = points[effective_mask(params, points)][:GENERIC_SAMPLES]
    n = len(points)
    if n < 20:  # a workspace box far from the reachable space: fall back to FK of random motor angles
        from ..kinematics import forward_kinematics
        points = np.atleast_2d(forward_kinematics(params, rng.uniform(-0.3, 0.6, size=(GENERIC_SAMPLES, 3))))
        n = len(points)
    jm = joint_motion(params, points, rng.uniform(-1.0, 1.0, (n, 3)), rng.uniform(-20.0, 20.0, (n, 3)))
    w = closed_loop_regressor(delta_model(params, "lumped"), jm).reshape(3 * n, len(STANDARD))
    return base_parameters(w, STANDARD)


def identification_regressor(family: MassFamily, joints: JointMotion, friction: bool = True
                             ) -> tuple[np.ndarray, np.ndarray]:
    """Φ (N, 3, k) and the fixed part τ₀ (N, 3) [N·m] with τ = Φ·θ + τ₀, θ = (ξ, φ) or ξ (the family's free
    fields ξ, then the six friction coefficients φ).

    Without ``friction`` the robot's own friction is part of τ₀.
    """
    model = delta_model(family.params, "lumped")  # the regressor depends on the geometry only
    n = len(joints)
    phi = np.empty((n, 3, len(family.names)))
    offset = np.empty((n, 3))
    for start in range(0, n, CHUNK):  # Y_c is (N, 3, 100) and its open-chain part (N, 12, 100): in chunks
        idx = np.arange(start, min(start + CHUNK, n))
        yc = closed_loop_regressor(model, take(joints, idx))
        phi[idx], offset[idx] = yc @ family.D, yc @ family.pi0
    yf = friction_regressor(joints.theta_dot)
    if friction:
        return np.concatenate([phi, yf], axis=2), offset
    return phi, offset + yf @ friction_values(family.params)


def model_torques(params: DeltaParams, mass_model: str, joints: JointMotion) -> np.ndarray:
    """The motor torques [N·m] (N, 3) of ``params`` with ``mass_model``, friction included, through the regressor:
    ``Y_c·π(params) + Y_f·φ(params)`` (equal to the inverse dynamics plus the friction torques)."""
    family = mass_family(params, mass_model)
    phi, offset = identification_regressor(family, joints, False)
    return phi @ family.given + offset


@dataclass(frozen=True)
class Identification:
    """The result of :func:`identify`.

    Attributes:
        params: the identified robot (the free fields and, if identified, the friction replaced).
        mass_model: the layout identified.
        names: the identified parameters (the family's free fields, :data:`~.family.FREE` or
            :data:`~.family.FREE_NO_ROTOR`, then the friction names if identified).
        values, se: their estimates and standard errors (k,) [kg; kg·m²; N·m·s/rad; N·m].
        at_bound: (k,) bool, the estimates held at a physical bound (0, or ``rotor_min`` for a rotor).
        condition_number: of the weighted regressor with unit-norm columns.
        sigma: (3,) residual RMS per motor of the first (ordinary) fit, the weights' σ [N·m].
        rms: (3,) residual RMS per motor of the final fit [N·m]; samples: N.
        base: the delta's base parameters; base_rows: the ones the free fields move;
        base_values: their values in the identified model (``base.values(π(ξ̂))[base_rows]``).
    """

    params: DeltaParams
    mass_model: str
    names: tuple[str, ...]
    values: np.ndarray
    se: np.ndarray
    at_bound: np.ndarray
    condition_number: float
    sigma: np.ndarray
    rms: np.ndarray
    samples: int
    base: BaseParameters
    base_rows: np.ndarray
    base_values: np.ndarray
    family: MassFamily = field(repr=False)

    @property
    def friction(self) -> bool:
        """Whether the friction was identified."""
        return len(self.names) > len(self.family.names)

    @property
    def rotor(self) -> bool:
        """Whether the rotor inertias were identified."""
        return "rotor1" in self.names

    @property
    def fixed(self) -> tuple[str, ...]:
        """The fields kept at the given robot's values (:func:`~.family.fixed_fields`)."""
        return fixed_fields(self.rotor, self.friction)

    def predict(self, joints: JointMotion) -> np.ndarray:
        """Motor torques [N·m] (N, 3) of the identified model for a joint motion (through the regressor)."""
        phi, offset = identification_regressor(self.family, joints, self.friction)
        return phi @ self.values + offset

    def summary(self) -> dict:
        """JSON-ready figures: parameters with units and standard errors, fixed fields, fit quality, base parameters."""
        fixed = {name: getattr(self.params, name) for name in self.fixed}
        return {
            "mass_model": self.mass_model, "samples": self.samples,
            "parameters": {n: {"value": float(v), "se": float(s), "unit": UNITS[n], "meaning": MEANING[n],
                               "at_bound": bool(b)}
                           for n, v, s, b in zip(self.names, self.values, self.se, self.at_bound, strict=True)},
            "fixed_by_choice": fixed,
            "condition_number": float(self.condition_number),
            "residual_rms_Nm": self.rms.tolist(), "first_fit_rms_Nm": self.sigma.tolist(),
            "base_parameters": [{"name": self.base.labels[j], "unit": self.base.unit(j),
                                 "description": self.base.description(j), "value": float(v)}
                                for j, v in zip(self.base_rows, self.base_values, strict=True)],
        }


KINDS = {"platform.m": "the platform-side mass", "Iyy": "the arms' inertia about their shafts",
         "mcx": "the arms' first moment along the arm (their gravity moment)",
         "mcz": "the arms' first moment across the arm"}
"""Short words for the base parameters a singular regressor cannot see (by their leader's kind)."""


def _kind(label: str) -> str:
    if label in KINDS:
        return KINDS[label]
    part = label.split(".")[-1]
    return KINDS[part] if label.startswith("arm") and part in KINDS else f"the base parameter led by {label}"


def _unseen(a: np.ndarray, names: tuple[str, ...], family: MassFamily, scale: np.ndarray) -> str:
    """Words for the directions of θ that the (column-scaled) regressor ``a`` cannot see: the parameters
    involved and the base parameters of the delta that those directions would change."""
    _, s, vt = np.linalg.svd(a, full_matrices=False)
    null = vt[s <= RANK_TOL * s[0]] if s[0] > 0 else vt
    base = delta_base_parameters(family.params)
    involved: list[str] = []
    kinds: list[str] = []
    for z in null:
        involved += [names[k] for k in np.flatnonzero(np.abs(z) > 0.2 * np.abs(z).max())]
        delta = z / np.where(scale > 0, scale, 1.0)
        moved = base.values(family.D @ delta[:len(family.names)])
        if np.abs(moved).max() > 0:
            kinds += [_kind(base.labels[j]) for j in np.flatnonzero(np.abs(moved) > 0.2 * np.abs(moved).max())]
    friction = [n for n in involved if n in FRICTION]
    text = ", ".join(n for n in dict.fromkeys(involved) if n not in FRICTION)
    if kinds:
        text += f" apart ({len(null) - len(set(friction))} combination(s) of {', '.join(dict.fromkeys(kinds))})"
    if friction:
        text += ("; " if text else "") + f"friction {', '.join(sorted(set(friction)))} (a motor that does not move)"
    return text


def min_samples(friction: bool = True, rotor: bool = True) -> int:
    """Samples an identification needs at least: one per identified parameter (5 inertial with the rotors or 3
    masses without, 6 friction), so that the 3 rows per sample leave twice as many residuals as parameters for
    the standard errors."""
    return len(free_fields(rotor)) + (len(FRICTION) if friction else 0)


MIN_SPEED = 0.05
"""Default of ``min_speed`` [rad/s]: samples with a motor slower than this are left out of the fit. Near rest
Coulomb friction is indeterminate (stiction holds any torque within ±c, where the model says c·sign 0 = 0):
on the MuJoCo plant with 2 N·m of Coulomb friction, keeping them biases the friction and leaves 0.58 N·m of
residual on a motor that reverses often; 0.05 rad/s drops about a quarter of an excitation's samples."""


def moving_mask(joints: JointMotion, min_speed: float = MIN_SPEED) -> np.ndarray:
    """(N,) bool: the samples :func:`identify` fits, those where every motor turns at ``min_speed`` [rad/s] or
    faster (see :data:`MIN_SPEED`)."""
    return np.all(np.abs(joints.theta_dot) >= min_speed, axis=1)


def identify(params: DeltaParams, joints: JointMotion, tau: np.ndarray, mass_model: str = "lumped", *,
             friction: bool = True, rotor: bool = True, rotor_min: float = 0.0,
             min_speed: float = MIN_SPEED) -> Identification:
    """Identify the free fields (:mod:`.family`) and the friction of ``mass_model`` from a joint motion and torques.

    Args:
        params: the nominal robot (geometry, g and the fixed fields are taken from it).
        joints: N samples of the robot's motion (closure-consistent, e.g. from
            :func:`~delta_pin.kinematics.joint_motion` or :func:`~delta_pin.identify.states.motion_from_motors`).
        tau: (N, 3) measured motor torques [N·m].
        friction: identify the six friction coefficients (else the robot's own are kept).
        rotor: identify each motor's rotor inertia with ``m1`` and ``mp`` (``m2`` fixed); else ``m1``, ``m2``, ``mp``
            with the robot's rotor inertias.
        rotor_min: the rotor inertias' lower bound [kg·m²] (a motor file's reflected inertia, when the file
            written is to hold only what exceeds it).
        min_speed: samples where some motor turns slower [rad/s] are left out (see :data:`MIN_SPEED`).

    Raises:
        InvalidParametersError: tau not a finite (N, 3) array, fewer samples than :func:`min_samples`, or a
            regressor that cannot see every parameter (naming the parameters and what they would change).
    """
    check_mass_model(mass_model)
    tau = check_batch(tau, "measured torques", samples=len(joints))[0]
    min_speed = as_real(min_speed, "min_speed", "rad/s")
    if not (math.isfinite(min_speed) and min_speed >= 0.0):
        raise InvalidParametersError(f"min_speed must be a finite speed ≥ 0 rad/s, got {min_speed}", "min_speed",
                                     min_speed)
    rotor_min = as_real(rotor_min, "rotor_min", "kg·m²")
    if not (math.isfinite(rotor_min) and rotor_min >= 0.0):
        raise InvalidParametersError(f"rotor_min must be a finite inertia ≥ 0 kg·m², got {rotor_min}", "rotor_min",
                                     rotor_min)
    free = free_fields(rotor)
    need = min_samples(friction, rotor)
    if len(joints) < need:
        raise InvalidParametersError(
            f"identification needs at least {need} samples (one per identified parameter: {', '.join(free)}"
            f"{' and 6 friction coefficients' if friction else ''}), got {len(joints)}", "samples", len(joints))
    moving = moving_mask(joints, min_speed)
    if np.count_nonzero(moving) < need:
        raise InvalidParametersError(
            f"only {np.count_nonzero(moving)} of the {len(joints)} samples have every motor turning at "
            f"{min_speed:g} rad/s or faster (below it Coulomb friction is indeterminate) and identification needs "
            f"at least {need}: a motion that stands still cannot show the arms' inertia or any friction; record "
            "one that moves every motor (delta-pin identify --excite writes one)", "samples", len(joints))
    joints, tau = take(joints, np.flatnonzero(moving)), tau[moving]
    family = mass_family(params, mass_model, rotor)
    phi, offset = identification_regressor(family, joints, friction)
    names = free + (FRICTION if friction else ())
    k = len(names)
    a = phi.reshape(-1, k)
    y = (tau - offset).reshape(-1)
    scale = np.linalg.norm(a, axis=0)
    live = np.where(scale > 0.0, scale, 1.0)
    rank, _ = column_rank(a)
    if rank < k or np.any(scale == 0.0):
        raise InvalidParametersError(
            f"the data ({len(joints)} samples) cannot identify every parameter, the regressor has rank {rank} of {k}: "
            f"it cannot see {_unseen(a / live, names, family, scale)}; record a motion that accelerates and moves "
            "every motor both ways (delta-pin identify --excite writes one)", "data", len(joints))
    lower = np.array([rotor_min if n.startswith("rotor") else 0.0 for n in names])

    def solve(rows: np.ndarray, target: np.ndarray) -> np.ndarray:
        sol = scipy.optimize.lsq_linear(rows / live, target, bounds=(lower * live, np.full(k, np.inf)),
                                        method="bvls", tol=1e-12)
        return np.asarray(sol.x) / live

    first = solve(a, y)
    dof = max(a.shape[0] - k, 1)
    resid = (y - a @ first).reshape(-1, 3)
    sigma = np.sqrt(np.sum(resid**2, axis=0) / (dof / 3.0))
    weight = 1.0 / np.maximum(sigma, 1e-9 * max(float(sigma.max()), 1e-300))
    w_rows = np.tile(weight, len(joints))
    aw, yw = a * w_rows[:, None], y * w_rows
    values = solve(aw, yw)
    rw = yw - aw @ values
    s2 = float(rw @ rw) / dof
    scaled = aw / np.linalg.norm(aw, axis=0)
    cond = float(np.linalg.cond(scaled))
    cov = np.linalg.pinv(aw.T @ aw) * s2
    se = np.sqrt(np.maximum(np.diag(cov), 0.0))
    at_bound = values <= lower + 1e-12 * live.max() / live
    values = np.where(at_bound, lower, values)
    rms = np.sqrt(np.mean(((y - a @ values).reshape(-1, 3)) ** 2, axis=0))
    xi = values[:len(free)]
    update = field_overrides(free, xi)
    if friction:
        update["viscous_friction"] = tuple(float(v) for v in values[len(free):len(free) + 3])
        update["coulomb_friction"] = tuple(float(v) for v in values[len(free) + 3:])
    identified = params.replace(**update)
    base = delta_base_parameters(params)
    moved = np.abs(base.combination @ family.D).max(axis=1)
    rows = np.flatnonzero(moved > 1e-12 * moved.max())
    base_values = base.values(family.standard(xi))[rows]
    return Identification(params=identified, mass_model=mass_model, names=names, values=values, se=se,
                          at_bound=at_bound, condition_number=cond, sigma=sigma, rms=rms, samples=len(joints),
                          base=base, base_rows=rows, base_values=base_values, family=family)
