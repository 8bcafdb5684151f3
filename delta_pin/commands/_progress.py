"""Progress on stderr for the command line: a tqdm bar on a terminal, nothing elsewhere.

Part of the promise (:mod:`delta_pin.commands._usage`): anything that may run longer than a second shows
progress when a person is watching, and nothing that a pipe or a log would have to filter.
"""

from __future__ import annotations

import contextlib
import os
import sys
from collections.abc import Callable, Iterator

PROGRESS_DELAY_S = 1.0
"""A progress bar appears only once its task has run this long [s] (shorter tasks draw nothing)."""


Update = Callable[..., None]
"""``update(done, total=None, note=None)``: the units finished so far (never decreasing; None: unchanged), the
total if it changed, and a note shown after the bar (what the current unit is doing, e.g. a solver's iteration)."""


@contextlib.contextmanager
def progress_bar(desc: str, total: float | None, unit: str = "it") -> Iterator[Update]:
    """``update(done, total=None, note=None)`` (:data:`Update`): a tqdm bar on stderr for a task of ``total``
    units (None: unknown), closed on exit.

    Only on a terminal (a pipe, a log file, the tests get nothing) and only once the task has run
    :data:`PROGRESS_DELAY_S`; a ticker thread redraws it every half second, so that a long step with
    no update still shows its elapsed time.
    """
    if not sys.stderr.isatty():
        yield lambda done, total=None, note=None: None
        return
    import threading
    import time

    from tqdm import tqdm

    try:  # a terminal that reports no size (a pseudo-terminal nobody sized) would get a bar of no rows: nothing
        size = os.get_terminal_size(sys.stderr.fileno())
        sized = size.columns > 0 and size.lines > 0
    except (OSError, ValueError, AttributeError):  # no file descriptor (the tests' stand-ins)
        sized = False
    bar = tqdm(total=total, desc=desc, unit=unit, unit_scale=True, file=sys.stderr, leave=False,
               delay=PROGRESS_DELAY_S, dynamic_ncols=sized, ncols=None if sized else 80, nrows=None if sized else 24)
    lock = threading.Lock()
    stop = threading.Event()
    drawn = [0.0]  # when redraw last drew

    def redraw() -> None:
        # tqdm's update(0) draws nothing once its first updates have raised its miniters: draw here, after the
        # delay and at most every 0.1 s
        now = time.time()
        if now - bar.start_t >= PROGRESS_DELAY_S and now - drawn[0] >= 0.1:
            bar.refresh()
            drawn[0] = now

    def update(done: float | None, total: float | None = None, note: str | None = None) -> None:
        with lock:
            if total is not None and total != bar.total:
                bar.total = total
            if note is not None:
                bar.set_postfix_str(note, refresh=False)
            step = 0.0 if done is None else max(0.0, done - bar.n)
            if step > 0.0:
                bar.update(step)
            else:
                redraw()

    def tick() -> None:
        while not stop.wait(0.5):
            with lock:
                redraw()

    ticker = threading.Thread(target=tick, name="progress", daemon=True)
    ticker.start()
    try:
        yield update
    finally:
        stop.set()
        ticker.join()
        bar.close()


def progress_callback(update: Update, offset: float = 0.0) -> Callable[[int, int], None]:
    """A library ``progress(done, total)`` callback feeding ``update(offset + done)``."""
    return lambda done, total: update(offset + done)
