"""Output files and directories, written all or nothing.

Every output is declared on an :class:`Outputs` before anything is computed (:meth:`Outputs.add`, checked by
:func:`output_file`: the extension names the format, the target is no directory or special file, no two options
name one file, none is an input); entering ``with outputs:`` reserves a temporary file next to each target,
:meth:`Outputs.write` fills it, and leaving the block renames them all into place or, on any exception, removes
them. An output directory is checked by :func:`output_dir`; a report drawn in a :func:`staged_dir` is moved in by
:func:`move_into`.
"""

from __future__ import annotations

import contextlib
import os
import shutil
import stat
import sys
import tempfile
from collections.abc import Callable, Iterator, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from types import TracebackType

from .. import interrupts
from ._in_out import claim_dir, claim_output
from ._usage import UsageError, refuse_same_file

FORMATS: Mapping[str, tuple[str, ...]] = {
    "csv": ("csv",),
    "npz": ("npz",),
    "figure": ("png", "svg", "pdf"),
    "json": ("json",),
    "html": ("html", "htm"),
    "urdf": ("urdf", "xml"),
    "mjcf": ("xml", "mjcf"),
    "markdown": ("md",),
    "toml": ("toml",),
    "recording": ("mcap", "db3"),
    "any": (),
}
"""Output kind → the file extensions (lower case, no dot) that name it; the first is the usual one
(``"any"``: the caller chose the format, any name goes). A figure is written in the format its
extension names."""

KIND_NAMES: Mapping[str, str] = {"csv": "a CSV table", "npz": "an NPZ archive", "figure": "a figure",
                                 "json": "a JSON document", "html": "an HTML page", "urdf": "a URDF",
                                 "mjcf": "an MJCF model", "markdown": "a Markdown report", "toml": "a TOML file",
                                 "recording": "a rosbag2 recording", "any": "a file"}
"""How messages name what an output kind is."""


@dataclass(frozen=True)
class OutputFile:
    """A checked output target.

    Attributes:
        path: the file as given; option: the option that named it (for messages); kind: a key of
            :data:`FORMATS`.
    """

    path: Path
    option: str
    kind: str

    @property
    def format(self) -> str:
        """The format its extension names, e.g. ``"png"``."""
        return self.path.suffix.lower().lstrip(".")

    @property
    def target(self) -> Path:
        """The file a rename replaces: the path itself, or where it points if it is a symbolic link."""
        return self.path.resolve() if self.path.is_symlink() else self.path


def output_file(path: Path, option: str, kind: str) -> OutputFile:
    """Check an output path before anything is computed (its directory is proven writable on reservation).

    Raises:
        UsageError: an extension that does not name the kind's format, an existing directory or
            special file at the path, a parent that is missing or not a directory.
    """
    if kind not in FORMATS:
        raise ValueError(f"unknown output kind {kind!r}")  # a programming error, not a user input
    spec = OutputFile(Path(path), option, kind)
    allowed = FORMATS[kind]
    wanted = f" ending in .{allowed[0]}" if allowed else ""
    if str(path).endswith(("/", os.sep)) or spec.path.name in ("", ".", ".."):
        raise UsageError(f"{option} {path}: names a directory; give a file name{wanted}")
    target = spec.target
    try:
        info = target.stat()
    except (FileNotFoundError, NotADirectoryError):  # the parent's checks below say which
        info = None
    except OSError as exc:
        raise UsageError(f"{option} {path}: cannot write it: {exc.strerror}") from None
    if info is not None:
        if stat.S_ISDIR(info.st_mode):
            raise UsageError(f"{option} {path}: is a directory; give a file name{wanted}")
        if not stat.S_ISREG(info.st_mode):
            raise UsageError(f"{option} {path}: exists and is not a regular file")
    if allowed and spec.format not in allowed:
        names = ", ".join(f".{e}" for e in allowed[:-1]) + (" or " if len(allowed) > 1 else "") + f".{allowed[-1]}"
        got = f"'.{spec.format}'" if spec.format else "no extension"
        raise UsageError(f"{option} {path}: writes {KIND_NAMES[kind]}, so it needs the extension {names} "
                         f"(got {got})")
    parent = target.parent
    if not parent.exists():
        raise UsageError(f"{option} {path}: no such directory {parent}")
    if not parent.is_dir():
        raise UsageError(f"{option} {path}: {parent} is not a directory")
    return spec


def output_dir(path: Path, option: str, *, force: bool = False, writes: Sequence[str] = ("**/*",)) -> Path:
    """Check an output directory before anything runs: new (in an existing directory, as every output file),
    empty, or with ``force`` one holding other files (the command's replace those of the same name).

    Args:
        writes: glob patterns (relative to it) of the files the run writes there (default: any), which may not be
            inputs.

    Raises:
        UsageError: the path is a file, its parent is missing or not a directory, it holds files and ``force``
            was not given, the directory it would be written in is not writable, or a file it would overwrite
            is an input.
    """
    path = Path(path)
    if path.exists() and not path.is_dir():
        raise UsageError(f"{option} {path}: exists and is not a directory")
    if path.is_dir():
        try:
            entries = sorted(p.name for p in path.iterdir())
        except OSError as exc:
            raise UsageError(f"{option} {path}: cannot read it: {exc.strerror}") from None
        if entries and not force:
            shown = ", ".join(entries[:3]) + (", …" if len(entries) > 3 else "")
            count = f"{len(entries)} entr{'y' if len(entries) == 1 else 'ies'}"
            raise UsageError(f"{option} {path}: exists and is not empty ({count}: {shown}); pass "
                             "--force to write into it (its files of the same name are replaced, the others left "
                             "alone)")
    existing = path if path.is_dir() else path.parent
    if not existing.is_dir():
        raise UsageError(f"{option} {path}: " + (f"{existing} is not a directory" if existing.exists() else
                                                 f"no such directory {existing}"))
    try:  # os.access says yes to root even on a read-only file system: try it
        with tempfile.TemporaryFile(dir=existing):
            pass
    except OSError as exc:
        raise UsageError(f"{option} {path}: cannot write in {existing}: {exc.strerror}") from None
    refuse_same_file(claim_dir, path, option, writes)
    return path


def new_file_mode() -> int:
    """The permissions a newly created file gets here (0o666 less the umask): what a renamed
    temporary file (created 0o600) is given."""
    mask = os.umask(0)
    os.umask(mask)
    return 0o666 & ~mask


@contextlib.contextmanager
def staged_dir(path: Path | None) -> Iterator[Path | None]:
    """A scratch directory in which a report for the output directory ``path`` (checked by :func:`output_dir`) is
    drawn, on the same file system (beside its nearest existing ancestor) so that :func:`move_into` renames;
    removed on leaving, whatever happened. ``None`` for no report.

    The report is drawn here before the command's ``with outputs:`` block and moved in inside it, after its
    other files are written: a failure while drawing leaves nothing, as for every other output.
    """
    if path is None:
        yield None
        return
    existing = Path(path)
    while not existing.exists():
        existing = existing.parent
    with interrupts.deferred():  # made and recorded, or not made
        scratch = Path(tempfile.mkdtemp(prefix=f".{Path(path).name or 'report'}.", suffix=".tmp", dir=existing))
    try:
        yield scratch
    finally:
        with interrupts.deferred():  # a signal must not leave half of it
            shutil.rmtree(scratch, ignore_errors=True)


def move_into(scratch: Path, out: Path) -> None:
    """Move every file of ``scratch`` into ``out`` (made if missing), replacing files of the same name, with the
    permissions a new file gets."""
    try:
        with interrupts.deferred():  # every file moves, or (on an error) the files moved so far stay
            out.mkdir(parents=True, exist_ok=True)
            mode = new_file_mode()
            for item in sorted(scratch.iterdir()):
                os.chmod(item, mode)
                os.replace(item, out / item.name)
    except OSError as exc:
        raise UsageError(f"cannot write {out}: {exc.strerror or exc}") from None


class Outputs:
    """The output files of one command, written all or nothing.

    Declare every file before computing (:meth:`add`), compute and write inside ``with outputs:``::

        outputs = Outputs()
        csv = outputs.add(args.output, "-o/--output", "csv")
        plot = outputs.add(args.plot, "--plot", "figure")      # None when not asked for
        with outputs:                                         # reserves a temporary file per target
            table = compute()
            outputs.write(csv, lambda path: write_csv(path, COLUMNS, table))
            if plot:
                outputs.write(plot, lambda path: draw(path))
        # here every file is in place; after an exception, none is

    Each temporary file sits in its target's directory (``.NAME.XXXX.tmp.EXT``, keeping the
    extension, so a figure's format follows it), so the final rename is atomic; it gets the
    permissions a new file would get (the umask's). A file declared but not written is not created.
    """

    def __init__(self) -> None:
        self._files: list[OutputFile] = []
        self._temps: dict[OutputFile, Path] = {}
        self._written: set[OutputFile] = set()
        self._open = False

    def add(self, path: Path | None, option: str, kind: str) -> OutputFile | None:
        """Declare an output (None when the option was not given); checked at once (:func:`output_file`).

        Raises:
            UsageError: as :func:`output_file`, two options naming the same file, or one of the inputs.
        """
        if path is None:
            return None
        if self._open:
            raise RuntimeError("declare every output before entering the block")  # a programming error
        spec = output_file(path, option, kind)
        for other in self._files:
            if os.path.abspath(other.target) == os.path.abspath(spec.target):
                raise UsageError(f"{option} and {other.option} name the same file {path}")
        refuse_same_file(claim_output, spec.target, spec.path, option)
        self._files.append(spec)
        return spec

    @property
    def files(self) -> tuple[OutputFile, ...]:
        return tuple(self._files)

    def __enter__(self) -> Outputs:
        self._open = True
        try:
            with interrupts.deferred():  # each temporary file is recorded the moment it exists
                self._reserve()
        except BaseException:
            self._discard()
            raise
        return self

    def _reserve(self) -> None:
        for spec in self._files:
            target = spec.target
            try:
                fd, name = tempfile.mkstemp(prefix=f".{target.name}.", suffix=f".tmp{target.suffix}",
                                            dir=target.parent)
            except OSError as exc:
                raise UsageError(f"{spec.option} {spec.path}: cannot write in {target.parent}: "
                                 f"{exc.strerror}") from None
            os.close(fd)
            self._temps[spec] = Path(name)

    def write(self, spec: OutputFile, writer: Callable[[Path], object]) -> None:
        """Run ``writer(path)`` on the reserved temporary file of ``spec`` (renamed into place on success).

        Raises:
            UsageError: ``cannot write PATH: REASON`` for an ``OSError`` of the writer (disk full, …).
        """
        if spec not in self._temps:
            raise RuntimeError(f"{spec.path} was not declared or the block was not entered")
        try:
            writer(self._temps[spec])
        except OSError as exc:
            raise UsageError(f"cannot write {spec.path}: {exc.strerror or exc}") from None
        self._written.add(spec)

    def __exit__(self, kind: type[BaseException] | None, exc: BaseException | None,
                 tb: TracebackType | None) -> None:
        self._open = False
        with interrupts.deferred():  # every file renamed into place and the rest removed, then a signal
            self._finish(commit=kind is None)

    def _finish(self, commit: bool) -> None:
        if not commit:
            self._discard()
            return
        mode = new_file_mode()
        try:
            for spec, temp in list(self._temps.items()):
                if spec not in self._written:
                    continue
                os.chmod(temp, mode)
                os.replace(temp, spec.target)
                del self._temps[spec]
        except OSError as exc:
            self._discard()
            raise UsageError(f"cannot write {spec.path}: {exc.strerror or exc}") from None
        self._discard()

    def _discard(self) -> None:
        with interrupts.deferred():
            for temp in self._temps.values():
                with contextlib.suppress(FileNotFoundError):
                    temp.unlink()
            self._temps.clear()
            self._written.clear()


def write_text(text: str, output: Path | None, kind: str = "urdf", option: str = "-o/--output") -> None:
    """Write ``text`` to ``output`` (all or nothing, an extension of ``kind``), or to stdout without one."""
    if output is None:
        sys.stdout.write(text)
        return
    outputs = Outputs()
    spec = outputs.add(output, option, kind)
    assert spec is not None
    with outputs:
        outputs.write(spec, lambda path: path.write_text(text, encoding="utf-8"))


def write_output(path: Path, writer: Callable[[Path], object], *, prog: str | None = None) -> None:
    """Run ``writer`` on a temporary file next to ``path`` and rename it into place on success.

    A one-file :class:`Outputs` (any extension). Commands with several files, or with computing still
    to do, declare them on an :class:`Outputs` first instead, so that nothing is computed for an
    output that cannot be written and a failure leaves none of them.

    Args:
        writer: writes the file, e.g. ``lambda p: np.savetxt(p, table)`` or a figure's save.
        prog: the message's prefix (``"delta-pin workspace"`` gives "delta-pin workspace: error: …");
            without it the command line adds its own ("delta-pin: error: …").

    Raises:
        UsageError: ``cannot write PATH: REASON``.
    """
    outputs = Outputs()
    try:
        spec = outputs.add(Path(path), "output", "any")
        assert spec is not None
        with outputs:
            outputs.write(spec, writer)
    except UsageError as exc:
        if prog:
            raise UsageError(f"{prog}: error: {exc}") from None
        raise
