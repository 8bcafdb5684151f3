"""Lazy package namespaces (PEP 562): a subpackage's public names, each imported from its module on first use.

A subpackage's ``__init__`` names its public names three times: in an ``if TYPE_CHECKING:`` block (what type
checkers and IDEs see), in ``__all__``, and in the table given to :func:`namespace` (where each lives at run
time); ``tests/test_lazy.py`` checks that the three agree. Importing the subpackage, or one module of it, then
imports nothing else: the command line's ``--help`` and a script that needs one function start without the
rest of the library (Pinocchio, SciPy). The package's own ``__init__`` does the same by hand, as it also keeps
the name ``delta_pin.identify`` the function's.
"""

from __future__ import annotations

import importlib
import sys
from collections.abc import Callable, Mapping
from typing import Any


def namespace(package: str, exports: Mapping[str, tuple[str, ...]]) -> tuple[Callable[[str], Any],
                                                                            Callable[[], list[str]]]:
    """The ``__getattr__`` and ``__dir__`` of the package ``package`` (its ``__name__``) for ``exports``.

    Args:
        exports: each module, as a relative import names it (``".fit"``, ``"..motor"``), → the public names it
            defines (or, for ``"..motor"``, the one the package re-exports).

    Returns:
        ``__getattr__(name)``: the object, imported from its module and kept in the package's namespace (later
        lookups skip the function); an unknown name is an :class:`AttributeError`, as for any module. And
        ``__dir__()``: the names the package has and will have.
    """
    homes = {name: module for module, names in exports.items() for name in names}
    names = vars(sys.modules[package])

    def __getattr__(name: str) -> Any:
        module = homes.get(name)
        if module is None:
            raise AttributeError(f"module {package!r} has no attribute {name!r}")
        value = getattr(importlib.import_module(module, package), name)
        names[name] = value
        return value

    def __dir__() -> list[str]:
        return sorted(set(names) | set(homes))

    return __getattr__, __dir__
