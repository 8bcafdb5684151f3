"""How a run ends on SIGINT (Ctrl-C) and SIGTERM (``kill``, ``timeout``, a job scheduler).

Python turns SIGINT into a :class:`KeyboardInterrupt` raised in the main thread, and lets SIGTERM kill
the process at once, leaving its temporary files behind. :func:`installed` makes both raise in the
main thread, SIGTERM as :class:`Terminated` (a :class:`KeyboardInterrupt`), so the same unwinding runs
for either: every ``with``/``finally`` on the way out removes what it made (the output files'
temporaries, a scratch directory, a Dask cluster), and a library that marks its work on Ctrl-C (an
Optuna trial marked failed) does so on a kill too.

Only the first signal raises; later ones, while that unwinding runs, are recorded and ignored, so a
second Ctrl-C cannot cut a cleanup in half. A few steps must not be cut at all (renaming finished
outputs into place, removing temporaries): they run inside :func:`deferred`, and a signal that
arrives there raises right after the block. One raised in a finalizer or a garbage-collector callback,
where Python prints it and goes on, is sent again to land in the program's own flow. Every import runs
deferred too: an exception raised in
the middle of a module's execution leaves that library half imported (trimesh then fails with a
``TypeError``), and one that crosses an extension module's initialisation (Boost.Python's, which
runs Python code through ``PyRun_String``) makes CPython kill the process with SIGINT at its very end
whatever the program did with the exception (exit −2 instead of 130). The module imports nothing but
the standard library, so the command line installs it before it imports anything heavy.
"""

from __future__ import annotations

import builtins
import contextlib
import os
import signal
import sys
import threading
import time
from collections.abc import Callable, Iterator
from types import FrameType
from typing import Any

SIGNALS = (signal.SIGINT, signal.SIGTERM)
"""The signals handled; exit code 128 + the signal's number (130, 143), as a shell reports a kill."""

RESEND_DELAY_S = 0.001
"""How long after a finalizer's hook has returned a signal raised inside it is sent again [s]."""


class Terminated(KeyboardInterrupt):
    """SIGTERM, raised in the main thread like Ctrl-C's :class:`KeyboardInterrupt`."""


class _State:
    """The one process-wide record of the signals (a module-level singleton: signals are process-wide)."""

    def __init__(self) -> None:
        self.received: int | None = None  # the first signal, the one being acted on
        self.pending: int | None = None  # a signal that arrived inside a deferred block
        self.depth = 0  # nesting of the main thread's deferred blocks (signals are handled in that thread only)
        self.import_: Callable[..., Any] | None = None  # the import function the deferring one wraps
        self.unraisablehook: Callable[[Any], None] | None = None  # the hook _unraisable stands in front of
        self.resend: threading.Thread | None = None  # _unraisable's sending of a signal again
        self.hooking = False  # inside _unraisable: a signal raised there would be lost again


_STATE = _State()
_PYTHON_IMPORT = builtins.__import__


def exception_for(signum: int) -> KeyboardInterrupt:
    return Terminated() if signum == signal.SIGTERM else KeyboardInterrupt()


def _handle(signum: int, frame: FrameType | None) -> None:
    if _STATE.received is not None or _STATE.hooking:
        return  # the first signal's unwinding is running, or about to be sent again: let it finish
    if _STATE.depth:
        _STATE.pending = _STATE.pending or signum
        return
    _STATE.received = signum
    raise exception_for(signum)


def _in_main_thread() -> bool:
    return threading.get_ident() == threading.main_thread().ident


def _deliver_pending() -> None:
    """Raise a signal that came during the main thread's deferred blocks, now that the outermost one ended."""
    if _STATE.pending is not None and _STATE.received is None:
        signum, _STATE.pending = _STATE.pending, None
        _STATE.received = signum
        raise exception_for(signum)


def _leave() -> None:
    """End one deferred block of the main thread; at the outermost one, raise a signal that came meanwhile."""
    _STATE.depth -= 1
    if not _STATE.depth:
        _deliver_pending()


def _deferring_import(name: str, globals: Any = None, locals: Any = None,  # __import__'s names
                      fromlist: Any = (), level: int = 0) -> Any:
    original = _STATE.import_ or _PYTHON_IMPORT  # uninstalled meanwhile (another thread was already calling us)
    if not _in_main_thread():
        return original(name, globals, locals, fromlist, level)
    _STATE.depth += 1
    try:
        return original(name, globals, locals, fromlist, level)
    finally:
        _leave()


def received() -> int | None:
    """The signal that interrupted this run (its number), or None."""
    return _STATE.received


def signal_of(exc: BaseException) -> int | None:
    """The signal an exception stands for: the one received (even when a library re-raised it as another
    exception, as CasADi does inside a solve), SIGTERM for :class:`Terminated`, SIGINT for another
    :class:`KeyboardInterrupt`; None for any other exception."""
    if _STATE.received is not None:
        return _STATE.received
    if isinstance(exc, Terminated):
        return signal.SIGTERM
    if isinstance(exc, KeyboardInterrupt):
        return signal.SIGINT
    return None


def install() -> None:
    """Handle SIGINT and SIGTERM as the module says for the rest of the process (the command line's entry),
    imports deferred included; in the main thread only (elsewhere a no-op: signals reach only that thread)."""
    if not _in_main_thread():
        return
    for s in SIGNALS:
        signal.signal(s, _handle)
    if _STATE.import_ is None:
        _STATE.import_ = builtins.__import__
        builtins.__import__ = _deferring_import
    if sys.unraisablehook is not _unraisable:
        _STATE.unraisablehook = sys.unraisablehook
        sys.unraisablehook = _unraisable


def _unraisable(unraisable: Any) -> None:
    """``sys.unraisablehook``: a signal's exception raised inside a finalizer or a garbage-collector callback
    cannot leave it (Python prints it as a traceback and goes on, the signal lost); send the signal again,
    from a timer thread, so that it lands in the program's own flow once the finalizer has returned."""
    signum = _STATE.received
    if signum is not None and isinstance(unraisable.exc_value, KeyboardInterrupt):
        left = threading.Event()

        def send_again() -> None:
            left.wait()  # not while the main thread is still in this hook (starting the thread waits on it)
            time.sleep(RESEND_DELAY_S)  # the hook's last bytecodes and the finalizer's return
            os.kill(os.getpid(), signum)

        _STATE.hooking = True
        try:
            _STATE.received = None
            _STATE.resend = threading.Thread(target=send_again, name="delta_pin signal resend", daemon=True)
            _STATE.resend.start()
        finally:
            _STATE.hooking = False
            left.set()
        return
    (_STATE.unraisablehook or sys.__unraisablehook__)(unraisable)


def _uninstall() -> None:
    """Undo :func:`install`'s import function and hook; a signal :func:`_unraisable` is sending again arrives
    first, while the handler is still this module's (and, the state restored after, is forgotten)."""
    if _STATE.resend is not None:
        _STATE.resend.join()
        _STATE.resend = None
        _STATE.received = _STATE.received or signal.SIGINT  # so that _handle, still installed, lets it pass
        for _ in range(3):  # a few bytecodes: Python runs a pending signal's handler between them
            pass
    if _STATE.import_ is not None:
        builtins.__import__ = _STATE.import_
        _STATE.import_ = None
    if _STATE.unraisablehook is not None:
        sys.unraisablehook = _STATE.unraisablehook
        _STATE.unraisablehook = None


@contextlib.contextmanager
def installed() -> Iterator[None]:
    """:func:`install` while the block runs; the previous handlers, import function and state come back
    after it (for a command run inside another program, a test or the live viewer's loop)."""
    if not _in_main_thread():
        yield
        return
    previous = {s: signal.getsignal(s) for s in SIGNALS}
    saved = (_STATE.received, _STATE.pending, _STATE.depth)
    ours = _STATE.import_ is None
    _STATE.received, _STATE.pending, _STATE.depth = None, None, 0
    install()
    try:
        yield
    finally:
        if ours:
            _uninstall()
        for s, handler in previous.items():
            signal.signal(s, handler)
        _STATE.received, _STATE.pending, _STATE.depth = saved


@contextlib.contextmanager
def deferred(*, block: bool = False) -> Iterator[None]:
    """Hold a signal that arrives while the block runs, then act on it as if it came right after the block.

    With :func:`install`'s handling, the outermost deferred block raises it on leaving. Without (the library
    used by another program), the block notes SIGINT and SIGTERM itself and, on leaving, raises each noted
    signal again to the handlers there were (Python's own: a ``KeyboardInterrupt``, the end of the process).
    With ``block``, the calling thread also blocks both signals while inside, so the threads it starts there
    — and the processes those start, which inherit the mask — never receive them (a Dask cluster's).
    Outside the main thread (where Python runs no signal handler) the block just runs.
    """
    if not _in_main_thread():
        yield
        return
    if signal.getsignal(signal.SIGINT) is _handle:
        _STATE.depth += 1
        try:
            with _blocked(block):
                yield
        finally:
            _leave()
        return
    caught: list[int] = []
    try:
        with _noted(caught), _blocked(block):  # unblocked before the noting ends: a signal the mask held is noted
            yield
    finally:
        for signum in dict.fromkeys(caught):
            signal.raise_signal(signum)


@contextlib.contextmanager
def _blocked(block: bool) -> Iterator[None]:
    """SIGINT and SIGTERM blocked for the calling thread (and what it starts) while the block runs, if ``block``."""
    if not block or not hasattr(signal, "pthread_sigmask"):
        yield
        return
    mask = signal.pthread_sigmask(signal.SIG_BLOCK, SIGNALS)
    try:
        yield
    finally:
        signal.pthread_sigmask(signal.SIG_SETMASK, mask)


@contextlib.contextmanager
def _noted(caught: list[int]) -> Iterator[None]:
    """SIGINT and SIGTERM appended to ``caught`` instead of handled while the block runs; the handlers restored."""

    def note(signum: int, frame: FrameType | None) -> None:
        caught.append(signum)

    previous = {s: signal.signal(s, note) for s in SIGNALS}
    try:
        yield
    finally:
        for s, handler in previous.items():
            signal.signal(s, signal.SIG_DFL if handler is None else handler)


WORDS: dict[int, str] = {signal.SIGINT: "interrupted", signal.SIGTERM: "terminated"}
"""What the one line on stderr says for each signal (``delta-pin: interrupted``)."""


def exit_at_once_on_signal(prog: str) -> None:
    """From now on, a signal ends the process at once with 128 + its number (the first signal's, if one
    came before), saying ``PROG: interrupted`` (or ``terminated``) unless that was said already: for the
    interpreter's shutdown, after every output is in place, when nothing is left to clean and raising
    could only print a traceback from the shutdown's threads."""

    def _exit(signum: int, frame: FrameType | None) -> None:
        if _STATE.received is None:
            os.write(2, f"{prog}: {WORDS[signum]}\n".encode())
        os._exit(128 + (_STATE.received or signum))

    if threading.current_thread() is threading.main_thread():
        for s in SIGNALS:
            signal.signal(s, _exit)
