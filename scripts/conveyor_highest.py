"""The highest belt speeds of the conveyor cycle (the README's "Conveyor tracking" numbers and the tests' instance).

The default cycle (pick (−0.1525, 0, −0.6) m, place (0.1525, 0, −0.6) m, 1 kg, thesis robot, example motor)
picked off a belt along +y: the highest belt speed with an intercept in the pick window
(:func:`delta_pin.cycle.conveyor.plan.belt_speed_limit`, a root search of several minimum-time solves), what bounds
it, for the product starting at y₀ = 0 and at y₀ = 0.15 m on the command's default grid (1000 points), and for
y₀ = 0.15 m on the tests' 150-point grid.

    python scripts/conveyor_highest.py [--write docs/conveyor/highest.json]

``--write`` stores them: the tests plan at the stored 150-point speed (feasible, the pick at the window's end) and
just above it (no intercept), and re-run its search once (the slow tier); a test checks the README's numbers
against the stored 1000-point ones.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from tqdm import tqdm

PICK, PLACE, PAYLOAD_KG = (-0.1525, 0.0, -0.6), (0.1525, 0.0, -0.6), 1.0
CASES = (("readme_y0_0", 0.0, 1000), ("readme_y0_0.15", 0.15, 1000), ("tests_y0_0.15", 0.15, 150))
"""(key, y₀ [m], grid points per leg) of each stored speed."""


def highest(y0: float, n_points: int) -> dict:
    """The highest belt speed [m/s] from ``y0`` [m] on ``n_points`` per leg and what bounds it."""
    from delta_pin import ConveyorTask, CycleTask, DeltaParams, MotorParams, SolverOptions
    from delta_pin.cycle.conveyor.plan import belt_speed_limit

    task = ConveyorTask(CycleTask(PICK, PLACE, payload=PAYLOAD_KG), 0.5, belt_y0=y0)
    limit = belt_speed_limit(DeltaParams(), MotorParams.example(), task, SolverOptions(n_points=n_points))
    return {"y0_m": y0, "n_points": n_points, "speed_m_s": limit.speed, "bound": limit.bound}


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--write", type=Path, metavar="JSON", help="store the speeds in this file")
    args = parser.parse_args(argv)
    out = {key: highest(y0, n) for key, y0, n in tqdm(CASES, file=sys.stderr, disable=not sys.stderr.isatty())}
    for key, row in out.items():
        print(f"{key}: {row['speed_m_s']:.4f} m/s from y0 = {row['y0_m']:g} m on {row['n_points']} points "
              f"(bound: {row['bound']})")
    if args.write is not None:
        args.write.parent.mkdir(parents=True, exist_ok=True)
        args.write.write_text(json.dumps(out, indent=2) + "\n", encoding="utf-8")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
