"""Option values (``delta_pin.commands._values``): a value outside its limits is refused in one line that states
them, the option and the value."""

from __future__ import annotations

import pytest

from delta_pin.commands._usage import UsageError
from delta_pin.commands._values import check_count, check_range


@pytest.mark.parametrize("call, message", [
    (lambda: check_range("--fps", 1e6, 0.0, 1000.0, unit="frames/s"),
     "--fps must lie in (0, 1000] frames/s, got 1e+06 frames/s"),
    (lambda: check_range("--dt", -1.0, 0.0, unit="s"), "--dt must be > 0 s, got -1 s"),
    (lambda: check_range("--dt", float("nan"), 0.0, unit="s"), "--dt must be > 0 s, got nan s"),
    (lambda: check_range("--step-deg", 400.0, 0.0, 360.0, unit="°"), "--step-deg must lie in (0°, 360°], got 400°"),
    (lambda: check_range("--payload", -1.0, 0.0, 1e4, unit="kg", low_open=False),
     "--payload must lie in [0, 10000] kg, got -1 kg"),
    (lambda: check_count("--points", 5, 20, 100), "--points must be between 20 and 100, got 5"),
    (lambda: check_count("--workers", 0), "--workers must be at least 1, got 0"),
])
def test_option_checks_state_the_limit(call, message):
    with pytest.raises(UsageError) as info:
        call()
    assert str(info.value) == message


def test_option_checks_pass_values_inside_and_absent_options():
    assert check_range("--fps", 1000.0, 0.0, 1000.0) == 1000.0  # the closed end is inside
    assert check_range("--fps", None, 0.0, 1000.0) is None
    assert check_count("--points", 20, 20) == 20
    with pytest.raises(UsageError):
        check_range("--fps", 0.0, 0.0, 1000.0)  # the open end is outside
