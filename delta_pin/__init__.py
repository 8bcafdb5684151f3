"""delta_pin: model-driven kinematics and dynamics of rotary delta robots on Pinocchio.

Data flows one way: parameters → description (xacro → URDF) → Pinocchio model → kinematics →
trajectories → dynamics → results. Everything is in SI units (m, s, rad, kg, N·m).
"""

from .analysis.workspace import (
    UsableBox,
    UsableCylinder,
    WorkspaceCost,
    WorkspaceResult,
    analyze_workspace,
    estimate_volume,
    evaluate_grid,
    largest_box,
    largest_cylinder,
    motor_angle_grid,
    workspace_cost,
)
from .calibrate import (
    Calibration,
    Measurements,
    PosePlan,
    ResidualModel,
    calibrate_kinematics,
    fit_residual,
    load_residual,
    plan_poses,
    read_measurements,
)
from .cycle import (
    Cycle,
    CycleTask,
    MotorParams,
    PlanarPath,
    PulseSchedule,
    SolverOptions,
    corner_path,
    pareto_front,
    pick_place_path,
    plan_cycle,
    pulse_schedule,
)
from .cycle.conveyor import ConveyorPlan, ConveyorTask, belt_speed_sweep, max_belt_speed, plan_conveyor
from .cycle.jerk import jerk_limited_time
from .cycle.jerklaw import JerkLaw
from .cycle.timing import time_optimal
from .description import MASS_MODELS, actuated_joints, closure_pairs, urdf_text
from .design import DesignProblem, DesignResult, DesignSpace, evaluate_design
from .dynamics.closed_loop import ClosedLoopForces, inverse_dynamics
from .dynamics.dispatch import METHODS, motion_torques, torques
from .dynamics.friction import friction_torques
from .errors import (
    AssemblyBranchError,
    ConvergenceError,
    DeltaPinError,
    InfeasibleError,
    InvalidParametersError,
    MissingDependencyError,
    SingularConfigurationError,
    UnreachableError,
)
from .export.mjcf import mjcf_text
from .export.recording import RobotStates, states_from_motion, write_recording
from .export.ros2 import write_package
from .identify import ExcitationResult, FourierExcitation, Identification, identify, optimize_excitation
from .kinematics import (
    JointMotion,
    elbow_positions,
    forward_kinematics,
    inverse_kinematics,
    jacobians,
    joint_motion,
    leg_axes,
    motor_velocity,
    passive_angles,
)
from .limits import in_effective_workspace
from .model import DeltaModel
from .motion import Motion
from .params import DeltaParams, LegGeometry
from .reference import thesis_adams, thesis_ros, thesis_trajectory
from .sim.controllers import FeedForward, PDController
from .sim.motion_control import ControlOptions, run_control
from .sim.mujoco_engine import inverse_agreement
from .sim.mujoco_loop import simulate
from .sim.replay import Replay, replay
from .sim.sampled_loop import ControlRun, PlantSpec
from .sim.stability import fitted_growth_rate
from .sim.time_scaled import TimeScaled
from .trajectory import LSPBProfile, Trajectory, builtin_trajectory, line_trajectory, sample_line
from .viz.viewer import DeltaScene, MeshcatServer, ViewerServerError, write_html

__version__ = "0.1.0"

__all__ = [
    "MASS_MODELS",
    "METHODS",
    "AssemblyBranchError",
    "Calibration",
    "ClosedLoopForces",
    "ControlOptions",
    "ControlRun",
    "ConvergenceError",
    "ConveyorPlan",
    "ConveyorTask",
    "Cycle",
    "CycleTask",
    "DeltaModel",
    "DeltaParams",
    "DeltaPinError",
    "DeltaScene",
    "DesignProblem",
    "DesignResult",
    "DesignSpace",
    "ExcitationResult",
    "FeedForward",
    "FourierExcitation",
    "Identification",
    "InfeasibleError",
    "InvalidParametersError",
    "JerkLaw",
    "JointMotion",
    "LSPBProfile",
    "LegGeometry",
    "Measurements",
    "MeshcatServer",
    "MissingDependencyError",
    "Motion",
    "MotorParams",
    "PDController",
    "PlanarPath",
    "PlantSpec",
    "PosePlan",
    "PulseSchedule",
    "Replay",
    "ResidualModel",
    "RobotStates",
    "SingularConfigurationError",
    "SolverOptions",
    "TimeScaled",
    "Trajectory",
    "UnreachableError",
    "UsableBox",
    "UsableCylinder",
    "ViewerServerError",
    "WorkspaceCost",
    "WorkspaceResult",
    "actuated_joints",
    "analyze_workspace",
    "belt_speed_sweep",
    "builtin_trajectory",
    "calibrate_kinematics",
    "closure_pairs",
    "corner_path",
    "elbow_positions",
    "estimate_volume",
    "evaluate_design",
    "evaluate_grid",
    "fit_residual",
    "fitted_growth_rate",
    "forward_kinematics",
    "friction_torques",
    "identify",
    "in_effective_workspace",
    "inverse_agreement",
    "inverse_dynamics",
    "inverse_kinematics",
    "jacobians",
    "jerk_limited_time",
    "joint_motion",
    "largest_box",
    "largest_cylinder",
    "leg_axes",
    "line_trajectory",
    "load_residual",
    "max_belt_speed",
    "mjcf_text",
    "motion_torques",
    "motor_angle_grid",
    "motor_velocity",
    "optimize_excitation",
    "pareto_front",
    "passive_angles",
    "pick_place_path",
    "plan_conveyor",
    "plan_cycle",
    "plan_poses",
    "pulse_schedule",
    "read_measurements",
    "replay",
    "run_control",
    "sample_line",
    "simulate",
    "states_from_motion",
    "thesis_adams",
    "thesis_ros",
    "thesis_trajectory",
    "time_optimal",
    "torques",
    "urdf_text",
    "workspace_cost",
    "write_html",
    "write_package",
    "write_recording",
]
