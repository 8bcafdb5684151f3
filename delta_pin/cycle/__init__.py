"""Pick-and-place cycles and motor sizing.

* :mod:`.path` — PH-quintic pick-and-place paths (G2, vertical ends) and the thesis-style corner path;
* :mod:`.motor` — motor parameters (TOML), the torque–speed envelope, sizing metrics;
* :mod:`.coefficients` — τ = a(s)·s̈ + b(s)·ṡ² + c(s) along a path from the inverse dynamics;
* :mod:`.limits` — the envelope at the arms and platform caps;
* :mod:`.timelaw` — time laws on an arc-length grid;
* :mod:`.timing` — minimum-time timing (exact forward/backward phase-plane passes).
"""
