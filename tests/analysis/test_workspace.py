"""Workspace analysis: counts against an independent recount, per-point re-checks, membership, the command.

The reference implementations (tests/analysis/conftest.py, taken as fixtures) share no code with
:mod:`delta_pin.analysis` or :mod:`delta_pin.kinematics`: forward kinematics by the radical plane of
the three spheres (a plain loop, one combination at a time), inverse kinematics by intersecting the
elbow circle with the forearm sphere's trace on the arm plane, and the constraints from their
definitions (θ3 = arccos(f·w), θ2 the signed angle from the arm to the forearm's projection, det by LAPACK).

Tolerances:

| check | tolerance | reason |
|---|---|---|
| counts, flags | exact | every grid value is ≥ 1.4e-6 from its threshold (checked), far above rounding |
| positions, FK vs reference | 1e-12 m | two closed forms in double precision on well-separated spheres |
| similarity scaling | 1e-9 relative | the same decisions on a scaled robot, up to rounding in the scaled lengths |
| dexterity vs SVD reference | decisions exact | closed form and SVD agree to ~1e-11, no grid value that near 0.2 |
"""

import io
import itertools
import json
import math
import re
import sys

import numpy as np
import pytest
from helpers import REPO_ROOT, THESIS

from delta_pin import InvalidParametersError
from delta_pin.analysis.inscribed import largest_cylinder
from delta_pin.analysis.volume import estimate_volume
from delta_pin.analysis.workspace import analyze_workspace, evaluate_grid, motor_angle_grid
from delta_pin.cli import main
from delta_pin.workspace_limits import CONSTRAINT_BITS, CONSTRAINTS, in_effective_workspace

# The thesis's singularity thresholds, to give with another geometry (in the same replace, so they are given).
THESIS_MARGINS = {"det_jx_min": 0.6, "det_jtheta_min": 4e-3, "dexterity_min": 0.0}
# The IRB 360-1/1600-sized geometry (Williams's published dimensions), limits derived from it.
IRB360 = THESIS.replace(L1=0.524, L2=1.244, RA=0.1637, RB=0.0439)


# ---------------------------------------------------------------------------- fixtures
@pytest.fixture(scope="module")
def irb_result():
    return analyze_workspace(IRB360, cell_m=0.04)


@pytest.fixture(scope="module")
def thesis_reference(reference_recount):
    return reference_recount(THESIS)


def _grid_keys(result):
    """(i, j, k) grid indices of each reachable point of a result."""
    idx = np.rint((result.theta_rad - result.params.theta1_min) / result.params.theta1_step).astype(int)
    return [tuple(row) for row in idx]


# ---------------------------------------------------------------------------- counts
def test_default_counts_are_stable(thesis_result):
    """The default 5° grid, to the last point (confirmed by the independent recount below)."""
    assert thesis_result.summary()["grid_points"] == 37**3
    assert (thesis_result.reachable, thesis_result.effective) == (50653, 9181)
    assert thesis_result.removed == {"theta2": 11465, "theta3": 3384, "det_jx": 6426, "det_jtheta": 15220,
                                     "box": 41472, "dexterity": 0}


def test_the_thesis_robot_s_other_counts_are_unchanged():
    """The 3° grid (42365 effective) and the thesis robot calibrated or turned: its own limits, its own counts."""
    _, _, flags = evaluate_grid(THESIS.replace(theta1_step_deg=3))
    assert (len(flags), np.count_nonzero(flags == 0)) == (61**3, 42365)
    _, _, flags = evaluate_grid(THESIS.replace(m1=3.0, payload=2.0))  # masses are not the workspace's
    assert np.count_nonzero(flags == 0) == 9181


@pytest.mark.slow
def test_counts_match_the_plain_loop(thesis_result, thesis_reference):
    ref = thesis_reference
    assert thesis_result.reachable == len(ref)
    for name in CONSTRAINTS:
        assert thesis_result.removed[name] == sum(name in bad for _, bad in ref.values()), name
    assert thesis_result.effective == sum(not bad for _, bad in ref.values())


def test_every_point_rechecked_from_its_own_angles(thesis_result, thesis_reference):
    """Effective points satisfy every constraint; a point counted under c violates c, and only those."""
    for key, p, flags in zip(_grid_keys(thesis_result), thesis_result.points_m, thesis_result.violations, strict=True):
        p_ref, bad = thesis_reference[key]
        assert max(abs(a - b) for a, b in zip(p, p_ref, strict=True)) <= 1e-12
        counted = {name for k, name in enumerate(CONSTRAINTS) if flags & (1 << k)}
        assert counted == bad, key


def test_thresholds_are_far_from_every_grid_value(thesis_result):
    """Why exact counts are meaningful: no grid value sits within rounding of a limit."""
    from delta_pin.kinematics import passive_angles
    from delta_pin.workspace_limits import dexterity, jacobian_determinants

    r, prm = thesis_result, THESIS
    t2, t3 = passive_angles(prm, r.points_m, r.theta_rad)
    djx, djt = jacobian_determinants(prm, r.points_m, r.theta_rad, t2, t3)
    gaps = [np.abs(t2 - prm.theta2_min), np.abs(t2 - prm.theta2_max), np.abs(t3 - prm.theta3_min),
            np.abs(t3 - prm.theta3_max), np.abs(np.abs(djx) - prm.det_jx_min),
            np.abs(np.abs(djt) - prm.det_jtheta_min), dexterity(prm, r.points_m, r.theta_rad) - prm.dexterity_min]
    for axis, (lo, hi) in enumerate([(prm.x_min, prm.x_max), (prm.y_min, prm.y_max), (prm.z_min, prm.z_max)]):
        gaps += [np.abs(r.points_m[:, axis] - lo), np.abs(r.points_m[:, axis] - hi)]
    assert min(float(g.min()) for g in gaps) > 1e-6


def test_counting_semantics(thesis_result):
    """Removed counts are per constraint over the reachable points, so they overlap."""
    r = thesis_result
    assert not r.points_m.flags.writeable  # a frozen result
    violates_any = np.count_nonzero(r.violations)
    assert r.effective == r.reachable - violates_any
    assert sum(r.removed.values()) > violates_any  # overlaps exist on the thesis grid
    assert np.array_equal(r.effective_points_m, r.points_m[r.violations == 0])
    assert r.effective_theta_rad.shape == r.effective_points_m.shape == (r.effective, 3)


def test_unreachable_combinations_on_a_sub_grid(reference_recount):
    """A short forearm leaves combinations whose spheres do not meet; a coarse sub-range recount."""
    params = THESIS.replace(L2=0.7, theta1_min_deg=-60, theta1_max_deg=80, theta1_step_deg=10)
    ref = reference_recount(params)
    points, _, flags = evaluate_grid(params)
    assert 0 < len(ref) < 15**3
    assert len(points) == len(ref)
    assert np.count_nonzero(flags == 0) == sum(not bad for _, bad in ref.values())
    for name, bit in zip(CONSTRAINTS, range(6), strict=True):
        assert np.count_nonzero(flags & (1 << bit)) == sum(name in bad for _, bad in ref.values())


def test_changing_one_limit_changes_only_its_count(thesis_result):
    """Counted separately: a stricter |det J_x| limit flags more points under det_jx and no others."""
    _, _, flags = evaluate_grid(THESIS.replace(det_jx_min=0.7))
    for bit, name in enumerate(CONSTRAINTS):
        count = np.count_nonzero(flags & (1 << bit))
        if name == "det_jx":
            assert count > thesis_result.removed[name]
        else:
            assert count == thesis_result.removed[name]
    assert np.all(flags | thesis_result.violations == flags)  # every old flag is kept


# ---------------------------------------------------------------------------- the grid
def test_grid_values():
    grid = motor_angle_grid(THESIS)
    assert len(grid) == 37 and grid[0] == THESIS.theta1_min and grid[-1] == THESIS.theta1_max
    np.testing.assert_allclose(np.diff(grid), THESIS.theta1_step, rtol=1e-12)
    assert len(motor_angle_grid(THESIS.replace(theta1_step_deg=2.5))) == 73


@pytest.mark.parametrize("overrides", [{"theta1_step_deg": 7}, {"theta1_step_deg": 200},
                                       {"theta1_min_deg": -90, "theta1_max_deg": 91, "theta1_step_deg": 2}])
def test_step_must_divide_the_range(overrides):
    with pytest.raises(InvalidParametersError, match=r"is not a whole number of .*° steps"):
        motor_angle_grid(THESIS.replace(**overrides))


# ---------------------------------------------------------------------------- IK membership
@pytest.mark.slow
def test_membership_agrees_with_the_grid(open_result, open_box, reference_membership):
    """Effective grid points pass the IK test, and the IK angles are the grid's own (elbow-out)."""
    from delta_pin import inverse_kinematics

    eff = open_result.effective_points_m
    assert np.all(in_effective_workspace(open_box, eff))
    assert np.all(reference_membership(open_box, eff))
    np.testing.assert_allclose(inverse_kinematics(open_box, eff), open_result.effective_theta_rad, atol=1e-12)


def test_membership_matches_the_reference_on_random_points(open_box, reference_membership):
    rng = np.random.default_rng(7)
    pts = rng.uniform([-1.0, -1.0, -1.5], [1.0, 1.0, 0.0], size=(20000, 3))
    inside = in_effective_workspace(open_box, pts)
    assert 0.1 < inside.mean() < 0.9  # both outcomes are exercised
    assert np.array_equal(inside, reference_membership(open_box, pts))
    assert in_effective_workspace(THESIS, [0.0, 0.0, -0.5]) is True


def test_membership_matches_the_reference_on_a_robot_given_by_its_geometry(reference_membership):
    """The IRB 360-sized robot's derived limits (dexterity margin, θ3-implied box) against the SVD reference."""
    rng = np.random.default_rng(11)
    p = IRB360
    pts = rng.uniform([p.x_min, p.y_min, p.z_min], [p.x_max, p.y_max, p.z_max], size=(20000, 3))
    inside = in_effective_workspace(p, pts)
    assert 0.1 < inside.mean() < 0.9
    assert np.array_equal(inside, reference_membership(p, pts))


def test_the_dexterity_counts_match_the_plain_loop(reference_recount):
    """The IRB 360-sized robot on a 15° grid: every constraint, dexterity by an SVD, recounted point by point."""
    params = IRB360.replace(theta1_step_deg=15)
    ref = reference_recount(params)
    points, _, flags = evaluate_grid(params)
    assert len(points) == len(ref)
    counted = [{name for name in CONSTRAINTS if f & CONSTRAINT_BITS[name]} for f in flags]
    assert counted == [bad for _, bad in ref.values()]
    assert 0 < sum("dexterity" in bad for _, bad in ref.values()) < len(ref)


# ---------------------------------------------------------------------------- geometry
def test_longer_forearm_reaches_lower(open_box):
    lows = []
    for l2 in (0.80, 0.88, 1.00):
        points, _, flags = evaluate_grid(open_box.replace(L2=l2, theta1_step_deg=10, **THESIS_MARGINS))
        lows.append((points[:, 2].min(), points[flags == 0, 2].min()))
    reach, effective = zip(*lows, strict=True)
    assert reach[0] > reach[1] > reach[2] and effective[0] > effective[1] > effective[2]
    # All arms straight down (θ = 90°) is the lowest reachable pose: z = −L1 − √(L2² − (RA − RB)²).
    assert reach[1] == pytest.approx(-THESIS.L1 - math.sqrt(0.88**2 - (THESIS.RA - THESIS.RB) ** 2), abs=1e-12)


def test_similar_robot_has_a_similar_workspace(thesis_result):
    """Scaling every length by k (det J_θ's threshold by k³) scales points by k and volumes by k³."""
    k = 1.7
    lengths = ("L1", "L2", "RA", "RB", "x_min", "x_max", "y_min", "y_max", "z_min", "z_max")
    scaled_params = THESIS.replace(**{n: getattr(THESIS, n) * k for n in lengths},
                                   **{**THESIS_MARGINS, "det_jtheta_min": THESIS.det_jtheta_min * k**3})
    scaled = analyze_workspace(scaled_params, cell_m=thesis_result.cell_m * k)
    assert scaled.removed == thesis_result.removed and scaled.effective == thesis_result.effective
    np.testing.assert_allclose(scaled.points_m, k * thesis_result.points_m, rtol=0, atol=1e-12 * k)
    assert scaled.volume_m3 == pytest.approx(k**3 * thesis_result.volume_m3, rel=1e-9)
    assert scaled.cylinder.diameter_m == pytest.approx(k * thesis_result.cylinder.diameter_m, rel=1e-9)


@pytest.mark.parametrize("k", [0.19, 1.7])  # the IRB 360 at a 10 cm arm and at a 0.9 m arm
def test_derived_limits_are_the_same_physical_margin_at_every_size(k, irb_result):
    """Nothing given: a similar robot k times the size gets the same decisions (scale-free margins, a box that
    scales with the robot): the same counts, points ×k, volume ×k³, cylinder ×k (cells ×k)."""
    scaled = analyze_workspace(IRB360.replace(**{n: getattr(IRB360, n) * k for n in ("L1", "L2", "RA", "RB")}),
                               cell_m=irb_result.cell_m * k)
    assert set(scaled.params.limit_sources().values()) == {"derived"}
    assert scaled.removed == irb_result.removed and scaled.effective == irb_result.effective
    np.testing.assert_allclose(scaled.points_m, k * irb_result.points_m, rtol=0, atol=1e-12 * k)
    assert scaled.volume_m3 == pytest.approx(k**3 * irb_result.volume_m3, rel=1e-9)
    assert scaled.cylinder.diameter_m == pytest.approx(k * irb_result.cylinder.diameter_m, rel=1e-9)
    # the thesis's det J_θ threshold, 4e-3 m³, is no such margin: the same robot at another size keeps another set
    _, _, fixed = evaluate_grid(scaled.params.replace(det_jtheta_min=4e-3))
    _, _, base = evaluate_grid(IRB360.replace(det_jtheta_min=4e-3))
    bit = CONSTRAINT_BITS["det_jtheta"]
    assert np.count_nonzero(fixed & bit) != np.count_nonzero(base & bit)


@pytest.mark.slow
@pytest.mark.readme
def test_the_docs_irb360_figures():
    """docs/guide/workspace.md: the IRB 360-sized robot with its derived limits, at the default 2 cm cells."""
    r = analyze_workspace(IRB360)
    assert (r.reachable, r.effective) == (50653, 29187)
    assert r.removed == {"theta2": 1147, "theta3": 15006, "det_jx": 0, "det_jtheta": 0, "box": 7158,
                         "dexterity": 12034}
    c = r.cylinder
    figures = [f"{r.volume_m3:.3f} m³", f"⌀ {c.diameter_m:.3f} m × {c.height_m:.3f} m",
               f"z from\n−{-c.z_min_m:.3f} to −{-c.z_max_m:.3f} m"]
    assert figures == ["2.161 m³", "⌀ 1.605 m × 0.510 m", "z from\n−1.243 to −0.732 m"]
    page = (REPO_ROOT / "docs" / "guide" / "workspace.md").read_text(encoding="utf-8")
    section = " ".join(re.split(r"\n\([\w-]+\)=\n", page.split("(irb360)=", 1)[1], maxsplit=1)[0].split())
    for text in [*figures, "29187 of the 50653", "50210", "1147", "15006", "12034", "7158", "3.452 m³"]:
        assert " ".join(text.split()) in section, text
    reach = IRB360.replace(theta2_min=0.0, theta2_max=math.pi, theta3_min=0.0, theta3_max=math.pi,
                           dexterity_min=0.0)
    _, _, flags = evaluate_grid(reach)
    assert np.count_nonzero(flags == 0) == 50210
    assert f"{estimate_volume(reach):.3f}" == "3.452"
    rc = largest_cylinder(reach)
    assert f"⌀ {rc.diameter_m:.3f} m × {rc.height_m:.3f} m" == "⌀ 1.730 m × 0.562 m"
    from delta_pin.commands.workspace import emptiness_notes

    given = IRB360.replace(det_jx_min=0.6, det_jtheta_min=4e-3, x_min=-0.4, x_max=0.4, y_min=-0.4, y_max=0.4,
                           z_min=-0.75, z_max=-0.3)
    (note,) = emptiness_notes(analyze_workspace(given))
    quoted = ("det_jx removes the most reachable grid points (50653 of 50653, 1576 of them by it alone); its limit "
              "det_jx_min = 0.6, given in the parameters, changes with --set det_jx_min=VALUE")
    assert quoted in note and quoted in section


def test_a_derived_box_removes_nothing_the_theta3_limits_keep(irb_result):
    """The IRB 360-sized robot's box (derived) removes grid points (those across the θ3 polygon), but each of
    them violates θ3 too: the box names the region, the joint limits shape it."""
    box, theta3 = irb_result.violates("box"), irb_result.violates("theta3")
    assert np.count_nonzero(box) > 0 and not np.any(box & ~theta3)


def test_rotated_motors_rotate_the_workspace(thesis_result):
    """Turning every motor azimuth by α turns the workspace by α about z: same counts, rotated points."""
    alpha = math.radians(40)
    rotated = THESIS.replace(motor_azimuths=tuple(a + alpha for a in THESIS.motor_azimuths),
                             x_min=-5.0, x_max=5.0, y_min=-5.0, y_max=5.0)  # a box that does not turn
    points, _, flags = evaluate_grid(rotated)
    base_points, _, base_flags = evaluate_grid(THESIS.replace(x_min=-5.0, x_max=5.0, y_min=-5.0, y_max=5.0))
    c, s = math.cos(alpha), math.sin(alpha)
    turned = base_points @ np.array([[c, s, 0], [-s, c, 0], [0, 0, 1]])
    np.testing.assert_allclose(points, turned, atol=1e-12)
    assert np.array_equal(flags, base_flags)


# ---------------------------------------------------------------------------- outputs and CLI
def run(argv, capsys):
    code = main(argv)
    out, err = capsys.readouterr()
    return code, out, err


def test_cli_json(capsys, thesis_result):
    code, out, err = run(["workspace", "--json"], capsys)
    assert code == 0 and err == ""  # no progress bar off a terminal
    assert out.count("\n") == 1
    data = json.loads(out)
    for key in ("grid_points", "reachable", "removed", "effective", "volume_m3", "cylinder"):
        assert key in data
    assert set(data["removed"]) == {"theta2", "theta3", "det_jx", "det_jtheta", "box", "dexterity"}
    assert set(data["cylinder"]) >= {"diameter_m", "height_m", "z_min_m", "z_max_m"}
    assert data["removed"] == thesis_result.removed and data["effective"] == thesis_result.effective
    assert data["cylinder"]["diameter_m"] == thesis_result.cylinder.diameter_m


@pytest.mark.slow
def test_cli_step_params_and_set(tmp_path, capsys):
    code, out, _ = run(["workspace", "--json", "--step-deg", "10", "--set", "L2=0.7"], capsys)
    data = json.loads(out)
    assert code == 0 and data["grid_points"] == 19**3 and data["reachable"] < 19**3
    robot = tmp_path / "robot.toml"
    robot.write_text("theta1_step_deg = 15\nz_min = -0.6\n")
    code, out, _ = run(["workspace", "--json", "--params", str(robot)], capsys)
    data = json.loads(out)
    assert code == 0 and data["grid_points"] == 13**3 and data["cylinder"]["z_min_m"] > -0.6


def test_cli_table(capsys):
    code, out, _ = run(["workspace", "--step-deg", "15"], capsys)
    assert code == 0 and "effective" in out and "removed by det_jtheta" in out and "cylinder" in out


@pytest.mark.slow
def test_cli_writes_npz_and_png(tmp_path, capsys):
    npz, png = tmp_path / "ws.npz", tmp_path / "ws.png"
    code, _, err = run(["workspace", "--step-deg", "10", "-o", str(npz), "--plot", str(png)], capsys)
    assert code == 0 and err == ""
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and png.stat().st_size > 20_000
    with np.load(npz) as data:
        points, flags = data["points_m"], data["violations"]
        assert points.shape == data["theta_rad"].shape == (19**3, 3)
        assert int(data["effective"]) == np.count_nonzero(flags == 0)
        assert list(data["constraints"]) == list(CONSTRAINTS)


IRB_SET = ["--set", "L1=0.524", "--set", "L2=1.244", "--set", "RA=0.1637", "--set", "RB=0.0439"]
THESIS_LIMITS_SET = [f"{k}={v}" for k, v in {"det_jx_min": 0.6, "det_jtheta_min": 0.004, "x_min": -0.4, "x_max": 0.4,
                                             "y_min": -0.4, "y_max": 0.4, "z_min": -0.75, "z_max": -0.3}.items()]


def test_cli_states_the_rule_that_chose_the_limits(capsys):
    """The thesis robot: its own limits, its counts; other lengths: derived limits, a workspace, no note."""
    code, out, _ = run(["workspace", "--step-deg", "10", "--cell-m", "0.05"], capsys)
    assert code == 0 and "limits                the thesis robot's own (L1, L2, RA, RB are the thesis's): " \
                          "|det J_x| > 0.6, |det J_θ| > 0.004 m³" in out and "note:" not in out
    code, out, _ = run(["workspace", "--step-deg", "10", "--cell-m", "0.05", "--json", *IRB_SET], capsys)
    data = json.loads(out)
    assert code == 0 and data["notes"] == [] and data["effective"] > 0.3 * data["reachable"]
    assert data["limits"]["rule"].startswith("derived from this robot's geometry (L1, L2, RA, RB are not the "
                                             "thesis's): |det J_x| > 0, |det J_θ| > 0 m³, σ_min/σ_max > 0.2")
    assert set(data["limits"]["sources"].values()) == {"derived"} and data["limits"]["thesis_geometry"] is False


def test_cli_never_leaves_an_empty_workspace_unexplained(capsys):
    """The issue's case: the thesis's limits imposed on the IRB 360-sized robot remove every point; the note
    names det_jx (it removes the most) and the option; given a looser det_jx_min, the box empties the cylinder."""
    argv = ["workspace", "--step-deg", "10", "--cell-m", "0.05", *IRB_SET,
            *itertools.chain.from_iterable(("--set", a) for a in THESIS_LIMITS_SET)]
    code, out, _ = run(argv, capsys)
    assert code == 0 and re.search(r"effective +0 ", out)
    note = ("note: the effective workspace is empty: det_jx removes the most reachable grid points (6859 of 6859, "
            "192 of them by it alone); its limit det_jx_min = 0.6, given in the parameters, changes with --set "
            "det_jx_min=VALUE or in the --params file (leave it out for this robot's own value)")
    assert note in out, out
    assert "except det_jx_min, det_jtheta_min, x_min, x_max, y_min, y_max, z_min, z_max (given)" in out
    code, out, _ = run([*argv, "--json"], capsys)
    assert ["note: " + n for n in json.loads(out)["notes"]] == [note]
    code, out, _ = run([*argv, "--set", "det_jx_min=0.3", "--json"], capsys)
    data = json.loads(out)
    assert data["effective"] > 0.01 * data["reachable"] and data["cylinder"]["diameter_m"] == 0.0
    assert data["notes"] == ["no usable cylinder fits in the effective workspace: box removes the most reachable "
                             "grid points (6234 of 6859, 3400 of them by it alone); its limits x_min = -0.4, x_max = "
                             "0.4, y_min = -0.4, y_max = 0.4, z_min = -0.75, z_max = -0.3, given in the parameters, "
                             "change with --set x_min=VALUE or in the --params file (leave it out for this robot's own "
                             "value)"]


def test_cli_names_a_nearly_empty_workspace(capsys):
    code, out, _ = run(["workspace", "--step-deg", "10", "--cell-m", "0.05", "--set", "dexterity_min=0.8", "--json"],
                       capsys)
    data = json.loads(out)
    assert code == 0 and 0 < data["effective"] < 0.01 * data["reachable"]
    removed = data["removed"]["dexterity"]
    assert data["notes"] == [f"the effective workspace is nearly empty ({data['effective']} of 6859 reachable grid "
                             f"points): dexterity removes the most reachable grid points ({removed}"
                             f" of 6859, 1104 of them by it alone); its limit dexterity_min = 0.8, given in the "
                             "parameters, changes with --set dexterity_min=VALUE or in the --params file (leave it out "
                             "for this robot's own value)"]


@pytest.mark.parametrize(
    "argv, fragment",
    [
        (["--step-deg", "7"],
         "theta1 range 180° (theta1_min -90° to theta1_max 90°) is not a whole number of 7° steps"),
        (["--step-deg", "0"], "--step-deg must lie in (0°, 360°], got 0°"),
        (["--step-deg", "-5"], "--step-deg must lie in (0°, 360°], got -5°"),
        (["--set", "theta1_min_deg=30", "--set", "theta1_max_deg=30"], "theta1_min"),
        (["--set", "theta1_step_deg=-1"], "theta1_step_deg must lie in (0°, 360°], got -1°"),
        (["--cell-m", "0"], "--cell-m must lie in (0, 10] m, got 0 m"),
        (["--step-deg", "abc"], "invalid float value"),
    ],
)
def test_cli_bad_input(argv, fragment, capsys):
    code, out, err = run(["workspace", *argv], capsys)
    assert code == 2 and out == ""
    lines = err.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in err
    assert fragment in lines[0]



class _Terminal(io.StringIO):
    def isatty(self) -> bool:
        return True


@pytest.mark.slow
def test_cli_draws_a_bar_on_a_terminal_for_long_runs_only(monkeypatch, capsys):
    """The bar is the command's: on a terminal, and only once the run has taken PROGRESS_DELAY_S; it counts
    every stage (grid, volume, cylinder, box) up to the estimate's total."""
    from delta_pin.commands import _progress

    for delay, drawn in ((0.0, True), (3600.0, False)):
        monkeypatch.setattr(_progress, "PROGRESS_DELAY_S", delay)
        terminal = _Terminal()
        monkeypatch.setattr(sys, "stderr", terminal)
        assert main(["workspace", "--json", "--step-deg", "10"]) == 0
        assert ("workspace" in terminal.getvalue()) is drawn
        assert json.loads(capsys.readouterr().out)["grid_points"] == 19**3
