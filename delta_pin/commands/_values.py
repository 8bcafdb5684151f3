"""Option values, checked first: a value outside its limits is refused in one line that states them."""

from __future__ import annotations

import math

from ._usage import UsageError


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

