"""Output files and directories (``delta_pin.commands._outputs``): checked before computing, written all or nothing.

Every subcommand keeps the promise with these, so they are tested on their own: a failure at
any point inside ``with outputs:`` leaves no file (not the targets, not the temporary files), a
success leaves exactly the targets with a new file's permissions, and the checks before computing
name the option, the value and the limit.
"""

from __future__ import annotations

import os
import stat
import sys

import pytest

from delta_pin.commands._outputs import Outputs, new_file_mode, output_dir, output_file, write_output
from delta_pin.commands._usage import UsageError

AS_ROOT = hasattr(os, "geteuid") and os.geteuid() == 0
UNWRITABLE_DIR = "/sys" if AS_ROOT else None  # root ignores permission bits; sysfs refuses new files even to root


def names(directory) -> list[str]:
    return sorted(p.name for p in directory.iterdir())


# ---------------------------------------------------------------------------- output files
@pytest.mark.parametrize("name, kind, message", [
    ("p.xyz", "figure", "writes a figure, so it needs the extension .png, .svg or .pdf (got '.xyz')"),
    ("d", "figure", "writes a figure, so it needs the extension .png, .svg or .pdf (got no extension)"),
    ("w.csv", "npz", "writes an NPZ archive, so it needs the extension .npz (got '.csv')"),
    ("t.npz", "csv", "writes a CSV table, so it needs the extension .csv (got '.npz')"),
    ("v.htm1", "html", "writes an HTML page, so it needs the extension .html or .htm (got '.htm1')"),
])
def test_an_extension_must_name_the_format(tmp_path, name, kind, message):
    with pytest.raises(UsageError) as info:
        output_file(tmp_path / name, "-o", kind)
    assert str(info.value) == f"-o {tmp_path / name}: {message}"


def test_output_paths_checked_before_computing(tmp_path):
    (tmp_path / "sub").mkdir()
    (tmp_path / "file.csv").write_text("x")
    for path, message in ((tmp_path / "sub", "is a directory; give a file name ending in .csv"),
                          (tmp_path / "missing" / "t.csv", f"no such directory {tmp_path / 'missing'}"),
                          (tmp_path / "file.csv" / "t.csv", f"{tmp_path / 'file.csv'} is not a directory")):
        with pytest.raises(UsageError, match=f"^-o {path}: {message}$"):
            output_file(path, "-o", "csv")
    fifo = tmp_path / "fifo.csv"
    os.mkfifo(fifo)  # a special file: a rename would replace the node itself
    with pytest.raises(UsageError, match=f"^-o {fifo}: exists and is not a regular file$"):
        output_file(fifo, "-o", "csv")
    outputs = Outputs()
    outputs.add(tmp_path / "a.csv", "-o", "csv")
    with pytest.raises(UsageError, match=r"^--plot and -o name the same file"):
        outputs.add(tmp_path / "a.csv", "--plot", "csv")


@pytest.mark.skipif(UNWRITABLE_DIR is None and sys.platform != "linux", reason="needs an unwritable directory")
def test_an_unwritable_directory_is_refused_before_computing(tmp_path):
    if UNWRITABLE_DIR is not None:
        directory = type(tmp_path)(UNWRITABLE_DIR)
    else:
        directory = tmp_path / "read-only"
        directory.mkdir()
        directory.chmod(0o500)
    outputs = Outputs()
    spec = outputs.add(directory / "t.csv", "-o", "csv")
    computed = []
    with pytest.raises(UsageError, match=f"^-o {directory / 't.csv'}: cannot write in {directory}: "), outputs:
        computed.append(True)  # never reached: entering the block reserves the file first
    assert spec is not None and not computed
    with pytest.raises(UsageError, match=f"^--out {directory / 'run'}: cannot write in {directory}: "):
        output_dir(directory / "run", "--out")


def test_all_or_nothing(tmp_path):
    """A failure anywhere inside the block leaves nothing; a success leaves exactly the targets."""
    for failure in (RuntimeError("boom"), KeyboardInterrupt()):
        outputs = Outputs()
        a = outputs.add(tmp_path / "a.csv", "-o", "csv")
        b = outputs.add(tmp_path / "b.png", "--plot", "figure")
        with pytest.raises(type(failure)), outputs:
            outputs.write(a, lambda p: p.write_text("table"))
            assert len(names(tmp_path)) == 2  # two reserved temporary files, no target yet
            raise failure
        assert names(tmp_path) == [] and a is not None and b is not None
    # an OSError of a writer (a full disk, say) is one line naming the target, and leaves nothing either
    outputs = Outputs()
    a = outputs.add(tmp_path / "a.csv", "-o", "csv")

    def full(path):
        raise OSError(28, "No space left on device")

    with pytest.raises(UsageError, match=f"^cannot write {tmp_path / 'a.csv'}: No space left on device$"), outputs:
        outputs.write(a, full)
    assert names(tmp_path) == []
    # success: the targets, with a new file's permissions, and an old file replaced only now
    (tmp_path / "a.csv").write_text("old")
    outputs = Outputs()
    a = outputs.add(tmp_path / "a.csv", "-o", "csv")
    b = outputs.add(tmp_path / "b.png", "--plot", "figure")
    unused = outputs.add(tmp_path / "c.json", "--json-out", "json")
    with outputs:
        outputs.write(a, lambda p: p.write_text("new"))
        assert (tmp_path / "a.csv").read_text() == "old"
        outputs.write(b, lambda p: p.write_bytes(b"png"))
    assert names(tmp_path) == ["a.csv", "b.png"] and unused is not None  # declared but unwritten: not created
    assert (tmp_path / "a.csv").read_text() == "new"
    for name in ("a.csv", "b.png"):
        assert stat.S_IMODE((tmp_path / name).stat().st_mode) == new_file_mode()


def test_a_symbolic_link_is_written_through(tmp_path):
    real = tmp_path / "real.csv"
    real.write_text("old")
    link = tmp_path / "link.csv"
    link.symlink_to(real)
    outputs = Outputs()
    spec = outputs.add(link, "-o", "csv")
    with outputs:
        outputs.write(spec, lambda p: p.write_text("new"))
    assert link.is_symlink() and real.read_text() == "new"


def test_the_temporary_file_keeps_the_extension(tmp_path):
    """A figure is saved in the format its name's extension names: the temporary name keeps it."""
    outputs = Outputs()
    spec = outputs.add(tmp_path / "f.svg", "--plot", "figure")
    seen = []
    with outputs:
        outputs.write(spec, lambda p: (seen.append(p), p.write_text("<svg/>")))
    assert seen[0].suffix == ".svg" and seen[0].parent == tmp_path and seen[0].name.startswith(".f.svg.")


def test_the_one_file_helper_is_all_or_nothing_too(tmp_path):
    # the one-file helper left for code that writes a single file of its own format
    with pytest.raises(UsageError, match=r"^delta-pin workspace: error: output .*: is a directory; give a file name$"):
        write_output(tmp_path, lambda p: p.write_text("x"), prog="delta-pin workspace")
    written = tmp_path / "ok.txt"
    write_output(written, lambda p: p.write_text("fine"))
    assert written.read_text() == "fine"
    assert sorted(f.name for f in tmp_path.iterdir()) == ["ok.txt"]  # no temporary file left behind
