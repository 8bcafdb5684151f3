"""Files other tools open: the MJCF of the delta (:mod:`~delta_pin.export.mjcf`, needs no MuJoCo).

Imports only the core (and :mod:`delta_pin.dynamics` where an export needs torques).
"""
