"""The ``[legs]`` table of a parameter file: per-leg lists read into :class:`~delta_pin.params.DeltaParams` fields.

A table of per-leg lists (leg i = motor i) is how a file gives an asymmetric robot; the fields store each leg's
length as its deviation from the nominal scalar (``dL1`` for ``L1``), so this module turns the lists into those
deviations (and the angles into radians) on top of a robot whose scalars it keeps.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any

from ._config import DEG
from .errors import InvalidParametersError

#: The per-leg lengths, each stored as its deviation from the nominal scalar field (``dL1`` for ``L1``).
LEG_LENGTHS = ("L1", "L2", "RA", "RB")


def leg_number(name: str, value: object, leg: int) -> float:
    """Leg ``leg``'s (0-based) value of ``name`` as a float, refused unless a finite number."""
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise InvalidParametersError(f"leg {leg + 1}'s {name} must be a finite number, got {value!r}", name, value)
    return float(value)


#: The keys of a ``[legs]`` table → the field they set (angles also as ``<key>_deg``).
LEGS_KEYS = {"L1": "dL1", "L2": "dL2", "RA": "dRA", "RB": "dRB", "azimuth": "motor_azimuths",
             "encoder_offset": "encoder_offsets"}


def legs_overrides(nominals: Mapping[str, float], table: object,
                   scalars: Mapping[str, Any] | None = None) -> dict[str, Any]:
    """The field overrides a ``[legs]`` table gives on top of a robot whose scalars it keeps.

    ``nominals``: the robot's nominal scalars, at least :data:`LEG_LENGTHS` (name → [m]; a robot's field
    values, ``vars(params)``, will do): a leg's length is stored as its deviation from them.

    The table: ``L1``, ``L2``, ``RA``, ``RB`` (lists of three [m], leg i = motor i), ``azimuth`` or
    ``azimuth_deg`` (lists of three, [rad] or [°]; the same as ``motor_azimuths``), ``encoder_offset`` or
    ``encoder_offset_deg``. Omitted keys keep the scalar fields (the legs equal to the nominal).

    Raises:
        InvalidParametersError: not a table, an unknown key (listing the known ones), a value not a list of
            three finite numbers, or a key also given by its field in the main table (``scalars``).
    """
    if not isinstance(table, Mapping):
        raise InvalidParametersError(f"[legs] must be a table of per-leg lists, got {table!r}", "legs", table)
    out: dict[str, Any] = {}
    for key, value in table.items():
        base, scale = key, 1.0
        if isinstance(key, str) and key.endswith("_deg") and key[:-4] in ("azimuth", "encoder_offset"):
            base, scale = key[:-4], DEG.scale
        if base not in LEGS_KEYS:
            raise InvalidParametersError(f"unknown [legs] key {key!r}; known: L1, L2, RA, RB, azimuth, azimuth_deg, "
                                         f"encoder_offset, encoder_offset_deg", "legs", key)
        field = LEGS_KEYS[base]
        if field in out:
            raise InvalidParametersError(f"[legs] {base} given twice (as {base} and {base}_deg)", "legs", key)
        given = [k for k in (scalars or {}) if isinstance(k, str) and k.removesuffix("_deg") == field]
        if given:
            raise InvalidParametersError(f"[legs] {key} and {given[0]} both set {field}; give one", "legs", key)
        if isinstance(value, (str, bytes, Mapping)) or not isinstance(value, Sequence) or len(value) != 3:
            raise InvalidParametersError(f"[legs] {key} needs a list of three values (legs 1, 2, 3), got {value!r}",
                                         "legs", value)
        numbers = [leg_number(f"[legs] {key}", v, i) * scale for i, v in enumerate(value)]
        if base in LEG_LENGTHS:
            nominal = nominals[base]
            out[field] = tuple(v - nominal for v in numbers)
        else:
            out[field] = tuple(numbers)
    return out
