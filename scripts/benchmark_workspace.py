"""Time the workspace analysis and measure its peak memory (benchmarks are not tests).

Run from the repository root: ``python scripts/benchmark_workspace.py [STEP_DEG ...]`` (default:
5 and 1). Each step runs in a fresh interpreter, so its peak resident memory (max RSS) is its own.
The CPU time next to the wall time shows whether other processes shared the cores.
The issue's targets: the 5° grid under 0.5 s, the 1° grid under 10 s and 2 GB on two cores.
"""

import json
import subprocess
import sys

_CHILD = """
import json, resource, sys, time
from delta_pin import DeltaParams
from delta_pin.workspace import estimate_volume, evaluate_grid, largest_box, largest_cylinder

params = DeltaParams().replace(theta1_step_deg=float(sys.argv[1]))
start, cpu = time.perf_counter(), time.process_time()
points, _, _ = evaluate_grid(params)
grid_s, grid_cpu_s = time.perf_counter() - start, time.process_time() - cpu
start = time.perf_counter()
estimate_volume(params), largest_cylinder(params), largest_box(params)
cartesian_s = time.perf_counter() - start
print(json.dumps({"grid_s": grid_s, "grid_cpu_s": grid_cpu_s, "cartesian_s": cartesian_s, "grid_points": len(points),
                  "max_rss_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0}))
"""


def measure(step_deg: float) -> dict:
    done = subprocess.run([sys.executable, "-c", _CHILD, str(step_deg)], capture_output=True, text=True, check=True)
    return json.loads(done.stdout)


if __name__ == "__main__":
    for step in [float(a) for a in sys.argv[1:]] or [5.0, 1.0]:
        m = measure(step)
        print(f"step {step:g}°: grid of {m['grid_points']} reachable points {m['grid_s']:.2f} s "
              f"(CPU {m['grid_cpu_s']:.2f} s), "
              f"volume + cylinder + box {m['cartesian_s']:.2f} s, peak memory {m['max_rss_mb']:.0f} MB")
