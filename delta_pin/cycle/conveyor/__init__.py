"""Conveyor tracking: picking products off a moving belt (and optionally placing them on a second one).

* :mod:`.task` — the conveyor task (belts, grip time, y₀) and its constants;
* :mod:`.geometry` — the tracking fillets, the grip line, the legs' paths, the belt line's reach, the pick window;
* :mod:`.leg_timing` — the robots of the legs and their minimum-time timing with moving ends;
* :mod:`.intercept` — where the robot meets the product (the root-find on the pick's y);
* :mod:`.plan` — the conveyor cycle and the highest belt speed (confirmed by plans);
* :mod:`.sweep` — picks/min and the pick window against the belt speed.

The belt
--------
The product rides a belt along +y at speed U [m/s], on the line x = x_pick, z = z_pick (the task's pick
point gives x and z). It is at y = y₀ (``belt_y0``, default the task's pick y) when the robot leaves the
place for it. The place is static or on a second belt along +y at U₂ through the place point.

The motion
----------
A moving belt end of a leg is a **tracking stretch**: the platform meets the belt line with the belt's
velocity (0, U, 0), stays with it for the grip time T at exactly that velocity (a straight line of
length U·T timed at constant ṡ = U), then rises off it. Around it the paths are those of
:mod:`delta_pin.cycle.path`, joined where the tangent is vertical (the one direction every vertical
plane shares, :func:`~delta_pin.cycle.path.join_paths`):

    … → (down, vertical) — descent fillet in the belt's plane → pick, moving at U along +y
      → grip line (U·T along +y) → rise fillet in the belt's plane → (up, vertical) → …

The descent fillet is the PH fillet of the static path mirrored in z (vertical down to horizontal +y,
zero curvature at both ends, so every joint stays G2), dropping :data:`TRACK_RISE` × h (h the lift
``height``) over :data:`TRACK_SPAN` × h along the belt; the rise fillet is its mirror image. The part between
the belts' fillets (or the static ends) is the static PH path lifting the rest of h, so the travel height is
the static cycle's, max(z_pick, z_place) + h. A belt at rest is a static end, as
in the static cycle, with no dwell (the static cycle has none): with both belts at rest the plan *is* the
static cycle of :func:`~delta_pin.cycle.planner.plan_cycle` (a test checks the cycle time to 1e-9 s).

Each leg is timed by the phase-plane minimum-time solver with its boundary path speeds (ṡ = U at a
moving end, 0 at a static one; :func:`~delta_pin.cycle.timing.phase_plane.time_optimal`'s ``ends``). The cycle starts
at the pick instant: legs ``grip`` (loaded), ``pick→place`` (loaded), ``release`` (loaded, a moving place
only), ``place→pick`` (empty); it is a :class:`~delta_pin.cycle.solution.Cycle` like the static one.

The intercept
-------------
The pick point moves with the product, so it is found by a root-find on the pick's y, y_k: the return
leg (place → pick at y_k, arriving at U) takes T_ret(y_k), and the product must be there then:

    g(y_k) = y_k − y₀ − U·T_ret(y_k) = 0,   y_k ∈ [y₀, y_hi(U)].

g(y₀) = −U·T_ret < 0 and g′ = 1 − U·T′_ret ≈ 1 (T_ret changes slowly with y_k), so a secant iteration
from y₀ and the first fixed-point step y₀ + U·T_ret(y₀) converges in a few steps (each one minimum-time
solve of the return leg). With products spaced so that the robot takes one per cycle, each leaves the
place with the next product at y₀: the same intercept every cycle, the periodic steady state.

The **pick window** is the interval of pick points y_k at which the pick and the whole tracking stretch
lie on the reachable part of the belt line [y_a, y_b] (the effective workspace: joint, singularity and
box limits, at the pick's x and z): the descent's span before the pick, the grip line U·T and the rise's
span after it, so y_k ∈ [y_a + w, y_b − U·T − w] with w = TRACK_SPAN·h. No intercept exists when
g(y_hi) < 0: the belt carries the product out of the window before the robot can reach it. The
**highest belt speed** solves g = 0 at the window's end y_hi(U) = y_b − w − U·T, i.e.
U = (y_b − w − y₀)/(T + T_ret(y_hi(U))), by fixed-point iteration in U (contracting: T_ret varies slowly).
"""
