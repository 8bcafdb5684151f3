"""The workspace limits a rotary delta derives from its own geometry, and the thesis's for its robot.

:class:`~delta_pin.params.DeltaParams` resolves every limit of :data:`ROBOT_LIMITS` not given to the
robot's own value: :data:`THESIS_LIMITS` on the thesis robot (its nominal L1, L2, RA, RB), and
:func:`derived_limits` on any other. The rest of the workspace limits (the motor-angle grid, the
passive-angle limits) are angles, the same for every robot: plain field defaults.

What is derived, and why (``docs/guide/workspace.md``):

* no determinant thresholds (0): |det J_x| has no unit but its workable range depends on the
  proportions, and |det J_θ| is in m³, so neither is one margin for every robot;
* the dexterity margin :data:`DEXTERITY_MIN` on σ_min/σ_max of J = J_x⁻¹·J_θ, which is scale-free
  and vanishes at both kinds of singularity: it replaces them;
* the box the other limits already imply, so that it removes nothing they admit: z from the lowest
  reach −max(L1 + L2) up to the base plane z = 0; x and y within the bounding box of the polygon the
  θ3 limits cut out (p·w_i = L2_i·cos θ3_i, w_i the shaft direction), cut to the horizontal reach
  max(|RA − RB| + L1 + L2); each bound widened by :data:`BOX_MARGIN` of the reach.

Nothing here depends on the rest of the package: it works on field values (name → SI), so that the
parameters can resolve their limits while they are being made.
"""

from __future__ import annotations

import functools
import itertools
import math
from collections.abc import Mapping
from typing import Any

import numpy as np

ROBOT_LIMITS = ("det_jx_min", "det_jtheta_min", "dexterity_min", "x_min", "x_max", "y_min", "y_max", "z_min", "z_max")
"""The workspace limits whose value depends on the robot (the fields of :class:`~delta_pin.params.DeltaParams`)."""

THESIS_LIMITS = {"det_jx_min": 0.6, "det_jtheta_min": 4e-3, "dexterity_min": 0.0, "x_min": -0.40, "x_max": 0.40,
                 "y_min": -0.40, "y_max": 0.40, "z_min": -0.75, "z_max": -0.30}
"""The thesis's limits for its robot: its determinant thresholds (det J_θ's in m³, so for that size only) and
its box [SI]; it used no dexterity margin."""

DEXTERITY_MIN = 0.2
"""The scale-free singularity margin of a robot given by its geometry: σ_min/σ_max of J = J_x⁻¹·J_θ > 0.2,
the floor ``delta-pin design`` uses (:class:`~delta_pin.design.DesignProblem`): for unit motor speeds the
platform speed varies at most 5 : 1 with the direction, and so (by duality) does the force the motors exert."""

BOX_MARGIN = 1e-6
"""Relative margin of a derived box beyond the bounds it is derived from [1] (of the robot's reach): the bounds
are suprema the open limits never attain, and rounding must not put an admitted point outside."""

_LENGTHS = ("L1", "L2", "RA", "RB")

LIMIT_INPUTS = (*_LENGTHS, *("d" + name for name in _LENGTHS), "motor_azimuths", "theta3_min", "theta3_max")
"""The fields :func:`derived_limits` reads (the caller checks them in range first)."""

_PAIRS = tuple(np.array(ab) for ab in zip(*itertools.combinations(range(10), 2), strict=True))
"""Every pair of the ten edges of the derived box's polygon (3 legs × 2 θ3 limits, 4 sides of the reach)."""


def derived_limits(p: Mapping[str, Any]) -> dict[str, float]:
    """Each limit of :data:`ROBOT_LIMITS` [SI] as a robot derives it from its field values ``p`` (name → SI;
    :data:`LIMIT_INPUTS` are read): see the module doc. Cached on those values (a robot is re-derived on every
    :meth:`~delta_pin.params.DeltaParams.replace`)."""
    return dict(_derived(*(p[name] for name in LIMIT_INPUTS)))


@functools.lru_cache(maxsize=256)
def _derived(*inputs: Any) -> tuple[tuple[str, float], ...]:
    p = dict(zip(LIMIT_INPUTS, inputs, strict=True))
    l1, l2, ra, rb = (np.array([p[name] + d for d in p["d" + name]], dtype=float) for name in _LENGTHS)
    reach_z = float(np.max(l1 + l2))
    reach_xy = float(np.max(np.abs(ra - rb) + l1 + l2))
    margin = BOX_MARGIN * reach_xy
    # θ3 ∈ (lo, hi) ⊂ [0, π] ⇒ p·w_i = L2_i cos θ3_i ∈ (L2_i cos hi, L2_i cos lo): a slab per leg; with the
    # reach square, half-planes n·q ≤ c whose polygon's corners are the feasible crossings of their edges
    az = np.asarray(p["motor_azimuths"], dtype=float)
    w = np.column_stack([-np.sin(az), np.cos(az)])
    normals = np.vstack([w, -w, np.eye(2), -np.eye(2)])
    bounds = np.concatenate([l2 * math.cos(p["theta3_min"]), -l2 * math.cos(p["theta3_max"]), np.full(4, reach_xy)])
    a, b = _PAIRS
    det = normals[a, 0] * normals[b, 1] - normals[a, 1] * normals[b, 0]
    crossing = np.abs(det) > 1e-9  # the two edges are not parallel
    a, b, det = a[crossing], b[crossing], det[crossing]
    q = np.column_stack([bounds[a] * normals[b, 1] - bounds[b] * normals[a, 1],
                         normals[a, 0] * bounds[b] - normals[b, 0] * bounds[a]]) / det[:, None]  # Cramer's rule
    feasible = np.all(q @ normals.T <= bounds + 1e-9 * reach_xy, axis=1)
    x0 = y0 = -reach_xy - margin
    x1 = y1 = reach_xy + margin  # the reach alone: the θ3 limits admit no point (the workspace is empty anyway)
    if np.any(feasible):
        (lo_x, lo_y), (hi_x, hi_y) = np.min(q[feasible], axis=0), np.max(q[feasible], axis=0)
        if lo_x < hi_x and lo_y < hi_y:  # else a degenerate polygon (a segment): the reach
            x0, y0, x1, y1 = lo_x - margin, lo_y - margin, hi_x + margin, hi_y + margin
    return (("det_jx_min", 0.0), ("det_jtheta_min", 0.0), ("dexterity_min", DEXTERITY_MIN),
            ("x_min", float(x0)), ("x_max", float(x1)), ("y_min", float(y0)), ("y_max", float(y1)),
            ("z_min", -reach_z * (1.0 + BOX_MARGIN)), ("z_max", 0.0))
