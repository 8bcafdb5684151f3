"""Measurement poses that make the calibration's parameters observable: the O1 index, maximized.

The O1 index of a pose set (Borm and Menq's observability index, in its product form) is the product of
the singular values of the scaled identification Jacobian over the identifiable parameters, i.e.
√det(JᵀJ): the D-optimality criterion, which the parameters' confidence ellipsoid's volume is inversely
proportional to. :func:`plan_poses` draws candidate poses inside the effective workspace (box, joint
and singularity limits: :func:`~delta_pin.workspace_limits.effective_mask`), picks N greedily (each addition the
candidate that raises det(JᵀJ) most, by the determinant lemma det(A + BᵀB) = det A·det(I + B A⁻¹ Bᵀ),
for all candidates at once) and then exchanges poses (Fedorov's exchange: remove one, add the best)
while the determinant grows.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import InfeasibleError, InvalidParametersError, as_count
from ..kinematics import inverse_kinematics
from ..params import DeltaParams
from ..workspace_limits import effective_mask
from .identifiability import Identifiability, analyse
from .kinematic_model import N_PARAMS, identification_jacobian
from .legs import column_scales, parameter_vector

DEFAULT_CANDIDATES = 2000
"""Candidate poses drawn by default. More candidates raise O1 further (for 40 poses on the thesis robot: 90 from 2000,
159 from 8000, i.e. the geometric mean of the 15 singular values 1.35 → 1.40) at a proportional cost (0.5 s → 4.7 s):
the default favours a quick plan; ``--candidates`` buys more."""
MAX_POSES = 1000
"""The largest plan (a tracker session measures tens to a few hundred poses)."""
EXCHANGE_PASSES = 4
"""Exchange passes at most (each visits every pose of the plan once); they stop when a pass gains nothing."""
RANDOM_DRAWS = 21
"""Random pose sets of the same size whose O1 the plan is compared with (their median)."""
REGULARIZATION = 1e-9
"""The greedy start A₀ = this × trace-scale × I lets the first picks be compared (any small value picks the
same first pose; it is removed before O1 is reported)."""


def workspace_poses(params: DeltaParams, count: int, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    """``count`` random platform positions inside the effective workspace and their encoder angles.

    Uniform in the workspace box, kept where :func:`~delta_pin.workspace_limits.effective_mask` holds.

    Returns:
        positions (count, 3) [m] and encoder angles (count, 3) [rad] (the nominal robot's IK).

    Raises:
        InfeasibleError: fewer than 1 % of the box's points are in the effective workspace.
    """
    count = as_count(count, "count")
    lo = np.array([params.x_min, params.y_min, params.z_min])
    hi = np.array([params.x_max, params.y_max, params.z_max])
    found: list[np.ndarray] = []
    have, drawn = 0, 0
    while have < count:
        batch = rng.uniform(lo, hi, size=(max(256, 2 * (count - have)), 3))
        drawn += len(batch)
        keep = batch[effective_mask(params, batch)]
        found.append(keep)
        have += len(keep)
        if have < count and drawn > 100 * count:
            raise InfeasibleError(f"only {have} of {drawn} random points of the workspace box are in the effective "
                                  f"workspace; {count} poses are needed", "effective workspace points",
                                  count, have)
    positions = np.concatenate(found)[:count]
    return positions, params.encoder_angles(inverse_kinematics(params, positions))


def scaled_jacobian(params: DeltaParams, theta_enc: np.ndarray) -> np.ndarray:
    """The identification Jacobian of the nominal robot at encoder angles (N, 3), columns scaled: (N, 3, 18)."""
    return identification_jacobian(parameter_vector(params), theta_enc) * column_scales(params)


def o1_index(jacobian: np.ndarray, free: np.ndarray) -> float:
    """O1 = the product of the singular values of the scaled Jacobian's free columns ((N, 3, 18) or (3N, 18))."""
    sv = np.linalg.svd(np.reshape(jacobian, (-1, N_PARAMS))[:, free], compute_uv=False)
    return float(np.prod(sv))


@dataclass(frozen=True)
class PosePlan:
    """N planned measurement poses.

    Attributes:
        positions: (N, 3) nominal platform positions [m]; theta: (N, 3) encoder angles [rad] to command.
        o1: the plan's O1 index; o1_random: the median O1 of :data:`RANDOM_DRAWS` random sets of N
            candidates; candidates: how many candidates it was chosen from.
        identifiability: of the candidate set (what any plan can identify at most).
    """

    positions: np.ndarray
    theta: np.ndarray
    o1: float
    o1_random: float
    candidates: int
    identifiability: Identifiability

    @property
    def gain(self) -> float:
        """O1 of the plan over the random sets' median."""
        return self.o1 / self.o1_random

    def summary(self) -> dict[str, object]:
        """JSON-ready figures of the plan."""
        n_free = int(np.sum(self.identifiability.free))
        return {"poses": len(self.positions), "candidates": self.candidates, "o1": self.o1,
                "o1_random_median": self.o1_random, "o1_gain": self.gain,
                "o1_geometric_mean": self.o1 ** (1.0 / n_free), "identifiable": n_free,
                "fixed": list(self.identifiability.fixed)}


def plan_poses(params: DeltaParams, count: int, *, candidates: int = DEFAULT_CANDIDATES, seed: int = 0) -> PosePlan:
    """Choose ``count`` measurement poses that maximize O1 (greedy, then exchanges) among random candidates.

    Args:
        count: poses wanted, from the fewest that identify every identifiable parameter (5 for 15 of them)
            up to :data:`MAX_POSES` and ``candidates``.
        candidates: random poses in the effective workspace to choose from; seed: their random generator's.

    Raises:
        InvalidParametersError: ``count`` or ``candidates`` out of range.
        InfeasibleError: the effective workspace is too small to draw the candidates.
    """
    count, candidates = as_count(count, "count"), as_count(candidates, "candidates")
    rng = np.random.default_rng(as_count(seed, "seed", 0))
    positions, theta = workspace_poses(params, candidates, rng)
    jac = scaled_jacobian(params, theta)  # (K, 3, 18)
    ident = analyse(jac.reshape(-1, N_PARAMS))
    free = ident.free
    least = -(-ident.rank // 3)
    if not least <= count <= min(MAX_POSES, candidates):
        raise InvalidParametersError(f"the plan's pose count must lie in [{least}, {min(MAX_POSES, candidates)}] "
                                     f"({ident.rank} identifiable parameters, 3 equations per pose; at most "
                                     f"{MAX_POSES} and the {candidates} candidates), got {count}", "count", count)
    b = jac[:, :, free]  # (K, 3, n)
    chosen = _greedy_exchange(b, count)
    o1 = o1_index(jac[chosen], free)
    draws = [o1_index(jac[rng.choice(candidates, count, replace=False)], free) for _ in range(RANDOM_DRAWS)]
    return PosePlan(positions[chosen], theta[chosen], o1, float(np.median(draws)), candidates, ident)


def _gains(b: np.ndarray, a_inv: np.ndarray) -> np.ndarray:
    """log det(I₃ + B_k A⁻¹ B_kᵀ) for every candidate block B_k (K, 3, n)."""
    m = (b @ a_inv) @ b.transpose(0, 2, 1) + np.eye(3)  # batched matmuls: far faster than one einsum
    sign, logdet = np.linalg.slogdet(m)
    return np.where(sign > 0.0, logdet, -np.inf)


def _greedy_exchange(b: np.ndarray, count: int) -> np.ndarray:
    """Indices of ``count`` blocks of ``b`` (K, 3, n) with a large det(Σ B_kᵀB_k): greedy, then exchanges."""
    k, _, n = b.shape
    info = np.einsum("kin,kim->kmn", b, b)  # B_kᵀB_k (K, n, n)
    scale = float(np.trace(info.sum(axis=0))) / n
    a = REGULARIZATION * scale * np.eye(n)
    taken = np.zeros(k, dtype=bool)
    chosen: list[int] = []
    for _ in range(count):
        gains = _gains(b, np.linalg.inv(a))
        gains[taken] = -np.inf
        best = int(np.argmax(gains))
        chosen.append(best)
        taken[best] = True
        a += info[best]
    a -= REGULARIZATION * scale * np.eye(n)
    for _ in range(EXCHANGE_PASSES):
        improved = False
        for slot in range(count):
            old = chosen[slot]
            reduced = a - info[old]
            sign, _ = np.linalg.slogdet(reduced)
            if sign <= 0.0:  # the others alone are rank-deficient: this pose is needed where it is
                continue
            gains = _gains(b, np.linalg.inv(reduced))
            gains[taken] = -np.inf
            gains[old] = _gains(b[old:old + 1], np.linalg.inv(reduced))[0]
            best = int(np.argmax(gains))
            if best != old and gains[best] > gains[old] + 1e-12:
                taken[old], taken[best] = False, True
                chosen[slot] = best
                a = reduced + info[best]
                improved = True
        if not improved:
            break
    return np.array(chosen)
