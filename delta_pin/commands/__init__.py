"""Subcommands of the ``delta-pin`` command line, one module each, and the parts they share.

:mod:`delta_pin.cli` builds the parser (:mod:`.parser`) from the subcommand modules and turns errors into exit
codes; the subcommands import their shared parts from the private modules here, never from :mod:`delta_pin.cli`,
so the dependency runs one way (``cli`` → ``commands``).

Each subcommand module (:data:`.parser.SUBCOMMANDS`) has ``register(subparsers)`` (:mod:`._subcommand`) and
imports NumPy and the library only inside its handler: the parser, its options' types and defaults come from the
standard library and modules that import nothing (:mod:`delta_pin.mass_models`,
:mod:`delta_pin.cycle.drive_limits`), so ``--help``, ``--version``, a refused option and ``completion`` answer
at once (``tests/test_cli.py`` checks the modules they load). No subcommand imports another:
what two of them share is a private module below them (the robot options :mod:`._robot`, the trajectory options
:mod:`._trajectory`, a cycle's options :mod:`._cycle_inputs` and :mod:`._conveyor`, the closed loop's
:mod:`._control_loop`, …; ``lint-imports`` checks it). The promise every subcommand keeps (exit 2 and one line
for a bad input, no partial output file, a resource budget, progress) is stated in :mod:`._usage`; the parts
that keep it are private modules named for what they hold (``_values``, ``_inputs``, ``_outputs``,
``_writers``, ``_budget``, ``_progress``).
"""
