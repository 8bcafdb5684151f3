"""Conveyor tracking: moving-end timing, the joined paths, the intercept, the pick window, the highest belt speed.

| check | tolerance | reason |
|---|---|---|
| belt speed 0 = the static cycle | 1e-9 s | the same paths and solves (the brief's bound; observed 0) |
| platform − belt velocity on the grip | 1e-6 m/s | the brief's bound; constant ṡ on a line is exact (observed 1e-16) |
| platform − product position on the grip | 1e-9 m | the intercept's residual, solved to 1e-10 m |
| velocity continuous at the pick, the grip's end | 1e-9 m/s | both legs' laws end/start at ṡ = U exactly |
| moving-end minimum time vs closed form | 1e-6 rel. at 800 points, O(h²) | an acceleration cap on a line: exact |
|   |   | but for the interval holding the switch (measured 2.6e-7; 6.8e-6 at 200 points) |
| joined path: p′ by central differences | 1e-6 | step 5e-6 m: O(h²) truncation (measured 2.6e-7) |
| joined path: p″ by central differences | 5e-4 1/m | O(h²), off the joints (measured 1.4e-4; p″ up to 117 1/m) |
| Pinocchio vs Method A torques | 1e-9 of the peak | independent formulations that agree to ~1e-15 (README) |
| picks/min = 60 / cycle time | 1e-12 relative | the same numbers written twice |
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from helpers import REPO_ROOT

from delta_pin import (
    ConveyorTask,
    CycleTask,
    DeltaParams,
    InfeasibleError,
    InvalidParametersError,
    MotorParams,
    SolverOptions,
    max_belt_speed,
    motion_torques,
    plan_conveyor,
    plan_cycle,
    pulse_schedule,
    torques,
)
from delta_pin.cli import main
from delta_pin.cycle.conveyor import plan as conveyor_plan
from delta_pin.cycle.conveyor.geometry import belt_reach, leg_path, pick_window
from delta_pin.cycle.conveyor.plan import belt_speed_limit
from delta_pin.cycle.path import PlanarPath, ph_line
from delta_pin.cycle.timing.constraints import Limits
from delta_pin.cycle.timing.phase_plane import time_optimal
from delta_pin.workspace_limits import in_effective_workspace

ROBOT, MOTOR = DeltaParams(), MotorParams.example()
PICK, PLACE = (-0.1525, 0.0, -0.6), (0.1525, 0.0, -0.6)
TASK = CycleTask(PICK, PLACE, payload=1.0)
OPT = SolverOptions(n_points=150)


Y0 = 0.15  # a product that starts 15 cm downstream: the pick window, not the envelope, bounds the belt speed


STORED = json.loads((REPO_ROOT / "docs" / "conveyor" / "highest.json").read_text(encoding="utf-8"))
"""The highest belt speeds found by ``python scripts/conveyor_highest.py --write docs/conveyor/highest.json``
(root searches of several minimum-time solves each): the tests plan at the stored speed and just above it."""


@pytest.fixture(scope="module")
def top() -> float:
    """The highest belt speed from y₀ = 0.15 m on the 150-point grid [m/s] (stored; re-found by
    :func:`test_the_stored_highest_belt_speed_is_found_again`)."""
    row = STORED["tests_y0_0.15"]
    assert (row["y0_m"], row["n_points"], row["bound"]) == (Y0, OPT.n_points, "window")
    return row["speed_m_s"]


@pytest.mark.slow
def test_the_stored_highest_belt_speed_is_found_again(top, monkeypatch):
    """The search, by both routes (the limit with its bound, and ``max_belt_speed``), gives the stored speed
    (1e-9 relative: the fixed point is iterated to 1e-9 m/s, the same solves in the same order)."""
    limit = belt_speed_limit(ROBOT, MOTOR, ConveyorTask(TASK, 0.5, belt_y0=Y0), OPT)
    assert limit.bound == "window"
    assert limit.speed == pytest.approx(top, rel=1e-9)
    searched = []

    def once(*args):  # max_belt_speed's search with the arguments above is the one just run (deterministic)
        searched.append(args)
        return limit if args == (ROBOT, MOTOR, ConveyorTask(TASK, 0.5, belt_y0=Y0), OPT, None) else \
            belt_speed_limit(*args)

    monkeypatch.setattr(conveyor_plan, "belt_speed_limit", once)
    assert max_belt_speed(ROBOT, MOTOR, ConveyorTask(TASK, 0.5, belt_y0=Y0), OPT) == pytest.approx(top, rel=1e-9)
    assert len(searched) == 1  # the route goes through the search


@pytest.mark.readme
def test_the_docs_highest_belt_speeds_are_the_stored_ones():
    """docs/guide/conveyor.md quotes the stored 1000-point speeds and their bounds."""
    text = (REPO_ROOT / "docs" / "guide" / "conveyor.md").read_text(encoding="utf-8")
    first, second = STORED["readme_y0_0"], STORED["readme_y0_0.15"]
    assert (first["bound"], second["bound"]) == ("envelope", "window")
    assert (f"From y₀ = 0 the highest belt speed is {first['speed_m_s']:.4f} m/s, bound by the envelope"
            in " ".join(text.split()))
    assert f"from y₀ = 0.15 m it is {second['speed_m_s']:.4f} m/s, bound by the window" in " ".join(text.split())


@pytest.fixture(scope="module")
def at_top(top):
    return plan_conveyor(ROBOT, MOTOR, ConveyorTask(TASK, top, belt_y0=Y0), options=OPT)


def test_belt_speed_zero_is_the_static_cycle():
    static = plan_cycle(ROBOT, MOTOR, TASK, options=OPT)
    plan = plan_conveyor(ROBOT, MOTOR, ConveyorTask(TASK, 0.0), options=OPT)
    assert abs(plan.cycle.cycle_time - static.cycle_time) <= 1e-9
    assert [leg.name for leg in plan.cycle.legs] == ["pick→place", "place→pick"]


@pytest.mark.slow
def test_at_the_highest_belt_speed_the_pick_is_inside_and_the_platform_moves_with_the_product(top, at_top):
    plan, u = at_top, top
    assert 0.3 < u < 1.5  # the window's 0.24 m over T + T_ret ≈ 0.3 s (measured 0.78 m/s)
    assert plan.window[0] <= plan.pick_y <= plan.window[1] + 1e-10
    assert plan.pick_y > plan.window[1] - 1e-6  # at the highest speed the intercept is at the window's end
    # the Motion on a dense grid of the grip stretch, independently of the planner's own quantities
    a, b = plan.grip_interval
    assert b - a == pytest.approx(plan.task.grip_time, rel=1e-12)
    t = np.linspace(a, b, 4001)
    m = plan.cycle.evaluate(t, side="left")  # at its end, the stretch that ends there
    assert np.max(np.abs(m.v - [0.0, u, 0.0])) <= 1e-6
    assert np.max(np.abs(m.a)) <= 1e-9  # no acceleration while gripping
    assert np.max(np.abs(m.p - plan.product_position(t))) <= 1e-9
    assert np.all(in_effective_workspace(ROBOT, m.p))
    # the product arrives at the pick exactly when the robot does: velocity continuous across the legs
    end = plan.cycle.evaluate([plan.cycle.cycle_time], side="left")
    assert np.max(np.abs(end.v[0] - [0.0, u, 0.0])) <= 1e-9
    assert np.max(np.abs(end.p[0] - plan.cycle.evaluate([0.0]).p[0])) <= 1e-12
    grip_end = [plan.cycle.evaluate([b], side=s).v[0] for s in ("left", "right")]
    assert np.max(np.abs(grip_end[0] - grip_end[1])) <= 1e-9


@pytest.mark.slow
def test_just_above_the_highest_belt_speed_there_is_no_intercept(top):
    with pytest.raises(InfeasibleError) as err:
        plan_conveyor(ROBOT, MOTOR, ConveyorTask(TASK, 1.02 * top, belt_y0=Y0), options=OPT)
    assert err.value.quantity == "belt speed"
    assert err.value.required == pytest.approx(1.02 * top)
    assert err.value.available == pytest.approx(top, rel=1e-6)
    assert f"{top:.4f}" in str(err.value) and "out of the pick window" in str(err.value)


def test_torques_of_the_moving_cycle_agree_between_pinocchio_and_method_a(at_top):
    cycle = at_top.cycle
    for leg, t0 in zip(cycle.legs, cycle.starts, strict=True):
        t = t0 + np.linspace(0.05, 0.95, 41) * leg.duration  # inside the leg: one robot
        tau = motion_torques(cycle, t)
        lagrange = torques(leg.params, cycle.evaluate(t), "lagrange")
        assert np.max(np.abs(tau - lagrange)) <= 1e-9 * np.max(np.abs(tau))


def test_moving_end_minimum_time_matches_the_closed_form():
    # a vertical line with only an acceleration cap A: accelerate from v0, brake to v1, t = (2vp − v0 − v1)/A
    length, accel, v0, v1 = 0.1, 20.0, 0.6, 0.3
    line = PlanarPath((ph_line(complex(0.0, -0.65), complex(0.0, -0.65 + length)),), (0.0, 0.0), (1.0, 0.0))
    limits = Limits((1e6, 1e6, 1e6), max_accel=accel)
    a_eff = accel * (1.0 - limits.margin)  # the caps are planned with the margin too
    vp = math.sqrt(a_eff * length + 0.5 * (v0**2 + v1**2))
    exact = (2.0 * vp - v0 - v1) / a_eff
    errors = {n: time_optimal(ROBOT, line, limits, n, ends=(v0, v1)).duration / exact - 1.0 for n in (200, 800)}
    assert 0.0 <= errors[800] <= 1e-6 and errors[800] <= errors[200] / 8.0  # O(h²): the switch inside one interval
    res = time_optimal(ROBOT, line, limits, 400, ends=(v0, v1))
    assert res.law.sd[0] == pytest.approx(v0, rel=1e-12)
    assert res.law.sd[-1] == pytest.approx(v1, rel=1e-9)
    with pytest.raises(InfeasibleError, match="too short to reach"):  # v1² > v0² + 2AL
        time_optimal(ROBOT, line, limits, 100, ends=(0.0, math.sqrt(2.0 * accel * length) * 1.01))


def test_the_joined_leg_is_g2_and_its_derivatives_are_right():
    path = leg_path(np.array(PLACE), False, np.array([PICK[0], 0.1, PICK[2]]), True, 0.025, 0.025,
                    reverse_middle=True)
    assert len(path.legs()) == 1 and len({path.plane(k) for k in range(len(path.pieces))}) == 2
    p, dp, _ = path.evaluate([path.length])
    np.testing.assert_allclose(dp[0], [0.0, 1.0, 0.0], atol=1e-12)  # it meets the belt along +y
    np.testing.assert_allclose(p[0], [PICK[0], 0.1, PICK[2]], atol=1e-12)
    h = 5e-6
    s = np.linspace(2 * h, path.length - 2 * h, 400)
    s = s[np.min(np.abs(s[:, None] - path.breaks[None, 1:-1]), axis=1) > 2 * h]  # the curvature's rate jumps there
    _, d1, d2 = path.evaluate(s)
    pm, pp = path.evaluate(s - h)[0], path.evaluate(s + h)[0]
    np.testing.assert_allclose((pp - pm) / (2 * h), d1, atol=1e-6)
    np.testing.assert_allclose((pp - 2 * path.evaluate(s)[0] + pm) / h**2, d2, atol=5e-4)
    np.testing.assert_allclose(np.linalg.norm(d1, axis=1), 1.0, atol=1e-12)
    for j in path.breaks[1:-1]:  # G2: the curvature vector is continuous at every joint
        left, right = path.evaluate([j * (1 - 1e-13)])[2][0], path.evaluate([j])[2][0]
        assert np.max(np.abs(left - right)) <= 1e-6


@pytest.mark.slow
def test_pick_window_and_a_moving_place(top):
    task = ConveyorTask(TASK, 0.5, grip_time=0.08, place_belt_speed=0.3)
    reach = belt_reach(ROBOT, task)
    assert reach == pytest.approx((ROBOT.y_min, ROBOT.y_max), abs=1e-9)  # the box bounds this belt line
    w = 0.5 * 0.025  # TRACK_SPAN × the lift
    assert task.span == pytest.approx(w)
    assert pick_window(reach, task) == pytest.approx((reach[0] + w, reach[1] - w - 0.04))
    plan = plan_conveyor(ROBOT, MOTOR, task, options=OPT)
    assert [leg.name for leg in plan.cycle.legs] == ["grip", "pick→place", "release", "place→pick"]
    t0 = plan.cycle.starts[2]
    t = t0 + np.linspace(0.0, task.grip_time, 401)
    m = plan.cycle.evaluate(t)
    assert np.max(np.abs(m.v - [0.0, 0.3, 0.0])) <= 1e-6  # the release rides the place belt
    np.testing.assert_allclose(m.p[0], PLACE, atol=1e-12)
    assert plan.cycle.legs[2].load_kg == 1.0 and plan.cycle.legs[3].load_kg == 0.0
    # the conveyor cycle is a Motion the stepper schedule accepts too
    schedule = pulse_schedule(plan.cycle, 200, 4, gear_ratio=MOTOR.gear_ratio)
    assert np.all(np.asarray(schedule.net_counts) == 0)  # a periodic cycle ends where it starts


def test_bad_conveyor_tasks():
    for kwargs, name in (({"belt_speed": -0.1}, "belt_speed"), ({"belt_speed": math.nan}, "belt_speed"),
                         ({"belt_speed": 0.5, "grip_time": 0.0}, "grip_time"),
                         ({"belt_speed": 0.5, "grip_time": 1e-6}, "at least 0.001 s"),
                         ({"belt_speed": 0.5, "place_belt_speed": math.inf}, "place_belt_speed")):
        with pytest.raises(InvalidParametersError, match=name):
            ConveyorTask(TASK, **kwargs)
    with pytest.raises(InvalidParametersError, match="corner"):
        ConveyorTask(CycleTask(PICK, PLACE, path_kind="corner"), 0.5)
    for limit in ({"max_jerk": 5000.0}, {"max_torque_rate": 5000.0}):  # timed bang-bang: refused, not dropped
        with pytest.raises(InvalidParametersError, match=f"{next(iter(limit))} cannot be combined with a moving belt"):
            ConveyorTask(CycleTask(PICK, PLACE, **limit), 0.5)
        assert not ConveyorTask(CycleTask(PICK, PLACE, **limit), 0.0).moving  # a belt at rest: the static plan
    with pytest.raises(InvalidParametersError, match="upstream"):
        plan_conveyor(ROBOT, MOTOR, ConveyorTask(TASK, 0.5, belt_y0=-0.39), options=OPT)


@pytest.mark.slow
def test_cli_sweep_figures_and_numbers(tmp_path, capsys):
    figure, table = tmp_path / "sweep.png", tmp_path / "sweep.csv"
    argv = ["cycle", "--pick", *map(str, PICK), "--place", *map(str, PLACE), "--payload", "1", "--points", "150",
            "--belt-speed-sweep", "0:1.5:4", "--plot", str(figure), "-o", str(table), "--json"]
    assert main(argv) == 0
    out = json.loads(capsys.readouterr().out)
    import matplotlib.image

    image = matplotlib.image.imread(figure)
    assert image.shape[0] > 200 and image.shape[1] > 200 and image[..., :3].std() > 0.05  # drawn, not blank
    # from y₀ = 0 the window leaves room for ~1.45 m/s, but the motors cannot brake the loaded platform off more
    # than ~1.17 m/s through the 12.5 mm rise after the grip: the envelope bounds the belt speed here
    top = out["max_belt_speed_m_s"]
    assert out["max_belt_speed_bound"] == "envelope" and 1.0 < top < 1.45
    rows = out["rows"]
    assert [r["belt_speed_m_s"] for r in rows] == pytest.approx([0.0, 0.5, 1.0, 1.5])
    for r in rows:
        assert r["feasible"] == (r["belt_speed_m_s"] <= top)
        if r["feasible"]:
            assert r["picks_per_min"] == pytest.approx(60.0 / r["cycle_time_s"], rel=1e-12)
            assert r["pick_window_m"][0] <= r["pick_y_m"] <= r["pick_window_m"][1]
    assert rows[0]["cycle_time_s"] == pytest.approx(plan_cycle(ROBOT, MOTOR, TASK, options=OPT).cycle_time, abs=1e-9)
    lines = table.read_text().splitlines()
    assert lines[0].split(",")[:2] == ["belt_speed_m_s", "feasible"] and len(lines) == 5
    assert lines[-1].split(",")[1] == "0" and lines[-1].split(",")[5] == ""  # no intercept: empty, not zero


@pytest.mark.slow
def test_cli_one_plan_json_and_figure(tmp_path, capsys):
    figure = tmp_path / "one.png"
    argv = ["cycle", "--pick", *map(str, PICK), "--place", *map(str, PLACE), "--points", "60", "--belt-speed", "0.4",
            "--belt-y0", "0.15", "--grip-time", "0.06", "--plot", str(figure), "--json"]
    assert main(argv) == 0
    out = json.loads(capsys.readouterr().out)
    c = out["conveyor"]
    assert c["belt_speed_m_s"] == 0.4 and c["grip_time_s"] == 0.06
    assert c["picks_per_min"] == pytest.approx(60.0 / out["cycle_time_s"], rel=1e-12)
    assert c["pick_window_m"][0] <= c["pick_y_m"] <= c["pick_window_m"][1]
    assert c["max_belt_speed_m_s"] > 0.4 and c["max_belt_speed_bound"] == "window"
    assert out["legs"][0]["name"] == "grip" and out["legs"][0]["duration_s"] == pytest.approx(0.06)
    assert figure.stat().st_size > 10_000


@pytest.mark.parametrize(("extra", "fragment"), [
    (["--belt-speed", "-1"], "--belt-speed must lie in [0, 20] m/s"),
    (["--belt-speed", "inf"], "--belt-speed must lie in [0, 20] m/s"),
    (["--belt-speed", "0.5", "--grip-time", "0"], "--grip-time must lie in [0.001, 1000] s"),
    (["--belt-speed", "1.8", "--belt-y0", "0.15"], "belt speed 1.8 m/s: the motors cannot b"),
    (["--belt-speed-sweep", "1:0.5:4"], "LO < HI"),
    (["--belt-speed-sweep", "0:1:1"], "--belt-speed-sweep N must be"),
    (["--belt-speed-sweep", "0:x:3"], "LO:HI:N"),
    # a negative LO, as one word or two: refused by its range, not by argparse as a missing value
    (["--belt-speed-sweep", "-1:1:3"], "--belt-speed-sweep LO must lie in [0, 20] m/s, got -1 m/s"),
    (["--belt-speed-sweep=-1:1:3"], "--belt-speed-sweep LO must lie in [0, 20] m/s, got -1 m/s"),
    (["--grip-time", "0.1"], "applies only with --belt-speed"),
    (["--belt-speed", "0.5", "--objective", "energy"], "--objective time"),
    (["--belt-speed", "0.5", "--max-jerk", "5000"], "max_jerk cannot be combined with a moving belt"),
])
def test_cli_refuses_bad_conveyor_input(tmp_path, capsys, extra, fragment):
    out = tmp_path / "out.csv"
    argv = ["cycle", "--pick", *map(str, PICK), "--place", *map(str, PLACE), "--points", "60", *extra, "-o", str(out)]
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("delta-pin") and fragment in err
    assert not out.exists() and list(tmp_path.iterdir()) == []
