"""Figures of the workspace analysis, after the seed's four-panel figure (matplotlib, Agg).

(a) reachable points within the passive-angle limits, coloured by z;
(b) of those, the points |det J_x| ≤ det_jx_min removes (green) among the rest (blue);
(c) the same for |det J_θ| ≤ det_jtheta_min, and (orange) σ_min/σ_max ≤ dexterity_min where that margin is
    in force (a robot given by its geometry, :data:`~delta_pin.derived_limits.ROBOT_LIMITS`);

The counts of (b) and (c) are *sequential* (among the points within the angle limits), while the
summary's ``removed`` counts are *independent* (over all reachable points, overlapping): each
legend gives both, so that the figure and the table of one run never contradict each other.
(d) the XZ view: points within the angle limits (grey) and the effective workspace (red), with
    the largest usable cylinder and box outlined.

Large clouds are thinned to a fixed number of points per panel by a regular stride (so the figure
is deterministic and quick to draw); each panel says how many points it stands for.
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from ..analysis.workspace import WorkspaceResult

if TYPE_CHECKING:
    from matplotlib.axes import Axes
    from mpl_toolkits.mplot3d import Axes3D

MAX_POINTS_PER_SET = 20_000  # per drawn set: enough to see the shape, small enough to draw fast


def plot_workspace(result: WorkspaceResult, path: str | Path, *, dpi: int = 110) -> Path:
    """Draw the four panels into one PNG at ``path`` and return the path."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    path = Path(path)
    params = result.params
    angles_ok = ~result.violates("theta2", "theta3")
    p = result.points_m
    fig = plt.figure(figsize=(13, 10.5))
    fig.suptitle(
        f"Workspace of the delta (L1 = {params.L1} m, L2 = {params.L2} m, RA = {params.RA} m, RB = {params.RB} m): "
        f"{result.grid_points} motor-angle combinations, step {np.degrees(params.theta1_step):.4g}°",
        fontsize=11,
    )

    ax = fig.add_subplot(2, 2, 1, projection="3d")
    shown = _thin(p[angles_ok])
    cloud = ax.scatter(*shown.T, c=shown[:, 2], cmap="viridis", s=1.5, linewidths=0)
    fig.colorbar(cloud, ax=ax, shrink=0.6, pad=0.12, label="z [m]")
    _label_3d(ax, f"(a) reachable within the θ2, θ3 limits ({np.count_nonzero(angles_ok)} points)")

    labels = {"det_jx": f"|det J_x| ≤ {params.det_jx_min:g}", "det_jtheta": f"|det J_θ| ≤ {params.det_jtheta_min:g} m³",
              "dexterity": f"σ_min/σ_max ≤ {params.dexterity_min:g}"}
    # (c) adds the dexterity margin where it is in force (a robot given by its geometry): it is 0 at both kinds
    # of singularity
    shown_dexterity = params.dexterity_min > 0.0 or result.removed["dexterity"] > 0
    panels = [("b", "singularities J_x ≈ 0", ["det_jx"]),
              ("c", "singularities J_θ ≈ 0" + (" and the dexterity margin" if shown_dexterity else ""),
               ["det_jtheta", *(["dexterity"] if shown_dexterity else [])])]
    for index, (letter, title, names) in enumerate(panels):
        ax = fig.add_subplot(2, 2, 2 + index, projection="3d")
        removed = {name: angles_ok & result.violates(name) for name in names}
        kept = angles_ok & ~np.logical_or.reduce(list(removed.values()))
        ax.scatter(*_thin(p[kept]).T, color="tab:blue", s=1.5, alpha=0.4, linewidths=0,
                   label="within the angle limits")
        for name, colour in zip(names, ("tab:green", "tab:orange"), strict=False):
            ax.scatter(*_thin(p[removed[name]]).T, color=colour, s=2.0, linewidths=0,
                       label=f"removed: {labels[name]}: {np.count_nonzero(removed[name])} of these\n"
                             f"({result.removed[name]} of all reachable points, the table's count)")
        ax.legend(loc="upper left", fontsize=8, markerscale=5)
        _label_3d(ax, f"({letter}) {title} against the angle limits")

    xz = fig.add_subplot(2, 2, 4)
    within, effective = _thin(p[angles_ok]), _thin(result.effective_points_m)
    xz.scatter(within[:, 0], within[:, 2], color="0.75", s=1.0, linewidths=0, label="within the angle limits")
    xz.scatter(effective[:, 0], effective[:, 2], color="tab:red", s=1.5, linewidths=0,
               label=f"effective workspace ({result.effective} points)")
    _outline(xz, result)
    xz.set_xlabel("x [m]")
    xz.set_ylabel("z [m]")
    xz.set_aspect("equal", adjustable="datalim")
    xz.grid(True, linewidth=0.3)
    xz.legend(loc="lower left", fontsize=8, markerscale=5)
    xz.set_title(f"(d) XZ view; volume ≈ {result.volume_m3:.4g} m³", fontsize=10)

    fig.tight_layout(rect=(0, 0, 1, 0.96))
    fig.savefig(path, dpi=dpi)
    plt.close(fig)
    return path


def _thin(points: np.ndarray) -> np.ndarray:
    """At most MAX_POINTS_PER_SET points, every k-th one (deterministic)."""
    stride = max(1, -(-len(points) // MAX_POINTS_PER_SET))
    return points[::stride]


def _label_3d(ax: Axes3D, title: str) -> None:
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_zlabel("z [m]")
    ax.set_title(title, fontsize=10)
    ax.tick_params(labelsize=7)


def _outline(ax: Axes, result: WorkspaceResult) -> None:
    """The usable cylinder and box as rectangles in the XZ plane (y = 0); one rectangle, labelled as both,
    where they coincide (the box clipped by the workspace box to the cylinder's section)."""
    outlines: list[tuple[tuple[float, float, float], str, list[str]]] = []
    for solid, half, style, name in ((result.cylinder, result.cylinder.radius_m, "-", "cylinder"),
                                     (result.box, 0.5 * result.box.width_m, "--", "box")):
        if solid.height_m <= 0.0:
            continue
        rect = (half, solid.z_min_m, solid.z_max_m)
        same = [o for o in outlines if np.allclose(o[0], rect, rtol=0.0, atol=1e-9)]
        if same:
            same[0][2].append(name)
            continue
        outlines.append((rect, style, [name]))
    for (half, z0, z1), style, names in outlines:
        xs = [-half, half, half, -half, -half]
        zs = [z0, z0, z1, z1, z0]
        label = " = ".join(f"largest {n}" for n in names)
        ax.plot(xs, zs, style, color="black", linewidth=1.0, label=f"{label}: {2 * half:.3f} m × {z1 - z0:.3f} m")
