"""ROS 2 recordings, written with rosbags and read back by independent readers: MCAP files with ``mcap`` +
``mcap-ros2-support``, SQLite 3 files with Python's ``sqlite3`` and mcap-ros2-support's CDR decoder.

What is checked, and its tolerance:

=====================================================  =========  ==========================================
quantity                                               bound      why
=====================================================  =========  ==========================================
loop closure, positions re-fed to Pinocchio's FK        1e-9 m     the issue's bound; the closed-form
  (the URDF taken from the recording itself)                       kinematics close them to ~1e-15 m
TF chains (/tf_static + /tf) vs Pinocchio's oMf         1e-12 m    two exact compositions of the same
                                                                   joint placements, rounding only
efforts vs ``delta-pin torques`` / ``delta-pin cycle``  exact      same computation on the same samples;
                                                                   %.17g CSV and CDR float64 are lossless
velocities vs central differences of the positions     see test   O(dt²·q⃛) away from the switch times
=====================================================  =========  ==========================================
"""

from __future__ import annotations

import sqlite3
import sys
import xml.etree.ElementTree as ET
from collections import Counter, defaultdict
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
from helpers import REPO_ROOT
from hypothesis import given, settings
from hypothesis import strategies as st
from mcap.reader import make_reader
from mcap_ros2._dynamic import generate_dynamic
from mcap_ros2.decoder import DecoderFactory

from delta_pin import DeltaModel, DeltaParams, InvalidParametersError, MissingDependencyError, urdf_text
from delta_pin.cli import main
from delta_pin.export import recording
from delta_pin.export.recording import (
    LATCHED,
    TOPIC_DESCRIPTION,
    TOPIC_JOINT_STATES,
    TOPIC_PATH,
    TOPIC_TF,
    TOPIC_TF_STATIC,
    TOPIC_TYPES,
    RobotStates,
    states_from_motion,
    write_recording,
)
from delta_pin.export.tf_tree import quaternions_xyzw, rpy_matrix
from delta_pin.straight_line import builtin_trajectory

DT = 1e-3
CLOSURE_BOUND = 1e-9  # m: the bound


# ---------------------------------------------------------------------------- independent readers
def read_mcap(path: Path) -> dict:
    """Topics, types, QoS, message log times and decoded messages of an MCAP file, via the mcap library."""
    out: dict = {"types": {}, "qos": {}, "messages": defaultdict(list), "log_times": defaultdict(list)}
    with path.open("rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        summary = reader.get_summary()
        for channel in summary.channels.values():
            out["types"][channel.topic] = summary.schemas[channel.schema_id].name
            out["qos"][channel.topic] = channel.metadata["offered_qos_profiles"]
            assert channel.message_encoding == "cdr"
        for _, channel, message, decoded in reader.iter_decoded_messages(log_time_order=True):
            out["messages"][channel.topic].append(decoded)
            out["log_times"][channel.topic].append(message.log_time)
    return out


def read_sqlite3(path: Path) -> dict:
    """The same from a rosbag2 SQLite 3 file, via sqlite3 and the message definitions stored in it."""
    out: dict = {"types": {}, "qos": {}, "messages": defaultdict(list), "log_times": defaultdict(list)}
    with sqlite3.connect(f"file:{path}?mode=ro", uri=True) as db:
        definitions = dict(db.execute("SELECT topic_type, encoded_message_definition FROM message_definitions"))
        topics = {}
        for tid, name, kind, fmt, qos in db.execute(
                "SELECT id, name, type, serialization_format, offered_qos_profiles FROM topics"):
            assert fmt == "cdr"
            out["types"][name], out["qos"][name] = kind, qos
            topics[tid] = (name, generate_dynamic(kind, definitions[kind])[kind])
        for tid, stamp, data in db.execute("SELECT topic_id, timestamp, data FROM messages ORDER BY timestamp, id"):
            name, decode = topics[tid]
            out["messages"][name].append(decode(data))
            out["log_times"][name].append(stamp)
    return out


def movable_joints(urdf: str) -> list[str]:
    """The URDF's non-fixed joints, in document order (read here with ElementTree, not the package's parser)."""
    return [j.get("name") for j in ET.fromstring(urdf).findall("joint") if j.get("type") != "fixed"]


def stamp_ns(header) -> int:
    return header.stamp.sec * 1_000_000_000 + header.stamp.nanosec


def transform_matrix(t) -> np.ndarray:
    q = t.transform.rotation
    m = np.eye(4)
    m[:3, :3] = pin.Quaternion(q.w, q.x, q.y, q.z).toRotationMatrix()
    m[:3, 3] = [t.transform.translation.x, t.transform.translation.y, t.transform.translation.z]
    return m


def world_poses(static: list, dynamic: list) -> dict[str, np.ndarray]:
    """Every frame's pose in base_link, chaining the TF edges (child → parent) of one instant."""
    edges = {t.child_frame_id: (t.header.frame_id, transform_matrix(t)) for t in [*static, *dynamic]}
    poses = {"base_link": np.eye(4)}

    def pose(frame: str) -> np.ndarray:
        if frame not in poses:
            parent, m = edges[frame]
            poses[frame] = pose(parent) @ m
        return poses[frame]

    for frame in edges:
        pose(frame)
    return poses


# ---------------------------------------------------------------------------- fixtures
@pytest.fixture(scope="module")
def t3_files(tmp_path_factory) -> dict[str, Path]:
    """Thesis trajectory 3 recorded by the command line in both formats, and its torques CSV."""
    root = tmp_path_factory.mktemp("record")
    files = {"mcap": root / "t3.mcap", "sqlite3": root / "t3.db3", "csv": root / "t3.csv"}
    for fmt in ("mcap", "sqlite3"):
        assert main(["record", "--trajectory", "3", "--mass-model", "distributed", "--dt", str(DT), "-o",
                     str(files[fmt]), "--format", fmt]) == 0
    assert main(["torques", "--trajectory", "3", "--methods", "pinocchio", "--mass-model", "distributed", "--dt",
                 str(DT), "-o", str(files["csv"])]) == 0
    return files


@pytest.fixture(scope="module", params=["mcap", "sqlite3"])
def t3(request, t3_files) -> dict:
    read = read_mcap if request.param == "mcap" else read_sqlite3
    return read(t3_files[request.param])


# ---------------------------------------------------------------------------- what a recording holds
@pytest.mark.xdist_group("recording-t3")  # one worker records trajectory 3 for them all
def test_topics_types_counts_and_qos(t3):
    traj = builtin_trajectory(3, DeltaParams(), dt=DT)
    assert t3["types"] == TOPIC_TYPES
    counts = Counter({topic: len(msgs) for topic, msgs in t3["messages"].items()})
    assert counts == {TOPIC_JOINT_STATES: len(traj), TOPIC_TF: len(traj), TOPIC_TF_STATIC: 1,
                      TOPIC_DESCRIPTION: 1, TOPIC_PATH: 1}
    for topic, qos in t3["qos"].items():
        assert ("durability: transient_local" in qos) == (topic in LATCHED), (topic, qos)
        assert "reliability: reliable" in qos


@pytest.mark.xdist_group("recording-t3")  # one worker records trajectory 3 for them all
def test_time_stamps_follow_the_trajectory_grid(t3):
    traj = builtin_trajectory(3, DeltaParams(), dt=DT)
    for topic in (TOPIC_JOINT_STATES, TOPIC_TF):
        log = np.array(t3["log_times"][topic])
        headers = np.array([stamp_ns(m.header if topic == TOPIC_JOINT_STATES else m.transforms[0].header)
                            for m in t3["messages"][topic]])
        assert np.array_equal(log, headers)
        assert np.array_equal(log, np.rint(traj.t * 1e9).astype(np.int64))
    # the one-off topics come first: a reader meets the description before the states
    for topic in LATCHED:
        assert t3["log_times"][topic] == [0]


@pytest.mark.xdist_group("recording-t3")  # one worker records trajectory 3 for them all
def test_robot_description_is_the_urdf(t3):
    (description,) = t3["messages"][TOPIC_DESCRIPTION]
    assert description.data == urdf_text(DeltaParams(), "distributed")


@pytest.mark.xdist_group("recording-t3")  # one worker records trajectory 3 for them all
def test_every_joint_state_closes_the_loops_in_pinocchio(t3):
    """Positions of every message, re-fed to Pinocchio's forward kinematics of the recording's own URDF."""
    urdf = t3["messages"][TOPIC_DESCRIPTION][0].data
    model = pin.buildModelFromXML(urdf)
    data = model.createData()
    names = movable_joints(urdf)
    index = [model.idx_qs[model.getJointId(n)] for n in names]
    frames = [(model.getFrameId(f"leg{i}_loop_a"), model.getFrameId(f"leg{i}_loop_b")) for i in (1, 2, 3)]
    worst = 0.0
    for msg in t3["messages"][TOPIC_JOINT_STATES]:
        assert list(msg.name) == names
        q = np.zeros(model.nq)
        q[index] = msg.position
        pin.framesForwardKinematics(model, data, q)
        gaps = [np.linalg.norm(data.oMf[a].translation - data.oMf[b].translation) for a, b in frames]
        worst = max(worst, *gaps)
    assert worst <= CLOSURE_BOUND, worst
    # the positions are not trivially closed: zero passive angles would open every loop by decimetres
    q = np.zeros(model.nq)
    q[index[:6]] = t3["messages"][TOPIC_JOINT_STATES][0].position[:6]
    pin.framesForwardKinematics(model, data, q)
    assert np.linalg.norm(data.oMf[frames[1][0]].translation - data.oMf[frames[1][1]].translation) > 0.1


@pytest.mark.xdist_group("recording-t3")  # one worker records trajectory 3 for them all
def test_efforts_are_the_torques_of_delta_pin_torques(t3, t3_files):
    csv = np.loadtxt(t3_files["csv"], delimiter=",", skiprows=1)
    header = t3_files["csv"].read_text(encoding="utf-8").splitlines()[0].split(",")
    expected = csv[:, [header.index(f"pinocchio_tau{k}_Nm") for k in (1, 2, 3)]]
    messages = t3["messages"][TOPIC_JOINT_STATES]
    names = list(messages[0].name)
    motors = [names.index(f"leg{i}_motor") for i in (1, 2, 3)]
    effort = np.array([m.effort for m in messages])
    assert np.array_equal(effort[:, motors], expected)  # same computation, lossless formats: exact
    assert np.abs(expected).max() > 10.0  # trajectory 3 loads the motors: the comparison is not of zeros
    others = [k for k in range(len(names)) if k not in motors]
    assert np.all(effort[:, others] == 0.0)  # no actuator acts on a passive joint or a platform slide
    positions = np.array([m.position for m in messages])
    motor_angles = csv[:, [header.index(f"motor{k}_rad") for k in (1, 2, 3)]]
    platform = csv[:, [header.index(f"{a}_m") for a in "xyz"]]
    np.testing.assert_array_equal(positions[:, motors], motor_angles)
    np.testing.assert_array_equal(positions[:, [names.index(f"platform_{a}") for a in "xyz"]], platform)


@pytest.mark.xdist_group("recording-t3")  # one worker records trajectory 3 for them all
def test_velocities_are_the_derivatives_of_the_positions(t3):
    """Central differences of the recorded positions against the recorded velocities, away from the LSPB
    switches (the acceleration jumps there). The difference error is dt²/6·|q⃛|: bound it by the recorded
    accelerations' own variation, measured from the velocities (|Δv̇|/dt ≈ |q⃛|)."""
    messages = t3["messages"][TOPIC_JOINT_STATES]
    q = np.array([m.position for m in messages])
    v = np.array([m.velocity for m in messages])
    traj = builtin_trajectory(3, DeltaParams(), dt=DT)
    near_switch = np.min(np.abs(traj.t[:, None] - traj.profile.switch_times[None, :]), axis=1) <= 2.5 * DT
    inner = np.flatnonzero(~near_switch[1:-1]) + 1
    central = (q[inner + 1] - q[inner - 1]) / (2 * DT)
    jerk = np.abs(np.diff(v, 2, axis=0)).max(axis=0) / DT**2  # |q⃛| per joint, from the velocities
    bound = DT**2 / 6.0 * jerk * 2.0 + 1e-12  # ×2: the jerk estimate is itself a difference
    assert np.all(np.abs(central - v[inner]) <= bound), (np.abs(central - v[inner]).max(axis=0), bound)
    assert np.abs(v).max() > 1.0  # the motion moves


@pytest.mark.xdist_group("recording-t3")  # one worker records trajectory 3 for them all
def test_tf_draws_the_robot_pinocchio_computes_and_closes_its_loops(t3):
    """/tf_static + /tf chained from base_link give every link where Pinocchio's FK puts it (the TF a
    robot_state_publisher would publish), and the forearm tips meet their sockets in TF too."""
    urdf = t3["messages"][TOPIC_DESCRIPTION][0].data
    model = pin.buildModelFromXML(urdf)
    data = model.createData()
    (static,) = t3["messages"][TOPIC_TF_STATIC]
    static_children = {t.child_frame_id for t in static.transforms}
    assert {f"leg{i}_loop_{s}" for i in (1, 2, 3) for s in "ab"} <= static_children  # the closure frames
    links = [f.name for f in model.frames if f.type == pin.FrameType.BODY]
    for k in (0, len(t3["messages"][TOPIC_TF]) // 2, -1):
        joints, tf = t3["messages"][TOPIC_JOINT_STATES][k], t3["messages"][TOPIC_TF][k]
        assert {t.child_frame_id for t in tf.transforms}.isdisjoint(static_children)
        poses = world_poses(static.transforms, tf.transforms)
        assert set(links) <= set(poses)
        q = np.zeros(model.nq)
        q[[model.idx_qs[model.getJointId(n)] for n in joints.name]] = joints.position
        pin.framesForwardKinematics(model, data, q)
        for name in links:
            want = data.oMf[model.getFrameId(name, pin.FrameType.BODY)].homogeneous
            assert np.abs(poses[name] - want).max() <= 1e-12, name
        for i in (1, 2, 3):
            gap = np.linalg.norm(poses[f"leg{i}_loop_a"][:3, 3] - poses[f"leg{i}_loop_b"][:3, 3])
            assert gap <= CLOSURE_BOUND


@pytest.mark.xdist_group("recording-t3")  # one worker records trajectory 3 for them all
def test_path_marker_is_the_platform_path(t3):
    (marker,) = t3["messages"][TOPIC_PATH]
    assert marker.type == 4 and marker.action == 0 and marker.header.frame_id == "base_link"  # LINE_STRIP, ADD
    assert marker.scale.x > 0.0 and marker.color.a == 1.0
    traj = builtin_trajectory(3, DeltaParams(), dt=DT)
    points = np.array([[p.x, p.y, p.z] for p in marker.points])
    np.testing.assert_array_equal(points, traj.p)


@pytest.mark.xdist_group("recording-t3")  # one worker records trajectory 3 for them all
def test_both_formats_hold_the_same_messages(t3_files):
    a, b = read_mcap(t3_files["mcap"]), read_sqlite3(t3_files["sqlite3"])
    for topic in TOPIC_TYPES:
        assert a["log_times"][topic] == b["log_times"][topic]
    for ma, mb in zip(a["messages"][TOPIC_JOINT_STATES], b["messages"][TOPIC_JOINT_STATES], strict=True):
        assert list(ma.position) == list(mb.position) and list(ma.effort) == list(mb.effort)


# ---------------------------------------------------------------------------- a cycle
@pytest.mark.slow
def test_a_cycle_recording_has_the_cycle_commands_torques(tmp_path):
    """``record --cycle`` with the options of ``delta-pin cycle`` records the cycle CSV's samples and torques."""
    options = ["--pick", "-0.1525", "0", "-0.6", "--place", "0.1525", "0", "-0.6", "--payload", "1", "--points", "300"]
    assert main(["record", "--cycle", *options, "-o", str(tmp_path / "c.mcap")]) == 0
    assert main(["cycle", *options, "-o", str(tmp_path / "c.csv"), "--json"]) == 0
    csv = np.loadtxt(tmp_path / "c.csv", delimiter=",", skiprows=1)
    header = (tmp_path / "c.csv").read_text(encoding="utf-8").splitlines()[0].split(",")
    bag = read_mcap(tmp_path / "c.mcap")
    messages = bag["messages"][TOPIC_JOINT_STATES]
    names = list(messages[0].name)
    motors = [names.index(f"leg{i}_motor") for i in (1, 2, 3)]
    effort = np.array([m.effort for m in messages])[:, motors]
    np.testing.assert_array_equal(effort, csv[:, [header.index(f"tau{k}_Nm") for k in (1, 2, 3)]])
    np.testing.assert_array_equal(np.array(bag["log_times"][TOPIC_JOINT_STATES]),
                                  np.rint(csv[:, 0] * 1e9).astype(np.int64))
    positions = np.array([m.position for m in messages])
    platform = positions[:, [names.index(f"platform_{a}") for a in "xyz"]]
    np.testing.assert_allclose(platform, csv[:, 1:4], rtol=0, atol=1e-12)  # the cycle's time law, evaluated twice
    np.testing.assert_allclose(platform[[0, -1]], [[-0.1525, 0.0, -0.6]] * 2, rtol=0, atol=1e-12)
    model = DeltaModel()
    q = np.zeros((len(messages), model.nq))
    q[:, [model.model.idx_qs[model.model.getJointId(n)] for n in names]] = positions
    assert max(np.abs(model.constraint_residual(qk)).max() for qk in q[::25]) <= CLOSURE_BOUND


def test_a_closed_loop_recording_is_the_plant_of_delta_pin_control(tmp_path):
    """``record --control`` records what ``delta-pin control`` logs for the same options: one sample per tick,
    the plant's platform (MuJoCo's, the loops closed about it in closed form), the applied torques as efforts.

    The platform and the efforts are the same run's numbers (CSV %.17g and CDR float64: exact). The motor
    angles are the closed-form IK of MuJoCo's platform, so they differ from the encoder's reading of MuJoCo's
    own motor joints by one count (2.0e-7 rad at 20 bits and 30:1) plus the soft closures' stretch: bound
    1e-6 rad (measured 2.0e-7 at the default 1e-4 s step), far below the tracking error (≈ 3e-4 rad).
    """
    loop = ["--trajectory", "1", "--timestep", "1e-3", "--hold", "0.05", "--plant-mass-model", "adams",
            "--payload-error", "0.5", "--friction", "0.5", "2"]
    assert main(["record", *loop, "--control", "computed-torque", "-o", str(tmp_path / "r.mcap")]) == 0
    assert main(["control", *loop, "--controller", "computed-torque", "-o", str(tmp_path / "c.csv")]) == 0
    header = (tmp_path / "c.csv").read_text(encoding="utf-8").splitlines()[0].split(",")
    csv = np.loadtxt(tmp_path / "c.csv", delimiter=",", skiprows=1)
    bag = read_mcap(tmp_path / "r.mcap")
    messages = bag["messages"][TOPIC_JOINT_STATES]
    assert len(messages) == len(csv) > 400  # one per controller tick: 1 kHz over the trajectory and the hold
    np.testing.assert_array_equal(np.array(bag["log_times"][TOPIC_JOINT_STATES]), np.rint(csv[:, 0] * 1e9))
    names = list(messages[0].name)
    positions = np.array([m.position for m in messages])
    effort = np.array([m.effort for m in messages])
    np.testing.assert_array_equal(effort[:, [names.index(f"leg{i}_motor") for i in (1, 2, 3)]],
                                  csv[:, [header.index(f"tau{k}_Nm") for k in (1, 2, 3)]])
    np.testing.assert_array_equal(positions[:, [names.index(f"platform_{a}") for a in "xyz"]],
                                  csv[:, [header.index(f"{a}_m") for a in "xyz"]])
    motors = positions[:, [names.index(f"leg{i}_motor") for i in (1, 2, 3)]]
    encoder = csv[:, [header.index(f"motor{k}_rad") for k in (1, 2, 3)]]
    assert np.abs(motors - encoder).max() <= 1e-6
    # the plant is not the reference: the recording shows the tracking error (≥ 10 µm somewhere)
    reference = csv[:, [header.index(f"{a}_ref_m") for a in "xyz"]]
    assert np.linalg.norm(positions[:, [names.index(f"platform_{a}") for a in "xyz"]] - reference, axis=1).max() > 1e-5
    model = DeltaModel()
    q = np.zeros((len(messages), model.nq))
    q[:, [model.model.idx_qs[model.model.getJointId(n)] for n in names]] = positions
    assert max(np.abs(model.constraint_residual(qk)).max() for qk in q[::25]) <= CLOSURE_BOUND


@pytest.mark.parametrize(("argv", "words"), [
    (["--trajectory", "1", "--rate", "500"], "--rate applies only with --control"),
    (["--trajectory", "1", "--control", "pd", "--dt", "0.01"], "--dt does not apply with --control"),
    (["--trajectory", "1", "--control", "pid"], "invalid choice: 'pid'"),
    (["--trajectory", "1", "--control", "pd", "--rate-fraction", "0.5"], "--rate-fraction applies only"),
    (["--trajectory", "1", "--control", "pd", "--bandwidth", "600"], "below half the controller rate"),
    (["--trajectory", "1", "--control", "pd", "--friction", "-1", "0"], "--friction VISCOUS must lie in [0"),
    (["--trajectory", "1", "--control", "pd", "--timestep", "1e-9"], "the budget"),
])
def test_closed_loop_recording_bad_input(tmp_path, capsys, argv, words):
    out = tmp_path / "x.mcap"
    assert main(["record", *argv, "-o", str(out)]) == 2
    err = capsys.readouterr().err
    assert words in err and err.count("\n") == 1, err
    assert not out.exists()


# ---------------------------------------------------------------------------- the library API
def test_states_round_trip_through_generalized_coordinates():
    params = DeltaParams()
    traj = builtin_trajectory(1, params, dt=5e-3)
    model = DeltaModel(params)
    tau = np.arange(3 * len(traj), dtype=float).reshape(-1, 3)
    states = RobotStates.from_joint_motion(traj.t, traj.joints, tau)
    q, v = states.generalized(model)
    again = RobotStates.from_generalized(model, traj.t, q, v, tau)  # what a simulation would hand over
    for name in ("t", "p", "v", "q", "qd", "tau"):
        np.testing.assert_array_equal(getattr(again, name), getattr(states, name))
    np.testing.assert_array_equal(states_from_motion(traj, traj.t, tau).q, states.q)


def test_bag_directory_output(tmp_path):
    traj = builtin_trajectory(5, DeltaParams(), dt=0.05)
    states = RobotStates.from_joint_motion(traj.t, traj.joints, np.zeros((len(traj), 3)))
    info = write_recording(tmp_path / "bag", states, storage="sqlite3", start_time=12.5)
    assert info.path.is_dir() and (info.path / "metadata.yaml").is_file()
    (db,) = info.path.glob("*.db3")
    read = read_sqlite3(db)
    assert read["log_times"][TOPIC_JOINT_STATES][0] == 12_500_000_000 == info.start_ns
    with pytest.raises(InvalidParametersError, match="exists"):
        write_recording(tmp_path / "bag", states)


@pytest.mark.parametrize(("kwargs", "match"), [
    ({"storage": "bag"}, "unknown recording format"),
    ({"storage": "sqlite3"}, "does not match the file suffix"),
    ({"start_time": -1.0}, "start_time"),
    ({"start_time": float("nan")}, "start_time"),
    ({"mass_model": "heavy"}, "mass model"),
])
def test_bad_recording_arguments_raise_and_write_nothing(tmp_path, kwargs, match):
    traj = builtin_trajectory(5, DeltaParams(), dt=0.05)
    states = RobotStates.from_joint_motion(traj.t, traj.joints, np.zeros((len(traj), 3)))
    with pytest.raises(InvalidParametersError, match=match):
        write_recording(tmp_path / "x.mcap", states, **kwargs)
    assert list(tmp_path.iterdir()) == []


def test_malformed_states_are_refused():
    traj = builtin_trajectory(5, DeltaParams(), dt=0.05)
    j, n = traj.joints, len(traj)
    ok = {"t": traj.t, "p": j.p, "v": j.v, "q": j.q, "qd": j.qd, "tau": np.zeros((n, 3))}
    for change, match in ((("t", traj.t[::-1]), "strictly increasing"), (("t", traj.t - 1.0), "≥ 0"),
                          (("tau", np.zeros((n, 2))), "shape"), (("p", np.full((n, 3), np.nan)), "finite"),
                          (("q", j.q[:-1]), "shape"), (("t", "soon"), "array of numbers")):
        with pytest.raises(InvalidParametersError, match=match):
            RobotStates(**{**ok, change[0]: change[1]})
    with pytest.raises(InvalidParametersError, match=r"lie in \[0"):
        states_from_motion(traj, [0.0, traj.duration + 1.0], np.zeros((2, 3)))
    close = RobotStates(**{**ok, "t": np.arange(n) * 1e-10})
    with pytest.raises(InvalidParametersError, match="1 ns apart"):
        write_recording("never.mcap", close)


def test_a_failed_write_leaves_no_file(tmp_path, monkeypatch):
    traj = builtin_trajectory(5, DeltaParams(), dt=0.05)
    states = RobotStates.from_joint_motion(traj.t, traj.joints, np.zeros((len(traj), 3)))
    target = tmp_path / "x.mcap"
    real = recording._write_bag

    def failing(rosbags, bag, fmt, messages):
        real(rosbags, bag, fmt, messages)  # a complete file in the scratch directory …
        raise OSError(28, "No space left on device")  # … then the disk fills up

    monkeypatch.setattr(recording, "_write_bag", failing)
    with pytest.raises(OSError):
        write_recording(target, states)
    assert list(tmp_path.iterdir()) == []  # neither the file nor the scratch directory


def test_without_rosbags_the_error_says_what_to_install(tmp_path, monkeypatch, capsys):
    monkeypatch.setitem(sys.modules, "rosbags", None)  # import rosbags now fails
    monkeypatch.setitem(sys.modules, "rosbags.rosbag2", None)
    traj = builtin_trajectory(5, DeltaParams(), dt=0.05)
    states = RobotStates.from_joint_motion(traj.t, traj.joints, np.zeros((len(traj), 3)))
    with pytest.raises(MissingDependencyError, match=r"pip install \"delta_pin\[ros\]\"") as err:
        write_recording(tmp_path / "x.mcap", states)
    assert err.value.package == "rosbags"
    assert main(["record", "--trajectory", "5", "-o", str(tmp_path / "y.mcap")]) == 2
    _, stderr = capsys.readouterr()
    assert stderr.count("\n") == 1 and "delta_pin[ros]" in stderr
    assert list(tmp_path.iterdir()) == []


# ---------------------------------------------------------------------------- command line
@pytest.mark.parametrize(("argv", "words"), [
    (["--trajectory", "3", "--format", "bag"], "invalid choice: 'bag'"),
    (["--trajectory", "3", "--format", "mcap", "-o", "{d}/x.db3"], "does not match"),
    (["--trajectory", "9"], "trajectory"),
    (["--pick", "0", "0", "-0.6"], "--pick needs --cycle"),
    (["--trajectory", "3", "-o", "{d}/r13.txt"], "needs the extension .mcap or .db3, or none for a bag directory"),
    (["--cycle", "--trajectory", "3", "--pick", "0", "0", "-0.6", "--place", "0.1", "0", "-0.6"], "not both"),
    ([], "give --trajectory N"),
    (["--trajectory", "3", "--dt", "0"], "--dt must be"),
    (["--trajectory", "3", "--start-time", "-2"], "--start-time must lie in [0"),
    (["--trajectory", "3", "-o", "{d}/missing/x.mcap"], "no such directory"),
])
def test_cli_errors_are_one_line_and_leave_no_file(tmp_path, capsys, argv, words):
    argv = [a.format(d=tmp_path) for a in argv]
    if "-o" not in argv:
        argv += ["-o", str(tmp_path / "x.mcap")]
    code = main(["record", *argv])
    out, err = capsys.readouterr()
    assert code == 2 and out == "" and err.count("\n") == 1 and "Traceback" not in err
    assert words in err, err
    assert list(tmp_path.iterdir()) == []


# ---------------------------------------------------------------------------- the TF helpers
@settings(max_examples=200, deadline=None)
@given(st.tuples(*[st.floats(-np.pi, np.pi)] * 3))
def test_rpy_and_quaternions_agree_with_pinocchio(rpy):
    rpy = np.array(rpy)
    rotation = rpy_matrix(rpy)
    np.testing.assert_allclose(rotation, pin.rpy.rpyToMatrix(*rpy), rtol=0, atol=1e-14)
    x, y, z, w = quaternions_xyzw(rotation[None])[0]
    back = pin.Quaternion(w, x, y, z).toRotationMatrix()
    np.testing.assert_allclose(back, rotation, rtol=0, atol=1e-14)
    assert w >= 0.0 and abs(np.linalg.norm([x, y, z, w]) - 1.0) <= 1e-15


@pytest.mark.readme
def test_the_docs_ros_example_runs(tmp_path, monkeypatch):
    """The Python example of docs/guide/ros2.md runs as printed and writes a recording of trajectory 3."""
    import re

    text = (REPO_ROOT / "docs" / "guide" / "ros2.md").read_text(encoding="utf-8")
    code = re.search(r"```python\n(.+?)\n```", text, re.S).group(1)
    monkeypatch.chdir(tmp_path)
    exec(compile(code, "docs/guide/ros2.md", "exec"), {})
    read = read_mcap(tmp_path / "t3.mcap")
    assert len(read["messages"][TOPIC_JOINT_STATES]) == len(builtin_trajectory(3))


def test_a_written_recording_is_said_in_one_line(tmp_path, capsys):
    """Success prints one line: the file, its storage and the samples and time span it holds (read back)."""
    out = tmp_path / "r.mcap"
    assert main(["record", "--trajectory", "3", "--dt", "0.01", "-o", str(out)]) == 0
    stdout, err = capsys.readouterr()
    messages = read_mcap(out)["messages"][TOPIC_JOINT_STATES]
    assert err == "" and stdout.count("\n") == 1
    assert stdout.startswith(f"wrote {out}: a rosbag2 recording (mcap) of {len(messages)} samples over ")
