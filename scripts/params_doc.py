"""The robot-parameter documentation from ``DeltaParams``'s metadata: ``python scripts/params_doc.py [--check]``.

One source, two outputs, both committed:

* ``delta_pin/data/robots/thesis.toml``: an example robot file with every parameter at its default
  (the thesis robot), its unit, meaning and allowed range in a comment, angles in degrees
  (``NAME_deg``); the limits that belong to the robot (``ROBOT_LIMITS``) are commented out, so that a
  copy with other lengths derives its own; it loads back to exactly ``DeltaParams()``;
* the parameter table of ``docs/concepts/parameters.md``, between ``<!-- params:begin -->`` and
  ``<!-- params:end -->``.

``--check`` only compares (exit 1 if either is stale); a test does that.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))  # the checkout this script belongs to
sys.path.insert(0, str(Path(__file__).resolve().parent))  # scripts/, also when a test loads this file
from docs_block import DocsBlock  # noqa: E402 - after the path it needs

from delta_pin._config import Spec  # noqa: E402 - after the path set-up above
from delta_pin.derived_limits import DEXTERITY_MIN, ROBOT_LIMITS  # noqa: E402
from delta_pin.params import SCHEMA, DeltaParams  # noqa: E402

PAGE = ROOT / "docs" / "concepts" / "parameters.md"
TOML = ROOT / "delta_pin" / "data" / "robots" / "thesis.toml"
BEGIN, END = "<!-- params:begin -->", "<!-- params:end -->"
BLOCK = DocsBlock(PAGE, BEGIN, END)
GROUP_TITLES = {"geometry": "geometry", "inertia": "masses and inertia", "environment": "environment",
                "workspace_limits": "workspace limits"}


def _minus(text: str) -> str:
    """Typeset a minus sign as the docs do (−)."""
    return text.replace("-", "−")


def _number(value: float) -> str:
    return f"{value + 0.0:.6g}"


def _values(spec: Spec, value: float | tuple[float, ...]) -> tuple[float, ...]:
    return value if isinstance(value, tuple) else (value,)


def _range(spec: Spec) -> str:
    """The allowed range as the table shows it: in degrees for an angle, else in SI."""
    return _minus(spec.range_text(spec.suffix))


def _default(spec: Spec, value: float | tuple[float, ...]) -> str:
    si = ", ".join(_number(v) for v in _values(spec, value))
    if spec.suffix is None:
        return _minus(si)
    degrees = ", ".join(f"{_number(v / spec.suffix.scale)}°" for v in _values(spec, value))
    return _minus(f"{si} ({degrees})")


#: What a limit of ROBOT_LIMITS defaults to on a robot that is not the thesis's (docs/guide/workspace.md).
DERIVED = {"det_jx_min": "0", "det_jtheta_min": "0", "dexterity_min": _number(DEXTERITY_MIN),
           **dict.fromkeys(("x_min", "x_max", "y_min", "y_max"), "θ3-implied"),
           "z_min": "−(L1 + L2)", "z_max": "0"}


def render_table() -> str:
    """The page's block: the parameter table, one row per field, grouped, every cell from the metadata.

    A limit of ``ROBOT_LIMITS`` shows the thesis robot's value, then what another geometry derives."""
    defaults = DeltaParams()
    lines = [BEGIN, "| field | unit | default | range | meaning |", "|---|---|---|---|---|"]
    for group, names in DeltaParams.groups().items():
        lines.append(f"| **{GROUP_TITLES[group]} — `params.{group}()`** | | | | |")
        for name in names:
            spec = SCHEMA.specs[name]
            default = _default(spec, getattr(defaults, name))
            if name in ROBOT_LIMITS:
                default += f" thesis; else {DERIVED[name]}"
            lines.append(f"| `{name}` | {spec.unit} | {default} | {_range(spec)} "
                         f"| {spec.doc.replace('|', chr(92) + '|')} |")
    lines.append(END)
    return "\n".join(lines)


def _toml_value(spec: Spec, value: float | tuple[float, ...]) -> tuple[str, str]:
    """(key suffix, TOML value) of a default: in degrees where the field takes them and they convert back
    to the very same float, else in SI (repr: the shortest text that reads back exactly)."""
    values = _values(spec, value)
    if spec.suffix is not None:
        degrees = tuple(round(v / spec.suffix.scale, 9) for v in values)
        if all(d * spec.suffix.scale == v for d, v in zip(degrees, values, strict=True)):
            values, key = degrees, f"_{spec.suffix.text}"
        else:
            key = ""
    else:
        key = ""
    text = [repr(float(v)) for v in values]
    return key, (f"[{', '.join(text)}]" if isinstance(value, tuple) else text[0])


def render_toml() -> str:
    """The example robot file: every field at its default, with unit, meaning and range."""
    defaults = DeltaParams()
    lines = [
        "# delta_pin robot parameters: the thesis robot, every field of DeltaParams at its default.",
        "#",
        "# Generated from DeltaParams's field metadata by `python scripts/params_doc.py`; a test checks that",
        "# it is fresh and that it loads back to exactly DeltaParams(). Copy it and change what differs:",
        "#   delta-pin urdf --params my_robot.toml    DeltaParams.from_toml(\"my_robot.toml\")",
        "# Values are SI; the angles are given in degrees here (NAME_deg; NAME alone takes radians).",
        "# Each comment: [unit] meaning; the allowed range (checked before any computation).",
        "",
        "[robot]",
    ]
    for group, names in DeltaParams.groups().items():
        lines += ["", f"# {GROUP_TITLES[group]}: params.{group}()"]
        if group == "workspace_limits":
            lines += ["# The limits below that start with '# ' belong to the robot: left out, each takes the robot's",
                      "# own value, the thesis's shown here on the thesis robot, derived from the geometry on any",
                      "# other (docs/guide/workspace.md). Remove the '# ' to impose a value on every geometry."]
        for name in names:
            spec = SCHEMA.specs[name]
            suffix, value = _toml_value(spec, getattr(defaults, name))
            written = spec.suffix if suffix else None
            unit, limits = (written.unit if written else spec.unit), spec.range_text(written)
            line = f"{name}{suffix} = {value}  # [{unit}] {spec.doc}; range {limits}"
            lines.append(f"# {line}" if name in ROBOT_LIMITS else line)
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=(__doc__ or "").splitlines()[0])
    parser.add_argument("--check", action="store_true", help="only compare; exit 1 if an output is stale")
    args = parser.parse_args(argv)
    table, toml = render_table(), render_toml()
    if args.check:
        stale = [name for name, fresh in ((f"{BLOCK.name}'s parameter table", BLOCK.is_fresh(table)),
                                          (str(TOML.relative_to(ROOT)), TOML.exists() and
                                           TOML.read_text(encoding="utf-8") == toml)) if not fresh]
        for name in stale:
            print(f"{name} is stale; run python scripts/params_doc.py", file=sys.stderr)
        return 1 if stale else 0
    BLOCK.write(table)
    TOML.parent.mkdir(parents=True, exist_ok=True)
    TOML.write_text(toml, encoding="utf-8")
    print(f"wrote {BLOCK.name}'s parameter table and {TOML.relative_to(ROOT)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
