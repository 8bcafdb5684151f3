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
