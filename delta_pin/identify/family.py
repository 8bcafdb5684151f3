"""What an identification fits: a mass model's family of standard parameters, affine in the free fields.

A parameter file describes the inertia through a mass model (``lumped``, ``distributed``, ``adams``:
:mod:`delta_pin.description`), so the identified model is that mass model's family: some fields free,
every other field **fixed by choice** at the given robot's value. For every mass model the standard
parameters are affine in the free fields, π(ξ) = π₀ + D·ξ (D from the Pinocchio models of unit values:
each layout's inertias are linear in the masses, and a rotor inertia adds to its arm's inertia about the
shaft), so the torques are linear in ξ.

**The free fields.** The ``lumped`` and ``adams`` layouts have five inertial base parameters with a
rotor per motor — the platform-side mass P, each arm's first moment along the arm F (the same for the
three legs: one set of masses) and each arm's inertia about its shaft S_i, which includes motor i's
rotor — and the six fields m1, m2, mp and the three rotors move them along only five directions
(a rotor, a heavier forearm and a lighter platform trade against each other). So one field is fixed:

* :data:`FREE` (the default): ``m1`` (the arm, from F), ``mp`` (the platform, from P) and each motor's
  reflected rotor inertia ``rotor1..3`` (``I_motor + dI_motor[i]``, from S_i); ``m2`` (one forearm rod: a
  light, simply weighed part) is fixed. A geared motor's rotor is a large share of S_i (the example motor
  reflects 0.117 kg·m² through 30:1, the thesis arm is 0.536 kg·m² about its shaft), and without it the
  masses must bend to carry it (on ``delta-pin control``'s log: the platform mass at its bound 0 and the
  misfit in 2 N·m of Coulomb friction);
* :data:`FREE_NO_ROTOR` (``rotor=False``): ``m1``, ``m2``, ``mp``, the rotor inertias fixed — three fields for
  P, F and the legs' common S. For a robot whose arms are not the layout's (the ``lumped`` arm is a uniform
  rod, heavier about its shaft than the thesis's ADAMS arm for the same masses) and whose rotor is known.

Each map from the free fields to the base parameters is invertible (for ``r_mass`` > 0), so the written file
reproduces the identified parameters exactly (tested).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from ..description import check_mass_model
from ..dynamics import delta_model
from ..params import DeltaParams
from .regressor import standard_parameters

MASSES = ("m1", "m2", "mp")
"""The mass fields an identification may free [kg]."""

ROTORS = ("rotor1", "rotor2", "rotor3")
"""Each motor's rotor inertia about its shaft, ``I_motor + dI_motor[i]`` [kg·m²], as identified parameters."""

FREE = ("m1", "mp", *ROTORS)
"""The fields identified by default (with each motor's rotor); ``m2`` is fixed."""

FREE_NO_ROTOR = MASSES
"""The fields identified with ``rotor=False``; the rotor inertias are fixed."""

GEOMETRY_FIXED = ("L1", "L2", "RA", "RB", "motor_azimuths", "dL1", "dL2", "dRA", "dRB", "encoder_offsets", "g",
                  "payload", "m_elbow", "r_mass")
"""The fields every identification keeps at the given robot's values (the geometry, gravity, the layout's
other masses)."""

UNITS = {"m1": "kg", "m2": "kg", "mp": "kg", **{name: "kg·m²" for name in ROTORS},
         **{f"viscous{i}": "N·m·s/rad" for i in (1, 2, 3)}, **{f"coulomb{i}": "N·m" for i in (1, 2, 3)}}

MEANING = {"m1": "mass of one arm", "m2": "mass of one forearm rod", "mp": "mass of the platform",
           **{name: f"rotor inertia of motor {i} about its shaft, at the arm (I_motor + dI_motor[{i - 1}])"
              for i, name in enumerate(ROTORS, start=1)},
           **{f"viscous{i}": f"viscous friction of motor {i}" for i in (1, 2, 3)},
           **{f"coulomb{i}": f"Coulomb friction of motor {i}" for i in (1, 2, 3)}}


def free_fields(rotor: bool = True) -> tuple[str, ...]:
    """The identified inertial fields: :data:`FREE`, or :data:`FREE_NO_ROTOR` without the rotor."""
    return FREE if rotor else FREE_NO_ROTOR


def fixed_fields(rotor: bool = True, friction: bool = True) -> tuple[str, ...]:
    """The :class:`~delta_pin.params.DeltaParams` fields an identification keeps at the given robot's values."""
    fixed = GEOMETRY_FIXED + (("m2",) if rotor else ("I_motor", "dI_motor"))
    return fixed + (() if friction else ("viscous_friction", "coulomb_friction"))


def field_values(params: DeltaParams, names: tuple[str, ...]) -> np.ndarray:
    """The values of free fields ``names`` in a robot, (k,) [kg, kg·m²]."""
    rotors = params.motor_inertias
    return np.array([rotors[ROTORS.index(n)] if n in ROTORS else getattr(params, n) for n in names], dtype=float)


def field_overrides(names: tuple[str, ...], values: np.ndarray) -> dict[str, Any]:
    """``DeltaParams.replace`` arguments that set free fields ``names`` to ``values``: the masses as they are,
    the rotors as ``I_motor`` (their mean) and ``dI_motor`` (each one's difference from it)."""
    out: dict[str, Any] = {n: float(v) for n, v in zip(names, values, strict=True) if n not in ROTORS}
    if any(n in ROTORS for n in names):
        rotors = [float(values[names.index(n)]) for n in ROTORS]
        mean = float(np.mean(rotors))
        out["I_motor"], out["dI_motor"] = mean, tuple(r - mean for r in rotors)
    return out


@dataclass(frozen=True)
class MassFamily:
    """The standard parameters of a mass model with free fields ξ: π(ξ) = pi0 + D·ξ.

    Attributes:
        params: the robot (its fixed fields); mass_model: the layout; names: the free fields (:data:`FREE` or
        :data:`FREE_NO_ROTOR`); pi0: (100,) the standard parameters with ξ = 0; D: (100, k) their change per unit
        of each free field [per kg, per kg·m²].
    """

    params: DeltaParams
    mass_model: str
    names: tuple[str, ...]
    pi0: np.ndarray
    D: np.ndarray

    def standard(self, xi: np.ndarray) -> np.ndarray:
        """π(ξ) (100,) for free fields ξ (k,) [kg, kg·m²]."""
        return self.pi0 + self.D @ np.asarray(xi, dtype=float)

    @property
    def given(self) -> np.ndarray:
        """ξ of the robot the family was built around, (k,)."""
        return field_values(self.params, self.names)


def mass_family(params: DeltaParams, mass_model: str = "lumped", rotor: bool = True) -> MassFamily:
    """The affine family π(ξ) of ``mass_model`` around ``params``, free fields :func:`free_fields` (exact: each mass
    model's inertias are linear in the masses and the rotors, and Pinocchio merges fixed links by adding them)."""
    check_mass_model(mass_model)
    names = free_fields(rotor)
    zero = params.replace(**field_overrides(names, np.zeros(len(names))))
    pi0 = standard_parameters(delta_model(zero, mass_model))
    cols = [standard_parameters(delta_model(zero.replace(**field_overrides(names, unit)), mass_model)) - pi0
            for unit in np.eye(len(names))]
    return MassFamily(params=params, mass_model=mass_model, names=names, pi0=pi0, D=np.column_stack(cols))
