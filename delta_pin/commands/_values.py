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



def parse_sweep_values(option: str, text: str, unit: str, low: float, high: float, max_count: int) -> list[float]:
    """``LO:HI:N`` → N evenly spaced values from LO to HI (each within [``low``, ``high``] in ``unit``, LO < HI,
    2 ≤ N ≤ ``max_count``), or a UsageError naming the value and the limit."""
    parts = text.split(":")
    if len(parts) != 3:
        raise UsageError(f"{option} must be LO:HI:N, got {text!r}")
    try:
        lo, hi = float(parts[0]), float(parts[1])
        n = int(parts[2])
    except ValueError:
        raise UsageError(f"{option} must be LO:HI:N with numbers LO, HI [{unit}] and a count N, got "
                         f"{text!r}") from None
    check_range(f"{option} LO", lo, low, high, unit=unit, low_open=False)
    check_range(f"{option} HI", hi, low, high, unit=unit, low_open=False)
    if lo >= hi:
        raise UsageError(f"{option} needs LO < HI, got LO = {lo:g} {unit} and HI = {hi:g} {unit}")
    check_count(f"{option} N", n, 2, max_count)
    return [lo + (hi - lo) * k / (n - 1) for k in range(n)]
