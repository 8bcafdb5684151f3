"""delta_pin: model-driven kinematics and dynamics of rotary delta robots on Pinocchio.

Data flows one way: parameters → description (xacro → URDF) → Pinocchio model → kinematics →
trajectories → dynamics → results. Everything is in SI units (m, s, rad, kg, N·m).

The public names below are imported on first use (PEP 562), so ``import delta_pin`` and the command
line start at once, without Pinocchio, SciPy or any subpackage; ``from delta_pin import X`` imports
just the module that defines ``X``.
"""

from __future__ import annotations

import importlib
import sys
import types
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:  # what type checkers and IDEs see; at run time, _EXPORTS says where each name lives
    from .analysis.inscribed import UsableBox, UsableCylinder, largest_box, largest_cylinder
    from .analysis.volume import estimate_volume
    from .analysis.workspace import (
        WorkspaceCost,
        WorkspaceResult,
        analyze_workspace,
        evaluate_grid,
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
        SustainedRate,
        ThermalState,
        corner_path,
        pareto_front,
        payload_sweep,
        pick_place_path,
        plan_cycle,
        pulse_schedule,
        sustained_rate,
        thermal_state,
    )
    from .cycle.conveyor.plan import ConveyorPlan, max_belt_speed, plan_conveyor
    from .cycle.conveyor.sweep import belt_speed_sweep
    from .cycle.conveyor.task import ConveyorTask
    from .cycle.grid_laws import JerkLaw
    from .cycle.timing.jerk import jerk_limited_time
    from .cycle.timing.phase_plane import time_optimal
    from .description import actuated_joints, closure_pairs, urdf_text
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
    from .line import (
        DurationTable,
        Line,
        LineResult,
        build_tables,
        line_sweep,
        simulate_line,
        winding_temperatures,
    )
    from .mass_models import MASS_MODELS
    from .motion import Motion
    from .params import DeltaParams, LegGeometry
    from .pinocchio_model import DeltaModel
    from .reference import thesis_adams, thesis_ros, thesis_trajectory
    from .sim.control_run import ControlOptions, run_control
    from .sim.controllers import FeedForward, PDController
    from .sim.mujoco_engine import inverse_agreement
    from .sim.mujoco_loop import simulate
    from .sim.replay import Replay, replay
    from .sim.sampled_loop import ControlRun, PlantSpec
    from .sim.stability import fitted_growth_rate
    from .sim.time_scaled import TimeScaled
    from .straight_line import LSPBProfile, Trajectory, builtin_trajectory, line_trajectory, sample_line
    from .viz.html_export import write_html
    from .viz.meshcat_server import MeshcatServer, ViewerServerError
    from .viz.scene import DeltaScene
    from .workspace_limits import in_effective_workspace

__version__ = "0.1.0"

_EXPORTS: dict[str, tuple[str, ...]] = {
    "analysis.inscribed": ("UsableBox", "UsableCylinder", "largest_box", "largest_cylinder"),
    "analysis.volume": ("estimate_volume",),
    "analysis.workspace": (
        "WorkspaceCost", "WorkspaceResult", "analyze_workspace", "evaluate_grid", "motor_angle_grid", "workspace_cost",
    ),
    "calibrate": (
        "Calibration", "Measurements", "PosePlan", "ResidualModel", "calibrate_kinematics", "fit_residual",
        "load_residual", "plan_poses", "read_measurements",
    ),
    "cycle": (
        "Cycle", "CycleTask", "MotorParams", "PlanarPath", "PulseSchedule", "SolverOptions", "SustainedRate",
        "ThermalState", "corner_path", "pareto_front", "payload_sweep", "pick_place_path", "plan_cycle",
        "pulse_schedule", "sustained_rate", "thermal_state",
    ),
    "cycle.conveyor.plan": ("ConveyorPlan", "max_belt_speed", "plan_conveyor"),
    "cycle.conveyor.sweep": ("belt_speed_sweep",),
    "cycle.conveyor.task": ("ConveyorTask",),
    "cycle.grid_laws": ("JerkLaw",),
    "cycle.timing.jerk": ("jerk_limited_time",),
    "cycle.timing.phase_plane": ("time_optimal",),
    "description": ("actuated_joints", "closure_pairs", "urdf_text"),
    "design": ("DesignProblem", "DesignResult", "DesignSpace", "evaluate_design"),
    "dynamics.closed_loop": ("ClosedLoopForces", "inverse_dynamics"),
    "dynamics.dispatch": ("METHODS", "motion_torques", "torques"),
    "dynamics.friction": ("friction_torques",),
    "errors": (
        "AssemblyBranchError", "ConvergenceError", "DeltaPinError", "InfeasibleError", "InvalidParametersError",
        "MissingDependencyError", "SingularConfigurationError", "UnreachableError",
    ),
    "export.mjcf": ("mjcf_text",),
    "export.recording": ("RobotStates", "states_from_motion", "write_recording"),
    "export.ros2": ("write_package",),
    "identify": ("ExcitationResult", "FourierExcitation", "Identification", "identify", "optimize_excitation"),
    "kinematics": (
        "JointMotion", "elbow_positions", "forward_kinematics", "inverse_kinematics", "jacobians", "joint_motion",
        "leg_axes", "motor_velocity", "passive_angles",
    ),
    "line": ("DurationTable", "Line", "LineResult", "build_tables", "line_sweep", "simulate_line",
             "winding_temperatures"),
    "workspace_limits": ("in_effective_workspace",),
    "mass_models": ("MASS_MODELS",),
    "pinocchio_model": ("DeltaModel",),
    "motion": ("Motion",),
    "params": ("DeltaParams", "LegGeometry"),
    "reference": ("thesis_adams", "thesis_ros", "thesis_trajectory"),
    "sim.controllers": ("FeedForward", "PDController"),
    "sim.control_run": ("ControlOptions", "run_control"),
    "sim.mujoco_engine": ("inverse_agreement",),
    "sim.mujoco_loop": ("simulate",),
    "sim.replay": ("Replay", "replay"),
    "sim.sampled_loop": ("ControlRun", "PlantSpec"),
    "sim.stability": ("fitted_growth_rate",),
    "sim.time_scaled": ("TimeScaled",),
    "straight_line": ("LSPBProfile", "Trajectory", "builtin_trajectory", "line_trajectory", "sample_line"),
    "viz.html_export": ("write_html",),
    "viz.meshcat_server": ("MeshcatServer", "ViewerServerError"),
    "viz.scene": ("DeltaScene",),
}
"""Each public name by the module (relative to the package) that defines it."""

_HOME = {name: module for module, names in _EXPORTS.items() for name in names}


def __getattr__(name: str) -> Any:
    module = _HOME.get(name)
    if module is None:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    value = getattr(importlib.import_module(f".{module}", __name__), name)
    globals()[name] = value  # later lookups skip this function
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_HOME))


class _Package(types.ModuleType):
    """The package's module type: importing a subpackage whose name is also a public function
    (``delta_pin.identify``) must not rebind that name to the subpackage, as the import system would."""

    def __setattr__(self, name: str, value: object) -> None:
        if isinstance(value, types.ModuleType) and name in _HOME:
            return  # the subpackage delta_pin.<name> was imported; the public name stays what _EXPORTS says
        super().__setattr__(name, value)


sys.modules[__name__].__class__ = _Package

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
    "DurationTable",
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
    "Line",
    "LineResult",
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
    "SustainedRate",
    "ThermalState",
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
    "build_tables",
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
    "line_sweep",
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
    "payload_sweep",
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
    "simulate_line",
    "states_from_motion",
    "sustained_rate",
    "thermal_state",
    "thesis_adams",
    "thesis_ros",
    "thesis_trajectory",
    "time_optimal",
    "torques",
    "urdf_text",
    "winding_temperatures",
    "workspace_cost",
    "write_html",
    "write_package",
    "write_recording",
]
