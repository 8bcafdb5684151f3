"""Input files, checked before anything runs: missing, a directory, not a regular file or unreadable is refused
in one line naming the option and the path; every file read is claimed as an input
(:mod:`~delta_pin.commands._in_out`)."""

from __future__ import annotations

import stat
from pathlib import Path

from ._in_out import claim_input
from ._usage import UsageError, refuse_same_file


def input_file(path: Path | None, option: str) -> Path | None:
    """``path`` if it names a readable regular file (None: the option was not given), claimed as an input.

    Raises:
        UsageError: ``--params DIR: is a directory, not a file`` and the like, before anything runs; an output
            declared so far is that file.
    """
    if path is None:
        return None
    try:
        info = path.stat()
    except FileNotFoundError:
        raise UsageError(f"{option} {path}: no such file") from None
    except OSError as exc:
        raise UsageError(f"{option} {path}: cannot read it: {exc.strerror}") from None
    if stat.S_ISDIR(info.st_mode):
        raise UsageError(f"{option} {path}: is a directory, not a file")
    if not stat.S_ISREG(info.st_mode):  # a FIFO or a device would block or never end
        raise UsageError(f"{option} {path}: is not a regular file")
    try:
        with path.open("rb"):
            pass
    except OSError as exc:
        raise UsageError(f"{option} {path}: cannot read it: {exc.strerror}") from None
    refuse_same_file(claim_input, path, option)
    return path

