"""The delta scene in meshcat: closed loops in every drawn frame, the mechanism's parts where the
kinematics put them, the overlays and torque colours, the path, the frames, playback on a clock."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
from viewer_helpers import (
    FPS,
    PARTS,
    VISUALS,
    animation_tracks,
    closure_gaps,
    html_commands,
    sockets,
    static_transforms,
)

from delta_pin import CycleTask, DeltaModel, InvalidParametersError, MotorParams, elbow_positions, leg_axes, plan_cycle
from delta_pin.straight_line import builtin_trajectory, line_trajectory
from delta_pin.viz.html_export import offline_visualizer, write_html
from delta_pin.viz.legend import nice_ceiling, torque_rgb
from delta_pin.viz.mechanism import MechanismStyle, rod_ends
from delta_pin.viz.scene import PATH_NODE, ROOT_NODE, WORKSPACE_NODE, DeltaScene, color_track_name, displayed_frames
from delta_pin.viz.staging import FLOOR_NODE


# ---------------------------------------------------------------------------- helpers
def rotation_from_js_quaternion(xyzw: np.ndarray) -> np.ndarray:
    x, y, z, w = xyzw
    return pin.Quaternion(w, x, y, z).toRotationMatrix()


# ---------------------------------------------------------------------------- scene
def test_displayed_frames_are_the_links_without_mass_carriers(model):
    names = {model.model.frames[i].name for i in displayed_frames(model)}
    assert {"base_link", "platform", "leg1_arm", "leg2_forearm", "leg3_loop_a", "leg3_loop_b"} <= names
    assert not any(n.endswith("_mass") or n.startswith("platform_slide") for n in names)
    assert all(model.model.frames[i].type == pin.FrameType.BODY for i in displayed_frames(model))


# ---------------------------------------------------------------------------- exported animation
def test_exported_animation_keeps_every_loop_closed(model, t3, t3_page):
    path, recording = t3_page
    tracks = animation_tracks(html_commands(path.read_text(encoding="utf-8")))
    # the q sent to meshcat: Pinocchio puts each forearm tip on its socket
    assert closure_gaps(model, recording.q).max() <= 1e-9
    # what the page draws: keyframes at t·fps, so the animation plays in real time
    platform = tracks[f"{VISUALS}/platform_0"]
    times, p = platform["position"]
    assert platform["fps"] == FPS
    assert np.allclose(times / FPS, recording.t, rtol=0, atol=1e-12)
    assert np.allclose(p[0], t3.start, atol=1e-12) and np.allclose(p[-1], t3.end, atol=1e-12)
    want = sockets(model, p)  # (K, leg, 3)
    half = 0.5 * model.params.L2
    for leg in range(3):
        tip_times, tip = tracks[f"{VISUALS}/leg{leg + 1}_loop_a_0"]["position"]
        assert np.array_equal(tip_times, times)
        assert np.abs(tip - want[:, leg]).max() <= 1e-9
        # the drawn forearm rod (a cylinder of length L2 along its local z) ends on the socket
        centre = tracks[f"{VISUALS}/leg{leg + 1}_forearm_0"]["position"][1]
        quats = tracks[f"{VISUALS}/leg{leg + 1}_forearm_0"]["quaternion"][1]
        for k in range(len(times)):
            axis = rotation_from_js_quaternion(quats[k])[:, 2]
            end = min((centre[k] + s * half * axis for s in (1.0, -1.0)),
                      key=lambda e: np.linalg.norm(e - want[k, leg]))
            assert np.linalg.norm(end - want[k, leg]) <= 1e-9


def test_the_forearms_are_two_parallel_rods_whose_ball_joints_meet_the_platform(model, t3_page):
    """The drawn parallelogram: in every keyframe each forearm's two rods run parallel to the centre line
    P_i − E_i, rod_spacing apart along the motor shaft w_i, from ball joints at E_i ± s/2·w_i to ball joints
    at the platform P_i ± s/2·w_i (1e-9 m: the closed-form kinematics close to ~1e-15 m; meshcat stores
    positions as floats of msgpack, doubles)."""
    path, recording = t3_page
    tracks = animation_tracks(html_commands(path.read_text(encoding="utf-8")))
    style = MechanismStyle.for_robot(model.params)
    _, w = leg_axes(model.params)
    theta = recording.q[:, model.leg_q[:, 0]]
    elbows = elbow_positions(model.params, theta)  # (F, leg, 3)
    joints = sockets(model, recording.p)
    for leg in range(3):
        for side in "ab":
            sign = -1.0 if side == "a" else 1.0
            elbow_ball = tracks[f"{PARTS}/ball{leg + 1}{side}_elbow"]["position"][1]
            platform_ball = tracks[f"{PARTS}/ball{leg + 1}{side}_platform"]["position"][1]
            assert np.abs(elbow_ball - (elbows[:, leg] + sign * 0.5 * style.rod_spacing * w[leg])).max() <= 1e-9
            assert np.abs(platform_ball - (joints[:, leg] + sign * 0.5 * style.rod_spacing * w[leg])).max() <= 1e-9
            rod = tracks[f"{PARTS}/rod{leg + 1}{side}"]
            centre, quats = rod["position"][1], rod["quaternion"][1]
            for k in range(len(recording.t)):
                axis = rotation_from_js_quaternion(quats[k])[:, 1]  # a meshcat cylinder runs along its local y
                ends = sorted((centre[k] + f * 0.5 * model.params.L2 * axis for f in (-1.0, 1.0)),
                              key=lambda e: np.linalg.norm(e - elbow_ball[k]))
                assert np.linalg.norm(ends[0] - elbow_ball[k]) <= 1e-9
                assert np.linalg.norm(ends[1] - platform_ball[k]) <= 1e-9
        a = tracks[f"{PARTS}/rod{leg + 1}a"]["position"][1]
        b = tracks[f"{PARTS}/rod{leg + 1}b"]["position"][1]
        np.testing.assert_allclose(b - a, np.broadcast_to(style.rod_spacing * w[leg], a.shape), rtol=0, atol=1e-9)
    np.testing.assert_array_equal(rod_ends(model.params, theta, recording.p, style)[:, 0, 1, 1],
                                  joints[:, 0] + 0.5 * style.rod_spacing * w[0])


def test_torque_colours_animate_the_arms_with_the_motion_torques(model, tmp_path):
    """--torque-colors: each arm's colour keyframes are its motor's torque (Pinocchio, the model's mass
    model, at the frame times) on the diverging scale whose round end the legend states."""
    from delta_pin.dynamics.dispatch import motion_torques

    t1 = builtin_trajectory(1, model.params)
    path = tmp_path / "torques.html"
    recording = write_html(path, model, motion=t1, fps=FPS, play=False, torque_colors=True)
    html = path.read_text(encoding="utf-8")
    commands = html_commands(html)
    np.testing.assert_array_equal(recording.tau, motion_torques(t1, recording.t))
    scale = nice_ceiling(np.abs(recording.tau).max())
    assert np.abs(recording.tau).max() <= scale <= 1.25 * np.abs(recording.tau).max()
    assert f"−{scale:g} … 0 … +{scale:g} N·m" in html
    (anim,) = [c for c in commands if c["type"] == "set_animation"]
    objects = {c["path"]: c["object"] for c in commands if c["type"] == "set_object"}
    for leg in (1, 2, 3):
        mesh_uuid = objects[f"{PARTS}/arm{leg}"]["object"]["uuid"]
        (entry,) = [e for e in anim["animations"] if e["path"] == f"{PARTS}/arm{leg}"]
        (track,) = [t for t in entry["clip"]["tracks"] if t["name"] == color_track_name(mesh_uuid)]
        assert track["type"] == "color"
        colors = np.array([k["value"] for k in track["keys"]])
        np.testing.assert_allclose(colors, torque_rgb(recording.tau[:, leg - 1], scale), rtol=0, atol=1e-12)
    # the colours do change along the motion: trajectory 1 swings the torques through tens of N·m
    assert np.ptp(torque_rgb(recording.tau, scale), axis=0).max() > 0.2


def test_workspace_overlay_draws_the_usable_box_and_cylinder_only_when_asked(model, tmp_path):
    from delta_pin.analysis.inscribed import largest_box, largest_cylinder

    with_overlay, without = tmp_path / "ws.html", tmp_path / "plain.html"
    write_html(with_overlay, model, position=[0.0, 0.0, -0.6], workspace=True)
    write_html(without, model, position=[0.0, 0.0, -0.6])
    on = {c["path"]: c for c in html_commands(with_overlay.read_text(encoding="utf-8")) if c["type"] == "set_object"}
    off = {c["path"] for c in html_commands(without.read_text(encoding="utf-8"))}
    assert not any(p.startswith(f"/meshcat/{WORKSPACE_NODE}") for p in off)
    box, cylinder = largest_box(model.params), largest_cylinder(model.params)
    geometry = on[f"/meshcat/{WORKSPACE_NODE}/box"]["object"]["geometries"][0]
    dims = [geometry["width"], geometry["height"], geometry["depth"]]
    assert dims == pytest.approx([box.width_m, box.width_m, box.height_m])
    material = on[f"/meshcat/{WORKSPACE_NODE}/cylinder"]["object"]["materials"][0]
    assert material["transparent"] and 0.0 < material["opacity"] < 0.5
    html = with_overlay.read_text(encoding="utf-8")
    assert f"usable cylinder ⌀ {cylinder.diameter_m:.3f}" in html and "usable box" in html
    assert '<div id="delta-legend">' not in without.read_text(encoding="utf-8")  # a plain pose: no legend


def test_exported_page_draws_path_start_pose_and_hidden_frames(model, t3, t3_page):
    path, recording = t3_page
    commands = html_commands(path.read_text(encoding="utf-8"))
    assert commands[-1]["type"] == "set_animation"  # after the objects it animates
    assert commands[-1]["options"] == {"play": False, "repetitions": 1}
    objects = {c["path"]: c["object"] for c in commands if c["type"] == "set_object"}
    tube = objects[f"/meshcat/{PATH_NODE}/tube"]
    assert tube["object"]["type"] == "Mesh"  # a tube: WebGL ignores line widths
    assert f"/meshcat/{FLOOR_NODE}" in objects
    transforms = static_transforms(commands)
    # the pose shown before playing is the first frame, closed as well
    assert np.allclose(transforms[f"{VISUALS}/platform_0"][:3, 3], t3.start, atol=1e-12)
    tips = np.array([transforms[f"{VISUALS}/leg{i}_loop_a_0"][:3, 3] for i in (1, 2, 3)])
    assert np.abs(tips - sockets(model, recording.p[:1])[0]).max() <= 1e-9
    props = [(c["path"], c["property"], c["value"]) for c in commands if c["type"] == "set_property"]
    assert (f"/meshcat/{ROOT_NODE}/frames", "visible", False) in props
    # the URDF's centre lines, arms, elbow and tip balls are replaced by the mechanism; base and platform stay
    for leg in (1, 2, 3):
        for link in ("arm", "forearm", "elbow", "loop_a", "mount"):
            assert (f"{VISUALS}/leg{leg}_{link}_0", "visible", False) in props
    assert not any(p[0] in (f"{VISUALS}/base_link_0", f"{VISUALS}/platform_0") for p in props)
    assert ("/Grid", "visible", False) in props
    assert not any(p.startswith(f"/meshcat/{ROOT_NODE}/frames/") for p in objects)


def test_frames_option_draws_a_triad_per_link(model, tmp_path):
    out = tmp_path / "frames.html"
    write_html(out, model, position=[0.1, -0.05, -0.6], frames=True)
    commands = html_commands(out.read_text(encoding="utf-8"))
    assert not any(c["type"] == "set_animation" for c in commands)
    triads = {c["path"].rsplit("/", 1)[1] for c in commands
              if c["type"] == "set_object" and c["path"].startswith(f"/meshcat/{ROOT_NODE}/frames/")}
    assert triads == {model.model.frames[i].name for i in displayed_frames(model)}
    transforms = static_transforms(commands)
    a = transforms[f"/meshcat/{ROOT_NODE}/frames/leg1_loop_a"][:3, 3]
    b = transforms[f"/meshcat/{ROOT_NODE}/frames/leg1_loop_b"][:3, 3]
    assert np.linalg.norm(a - b) <= 1e-9 and np.allclose(b, [0.1 + model.params.RB * leg_axes(model.params)[0][0, 0],
                                                             -0.05 + model.params.RB * leg_axes(model.params)[0][0, 1],
                                                             -0.6])


def test_a_pick_and_place_cycle_animates_with_its_place_pose(model, tmp_path):
    """A Motion other than a line: the default cycle with 1 kg (pick → place → pick). Its place instant,
    where the robot drops the payload, is a keyframe at the place point; every frame keeps the loops closed."""
    pick, place = [-0.1525, 0.0, -0.6], [0.1525, 0.0, -0.6]
    cycle = plan_cycle(model.params, MotorParams.example(), CycleTask(pick, place, payload=1.0))
    path = tmp_path / "cycle.html"
    recording = write_html(path, model, motion=cycle, fps=FPS, play=False)
    t_place = cycle.starts[1]
    assert t_place in recording.t and recording.t[-1] == cycle.duration
    assert np.all(np.diff(recording.t) <= 1.0 / FPS + 1e-12)
    tracks = animation_tracks(html_commands(path.read_text(encoding="utf-8")))
    times, p = tracks[f"{VISUALS}/platform_0"]["position"]
    np.testing.assert_allclose(times / FPS, recording.t, rtol=0, atol=1e-12)
    np.testing.assert_allclose(p[[0, -1]], [pick, pick], rtol=0, atol=1e-12)  # there and back
    np.testing.assert_allclose(p[np.flatnonzero(recording.t == t_place)[0]], place, rtol=0, atol=1e-12)
    np.testing.assert_allclose(p, cycle.evaluate(recording.t).p, rtol=0, atol=1e-12)  # the cycle's own time law
    assert closure_gaps(model, recording.q).max() <= 1e-9
    for leg in range(3):
        tips = tracks[f"{VISUALS}/leg{leg + 1}_loop_a_0"]["position"][1]
        assert np.abs(tips - sockets(model, p)[:, leg]).max() <= 1e-9
    with pytest.raises(InvalidParametersError, match="geometry"):
        write_html(tmp_path / "other.html", DeltaModel(model.params.replace(L1=0.6)), motion=cycle)


def test_fake_clock_playback_waits_for_each_frame(model):
    now = [0.0]
    waits = []

    def sleep(dt):
        waits.append(dt)
        now[0] += dt

    trajectory = line_trajectory(model.params, [0.0, 0.0, -0.5], [0.0, 0.0, -0.7], 0.5, 5.0)
    scene = DeltaScene(model, offline_visualizer())
    recording = scene.play(trajectory, fps=20.0, clock=lambda: now[0], sleep=sleep, speed=2.0)
    assert now[0] == pytest.approx(trajectory.profile.duration / 2.0)
    assert len(waits) == len(recording.t) - 1 and all(w > 0 for w in waits)
    with pytest.raises(InvalidParametersError, match="speed"):
        scene.play(trajectory, speed=0.0)
