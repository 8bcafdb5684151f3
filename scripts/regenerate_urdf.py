"""Regenerate the committed URDFs of the thesis robot (``urdf/``), one per mass model.

Run from the repository root: ``python scripts/regenerate_urdf.py``. A test checks that the
committed files equal a fresh rendering, so run this after every change to the xacro
(``delta_pin/xacro/delta.urdf.xacro``; ``xacro/delta.urdf.xacro`` is a symlink to it).
"""

from pathlib import Path

from delta_pin.description import URDF_FILES, urdf_text

if __name__ == "__main__":
    out = Path(__file__).resolve().parent.parent / "urdf"
    for mass_model, name in URDF_FILES.items():
        (out / name).write_text(urdf_text(mass_model=mass_model), encoding="utf-8")
        print(f"wrote urdf/{name}")
