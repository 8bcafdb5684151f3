"""Regenerate the README's picture of the robot: ``python scripts/readme_picture.py [--out docs/delta.png]``.

Writes the viewer's self-contained HTML (``delta-pin view --html``: the default pick-and-place cycle's first
frame, with the workspace overlay and the arms coloured by their motor torques) and renders it with
Debian's headless Chromium (software WebGL, no network, a fresh profile) to a PNG. Needs ``chromium``
(``apt-get install -y chromium``).
"""

from __future__ import annotations

import argparse
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
WINDOW = (1200, 900)  # px, the 4:3 the viewer frames its camera for


def render(page: Path, out: Path, window: tuple[int, int] = WINDOW) -> None:
    """Screenshot ``page`` in headless Chromium to ``out`` (PNG)."""
    exe = shutil.which("chromium") or shutil.which("chromium-browser")
    if exe is None:
        sys.exit("readme_picture: Chromium not found (apt-get install -y chromium)")
    with tempfile.TemporaryDirectory() as profile:
        cmd = [exe, "--headless", "--no-sandbox", "--use-gl=swiftshader", "--enable-unsafe-swiftshader",
               "--disable-gpu", "--disable-background-networking", "--disable-component-update", "--no-first-run",
               "--hide-scrollbars", f"--user-data-dir={profile}", f"--window-size={window[0]},{window[1]}",
               "--virtual-time-budget=5000", f"--screenshot={out.resolve()}", page.resolve().as_uri()]
        done = subprocess.run(cmd, capture_output=True, text=True, timeout=120)
    if done.returncode != 0 or not out.exists():
        sys.exit(f"readme_picture: Chromium failed: {done.stderr[-1000:]}")


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=ROOT / "docs" / "delta.png",
                        help="the PNG (default docs/delta.png)")
    args = parser.parse_args(argv)
    sys.path.insert(0, str(ROOT))
    from delta_pin import CycleTask, DeltaModel, MotorParams, plan_cycle, write_html

    model = DeltaModel()
    cycle = plan_cycle(model.params, MotorParams.example(),
                       CycleTask([-0.1525, 0.0, -0.6], [0.1525, 0.0, -0.6], payload=1.0))
    args.out.parent.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory() as scratch:
        page = Path(scratch) / "delta.html"
        write_html(page, model, motion=cycle, play=False, workspace=True, torque_colors=True,
                   title="delta_pin: the default pick-and-place cycle")
        render(page, args.out)
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
