"""The package's layout rules, read from the source with ``ast`` (nothing is imported or run).

* The command line's dependencies run one way: ``delta_pin.cli`` imports ``delta_pin.commands``,
  never the reverse (a circle made the subcommands depend on the entry point's import order).
* No library module uses a private (``_name``) name of another module: what others need is
  public, documented with units and shapes, so it cannot change behind their back.
* The xacro has one source, the package's copy; the repository's ``xacro/`` path links to it.
"""

from __future__ import annotations

import ast
import importlib
import os
import re
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
PACKAGE = ROOT / "delta_pin"


def module_name(path: Path) -> str:
    """``delta_pin/commands/urdf.py`` → ``delta_pin.commands.urdf``; a package's ``__init__.py`` → the package."""
    parts = path.relative_to(ROOT).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def library_files() -> list[Path]:
    return sorted(PACKAGE.rglob("*.py"))


def absolute_module(path: Path, node: ast.ImportFrom) -> str:
    """The absolute module of ``from <node.module> import ...`` in ``path`` (resolving ``.`` and ``..``)."""
    if not node.level:
        return node.module
    here = module_name(path)
    package = (here if path.name == "__init__.py" else here.rpartition(".")[0]).split(".")
    base = ".".join(package[: len(package) - (node.level - 1)])
    return f"{base}.{node.module}" if node.module else base


def parse(path: Path) -> ast.Module:
    return ast.parse(path.read_text(encoding="utf-8"), filename=str(path))


def imported_modules(path: Path) -> list[tuple[int, str, str | None]]:
    """Every import of ``path``, anywhere in it (also inside functions), as absolute names.

    Returns:
        (line, module, name) per imported name: ``from ..cli import main`` in
        ``delta_pin/commands/urdf.py`` gives ``(line, "delta_pin.cli", "main")``, ``import x.y``
        gives ``(line, "x.y", None)``. ``name`` may itself be a submodule (``from . import cli``).
    """
    found = []
    for node in ast.walk(parse(path)):
        if isinstance(node, ast.Import):
            found += [(node.lineno, alias.name, None) for alias in node.names]
        elif isinstance(node, ast.ImportFrom):
            found += [(node.lineno, absolute_module(path, node), alias.name) for alias in node.names]
    return found


def targets(module: str, name: str | None) -> set[str]:
    """The modules an import may load: the module itself and, for ``from M import N``, ``M.N``."""
    return {module} if name is None else {module, f"{module}.{name}"}


def imports_module(path: Path, wanted: str) -> list[int]:
    """Lines of ``path`` that import ``wanted`` or one of its submodules."""
    return sorted({line for line, module, name in imported_modules(path)
                   if any(t == wanted or t.startswith(wanted + ".") for t in targets(module, name))})


def test_commands_never_import_the_cli():
    files = sorted((PACKAGE / "commands").rglob("*.py"))
    assert len(files) > 1
    offenders = {str(f.relative_to(ROOT)): lines for f in files if (lines := imports_module(f, "delta_pin.cli"))}
    assert not offenders, f"move what these need from delta_pin/cli.py into delta_pin/commands/: {offenders}"


def test_the_cli_imports_the_commands():
    # The other half of the one-way rule, and a check that the import resolution above finds
    # relative imports, also ``..`` ones inside functions (else the test before it would pass on anything).
    assert imports_module(PACKAGE / "cli.py", "delta_pin.commands")
    assert imports_module(PACKAGE / "commands" / "urdf.py", "delta_pin.description")


# Cross-module private imports that remain, as (importing module, imported module, name). Each is
# known and to be removed by a later architecture issue; add none. An entry that no longer occurs
# fails the test too, so the list only shrinks.
KNOWN_PRIVATE_IMPORTS: set[tuple[str, str, str]] = set()


def is_private(name: str) -> bool:
    return name.startswith("_") and not (name.startswith("__") and name.endswith("__"))


def private_uses(path: Path, modules: set[str]) -> set[tuple[str, str, str]]:
    """``(this module, other module, name)`` for every private name of another package module used in ``path``.

    Covers ``from M import _x`` and attribute access ``M._x`` through a name bound to a package
    module (``from . import kinematics`` then ``kinematics._x``, ``import delta_pin.kinematics``
    then ``delta_pin.kinematics._x``, or an ``as`` alias of either).
    """
    here = module_name(path)
    tree = parse(path)
    uses, bound = set(), {}  # bound: local name → the module it names
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            for alias in node.names:
                local = alias.asname or alias.name.split(".")[0]
                bound[local] = alias.name if alias.asname else local
        elif isinstance(node, ast.ImportFrom):
            module = absolute_module(path, node)
            for alias in node.names:
                if f"{module}.{alias.name}" in modules:
                    bound[alias.asname or alias.name] = f"{module}.{alias.name}"
                elif module in modules and module != here and is_private(alias.name):
                    uses.add((here, module, alias.name))
    for node in ast.walk(tree):
        if isinstance(node, ast.Attribute) and is_private(node.attr):
            chain, value = [], node.value
            while isinstance(value, ast.Attribute):
                chain.insert(0, value.attr)
                value = value.value
            if isinstance(value, ast.Name) and value.id in bound:
                target = ".".join([bound[value.id], *chain])
                if target in modules and target != here:
                    uses.add((here, target, node.attr))
    return uses


def test_no_module_uses_another_modules_private_names():
    files = library_files()
    modules = {module_name(f) for f in files}
    found = set().union(*(private_uses(f, modules) for f in files))
    new = sorted(found - KNOWN_PRIVATE_IMPORTS)
    assert not new, f"make these public (with a docstring: units, shapes) instead of importing them: {new}"
    gone = sorted(KNOWN_PRIVATE_IMPORTS - found)
    assert not gone, f"remove these from KNOWN_PRIVATE_IMPORTS, they no longer occur: {gone}"


def test_the_repository_xacro_is_a_link_to_the_packaged_one():
    source = PACKAGE / "xacro" / "delta.urdf.xacro"
    link = ROOT / "xacro" / "delta.urdf.xacro"
    # The package data must be a regular file: every build and install then ships its bytes,
    # also from checkouts where git cannot create symlinks.
    assert source.is_file() and not source.is_symlink()
    assert link.is_symlink(), "xacro/delta.urdf.xacro must be a symlink to delta_pin/xacro/delta.urdf.xacro"
    assert not os.path.isabs(os.readlink(link)), "a relative link, so it holds in every clone"
    assert link.resolve() == source.resolve()


# Test modules that hold a promise of several modules rather than one module's tests, with what they hold.
# Every other test module is named for the module it tests (the list only shrinks: a stale entry fails too).
CROSS_CUTTING = {
    "tests/test_layout.py": "the package's layout rules",
    "tests/test_readme.py": "the README's set-up commands, length, links, figures and numbers",
    "tests/test_readme_commands.py": "the README's and the docs pages' commands, run as written",
    "tests/test_docs_pages.py": "the docs pages: titles, labels, links, the guide's index, the error tree",
    "tests/test_legs.py": "per-leg geometry, offsets and friction through every subpackage",
    "tests/commands/test_bad_input.py": "the command line's promise, one test per reported case",
    "tests/commands/test_cli_fuzz.py": "the command line's promise on drawn argument vectors",
    "tests/commands/test_commands_agree.py": "one rule per concern across the commands (#26 item 7)",
    "tests/commands/test_progress.py": "progress on a terminal across the commands (#26 item 8)",
    "tests/cycle/test_friction.py": "motor friction through every timing of the planner",
    "tests/cycle/test_grip.py": "the gripper-force limit through the planner and the command",
    "tests/cycle/test_motor_curves.py": "catalogue torque–speed curves through every timing",
    "tests/cycle/test_docs.py": "the default-cycle block of docs/guide/cycles.md",
    "tests/design/test_docs.py": "the design block of docs/guide/design.md",
    "tests/line/test_docs.py": "the schema and study blocks of docs/guide/line.md (scripts/line_study.py)",
    "tests/design/test_bruteforce.py": "the stored optimizer-vs-grid study (scripts/design_bruteforce.py)",
    "tests/dynamics/test_methods.py": "Methods A and B against Pinocchio, energy, the thesis and ADAMS",
    "tests/dynamics/test_threads.py": "the inverse dynamics from several threads",
    "tests/sim/test_mujoco.py": "MuJoCo as a second engine: the MJCF export and the engine",
    "tests/calibrate/test_calibration.py": "kinematic calibration: model, Jacobian, fit, plan, residual",
    "tests/identify/test_identification.py": "dynamic identification: regressor, base parameters, fit, studies",
    "tests/test_held_out_robots.py": "four robots that are not the thesis's: workspace, kinematics, cycle, URDF, MJCF",
    "tests/docs/test_cli_reference.py": "the command-line reference page covers the whole parser (docs/_ext)",
    "tests/docs/test_api_reference.py": "the API reference documents every public name once (docs/_ext, docs/api)",
    "tests/docs/test_site.py": "the built site in headless Chromium: figures drawn, the search answers",
    "tests/test_tutorials.py": "the tutorials (examples/plot_*.py): form, public API, references, quoted commands",
}


def test_the_tests_mirror_the_package():
    """``tests/<sub>/test_<module>.py`` tests ``delta_pin/<sub>/<module>.py`` (or ``_<module>.py``), and
    ``tests/test_<module>.py`` a module of the flat core (``test_init.py`` its ``__init__.py``): a reader finds
    a module's tests by its path."""
    tests = ROOT / "tests"
    files = sorted(tests.rglob("test_*.py"))
    assert len(files) > 40
    strays = []
    for path in files:
        rel = path.relative_to(ROOT).as_posix()
        where = path.parent.relative_to(tests)
        package = PACKAGE.joinpath(*where.parts)
        assert (package / "__init__.py").is_file() or not where.parts or rel in CROSS_CUTTING, \
            f"{rel}: tests/{where} names no subpackage"
        module = path.stem.removeprefix("test_")
        named = ((package / f"{module}.py").is_file() or (package / f"_{module}.py").is_file()
                 or (module == "init" and (package / "__init__.py").is_file()))  # test_init.py: the package's own
        if not named and rel not in CROSS_CUTTING:
            strays.append(rel)
    assert not strays, f"name these for the module they test, or list them in CROSS_CUTTING: {strays}"
    gone = sorted(set(CROSS_CUTTING) - {p.relative_to(ROOT).as_posix() for p in files})
    assert not gone, f"remove these from CROSS_CUTTING, they no longer exist: {gone}"


MAX_LINES = 600
"""The longest a library module may be: past it, a module holds more than one concept (the issue's rule)."""


def package_imports(path: Path, modules: set[str]) -> set[str]:
    """The package modules ``path`` imports anywhere in it (functions and ``TYPE_CHECKING`` blocks too):
    ``from M import N`` names ``M.N`` where that is a module, else ``M``."""
    found = set()
    for _, module, name in imported_modules(path):
        target = f"{module}.{name}" if name is not None and f"{module}.{name}" in modules else module
        if target in modules:
            found.add(target)
    return found


def import_cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """The strongly connected components of more than one module, or of one that imports itself (Tarjan)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    cycles: list[list[str]] = []

    def visit(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        on_stack.add(v)
        for w in sorted(graph[v]):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on_stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            component = []
            while True:
                w = stack.pop()
                on_stack.discard(w)
                component.append(w)
                if w == v:
                    break
            if len(component) > 1 or v in graph[v]:
                cycles.append(sorted(component))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return cycles


def test_the_cycle_finder_finds_a_cycle():
    # else the next test would pass on anything
    assert import_cycles({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == [["a", "b", "c"]]
    assert import_cycles({"a": {"b"}, "b": set()}) == []


def test_no_import_cycle_anywhere_in_the_package():
    """No module imports itself through others, counting imports inside functions: a circle makes the modules one
    room that cannot be read, tested or moved apart, and a late import only hides it. The package's ``__init__``
    is left out: it is the lazy public namespace, naming every module only for type checkers, and every import of a
    module runs it first anyway (``from .. import __version__`` is no circle)."""
    files = [f for f in library_files() if f != PACKAGE / "__init__.py"]
    modules = {module_name(f) for f in files}
    graph = {module_name(f): package_imports(f, modules) for f in files}
    assert not import_cycles(graph), f"break these import cycles: {import_cycles(graph)}"


def test_no_module_is_longer_than_the_limit():
    long = {str(f.relative_to(ROOT)): n for f in library_files()
            if (n := len(f.read_text(encoding="utf-8").splitlines())) > MAX_LINES}
    assert not long, f"split these modules (at most {MAX_LINES} lines each): {long}"


REFERENCE = re.compile(r":(?:func|class|mod|meth|data|attr|exc):`~?(delta_pin(?:\.\w+)+)`|``?(delta_pin(?:\.\w+)+)``?")


def resolves(dotted: str) -> bool:
    """Whether ``delta_pin.a.b.C.d`` names something: the longest importable module prefix, then attributes
    (a dataclass field or an annotated attribute of a class counts)."""
    parts = dotted.split(".")
    for i in range(len(parts), 0, -1):
        try:
            obj: object = importlib.import_module(".".join(parts[:i]))
        except ImportError:
            continue
        for name in parts[i:]:
            if not hasattr(obj, name):  # a field without a class default is only an annotation
                return isinstance(obj, type) and (name in getattr(obj, "__dataclass_fields__", {}) or any(
                    name in vars(k).get("__annotations__", {}) for k in obj.__mro__))
            obj = getattr(obj, name)
        return True
    return False


def test_the_reference_check_finds_a_stale_name():
    assert resolves("delta_pin.cycle.timing.phase_plane.time_optimal")
    assert resolves("delta_pin.params.DeltaParams.L1")
    assert not resolves("delta_pin.cycle.plan.plan_cycle")  # the module's name before #27
    assert not resolves("delta_pin.kinematics.no_such_function")


def test_every_reference_to_a_package_name_resolves():
    """Every ``delta_pin.…`` name in a docstring, comment, the README or a docs page names something that exists: a
    module moved or renamed leaves no reader (nor the API reference) pointing at its old home."""
    from helpers import doc_pages

    stale = {}
    for path in [*library_files(), *sorted((ROOT / "scripts").glob("*.py")), *doc_pages()]:
        names = {a or b for a, b in REFERENCE.findall(path.read_text(encoding="utf-8"))}
        if missing := sorted(n for n in names if not resolves(n)):
            stale[str(path.relative_to(ROOT))] = missing
    assert not stale, f"these references name nothing (moved or renamed?): {stale}"
