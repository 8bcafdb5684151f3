"""Design variables, their bounds, and a design's robot and motor.

A design is a point in a box of up to four variables, each with its own bounds:

==============  =====  =======================  =============================================
variable        unit   default bounds           what it sets
==============  =====  =======================  =============================================
``L1``          m      0.30 … 0.90              the arm length (and, scaled, the arm mass)
``L2``          m      0.60 … 1.40              the forearm length (and, scaled, the rod mass)
``RA``          m      0.10 … 0.35              the base radius (RB stays: the gripper sets it)
``gear_ratio``  1      10 … 60                  the motor's gear ratio G
==============  =====  =======================  =============================================

Masses follow the geometry (``mass_scaling="thesis"``, the default): a varied arm or forearm rod
keeps the thesis robot's mass per length, m1/L1 = 2.213/0.62 = 3.569 kg/m and m2/L2 = 0.6575/0.88 =
0.747 kg/m per rod; the platform keeps its mass. ``"fixed"`` keeps the masses as given. Variables that
are not varied keep the baseline's values (its lengths and masses untouched).
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass

from .._config import Spec
from ..errors import InvalidParametersError
from ..motor import SCHEMA as MOTOR_SCHEMA
from ..motor import MotorParams
from ..params import SCHEMA as ROBOT_SCHEMA
from ..params import DeltaParams

VARIABLES = ("L1", "L2", "RA", "gear_ratio")
"""The design variables, in their canonical order."""
UNITS = {"L1": "m", "L2": "m", "RA": "m", "gear_ratio": "1"}
DEFAULT_BOUNDS: dict[str, tuple[float, float]] = {
    "L1": (0.30, 0.90), "L2": (0.60, 1.40), "RA": (0.10, 0.35), "gear_ratio": (10.0, 60.0)}
"""Default bounds of each variable (SI): wide around the thesis robot (0.62, 0.88, 0.21, 30)."""
MASS_SCALINGS = ("thesis", "fixed")

#: A design variable within this share of its range from a bound is reported at that bound [1] (a sampler's
#: designs near a bound seldom reach it exactly: 5 % of the range flags e.g. L1 0.3216 m in 0.30 … 0.90 m).
AT_BOUND_SHARE = 0.05

_THESIS = DeltaParams()
ARM_MASS_PER_LENGTH = _THESIS.m1 / _THESIS.L1
"""m1/L1 of the thesis robot [kg/m] (3.569)."""
ROD_MASS_PER_LENGTH = _THESIS.m2 / _THESIS.L2
"""m2/L2 of the thesis robot [kg/m] per forearm rod (0.747)."""


def physical_range(name: str) -> tuple[str, Spec]:
    """What a design variable sets and that field's physical range, as the parameter classes check it:
    ``("the robot's L1", Spec)`` for the lengths, ``("the motor's gear_ratio", Spec)`` for the gear ratio."""
    if name == "gear_ratio":
        return "the motor's gear_ratio", MOTOR_SCHEMA.specs[name]
    return f"the robot's {name}", ROBOT_SCHEMA.specs[name]


@dataclass(frozen=True)
class Bound:
    """One design variable's closed interval [low, high] (SI).

    Raises:
        InvalidParametersError: an unknown variable, bounds not finite, low ≥ high, low ≤ 0 (every
            variable is a length or a gear ratio: only positive values have a physical sense), or an end
            outside the physical range the robot's or the motor's parameters allow (:func:`physical_range`),
            so that no trial of a study can be refused half-way.
    """

    name: str
    low: float
    high: float

    def __post_init__(self) -> None:
        if self.name not in VARIABLES:
            raise InvalidParametersError(
                f"unknown design variable {self.name!r}; known: {', '.join(VARIABLES)}", "vary", self.name)
        unit = UNITS[self.name]
        for end in ("low", "high"):
            value = getattr(self, end)
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
                raise InvalidParametersError(f"the {end} bound of {self.name} must be a finite number, got {value!r}",
                                             self.name, value)
            object.__setattr__(self, end, float(value))
        if not self.low < self.high:
            raise InvalidParametersError(
                f"bounds of {self.name}: LO ({self.low:g} {unit}) must be smaller than HI ({self.high:g} {unit})",
                self.name, self.low)
        if self.low <= 0.0:
            what = "a length" if unit == "m" else "a gear ratio"
            raise InvalidParametersError(
                f"bounds of {self.name}: LO must be > 0 ({what}), got {self.low:g} {unit}", self.name, self.low)
        owner, spec = physical_range(self.name)
        for end, value in (("LO", self.low), ("HI", self.high)):
            if not spec.contains(value):
                raise InvalidParametersError(f"bounds of {self.name}: {end} = {value:g}{_unit(unit)} lies outside "
                                             f"the physical range of {owner}, {spec.range_text()}", self.name, value)

    def contains(self, value: float) -> bool:
        return self.low <= value <= self.high


def _unit(unit: str) -> str:
    return "" if unit == "1" else f" {unit}"


@dataclass(frozen=True)
class DesignSpace:
    """The varied variables with their bounds, in :data:`VARIABLES` order, and how masses follow lengths.

    Build it with :meth:`create`; ``bounds`` holds one :class:`Bound` per varied variable.
    """

    bounds: tuple[Bound, ...]
    mass_scaling: str = "thesis"

    def __post_init__(self) -> None:
        if self.mass_scaling not in MASS_SCALINGS:
            raise InvalidParametersError(f"unknown mass scaling {self.mass_scaling!r}; expected thesis or fixed",
                                         "mass_scaling", self.mass_scaling)
        names = [b.name for b in self.bounds]
        if not names:
            raise InvalidParametersError("vary at least one design variable", "vary", names)
        if len(set(names)) != len(names):
            raise InvalidParametersError(f"a design variable is listed twice: {', '.join(names)}", "vary", names)
        object.__setattr__(self, "bounds", tuple(sorted(self.bounds, key=lambda b: VARIABLES.index(b.name))))

    @classmethod
    def create(cls, vary: Iterable[str] = VARIABLES, bounds: Mapping[str, tuple[float, float]] | None = None,
               mass_scaling: str = "thesis") -> DesignSpace:
        """The space of the variables ``vary`` with the default bounds, overridden by ``bounds``.

        Raises:
            InvalidParametersError: an unknown variable (in ``vary`` or ``bounds``), bounds for a variable
                that is not varied, bad bounds (see :class:`Bound`).
        """
        vary = [v.strip() for v in vary]
        for name in vary:
            if name not in VARIABLES:
                raise InvalidParametersError(f"unknown design variable {name!r}; known: {', '.join(VARIABLES)}",
                                             "vary", name)
        given = dict(bounds or {})
        for name in given:
            if name not in VARIABLES:
                raise InvalidParametersError(f"bounds for unknown design variable {name!r}; known: "
                                             f"{', '.join(VARIABLES)}", "bounds", name)
            if name not in vary:
                raise InvalidParametersError(f"bounds given for {name}, which is not varied (vary: {', '.join(vary)})",
                                             "bounds", name)
        return cls(tuple(Bound(n, *given.get(n, DEFAULT_BOUNDS[n])) for n in vary), mass_scaling)

    @property
    def names(self) -> tuple[str, ...]:
        return tuple(b.name for b in self.bounds)

    def bound(self, name: str) -> Bound:
        for b in self.bounds:
            if b.name == name:
                return b
        raise InvalidParametersError(f"{name} is not varied (vary: {', '.join(self.names)})", "vary", name)

    def check(self, values: Mapping[str, float]) -> dict[str, float]:
        """``values`` as floats, exactly the varied variables, each within its bounds.

        Raises:
            InvalidParametersError: a missing, unknown or out-of-bounds value.
        """
        out = {}
        for name in values:
            if name not in self.names:
                raise InvalidParametersError(f"{name} is not a varied design variable ({', '.join(self.names)})",
                                             name, values[name])
        for b in self.bounds:
            if b.name not in values:
                raise InvalidParametersError(f"the design lacks a value of {b.name}", b.name, None)
            v = values[b.name]
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
                raise InvalidParametersError(f"{b.name} must be a finite number, got {v!r}", b.name, v)
            if not b.contains(float(v)):
                raise InvalidParametersError(f"{b.name} = {v:g} {UNITS[b.name]} lies outside its bounds "
                                             f"[{b.low:g}, {b.high:g}]", b.name, v)
            out[b.name] = float(v)
        return out

    def at_bound(self, values: Mapping[str, float], share: float = AT_BOUND_SHARE) -> dict[str, str]:
        """The varied variables of a design that lie within ``share`` of their range from a bound (default
        :data:`AT_BOUND_SHARE`): name → ``"lower"`` or ``"upper"``, in the space's order. A best design there may
        be better still beyond it: the bound, not the physics, stopped the search, so widen it."""
        out = {}
        for b in self.bounds:
            v, width = float(values[b.name]), b.high - b.low
            if v - b.low <= share * width:
                out[b.name] = "lower"
            elif b.high - v <= share * width:
                out[b.name] = "upper"
        return out

    def baseline_values(self, params: DeltaParams, motor: MotorParams) -> dict[str, float]:
        """The varied variables' values of a given robot and motor (not checked against the bounds)."""
        return {n: float(motor.gear_ratio if n == "gear_ratio" else getattr(params, n)) for n in self.names}

    def apply(self, params: DeltaParams, motor: MotorParams, values: Mapping[str, float]
              ) -> tuple[DeltaParams, MotorParams]:
        """The robot and motor of a design: ``values`` (name → SI value) on top of ``params`` and ``motor``.

        With ``mass_scaling="thesis"`` a varied L1 sets m1 = 3.569 kg/m·L1 and a varied L2 sets
        m2 = 0.747 kg/m·L2; unvaried lengths keep their masses. Nothing is checked against the bounds
        here (the baseline lies wherever it lies).
        """
        robot = {n: float(v) for n, v in values.items() if n in ("L1", "L2", "RA")}
        if self.mass_scaling == "thesis":
            if "L1" in robot:
                robot["m1"] = ARM_MASS_PER_LENGTH * robot["L1"]
            if "L2" in robot:
                robot["m2"] = ROD_MASS_PER_LENGTH * robot["L2"]
        new_motor = motor
        if "gear_ratio" in values and float(values["gear_ratio"]) != motor.gear_ratio:
            changed = motor.replace(gear_ratio=float(values["gear_ratio"]))
            # the baseline's label may name its gearbox ("… + 30:1 gearbox"): the design's says what it is
            new_motor = changed.replace(name=motor_label(changed))
        return params.replace(**robot), new_motor


def motor_label(motor: MotorParams) -> str:
    """A motor's ``name`` made from its values: ``design: servo, 7.16 N·m peak, 2.39 N·m continuous, 5000 rpm,
    54.59:1 gearbox`` (motor side, four significant digits)."""
    rpm = motor.no_load_speed * 60.0 / (2.0 * math.pi)
    return (f"design: {motor.kind}, {motor.peak_torque:.4g} N·m peak, {motor.continuous_torque:.4g} N·m continuous, "
            f"{rpm:.4g} rpm, {motor.gear_ratio:.4g}:1 gearbox")


def parse_bounds(items: Sequence[str]) -> dict[str, tuple[float, float]]:
    """``NAME=LO:HI`` strings (the command's ``--bounds``) → name → (LO, HI).

    Raises:
        InvalidParametersError: not of the form NAME=LO:HI with numbers, an unknown NAME.
    """
    out: dict[str, tuple[float, float]] = {}
    for text in items:
        name, sep, rest = text.partition("=")
        lo, sep2, hi = rest.partition(":")
        name = name.strip()
        if not (sep and sep2 and name):
            raise InvalidParametersError(f"--bounds expects NAME=LO:HI, got {text!r}", "bounds", text)
        if name not in VARIABLES:
            raise InvalidParametersError(f"--bounds: unknown design variable {name!r}; known: {', '.join(VARIABLES)}",
                                         "bounds", name)
        try:
            out[name] = (float(lo), float(hi))
        except ValueError:
            raise InvalidParametersError(f"--bounds {text!r}: LO and HI must be numbers", name, text) from None
    return out
