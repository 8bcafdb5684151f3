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
from .model import DeltaModel
from .params import DeltaParams
from .reference import thesis_adams, thesis_ros, thesis_trajectory
from .viewer import DeltaScene, MeshcatServer, ViewerServerError, write_html

__version__ = "0.1.0"

__all__ = [
    "MASS_MODELS",
    "DeltaModel",
    "DeltaParams",
    "DeltaPinError",
    "DeltaScene",
    "InvalidParametersError",
    "JointMotion",
    "MeshcatServer",
    "SingularConfigurationError",
    "UnreachableError",
    "ViewerServerError",
    "actuated_joints",
    "closure_pairs",
    "elbow_positions",
    "forward_kinematics",
    "inverse_kinematics",
    "jacobians",
    "joint_motion",
    "leg_axes",
    "motor_velocity",
    "passive_angles",
    "thesis_adams",
    "thesis_ros",
    "thesis_trajectory",
    "urdf_text",
    "write_html",
]
