"""Robot parameters: one frozen dataclass, SI units, the single source of truth.

Defaults describe the thesis robot (an ABB FlexPicker-type rotary delta). Angles are in
radians inside the library; TOML files and ``--set`` accept an angular field either in
radians under its own name or in degrees under ``<name>_deg`` (the edge conversion, done by
:mod:`delta_pin._config` like every parameter class's).

DESIGN
------
The fields fall into groups (geometry, inertia, environment, workspace limits), declared in each
field's metadata and returned by ``params.geometry()`` etc. as dicts of flat name → SI value, not as
nested dataclasses: the flat names are what TOML files, ``--set`` and every caller already use, so a
group is a view that ``DeltaParams(**params.geometry(), ...)`` and ``params.replace(**group)`` take
back unchanged, and a field is declared once (a nested class would repeat it, or rename it).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from ._config import DEG, Schema, Suffix, param
from .errors import InvalidParametersError

_DEG = DEG.scale

#: The groups of :class:`DeltaParams`' fields, in the order the docs list them.
GEOMETRY, INERTIA, ENVIRONMENT, WORKSPACE_LIMITS = "geometry", "inertia", "environment", "workspace_limits"
GROUPS = (GEOMETRY, INERTIA, ENVIRONMENT, WORKSPACE_LIMITS)

_MIN_LINK, _MAX_LENGTH, _MAX_BOX = 1e-4, 100.0, 1000.0  # [m]
_MAX_MASS, _MAX_INERTIA = 1e4, 1e4  # [kg], [kg·m²]
_TURN = 2.0 * math.pi  # [rad]


@dataclasses.dataclass(frozen=True)
class DeltaParams:
    """Geometry, masses and workspace limits of a rotary delta robot [SI].

    Frame: origin at the centre of the fixed base plane, z up. Motor i sits at azimuth
    ``motor_azimuths[i]`` about +z; its arm turns in the vertical plane through that
    azimuth, and ``theta > 0`` moves the arm tip down.

    The fields, by group (each group's values, name → SI value, from the method named after it;
    the README's "The robot model" has the table of units, defaults and meanings):

    * :meth:`geometry` [m, rad]: ``L1``, ``L2``, ``RA``, ``RB``, ``motor_azimuths`` — what the
      kinematics needs;
    * :meth:`inertia` [kg, kg·m², 1]: ``m1``, ``m2``, ``mp``, ``payload``, ``m_elbow``, ``I_motor``,
      ``r_mass`` — what the dynamics adds to the geometry;
    * :meth:`environment` [m/s²]: ``g`` — not a property of the robot but of where it works;
    * :meth:`workspace_limits` [rad, 1, m³, m]: ``theta1_min``, ``theta1_max``, ``theta1_step`` (the
      motor-angle grid), ``theta2_min`` … ``theta3_max`` (passive angles), ``det_jx_min``,
      ``det_jtheta_min`` (singularities), ``x_min`` … ``z_max`` (the box).

    The names stay flat (``params.L1``, ``L1 = 0.5`` in TOML, ``--set L1=0.5``); the groups are views.
    """

    # Declaration order is the order of the constructor's arguments, of as_dict() and of the
    # "known:" list in messages; the groups (not this order) are what the docs follow.
    # Physical ranges (checked before any maths, so that no overflow or degenerate geometry reaches
    # the kinematics, the xacro or the solvers): lengths 0.1 mm … 100 m (a millimetre-scale delta to
    # a crane), masses ≤ 1e4 kg, g ≤ 1000 m/s² (100 g), angles within one turn, the box within 1 km.
    L1: float = param("m", "arm length, shaft axis to elbow", 0.620, group=GEOMETRY, low=_MIN_LINK, high=_MAX_LENGTH)
    L2: float = param("m", "forearm length, elbow to platform joint", 0.880, group=GEOMETRY, low=_MIN_LINK,
                      high=_MAX_LENGTH)
    RA: float = param("m", "base radius, centre to motor shaft", 0.210, group=GEOMETRY, low=0.0, high=_MAX_LENGTH)
    RB: float = param("m", "platform radius, centre to platform joint", 0.050, group=GEOMETRY, low=0.0,
                      high=_MAX_LENGTH)
    m1: float = param("kg", "mass of one arm", 2.213, group=INERTIA, low=0.0, high=_MAX_MASS)
    m2: float = param("kg", "mass of one forearm rod (a forearm is a pair of rods)", 0.6575, group=INERTIA, low=0.0,
                      high=_MAX_MASS)
    mp: float = param("kg", "mass of the moving platform", 0.510, group=INERTIA, low=0.0, high=_MAX_MASS)
    payload: float = param("kg", "payload carried at the platform centre", 0.0, group=INERTIA, low=0.0,
                           high=_MAX_MASS)
    m_elbow: float = param("kg", "point mass at each elbow (joint hardware)", 0.0, group=INERTIA, low=0.0,
                           high=_MAX_MASS)
    I_motor: float = param("kg·m²", "rotor inertia of each motor about its shaft", 0.0, group=INERTIA, low=0.0,
                           high=_MAX_INERTIA)
    r_mass: float = param("1", "lumped model: fraction of the forearm mass put at the elbow", 0.5, group=INERTIA,
                          low=0.0, high=1.0)
    g: float = param("m/s²", "gravitational acceleration (along −z)", 9.81, group=ENVIRONMENT, low=0.0, high=1000.0)
    motor_azimuths: tuple[float, float, float] = param(
        "rad", "azimuth of motors 1, 2, 3 about +z from +x", (150.0 * _DEG, 270.0 * _DEG, 30.0 * _DEG),
        suffix=DEG, group=GEOMETRY, low=-_TURN, high=_TURN)
    theta1_min: float = param("rad", "lowest motor angle of the workspace grid", -90.0 * _DEG, suffix=DEG,
                              group=WORKSPACE_LIMITS, low=-math.pi, high=math.pi)
    theta1_max: float = param("rad", "highest motor angle of the workspace grid", 90.0 * _DEG, suffix=DEG,
                              group=WORKSPACE_LIMITS, low=-math.pi, high=math.pi)
    theta1_step: float = param("rad", "motor-angle step of the workspace grid", 5.0 * _DEG, suffix=DEG,
                               group=WORKSPACE_LIMITS, low=0.0, high=_TURN, low_open=True)
    theta2_min: float = param("rad", "passive elbow angle θ2, lower limit (exclusive)", 5.0 * _DEG, suffix=DEG,
                              group=WORKSPACE_LIMITS, low=0.0, high=math.pi)
    theta2_max: float = param("rad", "passive elbow angle θ2, upper limit (exclusive)", 175.0 * _DEG, suffix=DEG,
                              group=WORKSPACE_LIMITS, low=0.0, high=math.pi)
    theta3_min: float = param("rad", "passive forearm angle θ3, lower limit (exclusive)", 45.0 * _DEG, suffix=DEG,
                              group=WORKSPACE_LIMITS, low=0.0, high=math.pi)
    theta3_max: float = param("rad", "passive forearm angle θ3, upper limit (exclusive)", 135.0 * _DEG, suffix=DEG,
                              group=WORKSPACE_LIMITS, low=0.0, high=math.pi)
    # |det J_x| ≤ 1 for unit rows (Hadamard), |det J_θ| ≤ L1³
    det_jx_min: float = param("1", "singularity threshold: |det J_x| must exceed it", 0.6, group=WORKSPACE_LIMITS,
                              low=0.0, high=1.0)
    det_jtheta_min: float = param("m³", "singularity threshold: |det J_θ| must exceed it", 4e-3,
                                  group=WORKSPACE_LIMITS, low=0.0, high=_MAX_LENGTH**3)
    x_min: float = param("m", "workspace box, lower x (exclusive)", -0.40, group=WORKSPACE_LIMITS, low=-_MAX_BOX,
                         high=_MAX_BOX)
    x_max: float = param("m", "workspace box, upper x (exclusive)", 0.40, group=WORKSPACE_LIMITS, low=-_MAX_BOX,
                         high=_MAX_BOX)
    y_min: float = param("m", "workspace box, lower y (exclusive)", -0.40, group=WORKSPACE_LIMITS, low=-_MAX_BOX,
                         high=_MAX_BOX)
    y_max: float = param("m", "workspace box, upper y (exclusive)", 0.40, group=WORKSPACE_LIMITS, low=-_MAX_BOX,
                         high=_MAX_BOX)
    z_min: float = param("m", "workspace box, lower z (exclusive)", -0.75, group=WORKSPACE_LIMITS, low=-_MAX_BOX,
                         high=_MAX_BOX)
    z_max: float = param("m", "workspace box, upper z (exclusive)", -0.30, group=WORKSPACE_LIMITS, low=-_MAX_BOX,
                         high=_MAX_BOX)

    def __post_init__(self) -> None:
        _validate(vars(self))

    # -- construction ------------------------------------------------------------------
    def replace(self, **overrides: Any) -> DeltaParams:
        """A copy with some fields changed (validated). ``<angle>_deg`` keys are accepted; the errors
        speak the unit each value was written in."""
        values = SCHEMA.normalise(overrides)
        _validate({**vars(self), **values}, SCHEMA.written(overrides))
        return dataclasses.replace(self, **values)

    @classmethod
    def from_dict(cls, values: Mapping[str, Any], base: DeltaParams | None = None) -> DeltaParams:
        """Parameters from a mapping of field names to values, on top of ``base`` (defaults)."""
        return (base or cls()).replace(**values)

    @classmethod
    def from_toml(cls, path: str | Path, base: DeltaParams | None = None) -> DeltaParams:
        """Parameters from a TOML file of ``name = value`` lines (a ``[robot]`` table is also accepted)."""
        return cls.from_dict(SCHEMA.load(path), base)

    def with_assignments(self, assignments: list[str] | tuple[str, ...]) -> DeltaParams:
        """Apply ``NAME=VALUE`` strings (the CLI's ``--set``); VALUE is a number or a comma list."""
        values: dict[str, float | tuple[float, ...]] = {}
        for text in assignments:
            name, sep, raw = text.partition("=")
            name = name.strip()
            if not sep or not name:
                raise InvalidParametersError(f"--set expects NAME=VALUE, got {text!r}", None, text)
            try:
                parts = [float(s) for s in raw.split(",")]
            except ValueError:
                raise InvalidParametersError(
                    f"value of {name} must be a number, got {raw!r}", name, raw
                ) from None
            values[name] = parts[0] if len(parts) == 1 else tuple(parts)
        return self.replace(**values)

    # -- derived quantities --------------------------------------------------------------
    @property
    def lumped_platform_mass(self) -> float:
        """Platform point mass of the thesis's lumped model: mp + payload + 6(1 − r)m2 [kg]."""
        return self.mp + self.payload + 6.0 * (1.0 - self.r_mass) * self.m2

    @property
    def lumped_elbow_mass(self) -> float:
        """Mass carried rigidly at each elbow in the lumped model: m_elbow + 2 r m2 [kg]."""
        return self.m_elbow + 2.0 * self.r_mass * self.m2

    @property
    def lumped_arm_inertia(self) -> float:
        """Lumped model: arm, elbow mass and rotor inertia about the shaft [kg·m²].

        I_m + L1²(m1/3 + m_elbow + 2r·m2).
        """
        return self.I_motor + self.L1**2 * (self.m1 / 3.0 + self.lumped_elbow_mass)

    @property
    def lumped_arm_gravity_moment(self) -> float:
        """Lumped model: gravity moment amplitude of an arm, g·L1·(m1/2 + m_elbow + 2r·m2) [N·m]."""
        return self.g * self.L1 * (self.m1 / 2.0 + self.lumped_elbow_mass)

    @property
    def total_mass(self) -> float:
        """Total moving mass: 3 m1 + 6 m2 + 3 m_elbow + mp + payload [kg]."""
        return 3.0 * (self.m1 + 2.0 * self.m2 + self.m_elbow) + self.mp + self.payload

    # -- the groups of fields ------------------------------------------------------------
    def geometry(self) -> dict[str, Any]:
        """``L1``, ``L2``, ``RA``, ``RB`` [m] and ``motor_azimuths`` [rad]: name → value."""
        return SCHEMA.group_values(self, GEOMETRY)

    def inertia(self) -> dict[str, Any]:
        """The masses [kg], ``I_motor`` [kg·m²] and ``r_mass`` [1]: name → value."""
        return SCHEMA.group_values(self, INERTIA)

    def environment(self) -> dict[str, Any]:
        """``g`` [m/s²]: name → value."""
        return SCHEMA.group_values(self, ENVIRONMENT)

    def workspace_limits(self) -> dict[str, Any]:
        """The workspace grid and limits (angles [rad], det J_x [1], det J_θ [m³], box [m]): name → value."""
        return SCHEMA.group_values(self, WORKSPACE_LIMITS)

    @staticmethod
    def groups() -> dict[str, tuple[str, ...]]:
        """Group → the names of its fields (:data:`GROUPS` order; within a group, declaration order)."""
        groups = SCHEMA.groups()
        return {group: groups[group] for group in GROUPS}

    @staticmethod
    def field_names() -> tuple[str, ...]:
        """Every field's name, in declaration order."""
        return tuple(SCHEMA.specs)

    def as_dict(self) -> dict[str, Any]:
        """Field name → value (SI), in declaration order."""
        return dataclasses.asdict(self)


SCHEMA = Schema(DeltaParams, subject="", noun="parameter", table="robot", file_label="parameter file",
                file_key="params")
"""How :class:`DeltaParams` is written in files and overrides (:mod:`delta_pin._config`)."""


def _validate(p: Mapping[str, Any], written: Mapping[str, Suffix] | None = None) -> None:
    """Check field values (SI) before any maths; messages in the units of ``written`` (:meth:`Schema.written`)."""
    label, quantity = SCHEMA.label, SCHEMA.quantity
    if not (isinstance(p["motor_azimuths"], tuple) and len(p["motor_azimuths"]) == 3):
        raise InvalidParametersError(f"motor_azimuths must be a tuple of three angles in rad, got "
                                     f"{p['motor_azimuths']!r}", "motor_azimuths", p["motor_azimuths"])
    SCHEMA.check_values(p, written)
    az = [a % (2.0 * math.pi) for a in p["motor_azimuths"]]
    for i in range(3):
        for j in range(i + 1, 3):
            gap = abs(az[i] - az[j])
            if min(gap, 2.0 * math.pi - gap) < 1e-3:
                raise InvalidParametersError(
                    f"motor azimuths {i + 1} and {j + 1} coincide ({math.degrees(az[i]):.3f}° and "
                    f"{math.degrees(az[j]):.3f}°); the platform would be unconstrained",
                    "motor_azimuths",
                    p["motor_azimuths"],
                )
    for lo, hi in (("theta1_min", "theta1_max"), ("theta2_min", "theta2_max"), ("theta3_min", "theta3_max"),
                   ("x_min", "x_max"), ("y_min", "y_max"), ("z_min", "z_max")):
        if not p[lo] < p[hi]:
            # both in one unit: the one either was written in
            unit = (written or {}).get(lo) or (written or {}).get(hi)
            raise InvalidParametersError(
                f"{label(lo, written)} ({quantity(lo, p[lo], written, unit)}) must be smaller than "
                f"{label(hi, written)} ({quantity(hi, p[hi], written, unit)})", lo, p[lo])
    # The loops close somewhere on the central axis iff |RA − RB| ≤ L1 + L2 (the arm can
    # swing its elbow to any distance in [RA − L1, RA + L1] from the axis).
    gap = abs(p["RA"] - p["RB"])
    if gap > p["L1"] + p["L2"]:
        raise InvalidParametersError(
            f"the loops cannot close: |RA − RB| = {gap:.6g} m exceeds L1 + L2 = {p['L1'] + p['L2']:.6g} m",
            None,
            gap,
        )
