"""What the colours mean: the torque scale's round end and colours, and the legend's HTML."""

from __future__ import annotations

import math

import numpy as np

from delta_pin.viz.legend import LegendEntry, css_color, escape_html, legend_html, nice_ceiling, rgb_int, torque_rgb


def test_nice_ceiling_is_round_and_close():
    for x in (0.013, 0.9, 1.0, 1.01, 7.3, 90.8, 214.8, 999.0, 1e6 + 1):
        c = nice_ceiling(x)
        mantissa = c / 10.0 ** math.floor(math.log10(c) + 1e-12)
        assert x <= c <= 1.25 * x and round(mantissa, 9) in (1.0, 1.2, 1.5, 2.0, 2.5, 3.0, 4.0, 5.0, 6.0, 8.0), (x, c)
    assert nice_ceiling(0.0) == nice_ceiling(float("nan")) == 1.0


def test_torque_colours_diverge_from_a_light_grey_at_zero_and_saturate_beyond_the_scale():
    """A diverging scale: 0 N·m is the lightest colour, a light grey (channels within 0.01); the colour
    darkens (relative luminance, Rec. 709 weights) with |τ| on either side, red for + and blue for −;
    beyond ±scale the end colours."""
    scale = 12.0
    tau = np.linspace(-scale, scale, 13)
    colors = torque_rgb(tau, scale)
    luminance = colors @ np.array([0.2126, 0.7152, 0.0722])
    middle = colors[6]
    assert np.ptp(middle) < 0.01 and luminance.argmax() == 6
    assert np.all(np.diff(luminance[:7]) > 0) and np.all(np.diff(luminance[6:]) < 0)
    assert np.all(colors[7:, 0] > colors[7:, 2]) and np.all(colors[:6, 2] > colors[:6, 0])
    np.testing.assert_array_equal(torque_rgb([3 * scale, -3 * scale], scale), torque_rgb([scale, -scale], scale))


def test_colours_round_trip_to_css():
    assert rgb_int(np.array([1.0, 0.5, 0.0])) == 0xFF8000
    assert css_color(0xED7519) == "#ed7519" and css_color(rgb_int(np.array([0.0, 0.0, 1.0]))) == "#0000ff"


def test_legend_html_escapes_the_labels_and_is_empty_without_entries():
    assert legend_html([]) == ""
    html = legend_html([LegendEntry("#d62728", "platform path"), LegendEntry("transparent", "a < b & c > d")])
    assert html.startswith('<div id="delta-legend">') and html.count('<div class="row">') == 2
    assert "a &lt; b &amp; c &gt; d" in html and "a < b" not in html
    assert escape_html("<script>") == "&lt;script&gt;"
