"""Dynamic identification of a delta: masses, rotor inertias and motor friction from measured motions and torques.

* :mod:`~delta_pin.identify.regressor` — the closed-loop torque regressor Y_c(q, v, a) (Pinocchio's
  ``computeJointTorqueRegressor`` projected onto the motors) and the friction columns;
* :mod:`~delta_pin.identify.base` — base parameters by QR with column pivoting, in words;
* :mod:`~delta_pin.identify.family` — what is identified: the mass model's family, affine in the free fields
  (by default m1, mp and each motor's rotor inertia);
* :mod:`~delta_pin.identify.estimate` — weighted least squares with physical bounds, condition number,
  standard errors, the identified :class:`~delta_pin.params.DeltaParams`;
* :mod:`~delta_pin.identify.states` — joint motions from motor states;
* :mod:`~delta_pin.identify.data` — the identification CSV layouts;
* :mod:`~delta_pin.identify.excitation` — Fourier excitation trajectories (a Motion) optimized for the
  regressor's condition number inside the workspace and the motor envelope.

Imports the core, :mod:`delta_pin.dynamics` and :mod:`delta_pin.cycle` (the motor envelope).
"""

from typing import TYPE_CHECKING

from .._lazy import namespace

if TYPE_CHECKING:  # what type checkers and IDEs see; at run time, the table below says where each name lives
    from .base import BaseParameters, base_parameters
    from .data import TorqueData, load_data
    from .estimate import (
        Identification,
        delta_base_parameters,
        identification_regressor,
        identify,
        min_samples,
        model_torques,
        moving_mask,
    )
    from .excitation import ExcitationResult, FourierExcitation, optimize_excitation
    from .family import FREE, FREE_NO_ROTOR, ROTORS, MassFamily, fixed_fields, free_fields, mass_family
    from .regressor import FRICTION, STANDARD, closed_loop_regressor, friction_regressor, standard_parameters
    from .states import motion_from_motors

__getattr__, __dir__ = namespace(__name__, {
    ".base": ("BaseParameters", "base_parameters"),
    ".data": ("TorqueData", "load_data"),
    ".estimate": (
        "Identification", "delta_base_parameters", "identification_regressor", "identify", "min_samples",
        "model_torques", "moving_mask",
    ),
    ".excitation": ("ExcitationResult", "FourierExcitation", "optimize_excitation"),
    ".family": ("FREE", "FREE_NO_ROTOR", "ROTORS", "MassFamily", "fixed_fields", "free_fields", "mass_family"),
    ".regressor": ("FRICTION", "STANDARD", "closed_loop_regressor", "friction_regressor", "standard_parameters"),
    ".states": ("motion_from_motors",),
})

__all__ = [
    "FREE",
    "FREE_NO_ROTOR",
    "FRICTION",
    "ROTORS",
    "STANDARD",
    "BaseParameters",
    "ExcitationResult",
    "FourierExcitation",
    "Identification",
    "MassFamily",
    "TorqueData",
    "base_parameters",
    "closed_loop_regressor",
    "delta_base_parameters",
    "fixed_fields",
    "free_fields",
    "friction_regressor",
    "identification_regressor",
    "identify",
    "load_data",
    "mass_family",
    "min_samples",
    "model_torques",
    "motion_from_motors",
    "moving_mask",
    "optimize_excitation",
    "standard_parameters",
]
