"""The limits of a STEP/DIR stepper drive that a pulse schedule (:mod:`.steps`) is checked against.

A module of its own, importing nothing, so that the ``delta-pin steps`` options name these limits and
their defaults in ``--help`` without loading the planner (NumPy, Pinocchio).
"""

MAX_MICROSTEPS = 256
"""The finest microstepping of common drives (1/256 step); ``microsteps`` is a power of two up to it."""

MAX_STEPS_PER_REV = 100_000
"""Upper limit of ``steps_per_rev`` (1.8° motors have 200, 0.9° ones 400; encoders emulated by a drive
rarely exceed 10⁵ counts per revolution)."""

DEFAULT_MAX_PULSE_RATE_HZ = 200e3
"""A typical drive's STEP input limit [Hz] (opto-isolated inputs: 200–500 kHz)."""
