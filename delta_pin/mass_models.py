"""The mass models of the robot description, by name (see the xacro's header for what each lays out).

A module of its own, importing nothing, so that the command line's ``--mass-model`` options list them in
``--help`` without loading the library (NumPy, Pinocchio); :mod:`delta_pin.description` checks a name
against them.
"""

MASS_MODELS = ("lumped", "distributed", "adams")
"""The mass models the description knows (see the xacro's header)."""
