"""The command line's promise, and the parts every subcommand uses to keep it.

**The promise.** A bad input gives exit code 2 and one line on stderr naming the value and the
limit, never a traceback, and leaves no output file behind (not even a partial one); a good one
writes every file it was asked for, or none. Every subcommand keeps it with these parts, in this
order:

1. **Options** are checked first, their limits stated (:func:`check_range`, :func:`check_count`).
2. **Input files** (:func:`input_file`): missing, a directory, not a regular file (a FIFO would
   block), unreadable → one line naming the option and the path.
3. **Output files** are declared on an :class:`Outputs` before anything is computed
   (:meth:`Outputs.add`): the extension must name the format the command writes (:data:`FORMATS`),
   the target may not be a directory or a special file, two options may not name one file, and no
   output may be one of the inputs, by any name or link (:mod:`~delta_pin.commands._in_out`). Entering
   the ``with outputs:`` block reserves a temporary file next to each target (proving that the
   directory exists and is writable); :meth:`Outputs.write` fills it, and leaving the block renames
   them all into place, or, on any exception (a package error, Ctrl-C), removes them. An output
   directory (``validate --out``) is checked by :func:`output_dir`: new in an existing directory, empty, or
   with ``--force`` one holding other files.
4. **Resources** are estimated before anything large is allocated and checked against the
   :class:`Budget` of ``--max-samples N`` (default :data:`DEFAULT_MAX_SAMPLES`) and
   ``--max-memory-gb G`` (default :data:`DEFAULT_MAX_MEMORY_GB`); above it the command refuses,
   naming the estimate and the option that raises the budget.
5. **Progress** of anything that may run longer than a second, in :mod:`delta_pin.commands._progress`:
   ``progress_bar``, a tqdm bar on stderr that appears only on a terminal and only after ``PROGRESS_DELAY_S``.

Numbers written for people or programs never show ``-0`` (:func:`no_negative_zero`,
:func:`json_text`, :func:`fixed`).
"""

from __future__ import annotations

import argparse
import contextlib
import json
import math
import os
import shutil
import stat
import tempfile
from collections.abc import Callable, Iterator, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from types import TracebackType
from typing import Any

import numpy as np

from .. import interrupts
from ._in_out import SameFileError, claim_dir, claim_input, claim_output


class UsageError(Exception):
    """A command-line usage problem (reported in one line, exit 2)."""


def _claim(claim: Callable[..., None], *args: Any) -> None:
    """``claim(*args)`` (:mod:`~delta_pin.commands._in_out`), its refusal as a :class:`UsageError`."""
    try:
        claim(*args)
    except SameFileError as exc:
        raise UsageError(str(exc)) from None


# ---------------------------------------------------------------------------- option values
def check_range(option: str, value: float | None, low: float | None = None, high: float | None = None, *,
                unit: str = "", low_open: bool = True, high_open: bool = False) -> float | None:
    """``value`` (None: the option was not given) if finite and within its limits, else :class:`UsageError`.

    The limits are stated in the message: ``--fps must lie in (0, 1000] frames/s, got 1e+06``.

    Args:
        low, high: the limits (None: no limit on that side); low_open/high_open: exclusive ends.
        unit: the option's unit, for the message.
    """
    if value is None:
        return None
    inside = math.isfinite(value)
    if inside and low is not None:
        inside = value > low if low_open else value >= low
    if inside and high is not None:
        inside = value < high if high_open else value <= high
    if inside:
        return value
    degrees = unit == "°"
    suffix = f" {unit}" if unit and not degrees else ""

    def number(v: float) -> str:
        return f"{v:g}°" if degrees else f"{v:g}"

    if low is not None and high is not None:
        limit = f"lie in {'(' if low_open else '['}{number(low)}, {number(high)}{')' if high_open else ']'}{suffix}"
    elif low is not None:
        limit = f"be {'>' if low_open else '≥'} {number(low)}{suffix}"
    elif high is not None:
        limit = f"be {'<' if high_open else '≤'} {number(high)}{suffix}"
    else:
        limit = "be finite"
    raise UsageError(f"{option} must {limit}, got {value:.6g}{'°' if degrees else suffix}")


def check_count(option: str, value: int | None, low: int = 1, high: int | None = None) -> int | None:
    """An integer option within ``[low, high]`` (None: not given), else :class:`UsageError` naming the limits."""
    if value is None:
        return None
    if value < low or (high is not None and value > high):
        limit = f"between {low} and {high}" if high is not None else f"at least {low}"
        raise UsageError(f"{option} must be {limit}, got {value}")
    return value


# ---------------------------------------------------------------------------- input files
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
    _claim(claim_input, path, option)
    return path


# ---------------------------------------------------------------------------- output files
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
    _claim(claim_dir, path, option, writes)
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
        _claim(claim_output, spec.target, spec.path, option)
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


# ---------------------------------------------------------------------------- writers
def no_negative_zero(values: np.ndarray) -> np.ndarray:
    """``values`` with every −0.0 turned into 0.0 (x + 0.0 does exactly that, and nothing else)."""
    return np.asarray(values, dtype=float) + 0.0


def fixed(value: float, spec: str) -> str:
    """``format(value, spec)`` without a minus sign on a result that shows only zeros (``-0.000``)."""
    text = format(value, spec)
    if text.lstrip().startswith("-") and not any(c in "123456789" for c in text.split("e")[0]):
        text = text.replace("-", " " if text.startswith(" ") else "", 1)
    return text


def _clean(obj: Any) -> Any:
    if isinstance(obj, float):
        if not math.isfinite(obj):
            raise UsageError(f"internal error: a non-finite value {obj} in the output")  # never written silently
        return obj + 0.0
    if isinstance(obj, dict):
        return {k: _clean(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_clean(v) for v in obj]
    return obj


def json_text(data: Any, *, indent: int | None = None) -> str:
    """``data`` as JSON text ending in a newline: no −0, no NaN or infinity (JSON has none)."""
    return json.dumps(_clean(data), indent=indent) + "\n"


def write_csv(path: Path, columns: Sequence[str], table: np.ndarray, *,
              progress: Callable[[int], None] | None = None, chunk: int = 20_000) -> None:
    """A CSV with a header row and ``table`` (N, len(columns)) at full precision (``%.17g``), no −0.

    Raises:
        UsageError: a non-finite value (never written silently).
    """
    table = np.asarray(table, dtype=float)
    if table.ndim != 2 or table.shape[1] != len(columns):
        raise ValueError(f"table of shape {table.shape} for {len(columns)} columns")  # a programming error
    if not np.all(np.isfinite(table)):
        raise UsageError("internal error: non-finite values in the result")
    with open(path, "w", encoding="utf-8", newline="\n") as file:
        file.write(",".join(columns) + "\n")
        for start in range(0, len(table), chunk):
            np.savetxt(file, no_negative_zero(table[start:start + chunk]), delimiter=",", fmt="%.17g")
            if progress is not None:
                progress(min(start + chunk, len(table)))


# ---------------------------------------------------------------------------- resource budget
DEFAULT_MAX_SAMPLES = 10_000_000
"""Default ``--max-samples``: what a command may evaluate (trajectory samples, grid points, cells, …)."""

DEFAULT_MAX_MEMORY_GB = 4.0
"""Default ``--max-memory-gb``: the memory a command's arrays may take, by its estimate [GB = 1e9 bytes]."""


def _budget_count(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be a whole number ≥ 1, got {text!r}") from None
    if value < 1:
        raise argparse.ArgumentTypeError(f"must be a whole number ≥ 1, got {value}")
    return value


def _budget_gb(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be a number of GB > 0, got {text!r}") from None
    if not (math.isfinite(value) and value > 0.0):
        raise argparse.ArgumentTypeError(f"must be a finite number of GB > 0, got {text!r}")
    return value


def add_budget_options(parser: argparse.ArgumentParser) -> None:
    """``--max-samples N`` and ``--max-memory-gb G``: the budget :meth:`Budget.from_args` reads."""
    group = parser.add_argument_group("resource budget (checked against an estimate before computing)")
    group.add_argument("--max-samples", type=_budget_count, default=DEFAULT_MAX_SAMPLES, metavar="N",
                       help=f"refuse to evaluate more samples than this (default {DEFAULT_MAX_SAMPLES:,})")
    group.add_argument("--max-memory-gb", type=_budget_gb, default=DEFAULT_MAX_MEMORY_GB, metavar="G",
                       help=f"refuse to need more memory than this, in GB (default {DEFAULT_MAX_MEMORY_GB:g})")


@dataclass(frozen=True)
class Budget:
    """What a command may spend: samples evaluated and memory [bytes] of its arrays."""

    max_samples: int = DEFAULT_MAX_SAMPLES
    max_memory_gb: float = DEFAULT_MAX_MEMORY_GB

    @classmethod
    def from_args(cls, args: argparse.Namespace) -> Budget:
        return cls(args.max_samples, args.max_memory_gb)

    def check(self, what: str, *, samples: float = 0.0, memory_bytes: float = 0.0, advice: str = "") -> None:
        """Refuse unless the estimate fits the budget.

        Args:
            what: what is estimated, e.g. ``"the trajectory (dt = 1e-07 s)"``.
            samples, memory_bytes: the estimate (may be huge or infinite: it is never allocated).
            advice: what else would bring it down, e.g. ``"a larger --dt"``.

        Raises:
            UsageError: naming the estimate, the budget and the option that raises it.
        """
        other = f", or {advice}" if advice else ""
        if not samples <= self.max_samples:  # NaN and inf refuse too
            raise UsageError(f"{what} needs {_about(samples)} samples, more than the budget of "
                             f"{self.max_samples:,} (raise it with --max-samples N{other})")
        gb = memory_bytes / 1e9
        if not gb <= self.max_memory_gb:
            raise UsageError(f"{what} needs {_about(gb)} GB of memory, more than the budget of "
                             f"{self.max_memory_gb:g} GB (raise it with --max-memory-gb G{other})")


def _about(value: float) -> str:
    """``about 1.2e+09``, or ``more than 1e+308`` for an estimate too large for a float."""
    return f"about {value:.3g}" if math.isfinite(value) else "more than 1e+308"
