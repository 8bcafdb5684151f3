"""Parameter files and overrides: the one helper behind every frozen parameter class.

A parameter class (:class:`~delta_pin.params.DeltaParams`, :class:`~delta_pin.motor.MotorParams`,
and the coming design-bound and calibration files) is a frozen dataclass in SI units whose fields
are declared with :func:`param`: unit, meaning, an optional group and the unit-suffixed form the
field also accepts. A :class:`Schema` of the class turns what a user writes into SI field values:

* :meth:`Schema.normalise`: a key ``<name>_<suffix>`` (``theta1_step_deg``, ``no_load_speed_rpm``) is
  converted to SI under ``<name>``; unknown names are rejected with the list of the known ones, a
  name given in both forms is rejected, and values are type-checked (numbers, text, tuples of a
  fixed number of numbers; a bool is not a number);
* :meth:`Schema.load`: a TOML file of ``name = value`` lines, or the same lines as the only table,
  named after the class (``[robot]``, ``[motor]``); a missing file, a directory, an unreadable or
  non-UTF-8 file and malformed TOML each give a one-line error naming the file.

Every error is an :class:`~delta_pin.errors.InvalidParametersError` whose message names the file,
or the key and the value, and whose ``name``/``value`` attributes carry them.

* :meth:`Schema.check_values`: every numeric field is finite and within its **physical range**,
  declared with the field (``param(..., low=0, high=100, low_open=True)``: a length in (0, 100] m),
  checked before any maths. Messages speak the unit the user wrote: a value given as
  ``theta1_max_deg = 200`` is reported as "theta1_max_deg must lie in [-180°, 180°], got 200°", one
  given in SI in SI, both with six significant digits (:meth:`Schema.quantity`). Checks that relate
  fields (a minimum below its maximum, the loops able to close) stay with each class: they are its
  physics, not its spelling, and use :meth:`Schema.label` and :meth:`Schema.quantity` for the same words.

DESIGN
------
* Conversions happen only here, at the edge; inside the library every field is SI. A field accepts
  at most one suffix, declared next to it (:data:`DEG`, :data:`RPM`; a new unit is one more
  :class:`Suffix`), so ``<name>_<suffix>`` means one thing. A schema recognises only the suffixes
  its own fields use: ``L1_deg`` is "not an angle", while ``L1_rpm`` is an unknown robot parameter.
* The field metadata is the one source of a parameter's unit and meaning: messages take the unit
  from it and the docs' parameter table is checked against it (``tests/test_params.py``).
"""

from __future__ import annotations

import dataclasses
import math
import sys
from collections.abc import Iterable, Mapping, Sized
from dataclasses import dataclass
from functools import cached_property
from pathlib import Path
from typing import Any, cast

from .errors import InvalidParametersError

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover - Python 3.10
    import tomli as tomllib


@dataclass(frozen=True)
class Suffix:
    """A unit a field also accepts at the edge: ``<name>_<text> = v`` means ``<name> = v·scale`` (SI).

    Attributes:
        text: the key suffix, e.g. ``"deg"``.
        unit: the unit's symbol, e.g. ``"°"``.
        scale: SI value of one unit, e.g. π/180 rad.
        kind: what the fields accepting it are, for messages: ``"an angle"``.
    """

    text: str
    unit: str
    scale: float
    kind: str


DEG = Suffix("deg", "°", math.pi / 180.0, "an angle")
"""Degrees → radians."""

RPM = Suffix("rpm", "rpm", 2.0 * math.pi / 60.0, "a speed")
"""Revolutions per minute → rad/s."""


@dataclass(frozen=True)
class Spec:
    """What a field holds and how it may be written (the metadata :func:`param` attaches).

    Attributes:
        unit: SI unit (``"1"`` if dimensionless, ``""`` for text); doc: its meaning.
        suffix: the unit-suffixed form it also accepts, or None.
        group: the group it belongs to (e.g. ``"geometry"``), or None.
        text: a string instead of a number.
        size: a tuple of ``size`` numbers instead of one number, or None.
        columns: a table instead of one number: any number of rows of ``columns`` numbers each (e.g. a
            catalogue's torque–speed points), or None. A suffix converts the first column only (a speed
            column in rpm); the range check is the class's (it knows what the columns mean). ``None``
            is its "not given" value.
        low, high: the physical range of the value (of each value of a tuple) in SI, None for no limit
            on that side; low_open, high_open: whether that end is excluded.
    """

    unit: str
    doc: str
    suffix: Suffix | None = None
    group: str | None = None
    text: bool = False
    size: int | None = None
    low: float | None = None
    high: float | None = None
    low_open: bool = False
    high_open: bool = False
    columns: int | None = None

    def contains(self, value: float) -> bool:
        """Whether a finite SI value lies in the range."""
        if self.low is not None and not (value > self.low if self.low_open else value >= self.low):
            return False
        return self.high is None or (value < self.high if self.high_open else value <= self.high)

    def range_text(self, suffix: Suffix | None = None) -> str:
        """The range in words, in the unit of ``suffix`` (SI without): ``(0, 100] m``, ``[-180°, 180°]``,
        ``≥ 0 kg``; ``""`` without limits."""
        unit = suffix.unit if suffix is not None else self.unit
        scale = suffix.scale if suffix is not None else 1.0

        def number(v: float) -> str:
            return format_number(v / scale) + ("°" if unit == "°" else "")

        tail = "" if unit in ("°", "1", "") else f" {unit}"
        if self.low is not None and self.high is not None:
            return (f"{'(' if self.low_open else '['}{number(self.low)}, {number(self.high)}"
                    f"{')' if self.high_open else ']'}{tail}")
        if self.low is not None:
            return f"{'>' if self.low_open else '≥'} {number(self.low)}{tail}"
        if self.high is not None:
            return f"{'<' if self.high_open else '≤'} {number(self.high)}{tail}"
        return ""


def format_number(value: float) -> str:
    """A number for a message or a table: six significant digits, ``-`` for minus, never ``-0``."""
    text = f"{value + 0.0:.6g}"
    return "0" if text in ("-0", "0") else text


def param(unit: str, doc: str, default: Any = dataclasses.MISSING, *, suffix: Suffix | None = None,
          group: str | None = None, text: bool = False, size: int | None = None, low: float | None = None,
          high: float | None = None, low_open: bool = False, high_open: bool = False,
          columns: int | None = None) -> Any:
    """A dataclass field with its :class:`Spec` (no ``default``: a required field).

    A tuple default fixes ``size``; a string default makes the field ``text``. ``low``/``high``
    (SI, ends included unless ``low_open``/``high_open``) are its physical range. ``columns``: a table
    of rows of that many numbers (:class:`Spec`).
    """
    if isinstance(default, tuple):
        size = len(default)
    text = text or isinstance(default, str)
    metadata = {"spec": Spec(unit, doc, suffix, group, text, size, low, high, low_open, high_open, columns)}
    if default is dataclasses.MISSING:
        return dataclasses.field(metadata=metadata)
    return dataclasses.field(default=default, metadata=metadata)


_COUNTS = {2: "two", 3: "three", 4: "four", 6: "six"}


@dataclass(frozen=True)
class Schema:
    """How the values of one parameter class are written, and the words its messages use.

    Attributes:
        cls: the frozen dataclass, its fields declared with :func:`param`.
        subject: prefix of a field name in value messages (``""``, ``"motor "``: "motor gear_ratio must …").
        noun: what a key names (``"parameter"``, ``"motor parameter"``: "unknown motor parameter 'x'").
        table: the TOML table the values may sit in (``"robot"``).
        file_label: the file in messages (``"parameter file"``: "parameter file not found: …").
        file_key: ``InvalidParametersError.name`` of a file's errors (``"params"``).
    """

    cls: type
    subject: str
    noun: str
    table: str
    file_label: str
    file_key: str

    @cached_property
    def specs(self) -> dict[str, Spec]:
        """Field name → :class:`Spec`, in declaration order."""
        return {f.name: f.metadata["spec"] for f in dataclasses.fields(self.cls)}

    @cached_property
    def required(self) -> tuple[str, ...]:
        """Names of the fields without a default."""
        return tuple(f.name for f in dataclasses.fields(self.cls)
                     if f.default is dataclasses.MISSING and f.default_factory is dataclasses.MISSING)

    @cached_property
    def _suffixes(self) -> dict[str, Suffix]:
        return {s.suffix.text: s.suffix for s in self.specs.values() if s.suffix is not None}

    # -- keys and values ---------------------------------------------------------------------
    def normalise(self, values: Mapping[str, object]) -> dict[str, Any]:
        """Field values in SI from user keys: suffixed keys converted, names and types checked.

        Raises:
            InvalidParametersError: an unknown name (listing the known ones), a suffix the field does
                not accept, a field given twice, a value of the wrong type or length.
        """
        specs = self.specs
        out: dict[str, Any] = {}
        for key, value in values.items():
            name, scale = self._resolve(key, value)
            if name in out:
                written = specs[name].suffix
                other = f"{name}_{written.text}" if written is not None else name
                raise InvalidParametersError(f"{self.noun} {name} given twice (as {name} and {other})", name, value)
            out[name] = self._value(name, specs[name], value, scale)
        return out

    def written(self, values: Mapping[str, object]) -> dict[str, Suffix]:
        """Field name → the unit suffix it was written with, for the keys of ``values`` that used one
        (``{"theta1_max": DEG}`` for ``theta1_max_deg = 80``): what messages speak in."""
        out: dict[str, Suffix] = {}
        for key in values:
            if isinstance(key, str) and key not in self.specs:
                base, _, tail = key.rpartition("_")
                spec = self.specs.get(base)
                if spec is not None and spec.suffix is not None and spec.suffix.text == tail:
                    out[base] = spec.suffix
        return out

    def label(self, name: str, written: Mapping[str, Suffix] | None = None) -> str:
        """The field as the user wrote it: ``theta1_max_deg`` if given in degrees, else ``theta1_max``."""
        suffix = (written or {}).get(name)
        return f"{self.subject}{name}_{suffix.text}" if suffix is not None else f"{self.subject}{name}"

    def quantity(self, name: str, value: float, written: Mapping[str, Suffix] | None = None,
                 suffix: Suffix | None = None) -> str:
        """An SI value of field ``name`` in the unit it was written in (or ``suffix``'s): ``200°``,
        ``1e+300 m``, ``0.5`` (dimensionless), six significant digits."""
        unit_of = suffix if suffix is not None else (written or {}).get(name)
        if unit_of is not None:
            return format_number(value / unit_of.scale) + ("°" if unit_of.unit == "°" else f" {unit_of.unit}")
        unit = self.specs[name].unit
        return format_number(value) + ("" if unit in ("1", "") else f" {unit}")

    def check_values(self, values: Mapping[str, Any], written: Mapping[str, Suffix] | None = None) -> None:
        """Every numeric field of ``values`` (SI) a finite number within its range (:class:`Spec`).

        Raises:
            InvalidParametersError: naming the field and its value as written, and the range in
                the same unit ("L1 must lie in (0, 100] m, got 1e+300 m").
        """
        for name, spec in self.specs.items():
            if spec.text or spec.columns is not None or name not in values:
                continue
            value = values[name]
            items = value if isinstance(value, tuple) else (value,)
            for v in items:
                if isinstance(v, bool) or not isinstance(v, (int, float)):
                    raise InvalidParametersError(f"{self.label(name, written)} must be a number, got {v!r}", name, v)
                if not math.isfinite(v):
                    raise InvalidParametersError(f"{self.label(name, written)} must be finite, got {v}", name, v)
                if not spec.contains(v):
                    verb = "lie in" if spec.low is not None and spec.high is not None else "be"
                    limits = spec.range_text((written or {}).get(name))
                    raise InvalidParametersError(f"{self.label(name, written)} must {verb} {limits}, got "
                                                 f"{self.quantity(name, v, written)}", name, v)

    def coerce(self, name: str, value: object) -> Any:
        """An SI value of field ``name`` in its stored form (a table as tuples of floats), type-checked as
        :meth:`normalise` checks it: for values given to the class directly, not through a file."""
        return self._value(name, self.specs[name], value, 1.0)

    def _resolve(self, key: object, value: object) -> tuple[str, float]:
        """(field name, scale to SI) of a key."""
        specs = self.specs
        if isinstance(key, str) and key not in specs:
            base, _, tail = key.rpartition("_")
            if tail in self._suffixes and base in specs:
                accepted = specs[base].suffix
                if accepted is None or accepted.text != tail:
                    raise InvalidParametersError(
                        f"{self.subject}{base} is not {self._suffixes[tail].kind}; it has no {key} form", key, value)
                return base, accepted.scale
        if not isinstance(key, str) or key not in specs:
            known = ", ".join(specs)
            raise InvalidParametersError(f"unknown {self.noun} {key!r}; known: {known}", str(key), value)
        return key, 1.0

    def _value(self, name: str, spec: Spec, value: object, scale: float) -> Any:
        if spec.text:
            if not isinstance(value, str):
                raise InvalidParametersError(f"{self.subject}{name} must be a string, got {value!r}", name, value)
            return value
        if spec.columns is not None:
            return None if value is None else self._table(name, spec.columns, value, scale)
        if spec.size is not None:
            if isinstance(value, (str, bytes)) or not isinstance(value, Sized) or len(value) != spec.size:
                count = _COUNTS.get(spec.size, str(spec.size))
                raise InvalidParametersError(f"{self.subject}{name} needs {count} values, got {value!r}", name, value)
            return tuple(self._number(name, v) * scale for v in cast("Iterable[object]", value))
        return self._number(name, value) * scale

    def _table(self, name: str, columns: int, value: object, scale: float) -> tuple[tuple[float, ...], ...]:
        """A table as a tuple of rows of ``columns`` floats, the first column times ``scale`` (its suffix)."""
        count = _COUNTS.get(columns, str(columns))
        if isinstance(value, (str, bytes, Mapping)) or not isinstance(value, Sized) or len(value) == 0:
            raise InvalidParametersError(f"{self.subject}{name} must be a list of rows of {count} numbers, got "
                                         f"{value!r}", name, value)
        rows = []
        for row in cast("Iterable[object]", value):
            if isinstance(row, (str, bytes, Mapping)) or not isinstance(row, Sized) or len(row) != columns:
                raise InvalidParametersError(f"{self.subject}{name}: every row needs {count} numbers, got {row!r}",
                                             name, row)
            numbers = [self._number(name, v) for v in cast("Iterable[object]", row)]
            rows.append((numbers[0] * scale, *numbers[1:]))
        return tuple(rows)

    def _number(self, name: str, value: object) -> float:
        # bool is an int subclass, but True is no length; numpy floats are floats.
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise InvalidParametersError(f"{self.subject}{name} must be a number, got {value!r}", name, value)
        return float(value)

    def check_complete(self, values: Mapping[str, object]) -> None:
        """Raise unless ``values`` gives every required field (names in declaration order)."""
        missing = [name for name in self.required if name not in values]
        if missing:
            raise InvalidParametersError(f"{self.noun}s missing: {', '.join(missing)}", missing[0], None)

    # -- groups -------------------------------------------------------------------------------
    def groups(self) -> dict[str, tuple[str, ...]]:
        """Group → its field names (declaration order), groups in order of their first field."""
        out: dict[str, list[str]] = {}
        for name, spec in self.specs.items():
            if spec.group is not None:
                out.setdefault(spec.group, []).append(name)
        return {group: tuple(names) for group, names in out.items()}

    def group_values(self, obj: object, group: str) -> dict[str, Any]:
        """Field name → value (SI) of the fields of ``group`` in the instance ``obj``."""
        names = self.groups().get(group)
        if names is None:
            raise InvalidParametersError(f"unknown group {group!r}; known: {', '.join(self.groups())}", "group", group)
        return {name: getattr(obj, name) for name in names}

    # -- files --------------------------------------------------------------------------------
    def load(self, path: str | Path) -> dict[str, Any]:
        """The ``name = value`` pairs of a TOML file (unwrapping the class's table, if it is the only key).

        Raises:
            InvalidParametersError: as :func:`read_toml`.
        """
        return self.unwrap(read_toml(path, self.file_label, self.file_key))

    def loads(self, text: str, source: str) -> dict[str, Any]:
        """As :meth:`load`, from TOML text; ``source`` names it in messages."""
        return self.unwrap(parse_toml(text, source, self.file_key))

    def unwrap(self, data: dict[str, Any]) -> dict[str, Any]:
        """``data[table]`` if the document is that one table, else ``data`` (bare ``name = value`` lines)."""
        if set(data) == {self.table} and isinstance(data[self.table], dict):
            return data[self.table]
        return data


def read_toml(path: str | Path, label: str, key: str) -> dict[str, Any]:
    """The TOML document of a file.

    Args:
        label: what the file is, for messages (``"parameter file"``); key: the errors' ``name``.

    Raises:
        InvalidParametersError: the file does not exist, is a directory, cannot be read, is not
            UTF-8 text or is not valid TOML (the message names the path, and the line for TOML).
    """
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8-sig")  # a byte-order mark (as some editors write it) is no TOML
    except FileNotFoundError:
        raise InvalidParametersError(f"{label} not found: {path}", key, str(path)) from None
    except UnicodeDecodeError as exc:
        raise InvalidParametersError(f"{label} {path} is not UTF-8 text (byte {exc.start}: {exc.reason})", key,
                                     str(path)) from None
    except OSError as exc:
        # Reading a directory fails with IsADirectoryError on POSIX but PermissionError on Windows.
        if path.is_dir():
            raise InvalidParametersError(f"{label} {path} is a directory, not a file", key, str(path)) from None
        raise InvalidParametersError(f"cannot read {label} {path}: {exc.strerror or exc}", key, str(path)) from None
    return parse_toml(text, path, key)


def parse_toml(text: str, source: str | Path, key: str) -> dict[str, Any]:
    """The TOML document ``text``; ``source`` names it in the error for malformed TOML."""
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise InvalidParametersError(f"malformed TOML in {source}: {exc}", key, str(source)) from None
