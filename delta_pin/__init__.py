"""delta_pin: model-driven kinematics and dynamics of rotary delta robots on Pinocchio.

Data flows one way: parameters → description (xacro → URDF) → Pinocchio model → kinematics →
trajectories → dynamics → results. Everything is in SI units (m, s, rad, kg, N·m).
"""

from .description import MASS_MODELS, actuated_joints, closure_pairs, urdf_text
from .errors import DeltaPinError, InvalidParametersError, SingularConfigurationError, UnreachableError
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
from .dynamics.closed_loop import ClosedLoopForces, inverse_dynamics
from .dynamics.dispatch import METHODS, torques
from .export.mjcf import mjcf_text
from .model import DeltaModel
from .params import DeltaParams
from .reference import thesis_adams, thesis_ros, thesis_trajectory
from .sim.replay import Replay, replay
from .trajectory import LSPBProfile, Trajectory, builtin_trajectory, line_trajectory, sample_line
from .cycle import Cycle, MotorParams, PlanarPath, corner_path, pareto_front, pick_place_path, plan_cycle
from .limits import in_effective_workspace
from .analysis.workspace import (
    UsableBox,
    UsableCylinder,
    WorkspaceResult,
    analyze_workspace,
    motor_angle_grid,
)
from .viz.viewer import DeltaScene, MeshcatServer, ViewerServerError, write_html

__version__ = "0.1.0"

__all__ = [
    "METHODS",
    "MASS_MODELS",
    "ClosedLoopForces",
    "Cycle",
    "MotorParams",
    "PlanarPath",
    "corner_path",
    "pareto_front",
    "pick_place_path",
    "plan_cycle",
    "Replay",
    "replay",
    "LSPBProfile",
    "Trajectory",
    "builtin_trajectory",
    "inverse_dynamics",
    "line_trajectory",
    "sample_line",
    "torques",
    "DeltaModel",
    "DeltaParams",
    "DeltaPinError",
    "DeltaScene",
    "InvalidParametersError",
    "JointMotion",
    "MeshcatServer",
    "SingularConfigurationError",
    "UnreachableError",
    "UsableBox",
    "UsableCylinder",
    "WorkspaceResult",
    "ViewerServerError",
    "actuated_joints",
    "analyze_workspace",
    "closure_pairs",
    "elbow_positions",
    "forward_kinematics",
    "in_effective_workspace",
    "inverse_kinematics",
    "jacobians",
    "joint_motion",
    "leg_axes",
    "motor_angle_grid",
    "motor_velocity",
    "passive_angles",
    "thesis_adams",
    "thesis_ros",
    "thesis_trajectory",
    "urdf_text",
    "mjcf_text",
    "write_html",
]
