"""Robot parameters: one frozen dataclass, SI units, the single source of truth.

Defaults describe the thesis robot (an ABB FlexPicker-type rotary delta). Angles are in
radians inside the library; TOML files and ``--set`` accept an angular field either in
radians under its own name or in degrees under ``<name>_deg`` (the edge conversion).
"""

from __future__ import annotations

import dataclasses
import math
import sys
from dataclasses import dataclass, field
from pathlib import Path

from .errors import InvalidParametersError

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover - Python 3.10
    import tomli as tomllib

_DEG = math.pi / 180.0


def _f(default: float, unit: str, doc: str, *, angle: bool = False):
    return field(default=default, metadata={"unit": unit, "doc": doc, "angle": angle})


@dataclass(frozen=True)
class DeltaParams:
    """Geometry, masses and workspace limits of a rotary delta robot [SI].

    Frame: origin at the centre of the fixed base plane, z up. Motor i sits at azimuth
    ``motor_azimuths[i]`` about +z; its arm turns in the vertical plane through that
    azimuth, and ``theta > 0`` moves the arm tip down.
    """

    # geometry [m]
    L1: float = _f(0.620, "m", "arm length, shaft axis to elbow")
    L2: float = _f(0.880, "m", "forearm length, elbow to platform joint")
    RA: float = _f(0.210, "m", "base radius, centre to motor shaft")
    RB: float = _f(0.050, "m", "platform radius, centre to platform joint")
    # masses and inertia
    m1: float = _f(2.213, "kg", "mass of one arm")
    m2: float = _f(0.6575, "kg", "mass of one forearm rod (a forearm is a pair of rods)")
    mp: float = _f(0.510, "kg", "mass of the moving platform")
    payload: float = _f(0.0, "kg", "payload carried at the platform centre")
    m_elbow: float = _f(0.0, "kg", "point mass at each elbow (joint hardware)")
    I_motor: float = _f(0.0, "kg·m²", "rotor inertia of each motor about its shaft")
    r_mass: float = _f(0.5, "1", "lumped model: fraction of the forearm mass put at the elbow")
    g: float = _f(9.81, "m/s²", "gravitational acceleration (along −z)")
    motor_azimuths: tuple[float, float, float] = field(
        default=(150.0 * _DEG, 270.0 * _DEG, 30.0 * _DEG),
        metadata={"unit": "rad", "doc": "azimuth of motors 1, 2, 3 about +z from +x", "angle": True},
    )
    # workspace constraints
    theta1_min: float = _f(-90.0 * _DEG, "rad", "lowest motor angle of the workspace grid", angle=True)
    theta1_max: float = _f(90.0 * _DEG, "rad", "highest motor angle of the workspace grid", angle=True)
    theta1_step: float = _f(5.0 * _DEG, "rad", "motor-angle step of the workspace grid", angle=True)
    theta2_min: float = _f(5.0 * _DEG, "rad", "passive elbow angle θ2, lower limit (exclusive)", angle=True)
    theta2_max: float = _f(175.0 * _DEG, "rad", "passive elbow angle θ2, upper limit (exclusive)", angle=True)
    theta3_min: float = _f(45.0 * _DEG, "rad", "passive forearm angle θ3, lower limit (exclusive)", angle=True)
    theta3_max: float = _f(135.0 * _DEG, "rad", "passive forearm angle θ3, upper limit (exclusive)", angle=True)
    det_jx_min: float = _f(0.6, "1", "singularity threshold: |det J_x| must exceed it")
    det_jtheta_min: float = _f(4e-3, "m³", "singularity threshold: |det J_θ| must exceed it")
    x_min: float = _f(-0.40, "m", "workspace box, lower x (exclusive)")
    x_max: float = _f(0.40, "m", "workspace box, upper x (exclusive)")
    y_min: float = _f(-0.40, "m", "workspace box, lower y (exclusive)")
    y_max: float = _f(0.40, "m", "workspace box, upper y (exclusive)")
    z_min: float = _f(-0.75, "m", "workspace box, lower z (exclusive)")
    z_max: float = _f(-0.30, "m", "workspace box, upper z (exclusive)")

    def __post_init__(self):
        _validate(self)

    # -- construction ------------------------------------------------------------------
    def replace(self, **overrides) -> DeltaParams:
        """A copy with some fields changed (validated). ``<angle>_deg`` keys are accepted."""
        return dataclasses.replace(self, **_normalise(overrides))

    @classmethod
    def from_dict(cls, values: dict, base: DeltaParams | None = None) -> DeltaParams:
        """Parameters from a mapping of field names to values, on top of ``base`` (defaults)."""
        return (base or cls()).replace(**values)

    @classmethod
    def from_toml(cls, path: str | Path, base: DeltaParams | None = None) -> DeltaParams:
        """Parameters from a TOML file of ``name = value`` lines (a ``[robot]`` table is also accepted)."""
        path = Path(path)
        try:
            data = tomllib.loads(path.read_text(encoding="utf-8"))
        except FileNotFoundError:
            raise InvalidParametersError(f"parameter file not found: {path}", "params", str(path)) from None
        except tomllib.TOMLDecodeError as exc:
            raise InvalidParametersError(f"malformed TOML in {path}: {exc}", "params", str(path)) from None
        if set(data) == {"robot"} and isinstance(data["robot"], dict):
            data = data["robot"]
        return cls.from_dict(data, base)

    def with_assignments(self, assignments: list[str] | tuple[str, ...]) -> DeltaParams:
        """Apply ``NAME=VALUE`` strings (the CLI's ``--set``); VALUE is a number or a comma list."""
        values = {}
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
        """Lumped model: arm, elbow mass and rotor inertia about the shaft, I_m + L1²(m1/3 + m_elbow + 2r·m2) [kg·m²]."""
        return self.I_motor + self.L1**2 * (self.m1 / 3.0 + self.lumped_elbow_mass)

    @property
    def lumped_arm_gravity_moment(self) -> float:
        """Lumped model: gravity moment amplitude of an arm, g·L1·(m1/2 + m_elbow + 2r·m2) [N·m]."""
        return self.g * self.L1 * (self.m1 / 2.0 + self.lumped_elbow_mass)

    @property
    def total_mass(self) -> float:
        """Total moving mass: 3 m1 + 6 m2 + 3 m_elbow + mp + payload [kg]."""
        return 3.0 * (self.m1 + 2.0 * self.m2 + self.m_elbow) + self.mp + self.payload

    @staticmethod
    def field_names() -> tuple[str, ...]:
        return tuple(f.name for f in dataclasses.fields(DeltaParams))

    def as_dict(self) -> dict:
        return dataclasses.asdict(self)


_FIELDS = {f.name: f for f in dataclasses.fields(DeltaParams)}


def _normalise(values: dict) -> dict:
    """Map ``<angle>_deg`` keys to radians, reject unknown names, coerce numbers."""
    out = {}
    for key, value in values.items():
        name, scale = key, 1.0
        if key not in _FIELDS and key.endswith("_deg") and key[:-4] in _FIELDS:
            name, scale = key[:-4], _DEG
            if not _FIELDS[name].metadata["angle"]:
                raise InvalidParametersError(f"{name} is not an angle; it has no {key} form", key, value)
        if name not in _FIELDS:
            known = ", ".join(_FIELDS)
            raise InvalidParametersError(f"unknown parameter {key!r}; known: {known}", key, value)
        if name in out:
            raise InvalidParametersError(f"parameter {name} given twice (as {name} and {name}_deg)", name, value)
        if name == "motor_azimuths":
            if isinstance(value, (str, bytes)) or not hasattr(value, "__len__") or len(value) != 3:
                raise InvalidParametersError(
                    f"motor_azimuths needs three values, got {value!r}", name, value
                )
            out[name] = tuple(_number(name, v) * scale for v in value)
        else:
            out[name] = _number(name, value) * scale
    return out


def _number(name: str, value) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise InvalidParametersError(f"{name} must be a number, got {value!r}", name, value)
    return float(value)


def _validate(p: DeltaParams) -> None:
    for name in _FIELDS:
        value = getattr(p, name)
        if name == "motor_azimuths" and not (isinstance(value, tuple) and len(value) == 3):
            raise InvalidParametersError(f"motor_azimuths must be a tuple of three angles in rad, got {value!r}",
                                         name, value)
        values = value if isinstance(value, tuple) else (value,)
        for v in values:
            if isinstance(v, bool) or not isinstance(v, (int, float)):
                raise InvalidParametersError(f"{name} must be a number, got {v!r}", name, v)
            if not math.isfinite(v):
                raise InvalidParametersError(f"{name} must be finite, got {v}", name, v)
    for name in ("L1", "L2"):
        if getattr(p, name) <= 0.0:
            raise InvalidParametersError(f"{name} must be > 0 m, got {getattr(p, name)}", name, getattr(p, name))
    for name in ("RA", "RB"):
        if getattr(p, name) < 0.0:
            raise InvalidParametersError(f"{name} must be ≥ 0 m, got {getattr(p, name)}", name, getattr(p, name))
    for name in ("m1", "m2", "mp", "payload", "m_elbow", "I_motor", "g", "det_jx_min", "det_jtheta_min"):
        if getattr(p, name) < 0.0:
            unit = _FIELDS[name].metadata["unit"]
            raise InvalidParametersError(
                f"{name} must be ≥ 0 {unit}, got {getattr(p, name)}", name, getattr(p, name)
            )
    if not 0.0 <= p.r_mass <= 1.0:
        raise InvalidParametersError(f"r_mass must lie in [0, 1], got {p.r_mass}", "r_mass", p.r_mass)
    az = [a % (2.0 * math.pi) for a in p.motor_azimuths]
    for i in range(3):
        for j in range(i + 1, 3):
            gap = abs(az[i] - az[j])
            if min(gap, 2.0 * math.pi - gap) < 1e-3:
                raise InvalidParametersError(
                    f"motor azimuths {i + 1} and {j + 1} coincide ({math.degrees(az[i]):.3f}° and "
                    f"{math.degrees(az[j]):.3f}°); the platform would be unconstrained",
                    "motor_azimuths",
                    p.motor_azimuths,
                )
    for lo, hi in (("theta1_min", "theta1_max"), ("theta2_min", "theta2_max"), ("theta3_min", "theta3_max"),
                   ("x_min", "x_max"), ("y_min", "y_max"), ("z_min", "z_max")):
        if not getattr(p, lo) < getattr(p, hi):
            raise InvalidParametersError(
                f"{lo} ({getattr(p, lo)}) must be smaller than {hi} ({getattr(p, hi)})", lo, getattr(p, lo)
            )
    if p.theta1_step <= 0.0:
        raise InvalidParametersError(f"theta1_step must be > 0 rad, got {p.theta1_step}", "theta1_step", p.theta1_step)
    # The loops close somewhere on the central axis iff |RA − RB| ≤ L1 + L2 (the arm can
    # swing its elbow to any distance in [RA − L1, RA + L1] from the axis).
    gap = abs(p.RA - p.RB)
    if gap > p.L1 + p.L2:
        raise InvalidParametersError(
            f"the loops cannot close: |RA − RB| = {gap:.6g} m exceeds L1 + L2 = {p.L1 + p.L2:.6g} m",
            None,
            gap,
        )
