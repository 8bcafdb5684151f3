"""Kinematic calibration: fit each leg's geometry and encoder offset to measured platform positions.

* :mod:`~delta_pin.calibrate.kinematic_model`: encoder angles and 18 per-leg parameters → platform position (closed
  form), and the identification Jacobian ∂p/∂π by the implicit function theorem;
* :mod:`~delta_pin.calibrate.legs`: between :class:`~delta_pin.params.DeltaParams` and π, the columns' scales;
* :mod:`~delta_pin.calibrate.identifiability`: which parameters the data can separate (SVD), and in words
  which they cannot;
* :mod:`~delta_pin.calibrate.fit`: the least-squares fit (robust losses, outliers, standard errors);
* :mod:`~delta_pin.calibrate.accuracy`: how accurate the fit is away from its poses (leave-one-out, the expected
  model error over the workspace) and its warnings (implausible changes, a noise estimate not to be believed);
* :mod:`~delta_pin.calibrate.pose_plan`: measurement poses that maximize the O1 observability index;
* :mod:`~delta_pin.calibrate.residual`: a learned (scikit-learn) residual of the encoder angles;
* :mod:`~delta_pin.calibrate.measurements`: the CSV files, copied rows and repeated poses;
  :mod:`~delta_pin.calibrate.synthetic`: synthetic
  robots and measurements (with an arm deflection) for tests, studies and examples.

Imports: the core, :mod:`delta_pin.dynamics` (the holding torques of the synthetic deflection), SciPy, and
scikit-learn only to fit a residual.
"""

from typing import TYPE_CHECKING

from .._lazy import namespace

if TYPE_CHECKING:  # what type checkers and IDEs see; at run time, the table below says where each name lives
    from .fit import Calibration, calibrate_kinematics, position_errors, structural_identifiability
    from .identifiability import Identifiability
    from .measurements import Measurements, read_measurements, write_measurements
    from .pose_plan import PosePlan, plan_poses
    from .residual import ResidualModel, fit_residual, load_residual

__getattr__, __dir__ = namespace(__name__, {
    ".fit": ("Calibration", "calibrate_kinematics", "position_errors", "structural_identifiability"),
    ".identifiability": ("Identifiability",),
    ".measurements": ("Measurements", "read_measurements", "write_measurements"),
    ".pose_plan": ("PosePlan", "plan_poses"),
    ".residual": ("ResidualModel", "fit_residual", "load_residual"),
})

__all__ = [
    "Calibration",
    "Identifiability",
    "Measurements",
    "PosePlan",
    "ResidualModel",
    "calibrate_kinematics",
    "fit_residual",
    "load_residual",
    "plan_poses",
    "position_errors",
    "read_measurements",
    "structural_identifiability",
    "write_measurements",
]
