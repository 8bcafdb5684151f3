"""The machine's speed in one number: ``python scripts/yardstick.py`` prints ``rnea_us``.

``rnea_us`` is the median cost [µs] of one bare Python ``pin.rnea`` call on the thesis robot's
lumped Pinocchio model, over the samples of thesis trajectory 5 (10 000 samples, median of 5
repeats after a warm-up). Time targets of the project (the test suite, the benchmarks) are stated
for a machine where this figure is 2 µs; on a slower day a measured time is compared after
dividing it by ``rnea_us / 2``. ``scripts/bench.py`` reports the same figure through this module,
the test suite prints it in its header and ``.ci/run`` prints it with the run's wall time.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time

SAMPLES = 10_000
REFERENCE_US = 2.0  # the yardstick the project's time targets are stated at


def rnea_us(samples: int = SAMPLES, repeats: int = 5) -> float:
    """Median wall time [µs] of one Python ``pin.rnea`` call on the thesis robot (lumped model)."""
    import pinocchio as pin

    from delta_pin import DeltaParams, builtin_trajectory
    from delta_pin.dynamics import delta_model

    params = DeltaParams()
    spec = builtin_trajectory(5, params, dt=1e-3)
    traj = builtin_trajectory(5, params, dt=spec.profile.duration / (samples - 1))
    model = delta_model(params, "lumped")
    q, v, a = model.to_generalized(traj.joints)
    n = len(traj)

    def run() -> None:
        for k in range(n):
            pin.rnea(model.model, model.data, q[k], v[k], a[k])

    run()  # warm-up
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        run()
        times.append(time.perf_counter() - start)
    return statistics.median(times) / n * 1e6


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--wall-s", type=float, help="also print this wall time [s] scaled to the 2 µs yardstick")
    args = parser.parse_args(argv)
    us = rnea_us()
    line = f"yardstick: rnea_us = {us:.2f} µs (one pin.rnea call; targets are stated at {REFERENCE_US:g} µs)"
    if args.wall_s is not None:
        scaled = args.wall_s / (us / REFERENCE_US)
        line += f"; wall {args.wall_s:.0f} s = {scaled:.0f} s at {REFERENCE_US:g} µs"
    print(line)
    return 0


if __name__ == "__main__":
    sys.exit(main())
