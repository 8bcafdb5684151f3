"""The package's layout rules, read from the source with ``ast`` (nothing is imported or run).

* The command line's dependencies run one way: ``delta_pin.cli`` imports ``delta_pin.commands``,
  never the reverse (a circle made the subcommands depend on the entry point's import order).
"""

from __future__ import annotations

import ast
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
PACKAGE = ROOT / "delta_pin"


def module_name(path: Path) -> str:
    """``delta_pin/commands/urdf.py`` → ``delta_pin.commands.urdf``; a package's ``__init__.py`` → the package."""
    parts = path.relative_to(ROOT).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def library_files() -> list[Path]:
    return sorted(PACKAGE.rglob("*.py"))


def imported_modules(path: Path) -> list[tuple[int, str, str | None]]:
    """Every import of ``path``, anywhere in it (also inside functions), as absolute names.

    Returns:
        (line, module, name) per imported name: ``from ..cli import main`` in
        ``delta_pin/commands/urdf.py`` gives ``(line, "delta_pin.cli", "main")``, ``import x.y``
        gives ``(line, "x.y", None)``. ``name`` may itself be a submodule (``from . import cli``).
    """
    here = module_name(path)
    package = here if path.name == "__init__.py" else here.rpartition(".")[0]
    found = []
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"), filename=str(path))):
        if isinstance(node, ast.Import):
            found += [(node.lineno, alias.name, None) for alias in node.names]
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = ".".join(package.split(".")[: len(package.split(".")) - (node.level - 1)])
                module = f"{base}.{node.module}" if node.module else base
            else:
                module = node.module
            found += [(node.lineno, module, alias.name) for alias in node.names]
    return found


def targets(module: str, name: str | None) -> set[str]:
    """The modules an import may load: the module itself and, for ``from M import N``, ``M.N``."""
    return {module} if name is None else {module, f"{module}.{name}"}


def imports_module(path: Path, wanted: str) -> list[int]:
    """Lines of ``path`` that import ``wanted`` or one of its submodules."""
    return sorted({line for line, module, name in imported_modules(path)
                   if any(t == wanted or t.startswith(wanted + ".") for t in targets(module, name))})


def test_commands_never_import_the_cli():
    files = sorted((PACKAGE / "commands").glob("*.py"))
    assert len(files) > 1
    offenders = {str(f.relative_to(ROOT)): lines for f in files if (lines := imports_module(f, "delta_pin.cli"))}
    assert not offenders, f"move what these need from delta_pin/cli.py into delta_pin/commands/: {offenders}"


def test_the_cli_imports_the_commands():
    # The other half of the one-way rule, and a check that the import resolution above finds
    # relative imports, also ``..`` ones inside functions (else the test before it would pass on anything).
    assert imports_module(PACKAGE / "cli.py", "delta_pin.commands")
    assert imports_module(PACKAGE / "commands" / "urdf.py", "delta_pin.description")
