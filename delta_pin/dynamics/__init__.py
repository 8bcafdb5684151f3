"""Inverse dynamics of the delta: three methods behind one entry point.

* :mod:`~delta_pin.dynamics.dispatch` — :func:`torques`, the entry point for every method;
* :mod:`~delta_pin.dynamics.closed_loop` — generic actuated inverse dynamics of any Pinocchio model
  with rigid constraints;
* :mod:`~delta_pin.dynamics.leg_solver` — the same for the delta by its per-leg structure (fast);
* :mod:`~delta_pin.dynamics.lagrange` — the thesis's Method A; :mod:`~delta_pin.dynamics.virtual_work` — Method B;
  :mod:`~delta_pin.dynamics.closure` — the closure terms both build on;
* :mod:`~delta_pin.dynamics.holding` — whether the motors hold the platform at rest (gravity against the
  envelope at standstill), for the planner and the closed-loop runs alike.

Every route refuses a configuration too ill-conditioned to solve to 9 digits (:mod:`delta_pin.conditioning`).

Imports only the core modules (parameters, errors, description, kinematics, model, trajectory).
"""

from typing import TYPE_CHECKING

from .._lazy import namespace

if TYPE_CHECKING:  # what type checkers and IDEs see; at run time, the table below says where each name lives
    from .dispatch import METHODS, SOLVERS, check_method, delta_model, pinocchio_forces, torques
    from .friction import friction_torques

__getattr__, __dir__ = namespace(__name__, {
    ".dispatch": ("METHODS", "SOLVERS", "check_method", "delta_model", "pinocchio_forces", "torques"),
    ".friction": ("friction_torques",),
})

__all__ = ["METHODS", "SOLVERS", "check_method", "delta_model", "friction_torques", "pinocchio_forces", "torques"]
