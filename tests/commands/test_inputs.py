"""Input files (``delta_pin.commands._inputs``): missing, a directory, a special file or an unreadable one is
refused before anything runs, in one line naming the option and the path."""

from __future__ import annotations

import os

import pytest

from delta_pin.commands._inputs import input_file
from delta_pin.commands._usage import UsageError


def test_input_file_refuses_missing_directories_special_and_unreadable_files(tmp_path, monkeypatch):
    good = tmp_path / "robot.toml"
    good.write_text("L1 = 0.5\n")
    assert input_file(good, "--params") == good and input_file(None, "--params") is None
    fifo = tmp_path / "fifo.toml"
    os.mkfifo(fifo)  # opening it would block until a writer comes: refused without opening
    for path, message in ((tmp_path / "missing.toml", "no such file"), (tmp_path, "is a directory, not a file"),
                          (fifo, "is not a regular file")):
        with pytest.raises(UsageError, match=f"^--params {path}: {message}$"):
            input_file(path, "--params")
    # unreadable: root reads anything, so the refusal of open() is simulated
    real_open = type(good).open

    def refuse(self, *args, **kwargs):
        if self == good:
            raise PermissionError(13, "Permission denied")
        return real_open(self, *args, **kwargs)

    monkeypatch.setattr(type(good), "open", refuse)
    with pytest.raises(UsageError, match=f"^--params {good}: cannot read it: Permission denied$"):
        input_file(good, "--params")
