"""Package errors: the exception classes, their data, and no builtin exception for a bad user input.

The library's public callables (``delta_pin.__all__`` and the subpackages' main functions) are fed
malformed inputs — wrong shapes, ragged nestings, NaN and ±inf, wrong types (strings, ``None``,
mappings, bools, complex numbers where numbers go), empty arrays, values outside the domain — and
must raise a :class:`~delta_pin.errors.DeltaPinError` of the expected subclass: never a builtin
``ValueError``/``TypeError``/``IndexError``/``KeyError``/…, never a silent NaN result. First as a
table of (callable, bad argument, expected subclass), then with hypothesis building random
malformed arrays for the array arguments.

What is not fuzzed, and why:

* arguments typed as package objects (``DeltaParams``, ``DeltaModel``, ``JointMotion``,
  ``Trajectory``, ``MotorParams``, ``Limits``): they are built and validated by their own
  constructors (fuzzed here); passing, say, a string as the robot is a programming error mypy
  reports, not a user value;
* the result dataclasses of ``__all__`` (``Cycle``, ``Replay``, ``JointMotion``, ``Trajectory``,
  ``WorkspaceResult``, ``UsableBox``, ``UsableCylinder``, ``ClosedLoopForces``, ``PlanarPath``): the
  library builds them; users read them;
* an empty (0, 3) batch for the kinematics and ``in_effective_workspace``: a legitimate input,
  mapped to an empty result (the workspace analysis relies on it), so those rows are dropped.

The checks are exception classes, message fragments (the offending parameter must be named) and
the errors' attributes against independently computed values; those few numerical comparisons state
their tolerance and its reason where they are made.
"""

from __future__ import annotations

import math
import sys
import types
from functools import cache
from pathlib import Path

import numpy as np
import pytest
from conftest import THESIS
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

import delta_pin
from delta_pin import (
    ConvergenceError,
    ConveyorTask,
    DeltaModel,
    DeltaParams,
    DeltaPinError,
    DeltaScene,
    DurationTable,
    InfeasibleError,
    InvalidParametersError,
    JerkLaw,
    Line,
    LSPBProfile,
    MeshcatServer,
    MissingDependencyError,
    UnreachableError,
    analyze_workspace,
    belt_speed_sweep,
    build_tables,
    builtin_trajectory,
    corner_path,
    elbow_positions,
    forward_kinematics,
    in_effective_workspace,
    inverse_dynamics,
    inverse_kinematics,
    jacobians,
    jerk_limited_time,
    joint_motion,
    line_sweep,
    line_trajectory,
    max_belt_speed,
    mjcf_text,
    motor_angle_grid,
    motor_velocity,
    pareto_front,
    passive_angles,
    payload_sweep,
    pick_place_path,
    plan_conveyor,
    plan_cycle,
    pulse_schedule,
    replay,
    sample_line,
    simulate_line,
    sustained_rate,
    thermal_state,
    thesis_adams,
    thesis_ros,
    thesis_trajectory,
    torques,
    urdf_text,
    winding_temperatures,
    write_html,
)
from delta_pin.cli import main
from delta_pin.cycle.coefficients import path_dynamics
from delta_pin.cycle.task import CycleTask, SolverOptions
from delta_pin.cycle.timing import margin_check
from delta_pin.cycle.timing.constraints import Limits
from delta_pin.cycle.timing.energy import check_kappa
from delta_pin.cycle.timing.margin_check import midpoint_usage
from delta_pin.cycle.timing.phase_plane import minimum_time, time_optimal
from delta_pin.errors import as_count, as_float_array, as_real, check_batch
from delta_pin.export.recording import RobotStates, states_from_motion, write_recording
from delta_pin.export.ros2 import write_package
from delta_pin.motor import MotorParams
from delta_pin.sim import mujoco_engine, stability
from delta_pin.viz import html_export

MOTOR = MotorParams.example()
ROBOT = MOTOR.apply_to(THESIS)
FRICTIONAL = ROBOT.replace(viscous_friction=(0.5, 0.5, 0.5), coulomb_friction=(2.0, 2.0, 2.0))
LIMITS = Limits.from_motor(MOTOR)
PICK, PLACE = [-0.1525, 0.0, -0.6], [0.1525, 0.0, -0.6]
P0 = [0.0, 0.0, -0.6]
THETA0 = inverse_kinematics(THESIS, P0)
UNREACHABLE = [0.0, 0.0, -2.0]
TASK = CycleTask(PICK, PLACE)
OPT200 = SolverOptions(n_points=200)  # a coarse grid: the rows test input checks, not timing


# ---------------------------------------------------------------------------- shared objects (built once)
@cache
def model() -> DeltaModel:
    return DeltaModel(THESIS)


@cache
def motion():
    """A two-sample joint motion (so a (3, 3) force has the wrong number of samples)."""
    return joint_motion(THESIS, [P0, [0.1, 0.0, -0.6]], [[0.2, 0.0, 0.0]] * 2, [[0.0, 0.0, 1.0]] * 2)


@cache
def trajectory():
    return builtin_trajectory(1)


@cache
def ph_path():
    return pick_place_path(PICK, PLACE)


@cache
def bang_bang():
    """A minimum-time leg on a coarse grid (the rate-limited rows check inputs before any solve)."""
    return time_optimal(ROBOT, ph_path(), LIMITS, 60)


def rated(**rate_limits):
    """The rate-limited timing of :func:`bang_bang`'s leg (its grid, limits and warm start)."""
    leg = bang_bang()
    return jerk_limited_time(leg.dyn, leg.limits, bang_bang=leg, **rate_limits)


@cache
def cycle():
    return plan_cycle(THESIS, MOTOR, CycleTask(PICK, PLACE), options=SolverOptions(n_points=200))


@cache
def small_workspace():
    return analyze_workspace(THESIS.replace(theta1_step_deg=30.0), cell_m=0.1)


_SCRATCH: list[Path] = []


@pytest.fixture(autouse=True, scope="module")
def _scratch_dir(tmp_path_factory):
    _SCRATCH.append(tmp_path_factory.mktemp("errors"))


def scratch() -> Path:
    """A directory for the files a call would write (it must fail before writing them)."""
    return _SCRATCH[-1]


@cache
def excitation():
    return delta_pin.FourierExcitation.from_free(THESIS, 1.0, delta_pin.inverse_kinematics(THESIS, P0),
                                                 np.full((3, 2), 0.05))


def generalized():
    m = model()
    q, v, a = m.to_generalized(motion())
    return m, q, v, a


def states_arrays() -> dict:
    j = trajectory().joints
    return {"t": trajectory().t, "p": j.p, "v": j.v, "q": j.q, "qd": j.qd, "tau": np.zeros((len(j), 3))}


@cache
def states() -> RobotStates:
    return RobotStates(**states_arrays())


def id_call(**overrides):
    """``inverse_dynamics`` of the thesis robot's closed loops with one of q, v, a replaced."""
    m, q, v, a = generalized()
    args = dict(q=q, v=v, a=a) | overrides
    return inverse_dynamics(m.model, m.data, m.constraint_models, m.constraint_datas, m.actuated_v,
                            args["q"], args["v"], args["a"])


# ---------------------------------------------------------------------------- bad values
NOT_NUMBERS = {"str": "abc", "numeric str": "1.0", "None": None, "dict": {"x": 1.0}, "bool": True, "list": [1.0],
               "complex": 1j, "array": np.array([1.0, 2.0])}
NOT_NUMBERS_OPTIONAL = {k: v for k, v in NOT_NUMBERS.items() if k != "None"}  # None means "not given" there
NON_FINITE = {"nan": math.nan, "inf": math.inf}
NOT_NAMES = {"unknown": "foo", "None": None, "int": 3, "dict": {}, "list": ["lumped"],
             "array": np.array(["lumped", "adams"])}
NOT_COUNTS = {"str": "10", "None": None, "fraction": 10.5, "whole float": 10.0, "bool": True, "list": [10]}
NOT_POINTS = {"(2,)": [0.0, 0.0], "(3, 2)": np.zeros((3, 2)), "(4,)": [0.0, 0.0, 0.0, 0.0],
              "ragged": [[0.0, 0.0, -0.6], [0.0, 0.0]], "(2, 3, 3)": np.zeros((2, 3, 3)), "scalar": 0.5,
              "empty (0,)": [], "str": "abc", "numeric strs": ["0", "0", "-0.6"], "None": None, "dict": {"x": 0.0},
              "bools": [True, False, True], "complex": [1j, 0.0, -0.6], "None inside": [0.0, None, -0.6]}
NON_FINITE_POINTS = {"nan": [math.nan, 0.0, -0.6], "inf": [0.0, math.inf, -0.6], "-inf in a batch":
                     [P0, [0.0, -math.inf, -0.6]]}
NOT_SINGLE_POINTS = NOT_POINTS | {"batch (2, 3)": [P0, P0], "empty (0, 3)": np.zeros((0, 3))}
NOT_POINTS_OPTIONAL = {k: v for k, v in NOT_POINTS.items() if k != "None"}  # None: the default (zero, no force)


def with_(base: dict, **extra) -> dict:
    return base | {k.replace("_", " "): v for k, v in extra.items()}


# (name, callable of the bad value, bad values, expected class, message fragments: one must appear, or None)
IPE, UE = InvalidParametersError, UnreachableError
GROUPS = [
    # the design study (issue: dimensional optimization)
    ("DesignSpace bounds", lambda x: delta_pin.DesignSpace.create(["L1"], {"L1": x}),
     {"LO = HI": (0.5, 0.5), "LO < 0": (-1.0, 1.0), "LO > HI": (0.9, 0.3), "NaN": (float("nan"), 1.0)}, IPE,
     ("L1",)),
    ("DesignProblem diameter", lambda x: delta_pin.DesignProblem(diameter=x),
     {"zero": 0.0, "negative": -1.0, "NaN": float("nan"), "text": "1"}, IPE, ("diameter",)),
    ("evaluate_design values", lambda x: delta_pin.evaluate_design(delta_pin.DesignProblem(), x),
     {"out of bounds": {"L1": 5.0, "L2": 0.9, "RA": 0.2, "gear_ratio": 30.0}, "missing": {"L1": 0.5},
      "unknown": {"L9": 0.5}}, IPE, ("",)),
    # -- kinematics: malformed arrays are invalid input; a NaN or inf has no configuration (UnreachableError)
    ("inverse_kinematics p", lambda x: inverse_kinematics(THESIS, x), NOT_POINTS, IPE, ("platform position",)),
    ("inverse_kinematics p", lambda x: inverse_kinematics(THESIS, x), NON_FINITE_POINTS, UE, ("non-finite",)),
    ("inverse_kinematics times", lambda x: inverse_kinematics(THESIS, UNREACHABLE, times=x),
     {"str": "abc", "dict": {}, "wrong length": [0.0, 1.0], "bools": [True]}, IPE, ("times",)),
    ("forward_kinematics theta", lambda x: forward_kinematics(THESIS, x), NOT_POINTS, IPE, ("motor angles",)),
    ("forward_kinematics theta", lambda x: forward_kinematics(THESIS, x), NON_FINITE_POINTS, UE, ("non-finite",)),
    ("elbow_positions theta", lambda x: elbow_positions(THESIS, x), NOT_POINTS, IPE, ("theta",)),
    ("passive_angles p", lambda x: passive_angles(THESIS, x, THETA0), NOT_POINTS, IPE, ("platform position",)),
    ("passive_angles theta", lambda x: passive_angles(THESIS, P0, x),
     with_(NOT_POINTS, two_samples_for_one=[THETA0, THETA0], no_sample_for_one=np.zeros((0, 3))), IPE,
     ("motor angles",)),
    ("jacobians p", lambda x: jacobians(THESIS, x, THETA0), NOT_POINTS, IPE, ("platform position",)),
    ("motor_velocity v", lambda x: motor_velocity(THESIS, P0, THETA0, x), NOT_POINTS, IPE, ("platform velocity",)),
    ("motor_velocity p", lambda x: motor_velocity(THESIS, x, THETA0, [0.1, 0.0, 0.0]),
     with_(NOT_POINTS, no_sample_for_one=np.zeros((0, 3))), IPE, ("platform position",)),
    ("joint_motion p", lambda x: joint_motion(THESIS, x), NOT_POINTS, IPE, ("platform position",)),
    ("joint_motion p", lambda x: joint_motion(THESIS, x), NON_FINITE_POINTS, UE, ("non-finite",)),
    ("joint_motion v", lambda x: joint_motion(THESIS, P0, v=x),
     with_(NOT_POINTS_OPTIONAL, two_samples_for_one=[P0, P0]), IPE, ("platform velocity",)),
    ("joint_motion a", lambda x: joint_motion(THESIS, P0, a=x), NOT_POINTS_OPTIONAL, IPE, ("platform acceleration",)),
    ("joint_motion v", lambda x: joint_motion(THESIS, P0, v=x), {k: NON_FINITE_POINTS[k] for k in ("nan", "inf")},
     UE, ("non-finite",)),
    ("in_effective_workspace points", lambda x: in_effective_workspace(THESIS, x), NOT_POINTS | NON_FINITE_POINTS,
     IPE, ("points",)),
    # -- trajectories
    ("line_trajectory start", lambda x: line_trajectory(THESIS, x, [0.1, 0.0, -0.6], 1.0, 1.0),
     NOT_SINGLE_POINTS | NON_FINITE_POINTS, IPE, ("start",)),
    ("line_trajectory vmax", lambda x: line_trajectory(THESIS, P0, [0.1, 0.0, -0.6], x, 1.0),
     NOT_NUMBERS | NON_FINITE | {"zero": 0.0, "negative": -1.0}, IPE, ("vmax",)),
    ("line_trajectory amax", lambda x: line_trajectory(THESIS, P0, [0.1, 0.0, -0.6], 1.0, x),
     NOT_NUMBERS | NON_FINITE | {"zero": 0.0}, IPE, ("amax",)),
    ("line_trajectory dt", lambda x: line_trajectory(THESIS, P0, [0.1, 0.0, -0.6], 1.0, 1.0, dt=x),
     NOT_NUMBERS_OPTIONAL | NON_FINITE | {"zero": 0.0}, IPE, ("dt",)),
    ("line_trajectory grid", lambda x: line_trajectory(THESIS, P0, [0.1, 0.0, -0.6], 1.0, 1.0, grid=x),
     NOT_NAMES, IPE, ("grid",)),
    ("line_trajectory pas1", lambda x: line_trajectory(THESIS, P0, [0.1, 0.0, -0.6], 1.0, 1.0, grid="thesis",
                                                       pas1=x), with_(NOT_COUNTS, zero=0), IPE, ("pas1",)),
    ("LSPBProfile vmax", lambda x: LSPBProfile(0.1, x, 1.0), NOT_NUMBERS | NON_FINITE, IPE, ("vmax",)),
    ("sample_line t", lambda x: sample_line(THESIS, trajectory().start, trajectory().end, trajectory().profile, x),
     {"(3, 2)": np.zeros((3, 2)), "ragged": [[0.0], [0.0, 0.1]], "str": "abc", "None": None, "dict": {},
      "empty": [], "bools": [True, False], "nan": [0.0, math.nan], "outside": [-1.0]}, IPE, None),
    ("builtin_trajectory number", lambda x: builtin_trajectory(x),
     {"str": "1", "None": None, "float": 1.0, "bool": True, "nine": 9, "zero": 0, "list": [1], "dict": {}}, IPE,
     ("trajectory",)),
    ("builtin_trajectory dt", lambda x: builtin_trajectory(1, dt=x), NOT_NUMBERS_OPTIONAL | NON_FINITE, IPE, ("dt",)),
    ("thesis_adams number", thesis_adams, {"bool": True, "str": "1", "float": 1.0, "array": np.array([1, 2])}, IPE,
     ("trajectory",)),
    ("thesis_ros number", thesis_ros, {"bool": True, "nine": 9, "dict": {}}, IPE, ("trajectory",)),
    ("thesis_trajectory number", thesis_trajectory, {"dict": {}, "list": [1], "array": np.array([1])}, IPE,
     ("trajectory",)),
    # -- parameters
    ("DeltaParams L1", lambda x: DeltaParams(L1=x), NOT_NUMBERS | NON_FINITE | {"negative": -0.1}, IPE, ("l1",)),
    ("DeltaParams.replace L1", lambda x: THESIS.replace(L1=x), NOT_NUMBERS | NON_FINITE, IPE, ("l1",)),
    ("DeltaParams motor_azimuths", lambda x: DeltaParams(motor_azimuths=x),
     {"scalar": 0.5, "two": (1.0, 2.0), "str": "abc", "None": None, "str inside": (1.0, 2.0, "c"),
      "array": np.array([0.5, 2.5, 4.5]), "coincident": (0.0, 0.0, 2.0)}, IPE, ("motor",)),
    ("DeltaParams.with_assignments", THESIS.with_assignments,
     {"no value": ["L1"], "not a number": ["L1=abc"], "no name": ["=1"], "unknown": ["nope=1"]}, IPE, None),
    ("DeltaParams.from_dict", DeltaParams.from_dict,
     {"numeric str": {"L1": "0.5"}, "None": {"L1": None}, "bool": {"mp": True}, "unknown": {"L7": 1.0}}, IPE, None),
    # per-leg geometry and friction (issue 17)
    ("DeltaParams.with_legs LegGeometry", THESIS.with_legs,
     {"two legs": THESIS.legs[:2], "str": "abc", "None": None, "not legs": [1.0, 2.0, 3.0],
      "NaN L1": (delta_pin.LegGeometry(math.nan, 0.88, 0.21, 0.05, 2.6), *THESIS.legs[1:]),
      "L2 too short to close": (delta_pin.LegGeometry(0.1, 0.1, 0.6, 0.05, 2.6), *THESIS.legs[1:]),
      "coinciding azimuths": (*THESIS.legs[:2], delta_pin.LegGeometry(0.62, 0.88, 0.21, 0.05, THESIS.legs[1].azimuth)),
      "bool offset": (delta_pin.LegGeometry(0.62, 0.88, 0.21, 0.05, 2.6, True), *THESIS.legs[1:])}, IPE,
     ("leg", "azimuth")),
    ("DeltaParams.from_dict legs", lambda x: DeltaParams.from_dict({"legs": x}),
     {"not a table": [1.0], "two values": {"L1": [0.62, 0.62]}, "unknown key": {"L3": [0.6, 0.6, 0.6]},
      "str": {"RA": "abc"}, "inf": {"RB": [0.05, math.inf, 0.05]}, "bool": {"L2": [True, 0.88, 0.88]},
      "twice": {"azimuth": [0, 2, 4], "azimuth_deg": [0, 120, 240]}, "negative RB": {"RB": [0.05, -0.01, 0.05]},
      "factor 2": {"L1": [0.62, 0.2, 0.62]}}, IPE, ("legs", "leg")),
    ("DeltaParams.from_dict legs and field", lambda x: DeltaParams.from_dict({"legs": {"L1": x}, "dL1": [0, 0, 0]}),
     {"both": [0.62, 0.62, 0.62]}, IPE, ("dL1",)),
    ("DeltaParams.arm_angles", THESIS.arm_angles, {"(2,)": [0.0, 0.0], "str": "abc", "nan": [math.nan, 0.0, 0.0],
                                                   "None": None}, IPE, ("theta",)),
    ("DeltaParams.encoder_angles", THESIS.encoder_angles, {"(4,)": [0.0] * 4, "inf": [math.inf, 0.0, 0.0]}, IPE,
     ("theta",)),
    ("friction_torques theta_dot", lambda x: delta_pin.friction_torques(THESIS, x),
     {"(2,)": [0.0, 0.0], "scalar": 1.0, "str": "abc", "nan": [math.nan, 0.0, 0.0], "None": None}, IPE,
     ("theta_dot",)),
    ("MotorParams.replace peak_torque", lambda x: MOTOR.replace(peak_torque=x),
     NOT_NUMBERS | NON_FINITE | {"negative": -1.0}, IPE, ("peak_torque",)),
    ("MotorParams peak_torque", lambda x: MotorParams(x, 1.0, 1.0, 1.0), NOT_NUMBERS | NON_FINITE, IPE,
     ("peak_torque",)),
    # -- descriptions and models
    ("urdf_text mass_model", lambda x: urdf_text(THESIS, x), NOT_NAMES, IPE, ("mass model",)),
    ("mjcf_text mass_model", lambda x: mjcf_text(THESIS, x), NOT_NAMES, IPE, ("mass model",)),
    ("mjcf_text timestep", lambda x: mjcf_text(THESIS, timestep=x), NOT_NUMBERS | NON_FINITE | {"zero": 0.0}, IPE,
     ("timestep",)),
    ("DeltaModel mass_model", lambda x: DeltaModel(THESIS, x), NOT_NAMES, IPE, ("mass model",)),
    # -- inverse dynamics
    ("torques method", lambda x: torques(THESIS, motion(), x), NOT_NAMES, IPE, ("method",)),
    ("torques mass_model", lambda x: torques(THESIS, motion(), "pinocchio", x), NOT_NAMES, IPE, ("mass model",)),
    ("torques solver", lambda x: torques(THESIS, motion(), solver=x), NOT_NAMES, IPE, ("solver",)),
    ("torques f_ext", lambda x: torques(THESIS, motion(), f_ext=x),
     with_(NOT_POINTS_OPTIONAL | NON_FINITE_POINTS, three_samples_for_two=np.zeros((3, 3)), empty=np.zeros((0, 3))),
     IPE,
     ("f_ext",)),
    ("torques f_ext Method A", lambda x: torques(THESIS, motion(), "lagrange", f_ext=x),
     {"nan": [math.nan, 0.0, 0.0], "(2,)": [1.0, 0.0], "str": "abc"}, IPE, ("f_ext",)),
    ("torques f_ext Method B", lambda x: torques(THESIS, motion(), "virtual_work", f_ext=x),
     {"inf": [0.0, 0.0, math.inf], "(4,)": [1.0, 0.0, 0.0, 0.0]}, IPE, ("f_ext",)),
    ("torques Method A mass model", lambda x: torques(THESIS, motion(), "lagrange", x),
     {"distributed": "distributed", "adams": "adams"}, IPE, ("lumped",)),
    ("torques num_threads", lambda x: torques(THESIS, motion(), num_threads=x), with_(NOT_COUNTS, zero=0), IPE,
     ("num_threads",)),
    ("inverse_dynamics q", lambda x: id_call(q=x),
     {"(3, 3)": np.zeros((3, 3)), "str": "abc", "None": None, "nan": np.full((2, 12), math.nan),
      "one sample for two": np.zeros((1, 12))}, IPE, None),
    ("inverse_dynamics v", lambda x: id_call(v=x), {"ragged": [[0.0] * 12, [0.0]], "bools": np.ones((2, 12), bool)},
     IPE, None),
    # -- workspace
    ("analyze_workspace cell_m", lambda x: analyze_workspace(THESIS.replace(theta1_step_deg=30.0), cell_m=x),
     NOT_NUMBERS | NON_FINITE | {"zero": 0.0, "negative": -0.02}, IPE, ("cell_m",)),
    ("motor_angle_grid step", lambda x: motor_angle_grid(THESIS.replace(theta1_step_deg=x)), {"7°": 7.0}, IPE,
     ("whole number",)),
    ("WorkspaceResult.violates name", lambda x: small_workspace().violates(x), {"unknown": "foo", "None": None,
                                                                                 "int": 1}, IPE, ("constraint",)),
    # -- cycles: paths, motors, limits, timing, plans
    ("pick_place_path pick", lambda x: pick_place_path(x, PLACE), NOT_SINGLE_POINTS | NON_FINITE_POINTS, IPE,
     ("pick",)),
    ("pick_place_path height", lambda x: pick_place_path(PICK, PLACE, x),
     NOT_NUMBERS | NON_FINITE | {"zero": 0.0, "negative": -0.01}, IPE, ("height",)),
    ("pick_place_path fillet_width", lambda x: pick_place_path(PICK, PLACE, fillet_width=x),
     NOT_NUMBERS_OPTIONAL | {"nan": math.nan, "zero": 0.0, "too wide": 1.0}, IPE, ("fillet width",)),
    ("corner_path place", lambda x: corner_path(PICK, x), NOT_SINGLE_POINTS | NON_FINITE_POINTS, IPE, ("place",)),
    ("corner_path height", lambda x: corner_path(PICK, PLACE, x), NOT_NUMBERS | NON_FINITE, IPE, ("height",)),
    ("Limits torque", lambda x: Limits(x), NOT_POINTS | NON_FINITE_POINTS | {"zero": [0.0, 1.0, 1.0]}, IPE,
     ("torque",)),
    ("Limits margin", lambda x: Limits((1.0, 1.0, 1.0), margin=x), NOT_NUMBERS | {"nan": math.nan, "half": 0.5},
     IPE, ("margin",)),
    ("Limits.from_motor max_speed", lambda x: Limits.from_motor(MOTOR, max_speed=x),
     NOT_NUMBERS_OPTIONAL | NON_FINITE | {"zero": 0.0}, IPE, ("max_speed",)),
    ("check_kappa", check_kappa, NOT_NUMBERS | {"nan": math.nan, "above 1": 1.5}, IPE, ("kappa",)),
    ("path_dynamics grid", lambda x: path_dynamics(ROBOT, ph_path(), x),
     with_(NOT_COUNTS, two=2, nan_inside=[0.0, math.nan, ph_path().length], ragged=[[0.0], [0.0, 1.0]],
           strs=["0", "0.1", "0.2"]), IPE, ("grid",)),
    ("time_optimal n_points", lambda x: time_optimal(ROBOT, ph_path(), LIMITS, x), with_(NOT_COUNTS, two=2), IPE,
     ("n_points",)),
    ("PathDynamics.friction x", lambda x: path_dynamics(FRICTIONAL, ph_path(), 5).friction(x),
     {"str": "abc", "None": None, "nan": math.nan, "negative": -1.0, "(4,)": [1.0] * 4, "inf": [math.inf] * 5,
      "ragged": [[1.0], [1.0, 2.0]]}, IPE, ("x",)),
    ("CycleTask pick", lambda x: plan_cycle(THESIS, MOTOR, CycleTask(x, PLACE), options=OPT200),
     NOT_SINGLE_POINTS | NON_FINITE_POINTS, IPE, ("pick",)),
    ("CycleTask height", lambda x: plan_cycle(THESIS, MOTOR, CycleTask(PICK, PLACE, x), options=OPT200),
     NOT_NUMBERS | NON_FINITE, IPE, ("height",)),
    ("CycleTask payload", lambda x: plan_cycle(THESIS, MOTOR, CycleTask(PICK, PLACE, payload=x), options=OPT200),
     NOT_NUMBERS | NON_FINITE | {"negative": -1.0}, IPE, ("payload",)),
    ("plan_cycle kappa", lambda x: plan_cycle(THESIS, MOTOR, TASK, objective="kappa", kappa=x, options=OPT200),
     NOT_NUMBERS | {"nan": math.nan, "above 1": 1.5}, IPE, ("kappa",)),
    ("plan_cycle cycle_time", lambda x: plan_cycle(THESIS, MOTOR, TASK, objective="energy", cycle_time=x,
                                                   options=OPT200), NOT_NUMBERS_OPTIONAL | NON_FINITE | {"zero": 0.0},
     IPE, ("cycle time",)),
    ("CycleTask max_speed", lambda x: plan_cycle(THESIS, MOTOR, CycleTask(PICK, PLACE, max_speed=x), options=OPT200),
     NOT_NUMBERS_OPTIONAL | {"nan": math.nan, "zero": 0.0}, IPE, ("max_speed",)),
    ("CycleTask max_accel", lambda x: plan_cycle(THESIS, MOTOR, CycleTask(PICK, PLACE, max_accel=x), options=OPT200),
     NOT_NUMBERS_OPTIONAL | {"inf": math.inf}, IPE, ("max_accel",)),
    ("CycleTask max_grip_force", lambda x: CycleTask(PICK, PLACE, payload=1.0, max_grip_force=x),
     NOT_NUMBERS_OPTIONAL | {"nan": math.nan, "zero": 0.0, "negative": -5.0}, IPE, ("max_grip_force",)),
    ("CycleTask max_grip_force without payload", lambda x: CycleTask(PICK, PLACE, max_grip_force=x),
     {"50 N": 50.0}, IPE, ("payload",)),
    ("CycleTask max_payload_accel", lambda x: CycleTask(PICK, PLACE, payload=1.0, max_payload_accel=x),
     NOT_NUMBERS_OPTIONAL | {"inf": math.inf, "zero": 0.0}, IPE, ("max_payload_accel",)),
    ("CycleTask max_jerk", lambda x: CycleTask(PICK, PLACE, max_jerk=x),
     NOT_NUMBERS_OPTIONAL | NON_FINITE | {"zero": 0.0, "negative": -1.0}, IPE, ("max_jerk",)),
    ("CycleTask max_torque_rate", lambda x: CycleTask(PICK, PLACE, max_torque_rate=x),
     NOT_NUMBERS_OPTIONAL | NON_FINITE | {"zero": 0.0, "negative": -1.0}, IPE, ("max_torque_rate",)),
    ("jerk_limited_time max_jerk", lambda x: rated(max_jerk=x),
     NOT_NUMBERS_OPTIONAL | NON_FINITE | {"zero": 0.0, "negative": -1.0}, IPE, ("max_jerk",)),
    ("jerk_limited_time max_torque_rate", lambda x: rated(max_torque_rate=x),
     NOT_NUMBERS_OPTIONAL | NON_FINITE | {"zero": 0.0}, IPE, ("max_torque_rate",)),
    ("JerkLaw durations", lambda x: JerkLaw([0.0, 0.1, 0.2], [0.0, 1.0, 0.0], [0.0, 0.0, 0.0], x),
     {"negative": [0.1, -0.1], "zero": [0.1, 0.0], "nan": [0.1, math.nan], "(3,)": [0.1, 0.1, 0.1]}, IPE,
     ("law",)),
    ("jerk_limited_time too tight", lambda x: rated(max_jerk=x),
     {"1e-6 m/s³": 1e-6}, InfeasibleError, ("max_jerk", "too tight to finish")),
    ("plan_cycle max_grip_force below the weight", lambda x: plan_cycle(
        THESIS, MOTOR, CycleTask(PICK, PLACE, payload=1.0, max_grip_force=x), options=OPT200),
     {"5 N": 5.0, "the weight": 9.81}, InfeasibleError, ("grip force", "9.81")),
    ("plan_cycle max_grip_force with energy", lambda x: plan_cycle(
        THESIS, MOTOR, CycleTask(PICK, PLACE, payload=1.0, max_grip_force=50.0), objective=x, options=OPT200),
     {"energy": "energy"}, IPE, ("minimum-time objective only",)),
    ("MotorParams torque_speed", lambda x: MOTOR.replace(torque_speed=x),
     {"str": "abc", "one row": [[0.0, 7.16]], "rising": [[0.0, 7.16], [100.0, 8.0], [523.6, 1.0]],
      "ragged": [[0.0, 7.16], [100.0]], "nan": [[0.0, 7.16], [math.nan, 1.0]], "dict": {"a": 1}},
     IPE, ("torque_speed",)),
    ("SolverOptions n_points", lambda x: plan_cycle(THESIS, MOTOR, TASK, options=SolverOptions(n_points=x)),
     with_(NOT_COUNTS, two=2), IPE, ("n_points",)),
    ("SolverOptions n_energy", lambda x: plan_cycle(THESIS, MOTOR, TASK, objective="energy",
                                                 options=SolverOptions(n_points=200, n_energy=x)),
     with_(NOT_COUNTS, two=2), IPE, ("n_energy",)),
    ("SolverOptions margin", lambda x: plan_cycle(THESIS, MOTOR, TASK, options=SolverOptions(n_points=200, margin=x)),
     NOT_NUMBERS | {"nan": math.nan, "half": 0.5}, IPE, ("margin",)),
    ("plan_cycle objective", lambda x: plan_cycle(THESIS, MOTOR, TASK, objective=x), NOT_NAMES, IPE,
     ("objective",)),
    ("CycleTask path", lambda x: plan_cycle(THESIS, MOTOR, CycleTask(PICK, PLACE, path_kind=x)), NOT_NAMES, IPE,
     ("path",)),
    ("SolverOptions mass_model",
     lambda x: plan_cycle(THESIS, MOTOR, TASK, options=SolverOptions(n_points=200, mass_model=x)),
     NOT_NAMES, IPE, ("mass model",)),
    ("CycleTask fillet_width",
     lambda x: plan_cycle(THESIS, MOTOR, CycleTask(PICK, PLACE, fillet_width=x), options=OPT200),
     NOT_NUMBERS_OPTIONAL, IPE, ("fillet width",)),
    ("pareto_front kappas", lambda x: pareto_front(THESIS, MOTOR, TASK, kappas=x, options=OPT200),
     {"str": "abc", "None": None, "scalar": 0.5, "empty": [], "(3, 2)": np.zeros((3, 2)), "ragged": [[1.0], []],
      "dict": {"k": 1.0}, "nan": [1.0, math.nan], "above 1": [1.5], "complex": [1j]}, IPE, ("kappa",)),
    ("Cycle.sample dt", lambda x: cycle().sample(x), NOT_NUMBERS | NON_FINITE | {"zero": 0.0}, IPE, ("dt",)),
    ("TimeLaw.at t", lambda x: cycle().legs[0].law.at(x),
     {"str": "abc", "None": None, "nan": [math.nan], "2-D": [[0.0, 0.1]], "outside": [-1.0]}, IPE, ("t",)),
    ("TimeLaw.at side", lambda x: cycle().legs[0].law.at([0.0], x), NOT_NAMES, IPE, ("side",)),
    ("pulse_schedule steps_per_rev", lambda x: pulse_schedule(cycle(), x),
     with_(NOT_COUNTS, zero=0, negative=-200, huge=10**7), IPE, ("steps_per_rev",)),
    ("pulse_schedule microsteps", lambda x: pulse_schedule(cycle(), 200, x),
     with_(NOT_COUNTS, zero=0, three=3, twelve=12, above_256=512), IPE, ("microsteps",)),
    ("pulse_schedule gear_ratio", lambda x: pulse_schedule(cycle(), gear_ratio=x),
     NOT_NUMBERS_OPTIONAL | NON_FINITE | {"zero": 0.0, "negative": -10.0}, IPE, ("gear_ratio",)),
    ("pulse_schedule max_pulse_rate_hz", lambda x: pulse_schedule(cycle(), max_pulse_rate_hz=x),
     NOT_NUMBERS_OPTIONAL | NON_FINITE | {"zero": 0.0, "negative": -1e3}, IPE, ("max_pulse_rate_hz",)),
    ("pulse_schedule rate above the limit", lambda x: pulse_schedule(cycle(), 200, 256, max_pulse_rate_hz=x),
     {"1 kHz": 1e3, "200 kHz": 200e3}, InfeasibleError, ("kHz",)),
    # -- the sustained rate
    ("sustained_rate dwell", lambda x: sustained_rate(THESIS, MOTOR, TASK, dwell=x, options=OPT200),
     NOT_NUMBERS | NON_FINITE | {"negative": -0.1}, IPE, ("dwell",)),
    ("sustained_rate task", lambda x: sustained_rate(THESIS, MOTOR, x), {"None": None, "str": "abc", "dict": {}},
     IPE, ("task",)),
    ("payload_sweep payloads", lambda x: payload_sweep(THESIS, MOTOR, TASK, x, options=OPT200),
     {"str": "abc", "None": None, "scalar": 1.0, "empty": [], "nan": [math.nan], "negative": [-1.0],
      "(2, 2)": np.zeros((2, 2)), "dict": {"m": 1.0}}, IPE, ("payloads",)),
    ("thermal_state cycle", lambda x: thermal_state(x), {"None": None, "str": "abc", "task": TASK}, IPE, ("Cycle",)),
    # -- the picking line
    ("Line.from_dict", lambda x: Line.from_dict(x),
     {"None": None, "str": "abc", "unknown section": {"foo": {}}, "bad speed": {"belt": {"speed": -1.0}},
      "speed str": {"belt": {"speed": "fast"}}}, IPE, None),
    ("DurationTable ret", lambda x: DurationTable([0.0, 0.1], [0.0, 0.1], x, np.ones((2, 2)), 0.5, (0.0, 0.1)),
     {"str": "abc", "None": None, "nan": [[math.nan, 1.0], [1.0, 1.0]], "zero": np.zeros((2, 2)),
      "(1, 1)": [[1.0]]}, IPE, ("table", "ret")),
    ("build_tables line", lambda x: build_tables(x), {"None": None, "str": "abc", "task": TASK}, IPE, ("Line",)),
    ("simulate_line line", lambda x: simulate_line(x, ()), {"None": None, "str": "abc"}, IPE, ("Line",)),
    ("simulate_line tables", lambda x: simulate_line(Line(), x),
     {"None": None, "str": "abc", "numbers": [1.0, 2.0, 3.0], "too few": (DurationTable.constant(0.2, 0.2, 0.5,
                                                                                               (0.0, 0.1)),)},
     IPE, ("tables", "table")),
    ("line_sweep rates", lambda x: line_sweep(Line(), (), rates=x),
     {"str": "abc", "None inside": [None], "empty": [], "zero": [0.0], "nan": [math.nan], "(2, 2)": np.ones((2, 2))},
     IPE, ("rates",)),
    ("line_sweep robots", lambda x: line_sweep(Line(), (), robots=x),
     {"fraction": [1.5], "zero": [0], "too many": [4], "str": ["1"]}, IPE, ("robots",)),
    ("winding_temperatures start", lambda x: winding_temperatures(Line(), None, (), start=x),  # type: ignore[arg-type]
     {"None": None, "str": "warm", "int": 1}, IPE, ("start",)),
    ("winding_temperatures run", lambda x: winding_temperatures(Line(), x, ()),
     {"None": None, "str": "abc", "line": Line()}, IPE, ("result", "LineResult")),
    ("winding_temperatures line", lambda x: winding_temperatures(x, None, ()), {"None": None, "str": "abc"}, IPE,
     ("Line",)),
    # -- conveyor tracking
    ("ConveyorTask belt_speed", lambda x: ConveyorTask(TASK, x), NOT_NUMBERS | NON_FINITE | {"negative": -0.5,
                                                                                            "absurd": 1e3},
     IPE, ("belt_speed",)),
    ("ConveyorTask grip_time", lambda x: ConveyorTask(TASK, 0.5, x), NOT_NUMBERS | NON_FINITE | {"zero": 0.0,
                                                                                                "negative": -0.1},
     IPE, ("grip_time",)),
    ("ConveyorTask belt_y0", lambda x: ConveyorTask(TASK, 0.5, belt_y0=x), NOT_NUMBERS_OPTIONAL | NON_FINITE, IPE,
     ("belt_y0",)),
    ("ConveyorTask place_belt_speed", lambda x: ConveyorTask(TASK, 0.5, place_belt_speed=x),
     NOT_NUMBERS | NON_FINITE | {"negative": -0.5}, IPE, ("place_belt_speed",)),
    ("ConveyorTask task", lambda x: ConveyorTask(x, 0.5), {"None": None, "str": "abc", "tuple": (PICK, PLACE)}, IPE,
     ("task",)),
    ("plan_conveyor task", lambda x: plan_conveyor(THESIS, MOTOR, x), {"a CycleTask": TASK, "None": None}, IPE,
     ("ConveyorTask",)),
    ("plan_conveyor belt speed without an intercept",
     lambda x: plan_conveyor(THESIS, MOTOR, ConveyorTask(TASK, x), options=OPT200), {"3 m/s": 3.0}, InfeasibleError,
     ("belt speed 3 m/s", "highest belt speed")),
    ("plan_conveyor belt_y0 upstream", lambda x: plan_conveyor(THESIS, MOTOR, ConveyorTask(TASK, 0.5, belt_y0=x),
                                                               options=OPT200), {"-0.39 m": -0.39}, IPE, ("belt_y0",)),
    ("max_belt_speed belt_y0 unreachable", lambda x: max_belt_speed(THESIS, MOTOR, ConveyorTask(TASK, 0.5, belt_y0=x),
                                                                    OPT200), {"1 m": 1.0}, UnreachableError,
     ("belt line",)),
    ("belt_speed_sweep speeds", lambda x: belt_speed_sweep(THESIS, MOTOR, ConveyorTask(TASK, 0.0), x, options=OPT200),
     {"one": [0.5], "None": None, "str": "abc", "nan": [0.0, math.nan], "negative": [-1.0, 0.5], "2-D": [[0.0, 1.0]],
      "scalar": 0.5}, IPE, ("speeds",)),
    # -- forward simulation and stability
    ("replay max_step", lambda x: replay(THESIS, trajectory(), max_step=x), NOT_NUMBERS | NON_FINITE | {"zero": 0.0},
     IPE, ("max_step",)),
    ("replay armature", lambda x: replay(THESIS, trajectory(), max_step=0.05, armature=x),
     NOT_NUMBERS_OPTIONAL | {"nan": math.nan, "negative": -1.0}, IPE, ("armature",)),
    ("replay baumgarte", lambda x: replay(THESIS, trajectory(), max_step=0.05, baumgarte=x),
     {"three": [1.0, 2.0, 3.0], "str": "ab", "None": None, "nan": [math.nan, 1.0], "negative": [-1.0, 1.0],
      "ragged": [[1.0], [1.0, 2.0]], "bools": [True, True]}, IPE, ("baumgarte",)),
    ("replay mass_model", lambda x: replay(THESIS, trajectory(), x), NOT_NAMES, IPE, ("mass model",)),
    ("linearize_at_rest point", lambda x: stability.linearize_at_rest(THESIS, "lumped", x),
     NOT_SINGLE_POINTS | NON_FINITE_POINTS, IPE, ("point",)),
    ("linearize_at_rest step", lambda x: stability.linearize_at_rest(THESIS, "lumped", P0, step=x),
     NOT_NUMBERS | NON_FINITE | {"zero": 0.0}, IPE, ("step",)),
    ("fitted_growth_rate t", lambda x: stability.fitted_growth_rate(x, np.ones(3)),
     {"None": None, "str": "abc", "empty": [], "other length": [0.0, 1.0], "nan": [0.0, math.nan, 2.0]}, IPE, None),
    # -- MuJoCo (the input checks run before MuJoCo is needed, except for the mass model: see the test)
    ("mujoco replay timestep", lambda x: mujoco_engine.replay(THESIS, trajectory(), timestep=x),
     NOT_NUMBERS | NON_FINITE | {"zero": 0.0}, IPE, ("timestep",)),
    ("mujoco replay pd", lambda x: mujoco_engine.replay(THESIS, trajectory(), timestep=1e-3, pd=x),
     {"scalar": 1.0, "three": [1.0, 2.0, 3.0], "str": "ab", "nan": [math.nan, 1.0], "negative": [-1.0, 1.0],
      "ragged": [[1.0], [1.0, 2.0]], "dict": {"Kp": 1.0, "Kd": 1.0}}, IPE, ("pd",)),
    ("mujoco replay feed", lambda x: mujoco_engine.replay(THESIS, trajectory(), timestep=1e-3, feed=x),
     {"(3, 3)": np.zeros((3, 3)), "ragged": [[0.0, 0.0, 0.0], [0.0]], "str": "abc"}, IPE, ("feed",)),
    # -- viewer (fails before a file is written or a server started)
    ("write_html position", lambda x: write_html(scratch() / "x.html", model(), position=x),
     {k: NOT_SINGLE_POINTS[k] for k in ("(2,)", "ragged", "str", "dict", "batch (2, 3)", "empty (0, 3)", "bools")}
     | NON_FINITE_POINTS, IPE, ("position",)),
    ("write_html fps", lambda x: write_html(scratch() / "x.html", model(), trajectory=trajectory(), fps=x),
     NOT_NUMBERS | NON_FINITE | {"zero": 0.0}, IPE, ("fps", "frame rate")),
    ("DeltaScene axis_length", lambda x: DeltaScene(model(), html_export.offline_visualizer(), frames=True,
                                                    axis_length=x),
     NOT_NUMBERS_OPTIONAL | {"nan": math.nan, "zero": 0.0}, IPE, ("axis_length",)),
    ("MeshcatServer timeout", lambda x: MeshcatServer(timeout=x), NOT_NUMBERS | NON_FINITE | {"zero": 0.0}, IPE,
     ("timeout",)),
    ("scene_html viewer", lambda x: html_export.scene_html(x), {"live-like": types.SimpleNamespace(window=object())},
     IPE, ("offline_visualizer",)),
    # -- ROS 2 export (fails before a file or directory is written)
    ("RobotStates tau", lambda x: RobotStates(**{**states_arrays(), "tau": x}),
     NOT_POINTS | {"nan": np.full((len(trajectory()), 3), math.nan)}, IPE, ("tau",)),
    ("states_from_motion t", lambda x: states_from_motion(trajectory(), x, np.zeros((2, 3))),
     {"str": "abc", "None": None, "dict": {"t": 1.0}, "nan": [math.nan, 0.1], "late": [0.0, 1e3],
      "decreasing": [0.2, 0.1], "bools": [True, False]}, IPE, ("t must", "sample times")),
    ("write_recording storage", lambda x: write_recording(scratch() / "x", states(), storage=x),
     {k: v for k, v in NOT_NAMES.items() if k != "None"}, IPE, ("format",)),
    ("write_recording start_time", lambda x: write_recording(scratch() / "x.mcap", states(), start_time=x),
     NOT_NUMBERS | NON_FINITE | {"negative": -1.0}, IPE, ("start_time",)),
    ("write_package name", lambda x: write_package(scratch() / "pkg", name=x),
     {k: v for k, v in NOT_NAMES.items() if k != "unknown"} | {"upper case": "Delta", "dash": "delta-x"}, IPE,
     ("package name",)),
    ("write_package mass_model", lambda x: write_package(scratch() / "pkg", mass_model=x), NOT_NAMES, IPE,
     ("mass model",)),
    # -- closed-loop control (issue: motion control); the options fail before any plant is built
    ("ControlOptions rate_hz", lambda x: delta_pin.ControlOptions(rate_hz=x),
     NOT_NUMBERS | NON_FINITE | {"zero": 0.0, "negative": -1.0}, IPE, ("rate",)),
    ("ControlOptions bandwidth_hz", lambda x: delta_pin.ControlOptions(bandwidth_hz=x),
     NOT_NUMBERS | NON_FINITE | {"zero": 0.0, "above half the rate": 600.0}, IPE, ("bandwidth",)),
    ("ControlOptions damping", lambda x: delta_pin.ControlOptions(damping=x),
     NOT_NUMBERS | NON_FINITE | {"zero": 0.0}, IPE, ("damping",)),
    ("ControlOptions delay_ticks", lambda x: delta_pin.ControlOptions(delay_ticks=x),
     with_(NOT_COUNTS, two=2), IPE, ("delay",)),
    ("ControlOptions encoder_bits", lambda x: delta_pin.ControlOptions(encoder_bits=x),
     with_(NOT_COUNTS, zero=0, hundred=100), IPE, ("encoder bits",)),
    ("ControlOptions mass_model", lambda x: delta_pin.ControlOptions(mass_model=x), NOT_NAMES, IPE, ("mass model",)),
    ("ControlOptions plant", lambda x: delta_pin.ControlOptions(plant=x), {"str": "adams", "None": None, "dict": {}},
     IPE, ("plant",)),
    ("ControlOptions timestep", lambda x: delta_pin.ControlOptions(timestep=x),
     NOT_NUMBERS | NON_FINITE | {"zero": 0.0, "denormal (found by the CLI fuzz)": 5e-324, "below period/1e6": 1e-12},
     IPE, ("timestep",)),
    ("ControlOptions hold", lambda x: delta_pin.ControlOptions(hold=x),
     NOT_NUMBERS | NON_FINITE | {"negative": -1.0}, IPE, ("hold",)),
    ("PlantSpec mass_model", lambda x: delta_pin.PlantSpec(mass_model=x),
     {k: v for k, v in NOT_NAMES.items() if k != "None"}, IPE, ("mass model",)),
    ("PlantSpec payload_error", lambda x: delta_pin.PlantSpec(payload_error=x), NOT_NUMBERS | NON_FINITE, IPE,
     ("payload error",)),
    ("PlantSpec viscous", lambda x: delta_pin.PlantSpec(viscous=x), NOT_NUMBERS | NON_FINITE | {"negative": -1.0},
     IPE, ("viscous",)),
    ("PlantSpec coulomb", lambda x: delta_pin.PlantSpec(coulomb=x), NOT_NUMBERS | NON_FINITE | {"negative": -1.0},
     IPE, ("coulomb",)),
    ("TimeScaled fraction", lambda x: delta_pin.TimeScaled(trajectory(), x),
     NOT_NUMBERS | NON_FINITE | {"zero": 0.0, "above 1": 1.5}, IPE, ("fraction",)),
    ("TimeScaled motion", lambda x: delta_pin.TimeScaled(x, 0.5), {"str": "abc", "None": None, "int": 3}, IPE,
     ("motion",)),
    ("run_control controllers", lambda x: delta_pin.run_control(trajectory(), x, MOTOR),
     {"unknown": "pid", "None": None, "int": 3, "empty": [], "unknown inside": ["pd", "pid"]}, IPE, ("controller",)),
    ("run_control options", lambda x: delta_pin.run_control(trajectory(), "pd", MOTOR, x),
     {"str": "abc", "int": 3, "dict": {}}, IPE, ("options",)),
    ("run_control motion", lambda x: delta_pin.run_control(x, "pd", MOTOR), {"str": "abc", "None": None}, IPE,
     ("motion",)),
    ("FeedForward times", lambda x: delta_pin.FeedForward(x, np.zeros((3, 3))),
     {"str": "abc", "None": None, "too few": [0.0, 1.0], "2-D": [[0.0]], "nan": [0.0, math.nan, 1.0],
      "decreasing": [0.2, 0.1, 0.3]}, IPE, ("feed-forward",)),
    ("FeedForward torque", lambda x: delta_pin.FeedForward([0.0, 0.1, 0.2], x),
     {"str": "abc", "None": None, "(2, 3)": np.zeros((2, 3)), "nan": np.full((3, 3), math.nan)}, IPE,
     ("feed-forward",)),
    ("PDController gains", lambda x: delta_pin.PDController(delta_pin.FeedForward([0.0, 0.1], np.zeros((2, 3))),
                                                            [0.0, 0.1], np.zeros((2, 3)), np.zeros((2, 3)), x),
     {"str": "abc", "one": (1.0,), "nan": (math.nan, 1.0), "negative": (-1.0, 1.0), "None": None}, IPE,
     ("pd", "gains")),
    ("PDController feed_forward", lambda x: delta_pin.PDController(x, [0.0, 0.1], np.zeros((2, 3)), np.zeros((2, 3))),
     {"str": "abc", "None": None, "array": np.zeros((2, 3))}, IPE, ("feed_forward",)),
    ("PDController theta_ref", lambda x: delta_pin.PDController(delta_pin.FeedForward([0.0, 0.1], np.zeros((2, 3))),
                                                                [0.0, 0.1], x, np.zeros((2, 3))),
     {"str": "abc", "(3, 3)": np.zeros((3, 3)), "None": None}, IPE, ("reference",)),
    ("motion_torques t", lambda x: delta_pin.motion_torques(trajectory(), x),
     {"str": "abc", "None": None, "nan": [math.nan], "before": [-1.0], "2-D": [[0.0, 0.1]], "after": [1e3],
      "dict": {}}, IPE, ("t", "time")),
    ("motion_torques method", lambda x: delta_pin.motion_torques(trajectory(), [0.0], x), NOT_NAMES, IPE,
     ("method",)),
    ("motion_torques side", lambda x: delta_pin.motion_torques(trajectory(), [0.0], side=x), NOT_NAMES, IPE,
     ("side",)),
    # -- workspace helpers (bad-input issue: importable from delta_pin)
    ("workspace_cost cell_m", lambda x: delta_pin.workspace_cost(THESIS, x), NOT_NUMBERS | NON_FINITE | {"zero": 0.0},
     IPE, ("cell_m",)),
    ("workspace_cost workers", lambda x: delta_pin.workspace_cost(THESIS, 0.1, x),
     {"str": "abc", "zero": 0, "negative": -1, "fraction": 1.5, "bool": True}, IPE, ("workers",)),
    ("estimate_volume cell_m", lambda x: delta_pin.estimate_volume(THESIS, x), NOT_NUMBERS | NON_FINITE, IPE,
     ("cell_m",)),
    ("evaluate_grid workers", lambda x: delta_pin.evaluate_grid(THESIS.replace(theta1_step_deg=30.0), workers=x),
     {"str": "abc", "zero": 0, "negative": -1, "fraction": 1.5}, IPE, ("workers",)),
    ("evaluate_grid progress", lambda x: delta_pin.evaluate_grid(THESIS.replace(theta1_step_deg=30.0), workers=1,
                                                                 progress=x), {"str": "abc", "int": 3}, IPE,
     ("progress",)),
    ("largest_box cell_m", lambda x: delta_pin.largest_box(THESIS, x), NOT_NUMBERS | NON_FINITE | {"zero": 0.0}, IPE,
     ("cell_m",)),
    ("largest_cylinder cell_m", lambda x: delta_pin.largest_cylinder(THESIS, x), NOT_NUMBERS | NON_FINITE, IPE,
     ("cell_m",)),
    # dynamic identification (issue 17)
    ("identify tau", lambda x: delta_pin.identify(THESIS, motion(), x), NOT_POINTS | NON_FINITE_POINTS, IPE,
     ("measured torques",)),
    ("identify mass_model", lambda x: delta_pin.identify(THESIS, motion(), np.zeros((len(motion()), 3)), x),
     NOT_NAMES, IPE, ("mass model",)),
    ("identify min_speed", lambda x: delta_pin.identify(THESIS, motion(), np.zeros((len(motion()), 3)),
                                                       min_speed=x), NOT_NUMBERS | NON_FINITE | {"negative": -1.0},
     IPE, ("min_speed",)),
    ("optimize_excitation period", lambda x: delta_pin.optimize_excitation(THESIS, period=x, iterations=0),
     NOT_NUMBERS | NON_FINITE | {"zero": 0.0}, IPE, ("period",)),
    ("optimize_excitation harmonics", lambda x: delta_pin.optimize_excitation(THESIS, harmonics=x, iterations=0),
     NOT_COUNTS | {"one": 1}, IPE, ("harmonics",)),
    ("FourierExcitation evaluate t", lambda x: excitation().evaluate(x),
     {"str": "abc", "None": None, "nan": [math.nan], "(2, 2)": np.zeros((2, 2)), "beyond": [1e3]}, IPE, ("t",)),
]
MUJOCO_ROWS = [
    # MujocoDelta needs MuJoCo before it checks the mass model: without it the call is a MissingDependencyError.
    ("mujoco inverse_torques mass_model", lambda x: mujoco_engine.inverse_torques(THESIS, motion(), x), NOT_NAMES,
     IPE, ("mass model",)),
    ("inverse_agreement mass_model", lambda x: delta_pin.inverse_agreement(THESIS, trajectory(), x), NOT_NAMES, IPE,
     ("mass model",)),
    ("inverse_agreement reference", lambda x: delta_pin.inverse_agreement(THESIS, trajectory(), "lumped", x),
     {"str": "abc", "(2, 3)": np.zeros((2, 3)), "nan": np.full((len(trajectory()), 3), math.nan)}, IPE,
     ("reference",)),
    ("inverse_agreement trajectory", lambda x: delta_pin.inverse_agreement(THESIS, x, "lumped"),
     {"str": "abc", "None": None}, IPE, ("trajectory",)),
]

# -- kinematic calibration (issue 17): measurements, the fit, the plan, the learned residual
_THETA8 = np.array([[0.1 * k, 0.2, 0.05 * k] for k in range(8)])
_MEAS8 = delta_pin.Measurements(_THETA8, forward_kinematics(THESIS, _THETA8))
CALIBRATION_ROWS = [
    ("Measurements theta", lambda x: delta_pin.Measurements(x, np.zeros((2, 3))), NOT_POINTS | NON_FINITE_POINTS,
     IPE, ("encoder angles",)),
    ("Measurements position", lambda x: delta_pin.Measurements(_THETA8, x),
     {"(2, 3)": np.zeros((2, 3)), "nan": np.full((8, 3), math.nan), "str": "abc"}, IPE, ("positions",)),
    ("Measurements sigma", lambda x: delta_pin.Measurements(_THETA8, _MEAS8.position, x),
     {"zero": np.zeros(8), "negative": -np.ones(8), "nan": np.full(8, math.nan), "short": np.ones(3), "str": "abc"},
     IPE, ("sigma",)),
    ("read_measurements path", delta_pin.read_measurements, {"missing": "/nonexistent/m.csv", "dir": "/"}, IPE,
     ("measurements",)),
    ("calibrate_kinematics loss", lambda x: delta_pin.calibrate_kinematics(THESIS, _MEAS8, loss=x), NOT_NAMES, IPE,
     ("loss",)),
    ("calibrate_kinematics f_scale", lambda x: delta_pin.calibrate_kinematics(THESIS, _MEAS8, f_scale=x),
     NOT_NUMBERS | NON_FINITE | {"zero": 0.0}, IPE, ("f_scale",)),
    ("calibrate_kinematics outlier_k", lambda x: delta_pin.calibrate_kinematics(THESIS, _MEAS8, outlier_k=x),
     NOT_NUMBERS | NON_FINITE | {"negative": -1.0}, IPE, ("outlier_k",)),
    ("calibrate_kinematics data", lambda x: delta_pin.calibrate_kinematics(THESIS, x),
     {"array": np.zeros((8, 6)), "None": None, "too few": _MEAS8.subset(np.arange(5))}, IPE, ("data", "poses")),
    ("plan_poses count", lambda x: delta_pin.plan_poses(THESIS, x, candidates=50),
     with_(NOT_COUNTS, zero=0, four=4, above_candidates=51), IPE, ("count",)),
    ("plan_poses candidates", lambda x: delta_pin.plan_poses(THESIS, 10, candidates=x), with_(NOT_COUNTS, zero=0),
     IPE, ("candidates", "count")),
    ("fit_residual kind", lambda x: delta_pin.fit_residual(x, _THETA8, np.zeros((8, 3)), THESIS), NOT_NAMES, IPE,
     ("kind",)),
    ("fit_residual residual", lambda x: delta_pin.fit_residual("gp", _THETA8, x, THESIS),
     {"(2, 3)": np.zeros((2, 3)), "nan": np.full((8, 3), math.nan), "str": "abc", "None": None}, IPE,
     ("residuals",)),
    ("load_residual path", delta_pin.load_residual, {"missing": "/nonexistent/r.npz", "not npz": __file__}, IPE,
     ("residual",)),
]
GROUPS += CALIBRATION_ROWS
"""Dataclasses the calibration returns (read, not called with user values): :class:`PosePlan`, :class:`Calibration`,
:class:`ResidualModel` (built by :func:`fit_residual` and :func:`load_residual`, both fuzzed here)."""


SLOW_ROWS = {"plan_conveyor belt speed without an intercept"}
"""Rows that take seconds (the refusal is found by planning): the slow tier."""


def _cases(groups):
    for name, fn, values, expected, fragments in groups:
        marks = [pytest.mark.slow] if name in SLOW_ROWS else []
        for label, value in values.items():
            yield pytest.param(fn, value, expected, fragments, id=f"{name}-{label}", marks=marks)


def _normalized(text: str) -> str:
    return text.lower().replace("_", " ")


def check_raises(fn, value, expected, fragments) -> DeltaPinError:
    with pytest.raises(expected) as info:  # a builtin exception or a return fails this
        fn(value)
    message = _normalized(str(info.value))
    assert message.strip(), "an empty message"
    if fragments is not None:
        assert any(_normalized(f) in message for f in fragments), f"{fragments} not in {info.value}"
    return info.value


@pytest.mark.parametrize("fn, value, expected, fragments", list(_cases(GROUPS)))
def test_bad_input_raises_a_package_error(fn, value, expected, fragments):
    check_raises(fn, value, expected, fragments)


@pytest.mark.parametrize("fn, value, expected, fragments", list(_cases(MUJOCO_ROWS)))
def test_bad_input_raises_a_package_error_mujoco(fn, value, expected, fragments):
    pytest.importorskip("mujoco")
    check_raises(fn, value, expected, fragments)


def test_the_table_covers_every_public_callable():
    """Every function and class of ``delta_pin.__all__`` is fuzzed above, or listed here as not
    taking user values (see the module docstring)."""
    not_fuzzed = {
        "MASS_MODELS", "METHODS", "__version__",  # constants
        "ClosedLoopForces", "Cycle", "PulseSchedule", "JointMotion", "PlanarPath", "Replay", "Trajectory", "UsableBox",
        "UsableCylinder", "WorkspaceResult", "DesignResult", "ControlRun",
        "WorkspaceCost", "ExcitationResult", "Identification", "ConveyorPlan",  # results the library builds
        "DeltaPinError", "InvalidParametersError", "UnreachableError", "SingularConfigurationError",
        "InfeasibleError", "ConvergenceError", "MissingDependencyError", "ViewerServerError",
        "AssemblyBranchError",  # the errors
        "actuated_joints", "closure_pairs",  # read the library's own URDF text
        "leg_axes",  # takes only the (validated) parameters
        "simulate",  # takes only package objects (plants, a step schedule, a controller), each validated when built
        "Motion",  # a protocol: nothing to call
        "Calibration", "PosePlan", "ResidualModel",  # calibration results the library builds
        "SustainedRate", "ThermalState", "LineResult",  # results the library builds
    }
    names = " ".join(name for name, *_ in GROUPS + MUJOCO_ROWS)
    missing = [n for n in delta_pin.__all__ if n not in not_fuzzed and n not in names]
    assert missing == []


# ---------------------------------------------------------------------------- hypothesis: random malformed arrays
finite = st.floats(-1.0, 1.0)


def malformed(width: int, valid_shapes: list[tuple[int, ...]], valid):
    """Random arrays ``valid`` refuses: wrong shapes (random and near misses), a NaN or ±inf at a random
    place of a valid shape, bool/complex/string/object dtypes, ragged nestings and non-arrays."""
    wrong_shape = st.one_of(
        hnp.array_shapes(min_dims=0, max_dims=3, min_side=0, max_side=width + 1),
        st.sampled_from([(width - 1,), (width + 1,), (2, width - 1), (1, width, 1), (2, width + 1)]),
    ).filter(lambda s: not valid(s)).flatmap(lambda s: hnp.arrays(np.float64, s, elements=finite))

    @st.composite
    def non_finite(draw):
        arr = draw(hnp.arrays(np.float64, st.sampled_from(valid_shapes), elements=finite))
        flat = arr.reshape(-1)
        flat[draw(st.integers(0, flat.size - 1))] = draw(st.sampled_from([math.nan, math.inf, -math.inf]))
        return arr

    wrong_dtype = st.sampled_from(valid_shapes).flatmap(lambda s: st.one_of(
        hnp.arrays(np.bool_, s),
        hnp.arrays(np.complex128, s, elements=st.complex_numbers(max_magnitude=1.0, allow_nan=False)),
        hnp.arrays("U3", s, elements=st.text("0123456789.-", min_size=1, max_size=3)),
        hnp.arrays(object, s, elements=st.one_of(st.none(), st.just("x"), st.just({}))),
    ))
    ragged = st.lists(st.lists(finite, min_size=0, max_size=width + 1), min_size=2, max_size=4).filter(
        lambda rows: len({len(r) for r in rows}) > 1)
    others = st.sampled_from(["abc", {"x": 1.0}, 1j, True, object()])  # None: a default for some, in the table
    return st.one_of(wrong_shape, non_finite(), wrong_dtype, ragged, others)


def batch(width=3):
    return lambda s: (len(s) == 1 and s[0] == width) or (len(s) == 2 and s[1] == width)


def rows(counts: tuple[int, ...], width=3):
    return lambda s: (s == (width,) and 1 in counts) or (len(s) == 2 and s[1] == width and s[0] in counts)


ARRAY_TARGETS = [
    # (name, callable of the array, valid shapes for the non-finite and dtype variants, validity of a shape)
    ("inverse_kinematics", lambda x: inverse_kinematics(THESIS, x), [(3,), (4, 3)], batch()),
    ("forward_kinematics", lambda x: forward_kinematics(THESIS, x), [(3,), (2, 3)], batch()),
    ("joint_motion p", lambda x: joint_motion(THESIS, x), [(3,), (3, 3)], batch()),
    ("joint_motion v", lambda x: joint_motion(THESIS, P0, v=x), [(3,), (1, 3)], rows((1,))),
    ("passive_angles theta", lambda x: passive_angles(THESIS, P0, x), [(3,), (1, 3)], rows((1,))),
    ("in_effective_workspace", lambda x: in_effective_workspace(THESIS, x), [(3,), (5, 3)], batch()),
    ("torques f_ext", lambda x: torques(THESIS, motion(), f_ext=x), [(3,), (2, 3)], rows((1, 2))),
    ("line_trajectory end", lambda x: line_trajectory(THESIS, P0, x, 1.0, 1.0), [(3,)], lambda s: s == (3,)),
    ("pick_place_path place", lambda x: pick_place_path(PICK, x), [(3,)], lambda s: s == (3,)),
    ("inverse_dynamics a", lambda x: id_call(a=x), [(12,), (2, 12)], rows((1, 2), 12)),
]


@pytest.mark.parametrize("name, fn, shapes, valid", ARRAY_TARGETS, ids=[t[0] for t in ARRAY_TARGETS])
def test_random_malformed_arrays_raise_package_errors(name, fn, shapes, valid):
    width = shapes[0][-1]

    @settings(max_examples=60, deadline=None)
    @given(x=malformed(width, shapes, valid))
    def check(x):
        with pytest.raises(DeltaPinError):
            fn(x)

    check()


def test_the_checks_accept_what_numpy_users_pass():
    """Positive controls, so that the refusals above are not everything being refused: numpy scalars,
    0-d arrays, integer and float32 arrays, lists mixing numpy and Python numbers, a (1, 3) batch."""
    assert as_real(np.float32(0.5), "x") == 0.5 and as_real(np.array(2), "x") == 2.0 and as_real(3, "x") == 3.0
    assert as_count(np.int64(7), "n") == 7
    np.testing.assert_array_equal(as_float_array([np.float64(1.0), 2, np.int32(3)], "x"), [1.0, 2.0, 3.0])
    arr, single = check_batch(np.array([[0, 0, -1]], dtype=np.int16), "p")
    assert arr.dtype == np.float64 and arr.shape == (1, 3) and not single
    theta = inverse_kinematics(THESIS, np.array(P0, dtype=np.float32))
    np.testing.assert_allclose(theta, THETA0, atol=1e-7)  # float32 input rounds P0 to ~3e-8 m
    np.testing.assert_array_equal(torques(THESIS, motion(), f_ext=[[0.0, 0.0, 1.0]]),
                                  torques(THESIS, motion(), f_ext=np.array([0, 0, 1])))


# ---------------------------------------------------------------------------- the classes and their data
def test_the_classes_tell_wrong_call_from_infeasible_from_unconverged():
    for cls in (InfeasibleError, ConvergenceError, MissingDependencyError):
        assert issubclass(cls, DeltaPinError)
        assert not issubclass(cls, InvalidParametersError) and not issubclass(InvalidParametersError, cls)
    assert not issubclass(InfeasibleError, ConvergenceError) and not issubclass(ConvergenceError, InfeasibleError)
    assert issubclass(MissingDependencyError, ImportError)  # `except ImportError` guards keep working
    err = InfeasibleError("m", "cycle time", 0.1, 0.29, "s", [0, 0, -0.6])
    assert (err.quantity, err.required, err.available, err.unit) == ("cycle time", 0.1, 0.29, "s")
    assert err.point.dtype == np.float64 and err.point.tolist() == [0.0, 0.0, -0.6]
    err = ConvergenceError("m", "secant", np.int64(5), np.float64(1e-3), "s")
    assert (err.solver, err.iterations, err.residual, err.unit) == ("secant", 5, 1e-3, "s")
    assert type(err.iterations) is int and type(err.residual) is float


def test_a_weak_motor_is_infeasible_and_says_by_how_much():
    """The data match an independent static inverse dynamics (Method A) at the reported point."""
    weak = Limits((20.0, 20.0, 20.0), (17.0, 17.0, 17.0))
    loaded = ROBOT.replace(payload=2.0)
    dyn = path_dynamics(loaded, ph_path(), 100)
    with pytest.raises(InfeasibleError, match="motor 1 is too weak to hold") as info:
        minimum_time(dyn, weak)
    err = info.value
    assert (err.quantity, err.unit, err.available) == ("holding torque of motor 1", "N·m", 20.0)
    hold = torques(loaded, joint_motion(loaded, err.point), "lagrange")[0]
    # Pinocchio's structured solver (the path coefficients) and Method A agree to ~1e-15 of the peak
    assert err.required == pytest.approx(abs(hold[0]), rel=1e-9)
    assert err.required > err.available


def test_a_cycle_time_below_the_minimum_is_infeasible_with_the_minimum():
    with pytest.raises(InfeasibleError, match="shorter than the minimum") as info:
        plan_cycle(THESIS, MOTOR, TASK, objective="energy", cycle_time=0.1, options=OPT200)
    err = info.value
    assert (err.quantity, err.unit, err.required) == ("cycle time", "s", 0.1)
    # the same deterministic minimum-time legs: equal to rounding
    assert err.available == pytest.approx(cycle().cycle_time, rel=1e-12)
    assert err.available > err.required


def test_an_unsettled_margin_check_is_a_convergence_error_with_its_excess(monkeypatch):
    """With one round allowed, a 100-point grid's first plan (whose torques bulge between grid
    points, measured: about 10 % over the envelope) stops the check; the residual is that excess."""
    dyn = path_dynamics(ROBOT, ph_path(), 100)
    first = minimum_time(dyn, LIMITS, check=False)
    excess = float(np.max(midpoint_usage(dyn, first.law, LIMITS))) - (1.0 - 0.5 * LIMITS.margin)
    assert excess > 0.0
    monkeypatch.setattr(margin_check, "MAX_MARGIN_ROUNDS", 1)
    with pytest.raises(ConvergenceError, match="did not settle in 1 rounds") as info:
        minimum_time(dyn, LIMITS)
    err = info.value
    assert (err.solver, err.iterations) == ("envelope margin check", 1)
    assert err.residual == pytest.approx(excess, rel=1e-12)  # the same computation, redone


def test_missing_mujoco_is_a_missing_dependency_with_its_install_command(monkeypatch):
    monkeypatch.setitem(sys.modules, "mujoco", None)  # makes `import mujoco` raise ImportError
    with pytest.raises(MissingDependencyError) as info:
        mujoco_engine.require_mujoco()
    err = info.value
    assert (err.package, err.install, err.found_version) == ("mujoco", "pip install delta_pin[mujoco]", None)
    assert err.install in str(err) and err.name == "mujoco"
    with pytest.raises(MissingDependencyError):  # the engine needs it before anything else
        mujoco_engine.MujocoDelta(THESIS)


def test_an_old_mujoco_is_a_missing_dependency_naming_its_version(monkeypatch):
    monkeypatch.setitem(sys.modules, "mujoco", types.SimpleNamespace(__version__="3.1.6"))
    with pytest.raises(MissingDependencyError, match=r"MuJoCo 3\.1\.6 is too old") as info:
        mujoco_engine.require_mujoco()
    assert info.value.found_version == "3.1.6" and info.value.install in str(info.value)
    assert "-U" in info.value.install


def test_missing_meshcat_is_a_missing_dependency(monkeypatch):
    monkeypatch.setitem(sys.modules, "meshcat", None)
    with pytest.raises(MissingDependencyError) as info:
        html_export.offline_visualizer()
    assert info.value.package == "meshcat" and info.value.install in str(info.value)


def test_unreachable_keeps_its_data_with_checked_times():
    with pytest.raises(UnreachableError) as info:
        inverse_kinematics(THESIS, [P0, UNREACHABLE], times=[0.0, 0.5])
    err = info.value
    assert (err.index, err.time) == (1, 0.5) and err.point.tolist() == UNREACHABLE and err.leg in (1, 2, 3)


# ---------------------------------------------------------------------------- the command line
def run(argv, capsys):
    code = main(argv)
    out, err = capsys.readouterr()
    return code, out, err


def assert_one_line_exit_2(code, err, *fragments):
    assert code == 2
    lines = err.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in err, err
    for fragment in fragments:
        assert fragment in lines[0]


def test_cli_infeasible_cycle_exits_2_in_one_line(tmp_path, capsys):
    motor = tmp_path / "weak.toml"
    motor.write_text("peak_torque = 0.5\ncontinuous_torque = 0.3\nno_load_speed_rpm = 3000\nmotor_constant = 0.1\n"
                     "gear_ratio = 30\n")
    argv = ["cycle", "--pick", *map(str, PICK), "--place", *map(str, PLACE), "--motor", str(motor), "--points", "200",
            "-o", str(tmp_path / "c.csv")]
    code, _, err = run(argv, capsys)
    assert_one_line_exit_2(code, err, "delta-pin: error:", "too weak to hold the platform")
    assert not (tmp_path / "c.csv").exists()
    with pytest.raises(InfeasibleError):  # what the command ran into
        plan_cycle(THESIS, MotorParams.from_toml(motor), TASK, options=OPT200)


def test_cli_missing_mujoco_exits_2_in_one_line(monkeypatch, capsys):
    """No subcommand needs MuJoCo (``validate`` skips its section without it), so a stand-in ``mjcf``
    handler asks for it as a MuJoCo subcommand would; the handler must still print one line."""
    from delta_pin.commands import mjcf

    monkeypatch.setitem(sys.modules, "mujoco", None)
    monkeypatch.setattr(mjcf, "run", lambda args: mujoco_engine.require_mujoco() and 0)
    code, _, err = run(["mjcf"], capsys)
    assert_one_line_exit_2(code, err, "MuJoCo is not installed: pip install delta_pin[mujoco]")


def test_cli_missing_meshcat_exits_2_in_one_line(tmp_path, monkeypatch, capsys):
    monkeypatch.setitem(sys.modules, "meshcat", None)
    out = tmp_path / "v.html"
    code, _, err = run(["view", "--html", str(out)], capsys)
    assert_one_line_exit_2(code, err, "meshcat", "pip install")
    assert not out.exists()


def test_friction_too_strong_to_move_is_infeasible_and_names_the_friction():
    """Coulomb friction above the motors' standstill torque: no admissible motion, an InfeasibleError naming the
    friction and the envelope (not a convergence failure)."""
    strong = ROBOT.replace(coulomb_friction=(300.0, 300.0, 300.0))  # > 215 N·m at standstill
    with pytest.raises(InfeasibleError, match=r"with the motors' friction \(0, 0, 0 N·m·s/rad, 300, 300, 300 N·m\)"):
        minimum_time(path_dynamics(strong, ph_path(), 100), LIMITS)
