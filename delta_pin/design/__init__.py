"""Dimensional optimization: the delta (and its gear ratio) for the lowest energy per pick, under a required
workspace.

* :mod:`.space` — design variables (L1, L2, RA, gear ratio), bounds, masses following the lengths;
* :mod:`.cylinder` — usable points (reach, passive angles, dexterity floor) and the required cylinder's
  placement, sampled so that a 1 cm bump of infeasibility cannot hide;
* :mod:`.evaluate` — :func:`evaluate_design`: one design → feasibility, minimum cycle time, energy per
  cycle at the rate, torque ratios, dexterity, moving mass (pure, picklable);
* :mod:`.parallel` — evaluating batches in-process or on Dask distributed (optional extra ``design``);
* :mod:`.search` — the Optuna study: TPE (energy or time), NSGA-II (Pareto), ask-and-tell in batches,
  resumable storage (optional extra ``design``).
"""

from typing import TYPE_CHECKING

from .._lazy import namespace

if TYPE_CHECKING:  # what type checkers and IDEs see; at run time, the table below says where each name lives
    from .cylinder import Placement, dexterity, place_cylinder, usable
    from .evaluate import DESIGN_OPTIONS, DesignProblem, DesignResult, design_params, evaluate_design
    from .space import DEFAULT_BOUNDS, VARIABLES, Bound, DesignSpace, parse_bounds

__getattr__, __dir__ = namespace(__name__, {
    ".cylinder": ("Placement", "dexterity", "place_cylinder", "usable"),
    ".evaluate": ("DESIGN_OPTIONS", "DesignProblem", "DesignResult", "design_params", "evaluate_design"),
    ".space": ("DEFAULT_BOUNDS", "VARIABLES", "Bound", "DesignSpace", "parse_bounds"),
})

__all__ = [
    "DEFAULT_BOUNDS",
    "DESIGN_OPTIONS",
    "VARIABLES",
    "Bound",
    "DesignProblem",
    "DesignResult",
    "DesignSpace",
    "Placement",
    "design_params",
    "dexterity",
    "evaluate_design",
    "parse_bounds",
    "place_cylinder",
    "usable",
]
