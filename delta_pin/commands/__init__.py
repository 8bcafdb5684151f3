"""Subcommands of the ``delta-pin`` command line, one module each (see :mod:`delta_pin.cli`)."""
