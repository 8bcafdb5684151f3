"""Figures of a picking line (Agg) and its animation in the viewer.

* :func:`gantt_figure` — each robot's timeline: its return legs, grips and loaded legs, failed picks marked;
* :func:`sweep_figure` — missed fraction against arrival rate, one panel per strategy, a curve per robot count;
* :func:`tolerance_figure` — failed fraction against the camera's noise for several gripper tolerances, the
  simulation's points over the normal distribution's curve;
* :func:`windings_figure` — each robot's winding temperatures over a run, its limit and the equilibrium of the
  run's load;
* :func:`line_html` — several robots on one belt with the products as boxes, one self-contained HTML page
  (the viewer's offline export, :mod:`delta_pin.viz.html_export`).

In the animation each robot's platform follows the conveyor planner's paths of its legs
(:func:`~delta_pin.cycle.conveyor.geometry.return_path`, ``outward_path``) between the simulation's instants —
leaving the place, the pick, back at the place — timed along each path by a smooth rest-to-rest profile, not by
the planner's time law (the instants are the simulation's; the speeds between them are drawn, not planned).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path
from types import ModuleType
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from ..line.description import Line
    from ..line.results import LineResult
    from ..line.sweep import SweepPoint
    from ..line.windings import RobotWindings

#: Most simulated seconds the animation shows (its frames are recorded, so a long run would make a huge page).
MAX_ANIMATION_S = 10.0

#: Frames per second of the animation [1/s].
ANIMATION_FPS = 20.0

_PRODUCT_SIZE = 0.04  # drawn edge of a product box [m]


def _pyplot() -> ModuleType:
    """``matplotlib.pyplot`` on the Agg backend (selected before pyplot is first imported)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def gantt_figure(result: LineResult, path: str | Path, span: float | None = 30.0) -> Path:
    """Each robot's timeline over the first ``span`` seconds (None: the whole run): the return leg (place →
    pick), the grip and the loaded leg back to the place as bars, a failed pick in red; arrivals as ticks."""
    plt = _pyplot()
    m = len(result.robots)
    end = result.horizon_s if span is None else min(span, result.horizon_s)
    fig, ax = plt.subplots(figsize=(12, 1.2 + 0.7 * m))
    for a in result.attempts:
        if a.launch > end:
            continue
        y = m - a.robot
        ax.broken_barh([(a.launch, a.pick - a.launch)], (y - 0.35, 0.7), color="tab:blue")
        ax.broken_barh([(a.pick, a.place - a.pick)], (y - 0.35, 0.7), color="tab:orange" if a.success else "tab:red")
    arrivals = result.events[(result.events[:, 3] == 0) & (result.events[:, 0] <= end), 0]
    ax.vlines(arrivals, m + 0.6, m + 0.9, color="0.4", linewidth=0.8)
    ax.set_yticks([m - k for k in range(m)] + [m + 0.75],
                  [f"robot {k + 1}" for k in range(m)] + ["arrivals"])
    ax.set_xlim(0.0, end)
    ax.set_xlabel("time [s]")
    ax.set_title(f"{result.strategy}: {result.throughput_per_min:.1f} picks/min, missed "
                 f"{100 * result.missed_fraction:.2f} %, failed {100 * result.failed_fraction:.2f} % "
                 "(blue: place → pick; orange: grip and pick → place; red: a failed pick)")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return Path(path)


def sweep_figure(points: Sequence[SweepPoint], path: str | Path, *, limit: float | None = 0.001) -> Path:
    """Missed fraction against arrival rate: a panel per strategy, a curve per robot count; ``limit``: a dashed
    line at that missed fraction (default 0.1 %)."""
    plt = _pyplot()
    strategies = list(dict.fromkeys(p.strategy for p in points))
    counts = sorted({p.robots for p in points})
    fig, axes = plt.subplots(1, len(strategies), figsize=(4.5 * len(strategies), 4), sharey=True, squeeze=False)
    for ax, s in zip(axes[0], strategies, strict=True):
        for n in counts:
            mine = sorted((p.rate_per_min, p.missed_fraction) for p in points if p.strategy == s and p.robots == n)
            if mine:
                ax.plot(*zip(*mine, strict=True), marker="o", label=f"{n} robot{'s' if n > 1 else ''}")
        if limit is not None:
            ax.axhline(limit, color="0.5", linestyle="--", linewidth=0.8)
        ax.set_title(s)
        ax.set_xlabel("arrival rate [products/min]")
        ax.grid(True, alpha=0.3)
        ax.legend()
    axes[0][0].set_ylabel("missed fraction")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return Path(path)


def tolerance_figure(rows: Sequence[tuple[float, float, float]], path: str | Path) -> Path:
    """Failed fraction against the camera's noise σ [m]: ``rows`` of (tolerance [m], σ [m], simulated failed
    fraction) as points, one colour per tolerance, over exp(−ε²/(2σ²)) drawn as a curve."""
    from ..line.camera import failure_probability

    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(6.5, 4.2))
    for k, tol in enumerate(sorted({r[0] for r in rows})):
        mine = sorted((s, f) for t, s, f in rows if t == tol)
        sig = np.linspace(1e-6, max(s for s, _ in mine), 200)
        colour = f"C{k}"
        ax.plot(1e3 * sig, [failure_probability(tol, s) for s in sig], color=colour, linewidth=1,
                label=f"ε = {1e3 * tol:g} mm: exp(−ε²/2σ²)")
        ax.plot([1e3 * s for s, _ in mine], [f for _, f in mine], "o", color=colour)
    ax.set_xlabel("camera noise σ per axis [mm]")
    ax.set_ylabel("failed picks / attempts")
    ax.set_title("failed picks: simulated (points) and the normal distribution's value")
    ax.grid(True, alpha=0.3)
    ax.legend()
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return Path(path)


# ---------------------------------------------------------------------------- the animation
def windings_figure(windings: Sequence[RobotWindings], path: str | Path, strategy: str = "") -> Path:
    """A panel per robot: its three windings' temperature over the run [°C], the limit (dashed red) and each
    winding's equilibrium at the run's load (dotted, where it is finite and within twice the limit's rise)."""
    from .figure_style import MOTOR_COLOURS, pyplot

    plt = pyplot()
    m = len(windings)
    fig, axes = plt.subplots(m, 1, figsize=(10, 1.2 + 2.0 * m), sharex=True, squeeze=False)
    for k, (w, ax) in enumerate(zip(windings, axes[:, 0], strict=True)):
        for j in range(3):
            ax.plot(w.t, w.temp_c[:, j], color=MOTOR_COLOURS[j], linewidth=1.0, label=f"motor {j + 1}")
            steady = w.steady_c[j]
            if np.isfinite(steady) and steady < 2.0 * w.max_temp_c:
                ax.axhline(steady, color=MOTOR_COLOURS[j], linestyle=":", linewidth=0.9)
        ax.axhline(w.max_temp_c, color="tab:red", linestyle="--", linewidth=1.0, label="limit")
        hot = ", ".join("runaway" if not np.isfinite(v) else f"{v:.0f}" for v in w.steady_c)
        ax.set_title(f"robot {k + 1}: from {w.start}, peak {w.peak_c.max():.1f} °C; at this load {hot} °C"
                     + (" — overheats" if w.overheats else ""), fontsize=9)
        ax.set_ylabel("winding [°C]")
        ax.legend(loc="upper left", fontsize=7, ncol=4)
    axes[-1, 0].set_xlabel("time [s]")
    fig.suptitle(f"winding temperatures pick by pick{f' ({strategy})' if strategy else ''}; dotted: the "
                 "equilibrium of the run's mean load", fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return Path(path)


def _smooth(x: np.ndarray) -> np.ndarray:
    """A rest-to-rest profile 0 → 1 on [0, 1] (cubic smoothstep)."""
    x = np.clip(x, 0.0, 1.0)
    return x * x * (3.0 - 2.0 * x)


def robot_platform(line: Line, result: LineResult, robot: int, t: np.ndarray) -> np.ndarray:
    """The platform of ``robot`` (0-based) at times t (F,) [s] in its line frame, (F, 3) [m] (module doc)."""
    from ..cycle.conveyor.geometry import belt_line, outward_path, return_path
    from ..line.durations import station_robot

    base = station_robot(line, line.robots[robot])
    places = np.asarray(base.places)
    p = np.repeat(places[:1], len(t), axis=0)
    grip = line.gripper.grip_time
    for a in result.attempts:
        if a.robot == robot and a.place <= t[0]:
            p[:] = places[a.place_to]  # where the robot waits, until a later attempt moves it
        if a.robot != robot or a.launch > t[-1] or a.place < t[0]:
            continue
        come, go = base.at(a.gripper_u, a.place_from), base.at(a.gripper_u, a.place_to)
        p[t >= a.place] = places[a.place_to]
        legs = ((a.launch, a.pick, return_path(come, a.gripper_y)),
                (a.pick, a.pick + grip, belt_line(go.pick_point(a.gripper_y), go.grip_length())),
                (a.pick + grip, a.place, outward_path(go, a.gripper_y)))
        for start, stop, path in legs:
            inside = (t >= start) & (t < stop)
            if np.any(inside):
                share = (t[inside] - start) / (stop - start)
                s = path.length * (share if stop - start == grip else _smooth(share))
                p[inside] = path.evaluate(s)[0]
    return p


def line_html(line: Line, result: LineResult, path: str | Path, span: float = MAX_ANIMATION_S,
              fps: float = ANIMATION_FPS, robots: Sequence[int] | None = None) -> Path:
    """The first ``span`` seconds of the run as one self-contained HTML page (module doc): every robot's arms,
    rods and platform over one belt (along the world's y), the products as boxes riding it, carried from their
    pick to the place, and their place. ``robots``: the robots drawn (0-based; default all), the view unchanged."""
    import meshcat.geometry as mg
    from meshcat.animation import Animation, AnimationTrack

    from ..export.tf_tree import quaternions_xyzw
    from ..kinematics import inverse_kinematics
    from ..line.durations import station_robot
    from .html_export import offline_visualizer, scene_html
    from .mechanism import MechanismStyle, part_poses, static_part_poses
    from .staging import aim

    end = min(span, result.horizon_s)
    t = np.arange(0.0, end + 0.5 / fps, 1.0 / fps)
    keys = (t * fps).tolist()
    viewer = offline_visualizer()
    root = viewer["line"]
    animation = Animation(default_framerate=fps)
    belt = line.belt
    s_min = -0.5
    s_max = line.robots[-1].position + 1.0
    root["belt"].set_object(mg.Box([belt.width, s_max - s_min, 0.01]), mg.MeshLambertMaterial(color=0x555555))
    root["belt"].set_transform(_translation([belt.centre_x, 0.5 * (s_min + s_max), belt.z - 0.005 - 0.5 * 0.02]))
    cam = line.camera
    root["camera_view"].set_object(mg.Box([belt.width, cam.field_of_view, 0.002]),
                                   mg.MeshLambertMaterial(color=0x9467BD, opacity=0.5, transparent=True))
    root["camera_view"].set_transform(_translation([belt.centre_x, cam.position + 0.5 * cam.field_of_view,
                                                    belt.z - 0.004]))
    platforms = {}
    for k, station in enumerate(line.robots):
        p = robot_platform(line, result, k, t)
        platforms[k] = p
        if robots is not None and k not in robots:
            continue
        params = station_robot(line, station).params
        style = MechanismStyle.for_robot(params)
        node = root[f"robot{k + 1}"]
        node.set_transform(_translation([0.0, station.position, 0.0]))
        node["base"].set_object(mg.Cylinder(0.01, params.RA * 1.2), mg.MeshLambertMaterial(color=0x3C4046))
        node["base"].set_transform(_rotation_x(math.pi / 2))
        for name, pose in static_part_poses(params, style).items():
            node[name].set_object(mg.Cylinder(style.motor_length, style.motor_radius),
                                  mg.MeshLambertMaterial(color=0x3C4046))
            node[name].set_transform(pose)
        for b, place in enumerate(station.place_points):
            node[f"tray{b + 1}"].set_object(mg.Box([0.12, 0.12, 0.01]), mg.MeshLambertMaterial(color=0x8C564B))
            node[f"tray{b + 1}"].set_transform(_translation(np.asarray(place) - [0.0, 0.0, 0.03]))
        theta = inverse_kinematics(params, p)
        poses = part_poses(params, theta, p, style)
        shapes = {"arm": (mg.Box([params.L1, style.arm_width, style.arm_depth]), 0xED7519),
                  "rod": (mg.Cylinder(params.L2, style.rod_radius), 0xBFC7D1),
                  "ball": (mg.Sphere(style.ball_radius), 0x262626),
                  "elbow_axle": (mg.Cylinder(style.rod_spacing, 0.8 * style.ball_radius), 0x262626),
                  "platform_axle": (mg.Cylinder(style.rod_spacing, 0.8 * style.ball_radius), 0x2666CC)}
        for name, frames in poses.items():
            kind = next(s for s in ("elbow_axle", "platform_axle", "arm", "rod", "ball") if name.startswith(s))
            geometry, colour = shapes[kind]
            node[name].set_object(geometry, mg.MeshLambertMaterial(color=colour))
            node[name].set_transform(frames[0])
            _track(animation, node[name], keys, frames[:, :3, 3], quaternions_xyzw(frames[:, :3, :3]),
                   AnimationTrack)
        disc = node["platform"]
        disc.set_object(mg.Cylinder(0.01, params.RB * 1.1), mg.MeshLambertMaterial(color=0x2666CC))
        frames = np.repeat(_rotation_x(math.pi / 2)[None], len(t), axis=0)
        frames[:, :3, 3] = p
        disc.set_transform(frames[0])
        _track(animation, disc, keys, p, quaternions_xyzw(frames[:, :3, :3]), AnimationTrack)
    arrival = result.events[result.events[:, 3] == 0]
    stations = np.array([r.position for r in line.robots])
    for product, t_arrive in ((int(e[1]), e[0]) for e in arrival if e[0] <= end):
        xyz = np.empty((len(t), 3))
        lateral = float(result.lateral[product])
        xyz[:, 0] = belt.centre_x + lateral
        xyz[:, 1] = belt.speed * (t - t_arrive)
        xyz[:, 2] = belt.z + 0.5 * _PRODUCT_SIZE
        hidden = [belt.centre_x + lateral, s_min, belt.z - 100.0]  # far below: not (or no more) on the line
        xyz[(t < t_arrive) | (xyz[:, 1] > s_max)] = hidden
        won = next((a for a in result.attempts if a.product == product and a.success), None)
        if won is not None:
            carried = (t >= won.pick) & (t < won.place)
            xyz[carried] = platforms[won.robot][carried] + [0.0, stations[won.robot], -0.5 * _PRODUCT_SIZE]
            placed = (t >= won.place) & (t < won.place + 0.5)  # half a second on the tray, then gone
            offset = np.array([0.0, stations[won.robot], 0.5 * _PRODUCT_SIZE])
            xyz[placed] = np.asarray(line.robots[won.robot].place_points[won.place_to]) + offset
            xyz[t >= won.place + 0.5] = hidden
        box = root[f"products/p{product}"]
        box.set_object(mg.Box([_PRODUCT_SIZE] * 3), mg.MeshLambertMaterial(color=0x2CA02C if won else 0xD62728))
        box.set_transform(_translation(xyz[0]))
        _track(animation, box, keys, xyz, np.tile([0.0, 0.0, 0.0, 1.0], (len(t), 1)), AnimationTrack)
    viewer["/Grid"].set_property("visible", False)
    viewer["/Axes"].set_property("visible", False)
    length = s_max - s_min
    aim(viewer, np.array([belt.centre_x, 0.5 * (s_min + s_max), belt.z + 0.3]),
        np.array([0.4, -0.45, 0.3]) * length)
    viewer.set_animation(animation, play=True, repetitions=1)
    legend = ('<div id="delta-legend">' + f"{len(line.robots)} robots, {belt.speed:g} m/s belt, "
              f"{result.strategy}: green products are picked, red ones missed (first {end:g} s)</div>")
    Path(path).write_text(scene_html(viewer, "delta_pin line", legend), encoding="utf-8")
    return Path(path)


def _track(animation: object, node: object, keys: list[float], xyz: np.ndarray, quat: np.ndarray,
           track: type) -> None:
    clip = animation.at_frame(node, 0.0).get_clip()  # type: ignore[attr-defined]
    clip.tracks["position"] = track("position", "vector3", list(keys), np.asarray(xyz).tolist())
    clip.tracks["quaternion"] = track("quaternion", "quaternion", list(keys), np.asarray(quat).tolist())


def _translation(xyz: Sequence[float] | np.ndarray) -> np.ndarray:
    out = np.eye(4)
    out[:3, 3] = np.asarray(xyz, dtype=float)
    return out


def _rotation_x(angle: float) -> np.ndarray:
    out = np.eye(4)
    c, s = math.cos(angle), math.sin(angle)
    out[1:3, 1:3] = [[c, -s], [s, c]]
    return out
