"""Simulation: forward dynamics driven by torques, in Pinocchio and in MuJoCo, and plant stability.

* :mod:`~delta_pin.sim.replay` — Pinocchio's constrained forward dynamics (RK4 + Baumgarte);
* :mod:`~delta_pin.sim.mujoco_engine` — MuJoCo (optional extra): rigid inverse cross-check and replay;
* :mod:`~delta_pin.sim.stability` — the closed-loop dynamics linearized at rest, growth-rate fits.

Imports the core, :mod:`delta_pin.dynamics` and :mod:`delta_pin.export` (the MJCF).
"""
