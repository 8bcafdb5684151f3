"""Base parameters: the combinations of standard parameters that the torques actually depend on.

Many standard parameters never move a motor (the platform only translates, so its inertia tensor
and first moments are invisible) and others only act together (a point at the elbow moves with
the arm, so the elbow link's mass only adds L1² to the arm's shaft inertia and L1 to its first
moment). A regressor W (rows: samples × motors, columns: parameters) evaluated on generic states
has the numerical rank r of the identifiable set; the base parameters are r independent columns
W_I and the rest expressed through them, ``W_D = W_I·β``, so ``W·π = W_I·(π_I + β·π_D)`` and the
base parameters are ``π_b = K·π`` with ``K = [1 | β]`` (columns re-ordered).

Finding them: the columns are scaled to unit norm (so that units do not decide) and factorized by
QR with column pivoting (SciPy's ``qr(pivoting=True)``); the rank is the number of pivots whose
|R_kk| exceeds :data:`RANK_TOL` of the first. Which columns are the pivots is then chosen in a
fixed order of preference (:func:`preference`, the physically meaningful ones first: the platform's
mass, each arm's shaft inertia and first moments, then the rest as listed), each kept if its
residual after the columns already kept exceeds :data:`RANK_TOL` of its norm — Gram–Schmidt
pivoting in that order, which gives the same rank and readable names.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import scipy.linalg

from ..errors import InvalidParametersError
from .regressor import unit_of

RANK_TOL = 1e-8
"""Relative size below which a pivot (or a residual column) counts as zero: the regressor's entries are
exact to ~1e-15 relative, so 1e-8 separates structural zeros (~1e-15) from weak directions (≥ 1e-4 on the
generic states of :func:`~delta_pin.identify.estimate.delta_base_parameters`)."""

COEFF_TOL = 1e-9
"""Coefficients of β smaller than this are rounding residue and set to 0."""

_PREFERRED = ("platform.m", *(f"arm{i}.{p}" for p in ("Iyy", "mcx", "mcz") for i in (1, 2, 3)))

WORDS = {
    "platform.m": "platform-side mass: the platform, the payload and the forearms' shares at the platform joints",
    **{f"arm{i}.Iyy": f"arm {i}'s inertia about its shaft, incl. the rotor and the elbow's and forearm's shares"
       for i in (1, 2, 3)},
    **{f"arm{i}.mcx": f"arm {i}'s first moment along the arm (its gravity moment / g), incl. the elbow's share"
       for i in (1, 2, 3)},
    **{f"arm{i}.mcz": f"arm {i}'s first moment across the arm, in its plane (a centre of mass off the arm line)"
       for i in (1, 2, 3)},
    **{f"viscous{i}": f"motor {i}'s viscous friction" for i in (1, 2, 3)},
    **{f"coulomb{i}": f"motor {i}'s Coulomb friction" for i in (1, 2, 3)},
}
"""Words for the base parameters led by these names; the others are described by their formula."""


def preference(names: Sequence[str]) -> list[int]:
    """Column order of preference for the pivots: :data:`_PREFERRED` first, then the rest in the given order."""
    first = [names.index(n) for n in _PREFERRED if n in names]
    return first + [k for k in range(len(names)) if k not in first]


@dataclass(frozen=True)
class BaseParameters:
    """The base parameters of a regressor's columns.

    Attributes:
        names: the columns' (standard) parameter names, (n,).
        independent: (r,) column indices of the pivots, in pivot order; each base parameter is led by one.
        combination: K (r, n) with ``π_b = K·π``.
    """

    names: tuple[str, ...]
    independent: np.ndarray
    combination: np.ndarray

    @property
    def rank(self) -> int:
        return int(self.independent.size)

    @property
    def labels(self) -> list[str]:
        """The leading standard parameter's name of each base parameter."""
        return [self.names[k] for k in self.independent]

    def formula(self, j: int) -> str:
        """Base parameter j as a sum of standard parameters, e.g. ``arm1.Iyy + 0.3844·elbow1.m``."""
        row = self.combination[j]
        lead = self.names[int(self.independent[j])]
        terms = [lead]
        for k in np.flatnonzero(row):
            if k == self.independent[j]:
                continue
            c = row[k]
            terms.append(f"{'−' if c < 0 else '+'} {abs(c):.6g}·{self.names[k]}")
        return " ".join(terms)

    def description(self, j: int) -> str:
        """Base parameter j in words (for the known leaders) and as a formula."""
        lead = self.names[int(self.independent[j])]
        words = WORDS.get(lead)
        return f"{words}: {self.formula(j)}" if words else self.formula(j)

    def unit(self, j: int) -> str:
        return unit_of(self.names[int(self.independent[j])])

    def values(self, pi: np.ndarray) -> np.ndarray:
        """π_b = K·π for standard parameters π (n,) or (…, n)."""
        return np.asarray(pi, dtype=float) @ self.combination.T


def column_rank(w: np.ndarray) -> tuple[int, np.ndarray]:
    """Numerical rank of W (m, n) and the unit-norm scaling used (n,): pivoted QR of the scaled columns."""
    norms = np.linalg.norm(w, axis=0)
    live = norms > 0.0
    scaled = w[:, live] / norms[live]
    if scaled.shape[1] == 0:
        return 0, norms
    r = scipy.linalg.qr(scaled, mode="r", pivoting=True)[0]
    diag = np.abs(np.diag(r))
    return int(np.sum(diag > RANK_TOL * diag[0])), norms


def base_parameters(w: np.ndarray, names: Sequence[str]) -> BaseParameters:
    """The base parameters of regressor W (m, n) with column names ``names`` (see the module docstring).

    Raises:
        InvalidParametersError: W not a finite (m, n) array with n names.
    """
    w = np.asarray(w, dtype=float)
    names = tuple(names)
    if w.ndim != 2 or w.shape[1] != len(names) or not np.all(np.isfinite(w)):
        raise InvalidParametersError(f"the regressor must be a finite (m, {len(names)}) array, got shape {w.shape}",
                                     "regressor", w.shape)
    rank, norms = column_rank(w)
    kept: list[int] = []
    basis = np.zeros((w.shape[0], 0))
    for k in preference(names):
        if norms[k] == 0.0 or len(kept) == rank:
            continue
        c = w[:, k] / norms[k]
        residual = c - basis @ (basis.T @ c)
        size = np.linalg.norm(residual)
        if size > RANK_TOL:
            kept.append(k)
            basis = np.column_stack([basis, residual / size])
    independent = np.array(kept, dtype=int)
    combination = np.zeros((len(kept), len(names)))
    combination[np.arange(len(kept)), independent] = 1.0
    dependent = np.array([k for k in range(len(names)) if k not in kept and norms[k] > 0.0], dtype=int)
    if dependent.size and independent.size:
        beta = np.linalg.lstsq(w[:, independent], w[:, dependent], rcond=None)[0]
        beta[np.abs(beta) < COEFF_TOL] = 0.0
        combination[:, dependent] = beta
    return BaseParameters(names=names, independent=independent, combination=combination)
