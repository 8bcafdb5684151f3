"""Files in and out: no output of a command may be one of its inputs.

``ik --input F.csv -o F.csv`` would replace the points with the results; ``calibrate M.csv --params R.toml -o
R.toml`` the nominal robot with the calibrated one; ``design --motor M.toml --best B.toml`` the motor with
``B_motor.toml`` when M is that file. Such a run is refused before any work, in one line naming both options:
``-o/--output F.csv is the --input file; write elsewhere``.

"The same file" is decided by the file system when both exist (:func:`os.path.samefile`: the device and the
inode), so another spelling (``./F.csv``, ``dir/../F.csv``), a symbolic link and a hard link to the input are
all caught; otherwise by the resolved paths (a study's storage and an output that are both still to be made).
An output directory (``validate --out``, ``--report``, ``ros-package OUTDIR``) clashes with an input when one of
the files the run writes into it already exists and is that input, and with an output file of the same run that
is the directory itself or one of the files written into it (``identify D.csv -o R.toml --report R.toml``).

Each command line run is one :func:`invocation` (entered by :func:`delta_pin.cli.main`): from there on
:func:`~delta_pin.commands._inputs.input_file` claims every file read, :class:`~delta_pin.commands._outputs.Outputs`
and :func:`~delta_pin.commands._outputs.output_dir` every file or directory written, and each claim is compared
with the claims of the other kind made so far, so the order in which a command checks its options does not matter.
Outside an invocation (the library's own use of these helpers) nothing is claimed.
"""

from __future__ import annotations

import contextlib
import fnmatch
import os
from collections.abc import Iterator, Sequence
from contextvars import ContextVar
from dataclasses import dataclass, field
from pathlib import Path


class SameFileError(Exception):
    """An output that is one of the inputs (the caller raises it as its usage error)."""


@dataclass
class _Claims:
    """What one invocation reads and writes, each with the option that named it (for messages)."""

    inputs: list[tuple[Path, str]] = field(default_factory=list)
    outputs: list[tuple[Path, Path, str]] = field(default_factory=list)
    """(the file a rename replaces, the path as given, the option)."""
    dirs: list[tuple[Path, tuple[str, ...], str]] = field(default_factory=list)
    """(the directory, the glob patterns of the files the run writes in it, the option)."""


_CLAIMS: ContextVar[_Claims | None] = ContextVar("delta_pin_claims", default=None)


@contextlib.contextmanager
def invocation() -> Iterator[None]:
    """One command's run: the files claimed inside are compared with each other (see the module's doc)."""
    token = _CLAIMS.set(_Claims())
    try:
        yield
    finally:
        _CLAIMS.reset(token)


def same_file(a: Path, b: Path) -> bool:
    """Whether ``a`` and ``b`` are one file: by device and inode when both exist, else by resolved path."""
    try:
        return os.path.samefile(a, b)
    except OSError:  # one is missing (or unreadable): only the same name can be the same file
        return os.path.realpath(a) == os.path.realpath(b)


def _shown(given: Path, other: Path) -> str:
    """`` OTHER`` when ``other`` is spelled otherwise than ``given`` (a link, another path), else nothing."""
    return "" if os.path.normpath(given) == os.path.normpath(other) else f" {other}"


def _overwritten(directory: Path, patterns: Sequence[str]) -> list[Path]:
    """The existing files of ``directory`` that a run writing ``patterns`` into it would replace."""
    if not directory.is_dir():
        return []
    return sorted({path for pattern in patterns for path in directory.glob(pattern) if not path.is_dir()})


def _check_input(claims: _Claims, path: Path, option: str) -> None:
    for target, given, out_option in claims.outputs:
        if same_file(path, target):
            raise SameFileError(f"{out_option} {given} is the {option} file{_shown(given, path)}; write elsewhere")
    for directory, patterns, out_option in claims.dirs:
        for written in _overwritten(directory, patterns):
            if same_file(path, written):
                alias = "" if os.path.normpath(written) == os.path.normpath(path) else f" (as {written})"
                raise SameFileError(f"{out_option} {directory} would overwrite the {option} file {path}{alias}; "
                                    "write elsewhere")


def _writes_into(target: Path, directory: Path, patterns: Sequence[str]) -> bool:
    """Whether a file at ``target`` is ``directory`` itself or a file a run writing ``patterns`` there makes (the
    paths compared resolved: either may not exist yet)."""
    file, folder = os.path.realpath(target), os.path.realpath(directory)
    if file == folder:
        return True
    relative = os.path.relpath(file, folder)
    return not relative.startswith(os.pardir) and any(
        fnmatch.fnmatch(relative, pattern) or fnmatch.fnmatch(relative, pattern.removeprefix("**/"))
        for pattern in patterns)


def _check_output(claims: _Claims, target: Path, given: Path, option: str) -> None:
    """An output file against the output directories claimed so far."""
    for directory, patterns, dir_option in claims.dirs:
        if _writes_into(target, directory, patterns):
            if os.path.realpath(target) == os.path.realpath(directory):
                raise SameFileError(f"{option} {given} is the {dir_option} directory; give them different names")
            raise SameFileError(f"{option} {given} is a file {dir_option} {directory} writes; write elsewhere")


def _check_inputs(probe: _Claims, claims: _Claims) -> None:
    """Each input claimed so far against the new outputs of ``probe``."""
    for path, option in claims.inputs:
        _check_input(probe, path, option)


def claim_input(path: Path, option: str) -> None:
    """Record a file the command reads (it need not exist yet: a study's storage); refuse it if an output claimed
    so far is that file or would overwrite it.

    Raises:
        SameFileError: ``-o/--output F.csv is the --input file; write elsewhere``.
    """
    claims = _CLAIMS.get()
    if claims is None:
        return
    _check_input(claims, Path(path), option)
    claims.inputs.append((Path(path), option))


def claim_output(target: Path, given: Path, option: str) -> None:
    """Record an output file (``target``: the file its rename replaces, ``given``: as the command line names it);
    refuse it if it is one of the inputs claimed so far, or an output directory's or one of its files.

    Raises:
        SameFileError: as :func:`claim_input`.
    """
    claims = _CLAIMS.get()
    if claims is None:
        return
    _check_inputs(_Claims(outputs=[(Path(target), Path(given), option)]), claims)
    _check_output(claims, Path(target), Path(given), option)
    claims.outputs.append((Path(target), Path(given), option))


def claim_read_write(path: Path, option: str) -> None:
    """Record a file the command both reads and writes (a study's storage, which need not exist yet): refused if
    it is an output or an input claimed so far, and later claims of either kind are compared with it.

    Raises:
        SameFileError: ``-o/--output F.csv is the --storage file; write elsewhere``, ``--storage F.toml is the
            --params file; write elsewhere``.
    """
    claims = _CLAIMS.get()
    if claims is None:
        return
    path = Path(path)
    _check_input(claims, path, option)
    claim_output(path, path, option)
    claims.inputs.append((path, option))


def claim_dir(directory: Path, option: str, writes: Sequence[str] = ("**/*",)) -> None:
    """Record an output directory and the glob patterns (relative to it) of the files the run writes there
    (default: any file in it); refuse it if one of those files exists and is one of the inputs claimed so far, or
    if an output file claimed so far is the directory or one of those files.

    Raises:
        SameFileError: ``--report R would overwrite the --params file R/summary.json; write elsewhere``,
            ``-o/--output R.toml is the --report directory; give them different names``.
    """
    claims = _CLAIMS.get()
    if claims is None:
        return
    probe = _Claims(dirs=[(Path(directory), tuple(writes), option)])
    _check_inputs(probe, claims)
    for target, given, out_option in claims.outputs:
        _check_output(probe, target, given, out_option)
    claims.dirs.append((Path(directory), tuple(writes), option))
