"""The package's namespace (``delta_pin/__init__.py``): every public name imported on first use, from one home."""

from __future__ import annotations

import ast
import json
import subprocess
import sys

import pytest
from helpers import REPO_ROOT

import delta_pin

HEAVY = ("numpy", "scipy", "pinocchio", "matplotlib", "mujoco", "casadi")


def declared_homes() -> dict[str, str]:
    """Each name of the ``if TYPE_CHECKING:`` block (what type checkers see) → its module."""
    tree = ast.parse((REPO_ROOT / "delta_pin" / "__init__.py").read_text())
    block = next(n for n in tree.body if isinstance(n, ast.If) and getattr(n.test, "id", "") == "TYPE_CHECKING")
    return {alias.name: node.module for node in block.body if isinstance(node, ast.ImportFrom) for alias in node.names}


def test_importing_the_package_imports_nothing_heavy():
    # a fresh interpreter: this one has imported everything already
    script = ("import sys, json, delta_pin; print(json.dumps(sorted(m for m in sys.modules "
              f"if m.split('.')[0] in {HEAVY!r} or m.startswith('delta_pin.'))))")
    loaded = json.loads(subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, check=True,
                                       cwd=REPO_ROOT).stdout)
    assert loaded == []


def test_the_three_lists_of_public_names_agree():
    homes = declared_homes()
    assert sorted(delta_pin.__all__) == sorted(homes) == sorted(delta_pin._HOME)
    assert len(set(delta_pin.__all__)) == len(delta_pin.__all__)
    assert {name: f".{module}" for name, module in delta_pin._HOME.items()} == {n: f".{m}" for n, m in homes.items()}


@pytest.mark.parametrize("name", delta_pin.__all__)
def test_each_public_name_is_its_homes_object(name):
    import importlib

    home = importlib.import_module(f"delta_pin.{delta_pin._HOME[name]}")
    assert getattr(delta_pin, name) is getattr(home, name)
    assert name in dir(delta_pin)


def test_importing_a_subpackage_keeps_the_function_of_its_name():
    # delta_pin.identify is a function and a subpackage; the import system would rebind the name to the module
    script = ("import delta_pin.identify.data, delta_pin, inspect; from delta_pin import identify; "
              "print(inspect.isfunction(delta_pin.identify), identify is delta_pin.identify)")
    out = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, check=True,
                         cwd=REPO_ROOT).stdout
    assert out.split() == ["True", "True"]


def test_an_unknown_name_is_an_attribute_error():
    with pytest.raises(AttributeError, match="has no attribute 'no_such_name'"):
        delta_pin.no_such_name  # noqa: B018  # the attribute access is the test
