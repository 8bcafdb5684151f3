"""What the colours of a delta scene mean: the page's legend, and the diverging scale on which the arms
show their motors' torques [N·m].

A colour is a 24-bit ``0xRRGGBB`` integer where meshcat takes one (materials), ``#rrggbb`` where a page
does (:func:`css_color`); a torque's colour is an RGB triple in [0, 1] (:func:`torque_rgb`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike


@dataclass(frozen=True)
class LegendEntry:
    """One line of the page's legend: a colour swatch (``#rrggbb``, or a CSS gradient) and its label."""

    swatch: str
    label: str


def legend_html(entries: list[LegendEntry]) -> str:
    """An HTML fragment listing ``entries`` (a swatch and a label each), for
    :func:`~delta_pin.viz.html_export.scene_html`."""
    if not entries:
        return ""
    rows = "".join(f'<div class="row"><span class="swatch" style="background: {escape_html(e.swatch)}"></span>'
                   f"{escape_html(e.label)}</div>" for e in entries)
    return f'<div id="delta-legend">{rows}</div>'


def torque_rgb(tau: ArrayLike, scale: float) -> np.ndarray:
    """Colours (…, 3) in [0, 1] of torques tau [N·m] on a diverging scale from −scale (blue) through 0 (light
    grey) to +scale (red): matplotlib's ``coolwarm``; beyond ±scale the end colours."""
    import matplotlib

    values = np.clip(0.5 + 0.5 * np.asarray(tau, dtype=float) / scale, 0.0, 1.0)
    return np.asarray(matplotlib.colormaps["coolwarm"](values))[..., :3]


def nice_ceiling(x: float) -> float:
    """The smallest round number ≥ x (x > 0): 1, 1.2, 1.5, 2, 2.5, 3, 4, 5, 6 or 8 × 10ᵏ, at most 25 % above
    x; 1 for x ≤ 0 or not finite. A colour scale's end."""
    if not (math.isfinite(x) and x > 0.0):
        return 1.0
    exponent = math.floor(math.log10(x))
    for step in (1.0, 1.2, 1.5, 2.0, 2.5, 3.0, 4.0, 5.0, 6.0, 8.0, 10.0):
        if step * 10.0**exponent >= x * (1.0 - 1e-12):
            return step * 10.0**exponent
    return 10.0 ** (exponent + 1)  # pragma: no cover - the loop ends at 10


def rgb_int(rgb: np.ndarray) -> int:
    """The 24-bit colour ``0xRRGGBB`` of an RGB triple ``rgb`` (3,) in [0, 1] (each channel rounded to 0…255)."""
    r, g, b = (round(255 * float(c)) for c in rgb)
    return (r << 16) | (g << 8) | b


def css_color(color: int) -> str:
    """``#rrggbb`` of a 24-bit colour ``0xRRGGBB``, for a page's style."""
    return f"#{color:06x}"


def escape_html(text: str) -> str:
    """``text`` with ``&``, ``<`` and ``>`` escaped, for an HTML page (quotes are left as they are)."""
    return text.replace("&", "&amp;").replace("<", "&lt;").replace(">", "&gt;")
