"""meshcat is imported only where something is drawn, and at a moment a caller can choose."""

from __future__ import annotations

import subprocess
import sys

from helpers import REPO_ROOT

VIEWER_MODULES = ("frame_sampling", "html_export", "legend", "meshcat_import", "meshcat_server", "scene", "staging")


def loaded_drawing_modules(code: str) -> str:
    """Run ``code`` in a fresh interpreter; then whether meshcat or ``pinocchio.visualize`` is loaded."""
    done = subprocess.run([sys.executable, "-c", code + "; import sys; "
                           "print(any(m.startswith(('meshcat', 'pinocchio.visualize')) for m in sys.modules))"],
                          cwd=REPO_ROOT, capture_output=True, text=True, timeout=60)
    assert done.returncode == 0, done.stderr
    return done.stdout.strip()


def test_importing_the_package_does_not_import_meshcat():
    modules = ", ".join(f"delta_pin.viz.{name}" for name in VIEWER_MODULES)
    assert loaded_drawing_modules(f"import delta_pin, {modules}") == "False"


def test_import_drawing_modules_loads_them_now():
    assert loaded_drawing_modules("from delta_pin.viz.meshcat_import import import_drawing_modules; "
                                  "import_drawing_modules()") == "True"
