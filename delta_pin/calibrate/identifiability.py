"""Which parameters measured positions can separate: the SVD of the scaled identification Jacobian.

The identification Jacobian of N poses, ∂p/∂π (3N × 18), its columns multiplied by the parameters'
nominal scales (:func:`~delta_pin.calibrate.legs.column_scales`) and its rows divided by the
measurement's σ, has 15 nonzero singular values for any rich set of poses, never 18:

* **RA and RB** enter a translating platform only through RA − RB (the sphere centre C_i holds
  RA_i − RB_i, nothing else does): RA_i + RB_i is invisible, three directions, one per leg. Here RB_i
  is fixed at its nominal value and RA_i absorbs the difference (the calibrated RA_i − RB_i is the
  identified quantity).
* Nothing else is lost **when the positions are measured in the base frame**, the frame the motors are
  placed in: a common rotation of the three azimuths rotates every position about z (the sum of the
  azimuth columns is ẑ × p, tested), a common change of the offsets moves all arms, a change of scale
  of all lengths scales p. Each leg's five remaining parameters (L1, L2, RA − RB, azimuth, offset) set
  its elbow circle's radius, its sphere radius, its centre's distance from the axis, its vertical
  plane and its phase, and a measured p pins each leg's sphere separately. (A tracker in a frame of
  its own would add six unknowns of the frame, of which the rotation about z trades against the
  azimuths' common part: not modelled here.)

:func:`analyse` finds the directions numerically (rank with a relative tolerance) and chooses which
parameters to fix by a preference order (RB last, so that it is RB that is fixed), column by column: a
column is free if it adds to the rank of the free ones. Each fixed parameter is described by the
combination of free ones it cannot be told apart from.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .kinematic_model import LEG_FIELDS, field_index, parameter_names

RANK_RTOL = 1e-8
"""A column adds to the rank when its part orthogonal to the free columns exceeds this × its norm;
a singular value below this × the largest is a lost direction. The structural ones are ~1e-16
(rounding); a weak but real direction of a poor pose set is ≳ 1e-4: 1e-8 separates the two."""

PREFERENCE = ("L1", "L2", "RA", "azimuth", "encoder_offset", "RB")
"""The order in which fields are made free (leg by leg within a field): the last ones get fixed."""


@dataclass(frozen=True)
class Identifiability:
    """What a set of poses can identify.

    Attributes:
        singular_values: (18,) of the scaled, weighted Jacobian, descending [m per scaled unit / σ].
        rank: the number of identifiable combinations.
        free: (18,) bool, the parameters fitted (the others stay at nominal).
        directions: for each fixed parameter, in π order, a sentence naming what it cannot be told
            apart from.
        condition: the condition number of the free columns (largest / smallest singular value).
    """

    singular_values: np.ndarray
    rank: int
    free: np.ndarray
    directions: tuple[str, ...]
    condition: float

    @property
    def fixed(self) -> tuple[str, ...]:
        """The names of the parameters fixed at nominal."""
        names = parameter_names()
        return tuple(names[k] for k in np.flatnonzero(~self.free))


def preference_order() -> list[int]:
    """π indices in :data:`PREFERENCE` order."""
    return [field_index(leg, name) for name in PREFERENCE for leg in (1, 2, 3)]


def analyse(jacobian: np.ndarray) -> Identifiability:
    """The identifiability of a scaled, weighted identification Jacobian (M, 18) (M = 3N rows)."""
    jacobian = np.asarray(jacobian, dtype=float)
    if jacobian.shape[0] > jacobian.shape[1]:
        # J = QR with orthonormal Q: R has J's singular values, column norms and every column's part
        # orthogonal to others, so everything below runs on 18 rows instead of 3N
        jacobian = np.asarray(np.linalg.qr(jacobian, mode="r"))
    sv = np.linalg.svd(jacobian, compute_uv=False)
    top = float(sv[0]) if sv.size else 0.0
    rank = int(np.sum(sv > RANK_RTOL * top)) if top > 0.0 else 0
    free = np.zeros(jacobian.shape[1], dtype=bool)
    basis = np.zeros((jacobian.shape[0], 0))
    for k in preference_order():
        column = jacobian[:, k]
        norm = float(np.linalg.norm(column))
        rest = column - basis @ (basis.T @ column)
        rest -= basis @ (basis.T @ rest)  # twice: Gram–Schmidt keeps its orthogonality to rounding
        if norm > 0.0 and np.linalg.norm(rest) > RANK_RTOL * norm and basis.shape[1] < rank:
            basis = np.hstack([basis, (rest / float(np.linalg.norm(rest)))[:, None]])
            free[k] = True
    names = parameter_names()
    directions = []
    if np.any(free):
        coef, *_ = np.linalg.lstsq(jacobian[:, free], jacobian[:, ~free], rcond=None)
    for j, k in enumerate(int(i) for i in np.flatnonzero(~free)):
        if not np.any(free):
            directions.append(f"{names[k]}: the poses see no parameter at all")
            continue
        terms = sorted(((float(c), names[i]) for c, i in zip(coef[:, j], np.flatnonzero(free), strict=True)
                        if abs(c) > 1e-3), key=lambda t: -abs(t[0]))
        if not terms:
            directions.append(f"{names[k]}: no effect on the platform at these poses")
            continue
        combination = " ".join(f"{'−' if c < 0 else '+'}{'' if m == 0 else ' '}{abs(c):.4g}·{n}"
                               for m, (c, n) in enumerate(terms)).removeprefix("+")
        text = f"{names[k]}: moves the platform exactly as {combination} does"
        leg, field = int(names[k][3]), names[k].split(".")[1]
        if field == "RB" and len(terms) == 1 and terms[0][1] == f"leg{leg}.RA" and abs(terms[0][0] + 1.0) < 1e-6:
            text += f" (RA and RB enter a translating platform only through RA − RB: fixed at nominal, leg{leg}.RA " \
                    f"carries the difference)"
        directions.append(text)
    kept = np.linalg.svd(jacobian[:, free], compute_uv=False) if np.any(free) else np.zeros(1)
    condition = float(kept[0] / kept[-1]) if kept[-1] > 0.0 else float("inf")
    return Identifiability(sv, rank, free, tuple(directions), condition)


def field_of(index: int) -> str:
    """The field name of π's entry ``index``."""
    return LEG_FIELDS[index % len(LEG_FIELDS)]
