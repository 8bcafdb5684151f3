"""IPOPT's iterations reported to Python while a CasADi solve runs (the rate-limited timing's progress).

A CasADi solve is one C call that holds Python's interpreter lock for its whole length (seconds to minutes on a
long leg): no progress bar can redraw, and Ctrl-C waits for the end. An ``iteration_callback`` runs Python after
every IPOPT iteration: it reports the count, and an exception raised there (Ctrl-C lands in it, being the first
Python code to run) stops IPOPT at once and is raised again when the solve returns.
"""

from __future__ import annotations

from collections.abc import Callable
from types import ModuleType
from typing import Any


class IterationWatch:
    """The ``iteration_callback`` of one solve: ``notify()`` after every IPOPT iteration.

    Pass :attr:`callback` as the solver's ``iteration_callback`` option, keep this object alive during the solve,
    and call :meth:`reraise` when it returns.

    Args:
        ca: the ``casadi`` module; nx, ng: the sizes of the program's x and g; notify: called with no argument.
    """

    def __init__(self, ca: ModuleType, nx: int, ng: int, notify: Callable[[], object]) -> None:
        self.error: BaseException | None = None
        watch = self

        class _Callback(ca.Callback):  # type: ignore[name-defined]  # CasADi ships no type information
            def __init__(self) -> None:
                ca.Callback.__init__(self)
                self.construct("iterations", {})

            def get_n_in(self) -> int:
                return int(ca.nlpsol_n_out())

            def get_n_out(self) -> int:
                return 1

            def get_name_in(self, i: int) -> str:
                return str(ca.nlpsol_out(i))

            def get_name_out(self, i: int) -> str:
                return "stop"

            def get_sparsity_in(self, i: int) -> Any:
                name = ca.nlpsol_out(i)
                if name == "f":
                    return ca.Sparsity.scalar()
                if name in ("x", "lam_x"):
                    return ca.Sparsity.dense(nx)
                if name in ("g", "lam_g"):
                    return ca.Sparsity.dense(ng)
                return ca.Sparsity(0, 0)

            def eval(self, arg: Any) -> list[int]:
                try:
                    notify()
                except BaseException as exc:  # Ctrl-C too: kept, IPOPT stopped, raised after it
                    watch.error = exc
                    return [1]  # non-zero: IPOPT stops ("User_Requested_Stop")
                return [0]

        self.callback = _Callback()

    def reraise(self) -> None:
        """Raise what ``notify`` raised during the solve, if anything."""
        if self.error is not None:
            error, self.error = self.error, None
            raise error
