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
import functools
import math
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any, cast

import numpy as np

from ._config import DEG, Schema, Suffix, format_number, param, parse_toml, read_toml
from .derived_limits import LIMIT_INPUTS, ROBOT_LIMITS, THESIS_LIMITS, derived_limits
from .errors import InvalidParametersError, as_float_array
from .leg_arrays import LegArrays
from .legs_table import LEG_LENGTHS, leg_number, legs_overrides

_DEG = DEG.scale

#: The groups of :class:`DeltaParams`' fields, in the order the docs list them.
GEOMETRY, INERTIA, ENVIRONMENT, WORKSPACE_LIMITS = "geometry", "inertia", "environment", "workspace_limits"
GROUPS = (GEOMETRY, INERTIA, ENVIRONMENT, WORKSPACE_LIMITS)

_MIN_LINK, _MAX_LENGTH, _MAX_BOX = 1e-4, 100.0, 1000.0  # [m]
_MAX_MASS, _MAX_INERTIA = 1e4, 1e4  # [kg], [kg·m²]
_TURN = 2.0 * math.pi  # [rad]
_MAX_VISCOUS, _MAX_COULOMB = 1e4, 1e6  # [N·m·s/rad], [N·m]
_ZEROS = (0.0, 0.0, 0.0)

#: The names :meth:`DeltaParams.leg_array` takes.
LEG_FIELDS = (*LEG_LENGTHS, "azimuth", "encoder_offset")


@dataclasses.dataclass(frozen=True)
class LegGeometry:
    """The geometry of one leg [m, rad]: what :attr:`DeltaParams.legs` returns per leg.

    Attributes:
        L1: arm length, shaft axis to elbow [m]; L2: forearm length, elbow to platform joint [m].
        RA: base radius of its motor shaft [m]; RB: platform radius of its platform joint [m].
        azimuth: φ_i [rad] about +z from +x, the direction u_i of both its motor and its platform joint.
        encoder_offset: [rad], the arm angle is θ = θ_encoder + encoder_offset.
    """

    L1: float
    L2: float
    RA: float
    RB: float
    azimuth: float
    encoder_offset: float = 0.0


@dataclasses.dataclass(frozen=True)
class DeltaParams:
    """Geometry, masses and workspace limits of a rotary delta robot [SI].

    Frame: origin at the centre of the fixed base plane, z up. Motor i sits at azimuth
    ``motor_azimuths[i]`` about +z; its arm turns in the vertical plane through that
    azimuth, and ``theta > 0`` moves the arm tip down.

    The fields, by group (each group's values, name → SI value, from the method named after it;
    ``docs/concepts/parameters.md`` has the table of units, defaults and meanings):

    * :meth:`geometry` [m, rad]: ``L1``, ``L2``, ``RA``, ``RB``, ``motor_azimuths`` — what the
      kinematics needs;
    * :meth:`inertia` [kg, kg·m², 1]: ``m1``, ``m2``, ``mp``, ``payload``, ``m_elbow``, ``I_motor`` (and its
      per-motor ``dI_motor``), ``r_mass``, the friction — what the dynamics adds to the geometry;
    * :meth:`environment` [m/s²]: ``g`` — not a property of the robot but of where it works;
    * :meth:`workspace_limits` [rad, 1, m³, m]: ``theta1_min``, ``theta1_max``, ``theta1_step`` (the
      motor-angle grid), ``theta2_min`` … ``theta3_max`` (passive angles), ``det_jx_min``,
      ``det_jtheta_min``, ``dexterity_min`` (singularity margins), ``x_min`` … ``z_max`` (the box).

    The names stay flat (``params.L1``, ``L1 = 0.5`` in TOML, ``--set L1=0.5``); the groups are views.

    The limits of :data:`ROBOT_LIMITS` belong to the robot: one not given (``None``, the default) takes
    the robot's own value, :func:`robot_limits` — the thesis's on the thesis robot (its L1, L2, RA, RB),
    derived from the geometry on any other. :meth:`replace` keeps that link: a limit at the robot's
    value follows a change of geometry, one given otherwise stays. After construction every field
    holds a number.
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
    # The limits that belong to the robot (ROBOT_LIMITS): None, their default, means "not given" and is resolved
    # in __post_init__ to the thesis's value on the thesis robot and to one derived from the geometry on any
    # other (robot_limits). |det J_x| ≤ 1 for unit rows (Hadamard), |det J_θ| ≤ L1³, σ_min/σ_max ≤ 1.
    det_jx_min: float = param("1", "singularity margin: |det J_x| (unit forearm rows) must exceed it", None,
                              group=WORKSPACE_LIMITS, low=0.0, high=1.0)
    det_jtheta_min: float = param("m³", "singularity margin: |det J_θ| = Π L1 sin θ2 sin θ3 must exceed it", None,
                                  group=WORKSPACE_LIMITS, low=0.0, high=_MAX_LENGTH**3)
    dexterity_min: float = param("1", "singularity margin: σ_min/σ_max of J = J_x⁻¹·J_θ must exceed it", None,
                                 group=WORKSPACE_LIMITS, low=0.0, high=1.0)
    x_min: float = param("m", "workspace box, lower x (exclusive)", None, group=WORKSPACE_LIMITS, low=-_MAX_BOX,
                         high=_MAX_BOX)
    x_max: float = param("m", "workspace box, upper x (exclusive)", None, group=WORKSPACE_LIMITS, low=-_MAX_BOX,
                         high=_MAX_BOX)
    y_min: float = param("m", "workspace box, lower y (exclusive)", None, group=WORKSPACE_LIMITS, low=-_MAX_BOX,
                         high=_MAX_BOX)
    y_max: float = param("m", "workspace box, upper y (exclusive)", None, group=WORKSPACE_LIMITS, low=-_MAX_BOX,
                         high=_MAX_BOX)
    z_min: float = param("m", "workspace box, lower z (exclusive)", None, group=WORKSPACE_LIMITS, low=-_MAX_BOX,
                         high=_MAX_BOX)
    z_max: float = param("m", "workspace box, upper z (exclusive)", None, group=WORKSPACE_LIMITS, low=-_MAX_BOX,
                         high=_MAX_BOX)
    # Per-leg geometry as deviations from the nominal scalars, so that the thesis robot and every
    # scalar override (``--set L1=0.5``) stay symmetric; the [legs] table writes absolute values.
    dL1: tuple[float, float, float] = param("m", "per-leg arm lengths: leg i's is L1 + dL1[i]", _ZEROS, group=GEOMETRY,
                                            low=-_MAX_LENGTH, high=_MAX_LENGTH)
    dL2: tuple[float, float, float] = param("m", "per-leg forearm lengths: leg i's is L2 + dL2[i]", _ZEROS,
                                            group=GEOMETRY, low=-_MAX_LENGTH, high=_MAX_LENGTH)
    dRA: tuple[float, float, float] = param("m", "per-leg base radii: leg i's is RA + dRA[i]", _ZEROS, group=GEOMETRY,
                                            low=-_MAX_LENGTH, high=_MAX_LENGTH)
    dRB: tuple[float, float, float] = param("m", "per-leg platform radii: leg i's is RB + dRB[i]", _ZEROS,
                                            group=GEOMETRY, low=-_MAX_LENGTH, high=_MAX_LENGTH)
    encoder_offsets: tuple[float, float, float] = param(
        "rad", "encoder offsets of motors 1, 2, 3: arm angle θ = θ_encoder + offset", _ZEROS, suffix=DEG,
        group=GEOMETRY, low=-math.pi, high=math.pi)
    viscous_friction: tuple[float, float, float] = param(
        "N·m·s/rad", "viscous friction of motors 1, 2, 3 at the arm (τ_f = b·θ̇ + c·sign θ̇)", _ZEROS, group=INERTIA,
        low=0.0, high=_MAX_VISCOUS)
    coulomb_friction: tuple[float, float, float] = param(
        "N·m", "Coulomb friction of motors 1, 2, 3 at the arm (τ_f = b·θ̇ + c·sign θ̇)", _ZEROS, group=INERTIA,
        low=0.0, high=_MAX_COULOMB)
    # Per-motor rotor inertia as deviations from the nominal I_motor, like the per-leg lengths: a motor file's
    # reflected inertia (MotorParams.apply_to) adds to I_motor, hence to every motor alike.
    dI_motor: tuple[float, float, float] = param(
        "kg·m²", "per-motor rotor inertias: motor i's is I_motor + dI_motor[i] (each ≥ 0)", _ZEROS, group=INERTIA,
        low=-_MAX_INERTIA, high=_MAX_INERTIA)

    def __post_init__(self) -> None:
        values = _resolve_limits(vars(self))
        for name in ROBOT_LIMITS:
            object.__setattr__(self, name, values[name])
        _validate(values)
        # Store each deviation as (X + d) − X: then the leg value X + d reads back from a [legs] table
        # (absolute values) to the very same deviation, bit for bit (exact by Sterbenz's lemma, which
        # _validate's factor-2 rule guarantees).
        for name in LEG_LENGTHS:
            nominal, dev = getattr(self, name), getattr(self, "d" + name)
            object.__setattr__(self, "d" + name, tuple((nominal + d) - nominal for d in dev))

    # -- construction ------------------------------------------------------------------
    def replace(self, **overrides: Any) -> DeltaParams:
        """A copy with some fields changed (validated). ``<angle>_deg`` keys are accepted; the errors
        speak the unit each value was written in.

        A limit of :data:`ROBOT_LIMITS` that holds this robot's own value (:meth:`default_limits`) and is
        not overridden follows the new geometry (it is re-derived); one overridden with ``None`` takes the
        new robot's value; every other value is kept.
        """
        unset = {name: None for name in ROBOT_LIMITS if name in overrides and overrides[name] is None}
        values = SCHEMA.normalise({k: v for k, v in overrides.items() if k not in unset})
        own = self.default_limits()
        follow = {name: None for name in ROBOT_LIMITS
                  if name not in values and name not in unset and getattr(self, name) == own[name]}
        written = SCHEMA.written(overrides)
        _validate(_resolve_limits({**vars(self), **follow, **unset, **values}, written), written)
        resolve: dict[str, Any] = {**follow, **unset}  # None: the new robot's own value (__post_init__)
        return dataclasses.replace(self, **resolve, **values)

    @classmethod
    def from_dict(cls, values: Mapping[str, Any], base: DeltaParams | None = None) -> DeltaParams:
        """Parameters from a mapping of field names to values, on top of ``base`` (defaults).

        A ``"legs"`` entry (a mapping: the TOML ``[legs]`` table, see :func:`legs_overrides`) gives
        per-leg values; a ``"robot"`` mapping beside it holds the scalar fields.
        """
        values = dict(values)
        legs = values.pop("legs", None)
        if set(values) == {"robot"} and isinstance(values["robot"], Mapping):
            values = dict(values["robot"])
        params = (base or cls()).replace(**values)
        if legs is None:
            return params
        return params.replace(**legs_overrides(vars(params), legs, values))

    @classmethod
    def from_toml(cls, path: str | Path, base: DeltaParams | None = None) -> DeltaParams:
        """Parameters from a TOML file of ``name = value`` lines (a ``[robot]`` table is also accepted),
        with an optional ``[legs]`` table of per-leg values (:func:`legs_overrides`)."""
        return cls.from_dict(read_toml(path, SCHEMA.file_label, SCHEMA.file_key), base)

    @classmethod
    def from_toml_text(cls, text: str, source: str = "<text>", base: DeltaParams | None = None) -> DeltaParams:
        """As :meth:`from_toml`, from TOML text (``source`` names it in messages)."""
        return cls.from_dict(parse_toml(text, source, SCHEMA.file_key), base)

    def to_toml(self) -> str:
        """A parameter file of every field (SI, floats by ``repr``) that :meth:`from_toml` reads back to an
        equal object, bit for bit: a ``[robot]`` table, and for an asymmetric robot a ``[legs]`` table of the
        absolute per-leg lengths and the encoder offsets instead of ``dL1`` … ``encoder_offsets``."""
        per_leg = {"d" + name for name in LEG_LENGTHS} | {"encoder_offsets"}
        lines = ["# delta_pin robot parameters (SI units), written by DeltaParams.to_toml()", "[robot]"]
        for name in SCHEMA.specs:
            if name in per_leg and not self.is_symmetric:
                continue
            lines.append(f"{name} = {_toml_number(getattr(self, name))}")
        if not self.is_symmetric:
            lines += ["", "# per-leg values of legs 1, 2, 3 (leg i = motor i)", "[legs]"]
            for name in LEG_LENGTHS:
                lines.append(f"{name} = {_toml_number(tuple(self.leg_array(name).tolist()))}")
            lines.append(f"encoder_offset = {_toml_number(self.encoder_offsets)}")
        return "\n".join(lines) + "\n"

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

    # -- per-leg values --------------------------------------------------------------------
    @property
    def legs(self) -> tuple[LegGeometry, LegGeometry, LegGeometry]:
        """The three legs' geometry (leg i = motor i + 1) [m, rad]."""
        arrays = [self.leg_array(name).tolist() for name in LEG_FIELDS]
        return tuple(LegGeometry(*(float(a[i]) for a in arrays)) for i in range(3))  # type: ignore[return-value]

    @functools.cached_property
    def leg_arrays(self) -> LegArrays:
        """The per-leg geometry as read-only arrays (:class:`~delta_pin.leg_arrays.LegArrays`), made on first use
        and kept: the same object on every access. Not part of equality, hashing or pickling (a copy or an
        unpickled robot makes its own; :meth:`replace` gives a new robot, hence a new view)."""
        return LegArrays.from_fields(vars(self))

    def __getstate__(self) -> dict[str, Any]:
        # the fields only: the view is derived (and its read-only arrays need not travel to a worker)
        state = dict(vars(self))
        state.pop("leg_arrays", None)
        return state

    def leg_array(self, name: str) -> np.ndarray:
        """Per-leg values of ``name`` (one of :data:`LEG_FIELDS`), shape (3,) [m or rad]: a writable copy of
        :attr:`leg_arrays`' array.

        ``L1``…``RB`` are nominal + deviation, so for a symmetric robot exactly the scalar field.
        """
        if name not in LEG_FIELDS:
            raise InvalidParametersError(f"unknown per-leg value {name!r}; known: {', '.join(LEG_FIELDS)}", "name",
                                         name)
        return np.array(getattr(self.leg_arrays, name))

    @property
    def is_symmetric(self) -> bool:
        """True iff every leg has the scalar ``L1``, ``L2``, ``RA``, ``RB`` and every encoder offset is 0
        (the azimuths are per leg in any case)."""
        return all(d == 0.0 for name in ("dL1", "dL2", "dRA", "dRB", "encoder_offsets") for d in getattr(self, name))

    def with_legs(self, legs: Sequence[LegGeometry]) -> DeltaParams:
        """A validated copy with these three legs (the nominal scalars unchanged; azimuths and encoder
        offsets taken from the legs).

        Raises:
            InvalidParametersError: not three :class:`LegGeometry`, or a leg out of range or unable to close.
        """
        if isinstance(legs, (str, bytes)) or not isinstance(legs, Sequence) or len(legs) != 3 or not all(
                isinstance(leg, LegGeometry) for leg in legs):
            raise InvalidParametersError(f"legs must be a sequence of three LegGeometry, got {legs!r}", "legs", legs)
        overrides: dict[str, Any] = {}
        for name in LEG_LENGTHS:
            nominal = getattr(self, name)
            overrides["d" + name] = tuple(leg_number(name, getattr(leg, name), i) - nominal
                                          for i, leg in enumerate(legs))
        overrides["motor_azimuths"] = tuple(leg_number("azimuth", leg.azimuth, i) for i, leg in enumerate(legs))
        overrides["encoder_offsets"] = tuple(leg_number("encoder_offset", leg.encoder_offset, i)
                                             for i, leg in enumerate(legs))
        return self.replace(**overrides)

    def arm_angles(self, theta_encoder: Any) -> np.ndarray:
        """Arm angles θ = θ_encoder + offset [rad], (..., 3) → (..., 3): the encoders' reading to what the
        library takes."""
        return _motor_array(theta_encoder, "theta_encoder") + np.asarray(self.encoder_offsets)

    def encoder_angles(self, theta_arm: Any) -> np.ndarray:
        """Encoder angles θ_encoder = θ − offset [rad], (..., 3) → (..., 3): the inverse of :meth:`arm_angles`."""
        return _motor_array(theta_arm, "theta_arm") - np.asarray(self.encoder_offsets)

    # -- the limits that belong to the robot -----------------------------------------------
    @property
    def is_thesis_geometry(self) -> bool:
        """True iff the nominal ``L1``, ``L2``, ``RA``, ``RB`` are the thesis robot's (0.62, 0.88, 0.21, 0.05 m):
        then the thesis's workspace limits are this robot's own (per-leg deviations and encoder offsets, a
        calibration of that robot, and the motor azimuths do not make it another robot)."""
        return _is_thesis_geometry(vars(self))

    def default_limits(self) -> dict[str, float]:
        """This robot's own value of each limit of :data:`ROBOT_LIMITS` (:func:`robot_limits`): name → SI value."""
        return robot_limits(vars(self))

    def limit_sources(self) -> dict[str, str]:
        """Each limit of :data:`ROBOT_LIMITS` → where its value comes from: ``"thesis"`` (the thesis robot's own),
        ``"derived"`` (derived from this geometry) or ``"given"`` (a value other than the robot's own)."""
        own, kind = self.default_limits(), ("thesis" if self.is_thesis_geometry else "derived")
        return {name: kind if getattr(self, name) == own[name] else "given" for name in ROBOT_LIMITS}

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
    def motor_inertias(self) -> np.ndarray:
        """Each motor's rotor inertia about its shaft, I_motor + dI_motor[i], (3,) [kg·m²]."""
        return np.array([self.I_motor + d for d in self.dI_motor])

    @property
    def lumped_arm_inertia(self) -> float:
        """Lumped model: arm, elbow mass and rotor inertia about the shaft [kg·m²], with the nominal L1.

        I_m + L1²(m1/3 + m_elbow + 2r·m2).

        Raises:
            InvalidParametersError: the motors' rotor inertias differ (``dI_motor``): use :attr:`lumped_arm_inertias`.
        """
        rotors = self.motor_inertias
        if not np.all(rotors == rotors[0]):
            raise InvalidParametersError(
                f"the motors' rotor inertias differ (I_motor + dI_motor = "
                f"{', '.join(format_number(float(v)) for v in rotors)} kg·m²), so there is no single arm inertia: "
                "use lumped_arm_inertias (per leg)", "dI_motor", self.dI_motor)
        return float(rotors[0]) + self.L1**2 * (self.m1 / 3.0 + self.lumped_elbow_mass)

    @property
    def lumped_arm_gravity_moment(self) -> float:
        """Lumped model: gravity moment amplitude of an arm, g·L1·(m1/2 + m_elbow + 2r·m2) [N·m]."""
        return self.g * self.L1 * (self.m1 / 2.0 + self.lumped_elbow_mass)

    @property
    def lumped_arm_inertias(self) -> np.ndarray:
        """:attr:`lumped_arm_inertia` of each leg with its own L1 and its motor's rotor inertia, (3,) [kg·m²] (the
        same formula, so a symmetric robot gets the scalar bit for bit)."""
        elbow = self.lumped_elbow_mass
        legs = zip(self.motor_inertias.tolist(), self.leg_array("L1").tolist(), strict=True)
        return np.array([rotor + l1**2 * (self.m1 / 3.0 + elbow) for rotor, l1 in legs])

    @property
    def lumped_arm_gravity_moments(self) -> np.ndarray:
        """:attr:`lumped_arm_gravity_moment` of each leg with its own L1, (3,) [N·m]."""
        elbow = self.lumped_elbow_mass
        return np.array([self.g * l1 * (self.m1 / 2.0 + elbow) for l1 in self.leg_array("L1").tolist()])

    @property
    def total_mass(self) -> float:
        """Total moving mass: 3 m1 + 6 m2 + 3 m_elbow + mp + payload [kg]."""
        return 3.0 * (self.m1 + 2.0 * self.m2 + self.m_elbow) + self.mp + self.payload

    # -- the groups of fields ------------------------------------------------------------
    def geometry(self) -> dict[str, Any]:
        """``L1``, ``L2``, ``RA``, ``RB`` [m] and ``motor_azimuths`` [rad]: name → value."""
        return SCHEMA.group_values(self, GEOMETRY)

    def inertia(self) -> dict[str, Any]:
        """The masses [kg], ``I_motor`` and ``dI_motor`` [kg·m²], ``r_mass`` [1] and the friction: name → value."""
        return SCHEMA.group_values(self, INERTIA)

    def environment(self) -> dict[str, Any]:
        """``g`` [m/s²]: name → value."""
        return SCHEMA.group_values(self, ENVIRONMENT)

    def workspace_limits(self) -> dict[str, Any]:
        """The workspace grid and limits (angles [rad], det J_x [1], det J_θ [m³], dexterity [1], box [m]):
        name → value."""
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


# ---------------------------------------------------------------------------- the limits that belong to the robot
#: The thesis robot's nominal lengths [m]: the geometry defaults.
THESIS_LENGTHS = {f.name: float(cast("float", f.default)) for f in dataclasses.fields(DeltaParams)
                  if f.name in LEG_LENGTHS}


def _is_thesis_geometry(p: Mapping[str, Any]) -> bool:
    return all(p[name] == value for name, value in THESIS_LENGTHS.items())


def robot_limits(p: Mapping[str, Any]) -> dict[str, float]:
    """The robot's own value of each limit of :data:`~delta_pin.derived_limits.ROBOT_LIMITS` [SI], from field
    values ``p`` (name → SI): :data:`~delta_pin.derived_limits.THESIS_LIMITS` on the thesis robot (nominal L1,
    L2, RA, RB the thesis's), :func:`~delta_pin.derived_limits.derived_limits` on any other. The geometry must
    already be valid in range (the caller checks it first)."""
    return dict(THESIS_LIMITS) if _is_thesis_geometry(p) else derived_limits(p)


def _resolve_limits(p: Mapping[str, Any], written: Mapping[str, Suffix] | None = None) -> dict[str, Any]:
    """``p`` with every limit of :data:`ROBOT_LIMITS` that is ``None`` replaced by the robot's own value."""
    out = dict(p)
    azimuths = out["motor_azimuths"]
    if all(out[name] is not None for name in ROBOT_LIMITS) or not (isinstance(azimuths, tuple) and len(azimuths) == 3):
        return out  # nothing to derive, or a malformed geometry that _validate names
    SCHEMA.check_values({name: out[name] for name in LIMIT_INPUTS}, written)  # what the derivation needs
    own = robot_limits(out)
    for name in ROBOT_LIMITS:
        if out[name] is None:
            out[name] = own[name]
    return out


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
    _validate_legs(p)
    _validate_rotors(p)


def _validate_rotors(p: Mapping[str, Any]) -> None:
    """Each motor's rotor inertia I_motor + dI_motor[i] within I_motor's range."""
    spec = SCHEMA.specs["I_motor"]
    for i, d in enumerate(p["dI_motor"]):
        v = p["I_motor"] + d
        if not (math.isfinite(v) and spec.contains(v)):
            raise InvalidParametersError(
                f"motor {i + 1}'s rotor inertia (I_motor {format_number(p['I_motor'])} kg·m² + dI_motor[{i}] "
                f"{format_number(d)} kg·m² = {format_number(v)} kg·m²) must lie in {spec.range_text()}", "dI_motor",
                p["dI_motor"])


def _validate_legs(p: Mapping[str, Any]) -> None:
    """Each leg's values within the scalar field's range, within a factor 2 of the nominal, and able to close."""
    values: dict[str, list[float]] = {}
    for name in LEG_LENGTHS:
        spec, nominal = SCHEMA.specs[name], p[name]
        values[name] = [nominal + d for d in p["d" + name]]
        for i, v in enumerate(values[name]):
            if not (math.isfinite(v) and spec.contains(v)):
                raise InvalidParametersError(
                    f"leg {i + 1}'s {name} (nominal {format_number(nominal)} m + d{name}[{i}] "
                    f"{format_number(p['d' + name][i])} m = {format_number(v)} m) must lie in {spec.range_text()}",
                    "d" + name, p["d" + name])
            # Deviations are stored as X + d − X; that is exact (and the [legs] table reads back bit for bit)
            # when the leg value lies within a factor 2 of the nominal (Sterbenz's lemma).
            if nominal != 0.0 and not (0.5 * nominal <= v <= 2.0 * nominal):
                raise InvalidParametersError(
                    f"leg {i + 1}'s {name} = {format_number(v)} m is more than a factor 2 from the nominal {name} = "
                    f"{format_number(nominal)} m; set the nominal {name} nearer the legs' values", "d" + name,
                    p["d" + name])
    for i in range(3):
        l1, l2, ra, rb = (values[name][i] for name in LEG_LENGTHS)
        if abs(ra - rb) > l1 + l2:
            raise InvalidParametersError(
                f"leg {i + 1}'s loop cannot close: |RA − RB| = {format_number(abs(ra - rb))} m exceeds L1 + L2 = "
                f"{format_number(l1 + l2)} m", "legs", i + 1)


def _toml_number(value: float | tuple[float, ...]) -> str:
    """A TOML value that reads back to the same float(s): ``repr`` is the shortest such text."""
    if isinstance(value, tuple):
        return "[" + ", ".join(repr(float(v)) for v in value) + "]"
    return repr(float(value))


def _motor_array(x: Any, name: str) -> np.ndarray:
    arr = as_float_array(x, name)
    if arr.ndim == 0 or arr.shape[-1] != 3:
        raise InvalidParametersError(f"{name} must have shape (..., 3), got {arr.shape}", name, x)
    if not np.all(np.isfinite(arr)):
        raise InvalidParametersError(f"{name} must be finite, got {arr!r}", name, x)
    return arr
