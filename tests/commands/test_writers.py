"""The formats written (``delta_pin.commands._writers``): no ``-0`` anywhere, and no non-finite value written
silently."""

from __future__ import annotations

import numpy as np
import pytest

from delta_pin.commands._usage import UsageError
from delta_pin.commands._writers import fixed, json_text, write_csv


def test_no_negative_zero_anywhere(tmp_path):
    path = tmp_path / "t.csv"
    write_csv(path, ["a", "b"], np.array([[-0.0, 1.0], [0.0, -2.5]]))
    assert path.read_text() == "a,b\n0,1\n0,-2.5\n"
    assert json_text({"x": -0.0, "y": [-0.0, -1.0]}) == '{"x": 0.0, "y": [0.0, -1.0]}\n'
    assert fixed(-0.0, ".3f") == "0.000" and fixed(-1e-9, "8.2f") == "    0.00" and fixed(-0.5, ".1f") == "-0.5"
    with pytest.raises(UsageError, match="non-finite"):
        json_text({"x": float("nan")})
    with pytest.raises(UsageError, match="non-finite"):
        write_csv(path, ["a"], np.array([[np.inf]]))
