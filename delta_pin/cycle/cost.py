"""What planning a cycle costs, for the estimates a command checks against its budget before any solve.

Each constant is an upper bound per unit of the planner's work, measured on the thesis robot's cycles (the
measured values are stated with each); the estimates multiply them by the grid points per leg
(:class:`~delta_pin.cycle.task.SolverOptions`), the legs and the solves. Samples count the kinematic and
inverse-dynamics evaluations; memory is in bytes.
"""

from __future__ import annotations

PLAN_SAMPLES_PER_POINT = 60
"""Kinematic and inverse-dynamics samples the minimum-time timing evaluates per grid point of a leg
(coefficients, graded grid, margin check; measured 18–61, most on small grids)."""

PLAN_BYTES_PER_POINT = 5_000
"""Memory per grid point of a leg [bytes] (the timing's coefficients and per-step lists; measured 3.2 KB)."""

RATE_SAMPLES_PER_POINT = 400
"""Kinematic and inverse-dynamics samples the rate-limited solve adds per grid point of a leg (the derivatives
along s, and per margin round the check's 13 instants × 3 of every interval; up to about 8 rounds)."""

RATE_BYTES_PER_POINT = 60_000
"""Memory of the rate-limited solve per grid point of one leg [bytes] (CasADi's expressions and IPOPT's sparse
factorization; measured about 30 KB)."""

BASE_BYTES = 100e6
"""Memory of the model and solver set-up [bytes]."""

SOLVES_PER_PLAN = 12
"""Minimum-time solves of one conveyor plan, for the budget: the intercept's secant steps (measured 4–6) and
the legs, with room."""

SOLVES_MAX_SPEED = 12
"""Solves of the highest-belt-speed search, for the budget (measured 4–8)."""
