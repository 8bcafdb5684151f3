"""The bench table of ``docs/performance.md``: one run of ``scripts/bench.py``, stored and rendered.

``python scripts/docs_bench.py --run`` runs the whole bench (a few minutes), stores its figures in
``docs/performance/bench.json`` (with the machine's description and the run's wall time) and rewrites the block of
``docs/performance.md`` between ``<!-- bench:begin -->`` and ``<!-- bench:end -->``: a sentence naming the machine,
the yardstick ``rnea_us`` and its ratio to the 2 µs the targets are stated at, then the bench's table. Without
``--run`` it renders the block from the stored figures; ``--check`` only compares (exit 1 if stale), as a test does.
Timings are not repeatable, so the check is that the page shows the stored run, not that a new run agrees.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))  # the checkout this script belongs to
sys.path.insert(0, str(Path(__file__).resolve().parent))  # scripts/, also when a test loads this file
from docs_block import DocsBlock  # noqa: E402 - after the path it needs
from yardstick import REFERENCE_US  # noqa: E402

PAGE = ROOT / "docs" / "performance.md"
RESULT = ROOT / "docs" / "performance" / "bench.json"
BLOCK = DocsBlock(PAGE, "<!-- bench:begin -->", "<!-- bench:end -->")


def run(repeats: int) -> None:
    """Run the bench once and store its figures beside the machine and the run's wall time."""
    import bench

    start = time.perf_counter()
    figures = bench.measure(repeats)
    RESULT.parent.mkdir(parents=True, exist_ok=True)
    RESULT.write_text(json.dumps({
        "machine": f"{os.cpu_count()}-core {platform.machine()}", "python": platform.python_version(),
        "repeats": repeats, "wall_time_s": time.perf_counter() - start, "figures": figures}, indent=2) + "\n",
        encoding="utf-8")


def render() -> str:
    """The block for the stored run, markers included."""
    import bench

    stored = json.loads(RESULT.read_text(encoding="utf-8"))
    figures = stored["figures"]
    minutes, seconds = divmod(round(stored["wall_time_s"]), 60)
    scale = figures["rnea_us"] / REFERENCE_US
    intro = (f"Measured with `python scripts/bench.py` (medians of {stored['repeats']} repeats, every figure from one "
             f"run, {minutes} m {seconds:02d} s, on a {stored['machine']} machine, Python {stored['python']}, where "
             f"the yardstick — the bare `pin.rnea` call, `rnea_us` — took {figures['rnea_us']:.2f} µs, {scale:.2f}× "
             f"the {REFERENCE_US:g} µs the targets are stated at: divide a time by {scale:.2f} before comparing it "
             "with its target). Compare the rows of one run with each other; under load every figure grows. "
             "Stored in `docs/performance/bench.json`; `python scripts/docs_bench.py --run` measures anew.")
    return f"{BLOCK.begin}\n{intro}\n\n```text\n{bench.table(figures)}\n```\n{BLOCK.end}"


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--run", action="store_true", help="run the bench (minutes) and store its figures first")
    parser.add_argument("--repeats", type=int, default=5, help="repeats per measurement (median), with --run")
    parser.add_argument("--check", action="store_true", help="only compare; exit 1 if the page is stale")
    args = parser.parse_args(argv)
    if args.run:
        run(args.repeats)
    block = render()
    code = BLOCK.update(block, args.check, "docs_bench.py")
    if not args.check:
        print(f"wrote {BLOCK.name}'s bench block from {RESULT.relative_to(ROOT)}")
    return code


if __name__ == "__main__":
    sys.exit(main())
