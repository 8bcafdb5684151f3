"""delta_pin: model-driven kinematics and dynamics of rotary delta robots on Pinocchio.

Data flows one way: parameters → description (xacro → URDF) → Pinocchio model → kinematics →
trajectories → dynamics → results. Everything is in SI units (m, s, rad, kg, N·m).
"""

from .analysis.workspace import (
    UsableBox,
    UsableCylinder,
    WorkspaceResult,
    analyze_workspace,
    motor_angle_grid,
)
from .cycle import (
    Cycle,
    CycleTask,
    MotorParams,
    PlanarPath,
    SolverOptions,
    corner_path,
    pareto_front,
    pick_place_path,
    plan_cycle,
)
from .description import MASS_MODELS, actuated_joints, closure_pairs, urdf_text
from .dynamics.closed_loop import ClosedLoopForces, inverse_dynamics
from .dynamics.dispatch import METHODS, torques
from .errors import (
    ConvergenceError,
    DeltaPinError,
    InfeasibleError,
    InvalidParametersError,
    MissingDependencyError,
    SingularConfigurationError,
    UnreachableError,
)
from .export.mjcf import mjcf_text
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
from .params import DeltaParams
from .reference import thesis_adams, thesis_ros, thesis_trajectory
from .sim.motion_control import ControlOptions, run_control
from .sim.replay import Replay, replay
from .sim.sampled_loop import ControlRun, PlantSpec
from .sim.time_scaled import TimeScaled
from .trajectory import LSPBProfile, Trajectory, builtin_trajectory, line_trajectory, sample_line
from .viz.viewer import DeltaScene, MeshcatServer, ViewerServerError, write_html

__version__ = "0.1.0"

__all__ = [
    "MASS_MODELS",
    "METHODS",
    "ClosedLoopForces",
    "ControlOptions",
    "ControlRun",
    "ConvergenceError",
    "Cycle",
    "CycleTask",
    "DeltaModel",
    "DeltaParams",
    "DeltaPinError",
    "DeltaScene",
    "InfeasibleError",
    "InvalidParametersError",
    "JointMotion",
    "LSPBProfile",
    "MeshcatServer",
    "MissingDependencyError",
    "Motion",
    "MotorParams",
    "PlanarPath",
    "PlantSpec",
    "Replay",
    "SingularConfigurationError",
    "SolverOptions",
    "TimeScaled",
    "Trajectory",
    "UnreachableError",
    "UsableBox",
    "UsableCylinder",
    "ViewerServerError",
    "WorkspaceResult",
    "actuated_joints",
    "analyze_workspace",
    "builtin_trajectory",
    "closure_pairs",
    "corner_path",
    "elbow_positions",
    "forward_kinematics",
    "in_effective_workspace",
    "inverse_dynamics",
    "inverse_kinematics",
    "jacobians",
    "joint_motion",
    "leg_axes",
    "line_trajectory",
    "mjcf_text",
    "motor_angle_grid",
    "motor_velocity",
    "pareto_front",
    "passive_angles",
    "pick_place_path",
    "plan_cycle",
    "replay",
    "run_control",
    "sample_line",
    "thesis_adams",
    "thesis_ros",
    "thesis_trajectory",
    "torques",
    "urdf_text",
    "write_html",
]
