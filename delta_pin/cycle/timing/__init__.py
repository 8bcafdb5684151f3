"""Timings of a fixed path: the time law s(t) of a leg within the motors' envelope and the platform's caps.

Every backend takes the path's coefficients on its grid (:class:`~delta_pin.cycle.coefficients.PathDynamics`)
and the constraints (:class:`~.constraints.Limits`), and hands back a :class:`~.result.Timing` (the law, the
margins it was planned with, the margin check's rounds), as toppra's algorithms share their constraints and
path:

* :mod:`.constraints` — the torque–speed envelope at the arms, the platform caps, the grip limit, rate limits;
* :mod:`.result` — the result every backend returns;
* :mod:`.phase_plane`, :mod:`.phase_plane_steps` — minimum time: exact forward/backward passes and their steps;
* :mod:`.energy` — the time–energy trade-off J_κ (tridiagonal barrier method);
* :mod:`.jerk` — jerk- and torque-rate-limited minimum time (collocation, CasADi + IPOPT);
* :mod:`.rates` — a timed leg's jerk and torque rate, measured (the jerk check, the ``--json`` report);
* :mod:`.lspb` — the corner path's LSPB baseline (each straight segment a trapezoidal profile);
* :mod:`.moving_ends` — timings that start or end moving (a conveyor's pick or place);
* :mod:`.margin_check` — the planning margins raised where the torque bulges between grid points;
* :mod:`.grid` — grids graded by arc length, turning and time;
* :mod:`.solver_progress` — IPOPT's iterations reported to a callback.
"""
