"""Pick-and-place paths: the PH-quintic properties, G2 joints, vertical ends, workspace and input errors.

| check | tolerance | reason |
|---|---|---|
| closed-form arc length vs adaptive quadrature of |r′| | 1e-10 m | issue requirement; observed ~1e-17 m (quad at epsabs 1e-12, far below the bound) |
| |r′(t)| = σ(t) (the polynomial) | 1e-14 relative | exact identity of PH curves, rounding only |
| Bernstein control polygon vs power-basis r(t) | 1e-15 m | two exact forms of one quintic |
| G2 at joints: position, unit tangent, curvature | 1e-12 m, 1e-12, 1e-9 1/m | exact by construction (κ = 0 both sides); rounding of mm-scale coordinates |
| vertical ends | 4e-15 | w0² ∝ i exactly; a few ulp of rounding in e^{±iπ/4}² |
| p′, p″ vs finite differences of p(s) | 1e-6, 1e-3 relative | central differences, h = 1e-6 m / 1e-4 m |
"""  # noqa: E501 - Markdown table rows cannot wrap

import math

import numpy as np
import pytest
from helpers import THESIS
from hypothesis import assume, given, settings
from hypothesis import strategies as st
from scipy.integrate import quad

from delta_pin import InvalidParametersError, UnreachableError
from delta_pin.cycle.path import PHQuintic, check_in_workspace, corner_path, ph_fillet, pick_place_path

PICK, PLACE = np.array([-0.1525, 0.0, -0.6]), np.array([0.1525, 0.0, -0.6])

complexes = st.builds(complex, st.floats(-1.0, 1.0), st.floats(-1.0, 1.0))


def quad_length(piece: PHQuintic) -> float:
    return quad(lambda t: abs(piece.hodograph(t)), 0.0, 1.0, epsabs=1e-12, epsrel=1e-12, limit=200)[0]


@settings(max_examples=60, deadline=None)
@given(w0=complexes, w1=complexes, w2=complexes)
def test_arc_length_is_the_closed_form_polynomial(w0, w1, w2):
    assume(abs(w0) + abs(w1) + abs(w2) > 0.05)
    piece = PHQuintic(w0, w1, w2, 0.3 - 0.6j)
    assert abs(piece.length - quad_length(piece)) <= 1e-10
    t = np.linspace(0.0, 1.0, 11)
    # |r′(t)| is the quartic σ(t) = |w(t)|²: a polynomial, not a square root of one
    scale = max(abs(w0), abs(w1), abs(w2)) ** 2
    np.testing.assert_allclose(np.abs(piece.hodograph(t)), piece.speed(t), rtol=1e-14, atol=1e-14 * scale)
    partial = [quad(lambda u: abs(piece.hodograph(u)), 0.0, tk, epsabs=1e-12, epsrel=1e-12)[0] for tk in t]
    np.testing.assert_allclose(piece.arc_length(t), partial, rtol=0, atol=1e-10)


@settings(max_examples=30, deadline=None)
@given(w0=complexes, w1=complexes, w2=complexes, t=st.floats(0.0, 1.0))
def test_control_polygon_matches_the_power_basis(w0, w1, w2, t):
    assume(abs(w0) + abs(w1) + abs(w2) > 0.05)
    piece = PHQuintic(w0, w1, w2, 0.1 + 0.2j)
    cp = piece.control_points()
    bern = sum(math.comb(5, k) * (1 - t) ** (5 - k) * t**k * cp[k] for k in range(6))
    assert abs(bern - complex(piece.point(t))) <= 1e-15 * (1 + np.abs(cp).max())


def test_default_path_pieces_against_quadrature():
    path = pick_place_path(PICK, PLACE, 0.025)
    assert len(path.pieces) == 2  # the widest fillets meet at the apex
    for piece in path.pieces + pick_place_path(PICK, PLACE, 0.04, fillet_width=0.03).pieces:
        assert abs(piece.length - quad_length(piece)) <= 1e-10


@pytest.mark.parametrize("rise, width", [(0.025, 0.025), (0.025, 0.1525), (0.05, 0.01), (0.002, 0.3)])
def test_fillet_spans_and_end_conditions(rise, width):
    up = ph_fillet(0j, rise, width)
    assert abs(up.end - complex(width, rise)) <= 1e-15
    assert up.curvature(0.0) == 0.0 and up.curvature(1.0) == 0.0
    t0, t1 = up.hodograph(0.0), up.hodograph(1.0)
    assert abs(t0 / abs(t0) - 1j) <= 4e-15 and abs(t1 / abs(t1) - 1.0) <= 4e-15
    down = ph_fillet(0j, rise, width, down=True)
    assert abs(down.end - complex(width, -rise)) <= 1e-15
    assert abs(down.hodograph(1.0) / abs(down.hodograph(1.0)) + 1j) <= 4e-15


def g2_errors(path):
    """Largest jumps of position, unit tangent and curvature across the joints of the pieces."""
    pos = tan = curv = 0.0
    for a, b in zip(path.pieces[:-1], path.pieces[1:], strict=True):
        pos = max(pos, abs(a.end - b.start))
        ta, tb = a.hodograph(1.0), b.hodograph(0.0)
        tan = max(tan, abs(ta / abs(ta) - tb / abs(tb)))
        curv = max(curv, abs(a.curvature(1.0) - b.curvature(0.0)))
    return pos, tan, curv


@pytest.mark.parametrize("place, height, width", [
    (PLACE, 0.025, None),
    (PLACE, 0.025, 0.025),  # square fillets and a straight line between them
    (np.array([0.1, 0.2, -0.65]), 0.03, None),  # different heights: a vertical line at the lower end
    (np.array([0.0, -0.25, -0.55]), 0.01, 0.004),
])
def test_g2_joints_and_vertical_ends(place, height, width):
    path = pick_place_path(PICK, place, height, fillet_width=width)
    pos, tan, curv = g2_errors(path)
    assert pos <= 1e-12 and tan <= 1e-12 and curv <= 1e-9
    p, dp, ddp = path.evaluate(np.array([0.0, path.length]))
    np.testing.assert_allclose(dp, [[0, 0, 1], [0, 0, -1]], atol=1e-15)
    np.testing.assert_allclose(ddp, 0.0, atol=1e-12)
    np.testing.assert_allclose(p, [PICK, place], atol=1e-15)
    top = max(PICK[2], place[2]) + height
    s = np.linspace(0.0, path.length, 2001)
    assert path.evaluate(s)[0][:, 2].max() == pytest.approx(top, abs=1e-12)


def test_arc_length_parameterization_by_finite_differences():
    path = pick_place_path(PICK, PLACE, 0.025)
    s = np.array([1e-3, 0.02, 0.1, 0.1668, 0.3])
    _, dp, ddp = path.evaluate(s)
    np.testing.assert_allclose(np.linalg.norm(dp, axis=1), 1.0, atol=1e-14)
    np.testing.assert_allclose(np.einsum("ij,ij->i", dp, ddp), 0.0, atol=1e-12)
    h = 1e-6
    fd = (path.evaluate(s + h)[0] - path.evaluate(s - h)[0]) / (2 * h)
    np.testing.assert_allclose(fd, dp, atol=1e-6)
    h = 1e-4
    fd2 = (path.evaluate(s + h)[1] - path.evaluate(s - h)[1]) / (2 * h)
    np.testing.assert_allclose(fd2, ddp, rtol=1e-3, atol=1e-3 * np.abs(ddp).max())
    idx, t = path.locate(s)
    for k, piece in enumerate(path.pieces):
        m = idx == k
        np.testing.assert_allclose(piece.arc_length(t[m]) + path.breaks[k], s[m], atol=1e-15)


def test_reversed_path_retraces_the_points():
    path = pick_place_path(PICK, PLACE, 0.025, fillet_width=0.05)
    back = path.reversed()
    s = np.linspace(0.0, path.length, 31)
    fwd, dfwd, ddfwd = path.evaluate(s)
    rev, drev, ddrev = back.evaluate(path.length - s)
    np.testing.assert_allclose(rev, fwd, atol=1e-15)
    np.testing.assert_allclose(drev, -dfwd, atol=1e-13)
    np.testing.assert_allclose(ddrev, ddfwd, atol=1e-9)


def test_corner_path_legs():
    path = corner_path(PICK, PLACE, 0.025)
    legs = path.legs()
    assert [round(leg.length, 12) for leg in legs] == [0.025, 0.305, 0.025]
    assert len(pick_place_path(PICK, PLACE).legs()) == 1
    np.testing.assert_allclose(legs[1].start, [-0.1525, 0.0, -0.575], atol=1e-15)


@pytest.mark.parametrize("pick, place, height, message", [
    (PICK, PICK, 0.025, "pick and place coincide"),
    (PICK, PICK + np.array([0, 0, 0.1]), 0.025, "apart horizontally"),  # the point 0.1 m above
    (PICK, PLACE, 0.0, "lift height must be > 0 m, got 0.0"),
    (PICK, PLACE, -0.01, "lift height must be > 0 m"),
    (PICK, [0.1, np.nan, -0.6], 0.025, "place must be finite"),
])
def test_bad_input(pick, place, height, message):
    with pytest.raises(InvalidParametersError, match=message):
        pick_place_path(pick, place, height)


def test_fillet_wider_than_half_the_distance():
    with pytest.raises(InvalidParametersError, match="fillet width must lie in"):
        pick_place_path(PICK, PLACE, 0.025, fillet_width=0.2)


def test_path_leaving_the_workspace_names_the_first_point():
    path = pick_place_path([0.0, 0.0, -0.6], [0.5, 0.0, -0.6], 0.025)
    with pytest.raises(UnreachableError, match=r"leaves the effective workspace at \(0\.400") as info:
        check_in_workspace(THESIS, path)
    assert info.value.point[0] > 0.4 >= 0.3999  # the first sample past x_max
    pts = path.sample().p
    assert np.all(pts[: info.value.index, 0] < 0.4)
    with pytest.raises(UnreachableError, match=r"z ∈ \(-0.75, -0.3\)"):  # the lift rises above z_max
        check_in_workspace(THESIS, pick_place_path([0.0, 0.0, -0.31], [0.1, 0.0, -0.31], 0.02))
    check_in_workspace(THESIS, pick_place_path(PICK, PLACE))  # the benchmark cycle fits
