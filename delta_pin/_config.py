"""Parameter files and overrides: the one helper behind every frozen parameter class.

A parameter class (:class:`~delta_pin.params.DeltaParams`, :class:`~delta_pin.cycle.motor.MotorParams`,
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
or the key and the value, and whose ``name``/``value`` attributes carry them. Range checks (a length
> 0, a ratio in [0, 1]) stay with each class: they are its physics, not its spelling.

DESIGN
------
* Conversions happen only here, at the edge; inside the library every field is SI. A field accepts
  at most one suffix, declared next to it (:data:`DEG`, :data:`RPM`; a new unit is one more
  :class:`Suffix`), so ``<name>_<suffix>`` means one thing. A schema recognises only the suffixes
  its own fields use: ``L1_deg`` is "not an angle", while ``L1_rpm`` is an unknown robot parameter.
* The field metadata is the one source of a parameter's unit and meaning: messages take the unit
  from it and the README's parameter table is checked against it (``tests/test_params.py``).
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
    """

    unit: str
    doc: str
    suffix: Suffix | None = None
    group: str | None = None
    text: bool = False
    size: int | None = None


def param(unit: str, doc: str, default: Any = dataclasses.MISSING, *, suffix: Suffix | None = None,
          group: str | None = None, text: bool = False, size: int | None = None) -> Any:
    """A dataclass field with its :class:`Spec` (no ``default``: a required field).

    A tuple default fixes ``size``; a string default makes the field ``text``.
    """
    if isinstance(default, tuple):
        size = len(default)
    text = text or isinstance(default, str)
    metadata = {"spec": Spec(unit, doc, suffix, group, text, size)}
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
        if spec.size is not None:
            if isinstance(value, (str, bytes)) or not isinstance(value, Sized) or len(value) != spec.size:
                count = _COUNTS.get(spec.size, str(spec.size))
                raise InvalidParametersError(f"{self.subject}{name} needs {count} values, got {value!r}", name, value)
            return tuple(self._number(name, v) * scale for v in cast("Iterable[object]", value))
        return self._number(name, value) * scale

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
        text = path.read_text(encoding="utf-8")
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
