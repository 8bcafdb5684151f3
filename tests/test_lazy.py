"""The subpackages' lazy namespaces (``delta_pin/_lazy.py``): each public name imported from its module on first use,
and named alike in the ``TYPE_CHECKING`` block, ``__all__`` and the table of :func:`delta_pin._lazy.namespace`."""

from __future__ import annotations

import ast
import importlib
import json
import subprocess
import sys

import pytest
from helpers import REPO_ROOT

HEAVY = ("numpy", "scipy", "pinocchio", "matplotlib", "mujoco", "casadi")
PACKAGE = REPO_ROOT / "delta_pin"
LAZY = sorted(".".join(path.parent.relative_to(REPO_ROOT).parts) for path in PACKAGE.rglob("__init__.py")
              if "namespace(__name__" in path.read_text(encoding="utf-8"))
"""Every subpackage whose ``__init__`` builds its namespace with :func:`delta_pin._lazy.namespace`."""


def declared(package: str) -> tuple[dict[str, str], dict[str, str]]:
    """From the source of ``package``'s ``__init__``: each name of its ``TYPE_CHECKING`` block → the relative
    module it is imported from, and each name of its ``namespace`` table → its module."""
    tree = ast.parse((REPO_ROOT.joinpath(*package.split(".")) / "__init__.py").read_text(encoding="utf-8"))
    block = next(n for n in tree.body if isinstance(n, ast.If) and getattr(n.test, "id", "") == "TYPE_CHECKING")
    typed = {alias.name: "." * node.level + (node.module or "")
             for node in block.body if isinstance(node, ast.ImportFrom) for alias in node.names}
    call = next(n.value for n in tree.body if isinstance(n, ast.Assign) and isinstance(n.value, ast.Call)
                and getattr(n.value.func, "id", "") == "namespace")
    table = ast.literal_eval(call.args[1])
    return typed, {name: module for module, names in table.items() for name in names}


def test_the_lazy_packages_are_found():
    # else the tests below would run on nothing
    assert {"delta_pin.calibrate", "delta_pin.cycle", "delta_pin.design", "delta_pin.dynamics",
            "delta_pin.identify"} <= set(LAZY)


@pytest.mark.parametrize("package", LAZY)
def test_the_three_lists_of_public_names_agree(package):
    typed, table = declared(package)
    names = importlib.import_module(package).__all__
    assert typed == table, "the TYPE_CHECKING block and the namespace table name other modules or names"
    assert sorted(names) == sorted(table) and len(set(names)) == len(names)


@pytest.mark.parametrize("package", LAZY)
def test_each_public_name_is_its_modules_object(package):
    module = importlib.import_module(package)
    _, table = declared(package)
    for name, home in table.items():
        assert getattr(module, name) is getattr(importlib.import_module(home, package), name)
        assert name in dir(module)


def test_importing_every_lazy_package_imports_nothing_heavy():
    # a fresh interpreter: this one has imported everything already
    script = (f"import importlib, json, sys; [importlib.import_module(p) for p in {LAZY!r}]; "
              f"print(json.dumps(sorted(m for m in sys.modules if m.split('.')[0] in {HEAVY!r})))")
    done = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, check=True, cwd=REPO_ROOT)
    assert json.loads(done.stdout) == []


def test_a_name_comes_from_its_module_on_first_use():
    script = ("import sys, delta_pin.cycle as c; before = 'delta_pin.cycle.planner' in sys.modules; "
              "f = c.plan_cycle; print(before, 'delta_pin.cycle.planner' in sys.modules, "
              "'plan_cycle' in vars(c), f.__module__)")
    done = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, check=True, cwd=REPO_ROOT)
    assert done.stdout.split() == ["False", "True", "True", "delta_pin.cycle.planner"]


def test_an_unknown_name_is_an_attribute_error():
    import delta_pin.cycle

    with pytest.raises(AttributeError, match=r"module 'delta_pin\.cycle' has no attribute 'no_such_name'"):
        delta_pin.cycle.no_such_name  # noqa: B018  # the attribute access is the test
    with pytest.raises(ImportError, match="cannot import name 'no_such_name'"):
        from delta_pin.cycle import no_such_name  # noqa: F401
