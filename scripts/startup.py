"""Start-up times of the command line and the package, as whole fresh processes (``scripts/bench.py`` reports them).

* ``startup_help_s``: ``delta-pin --help``, the console script's entry (:func:`delta_pin.cli.run`) in a new
  interpreter, from its start to its exit;
* ``startup_import_s``: ``python -c "import delta_pin"``.

Each is the median of at least 5 runs after one warm-up run, with the checkout's package first on the path and its
bytecode cache in use (``PYTHONDONTWRITEBYTECODE`` is dropped for these processes: an installed package runs from
compiled bytecode; the warm-up writes it if missing). A baseline checkout (another branch's tree, e.g. a copy of
``main``) can be measured in the same run, to compare before and after on the same machine at the same moment.
"""

from __future__ import annotations

import os
import statistics
import subprocess
import sys
import time
from pathlib import Path

from yardstick import REFERENCE_US  # scripts/ is on the path when a script runs

ROOT = Path(__file__).resolve().parent.parent
"""This checkout: its ``delta_pin`` is the one measured by default."""

ENTRY = "import sys; from delta_pin.cli import run; sys.argv[0] = 'delta-pin'; run()"
"""What the ``delta-pin`` console script runs."""

COMMANDS = {"startup_help_s": ["-c", ENTRY, "--help"], "startup_import_s": ["-c", "import delta_pin"]}


def startup_times(repeats: int = 5, checkout: Path = ROOT) -> dict[str, float]:
    """Median wall time [s] of each process of :data:`COMMANDS` (at least 5 runs) with ``checkout``'s package."""
    env = {key: value for key, value in os.environ.items() if key != "PYTHONDONTWRITEBYTECODE"}
    env["PYTHONPATH"] = os.pathsep.join(filter(None, [str(checkout), os.environ.get("PYTHONPATH")]))
    out = {}
    for key, args in COMMANDS.items():
        def once(args: list[str] = args) -> None:
            subprocess.run([sys.executable, *args], env=env, cwd=checkout, check=True, stdout=subprocess.DEVNULL)

        once()  # warm-up: the bytecode cache
        times = []
        for _ in range(max(5, repeats)):
            start = time.perf_counter()
            once()
            times.append(time.perf_counter() - start)
        out[key] = statistics.median(times)
    return out


def startup_run(repeats: int, baseline: Path | None = None) -> dict[str, float]:
    """The start-up times of :mod:`startup` [s], and with ``baseline`` those of that checkout (``*_baseline_s``)."""
    out = startup_times(repeats)
    if baseline is not None:
        before = startup_times(repeats, baseline)
        out |= {key.removesuffix("_s") + "_baseline_s": t for key, t in before.items()}
    return out


def startup_rows(r: dict[str, float]) -> list[tuple[str, str, str]]:
    """The start-up rows: each time, and at the 2 µs yardstick (divided by ``rnea_us`` / 2) against its target."""
    rows = []
    for key, what, target in (("startup_help", "delta-pin --help", 0.25), ("startup_import", "import delta_pin", 0.3)):
        for suffix, whose in (("_s", ""), ("_baseline_s", ", baseline checkout")):
            if key + suffix in r:
                scaled = r[key + suffix] / (r["rnea_us"] / REFERENCE_US)
                rows.append((f"start-up: {what} (whole process{whose})", f"{r[key + suffix]:.3f} s",
                             f"{scaled:.3f} s at 2 µs (target ≤ {target})"))
    return rows
