"""meshcat, imported where it is needed: meshcat, zmq, tornado and ``pinocchio.visualize`` take about a second
to import, so :mod:`delta_pin` imports them only when something is drawn; and the shape of the meshcat
commands that both the offline scene recorder (:mod:`delta_pin.viz.html_export`) and the live server's
clients (:mod:`delta_pin.viz.meshcat_server`) pass on.
"""

from __future__ import annotations

from types import ModuleType
from typing import Any, Protocol

from ..errors import MissingDependencyError


class MeshcatCommand(Protocol):
    """A meshcat command (``meshcat.commands.SetObject``, ``SetTransform``, …): its message as a dict."""

    def lower(self) -> dict[str, Any]: ...


def import_meshcat() -> ModuleType:
    """Import meshcat, without the DeprecationWarning its server module raises on import (pyzmq ≥ 17).

    Raises:
        MissingDependencyError: meshcat (or zmq, tornado) fails to import; the error says how to install it.
    """
    import warnings

    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", "zmq.eventloop.ioloop is deprecated", DeprecationWarning)
        try:
            import meshcat
            import meshcat.servers.zmqserver
        except ImportError as err:  # a dependency, but an installation can still lack it (or zmq, tornado)
            install = "pip install 'meshcat>=0.3.2,<0.4'"
            raise MissingDependencyError(f"the viewer needs meshcat, which failed to import ({err}): {install}",
                                         "meshcat", install) from err
    return meshcat


def import_drawing_modules() -> None:
    """Import meshcat and ``pinocchio.visualize`` now (≈ 1 s: Pinocchio loads all its back-ends).

    They are otherwise imported on first use; a caller can do it at a moment of its choosing, e.g.
    where an interrupt would not leave a half-imported library behind.
    """
    import_meshcat()
    import pinocchio.visualize  # noqa: F401
