"""The picking-line study behind the numbers and figures of the user guide's line page (issue #30, "Must show").

The example line (three thesis robots with the example motor, 1 m apart on a 0.5 m/s belt, the camera at the
line's start): its duration table and the table's interpolation error against direct plans; missed fraction
against arrival rate for each strategy and 1 … 3 robots (figure); for three robots the highest arrival rate with
< 0.1 % missed per strategy (bisection on the rate, one long seeded stream each); per-robot utilization at
300 products/min; the look-ahead's advantage at 500 products/min over five seeds, with its spread; failed picks
against the camera's noise for two gripper tolerances (figure, with the normal distribution's value); the
simulation's speed on this machine; the run animated in the viewer and rendered by headless Chromium; each robot's
winding temperatures at 300 products/min (from cold and the equilibrium of the load, figure) and the hottest
equilibrium against the arrival rate per strategy, with the highest rate whose windings all stay within the limit
(figure).

    python scripts/line_study.py OUT_DIR [--write docs/line/study.json] [--quick]
    python scripts/line_study.py OUT_DIR --thermal [--write docs/line/study.json]   # only the windings' part
    python scripts/line_study.py --docs [--check]     # the generated block of docs/guide/line.md from the JSON

Progress on stderr (tqdm); the figures, the animation and its screenshot go to OUT_DIR.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

import numpy as np
from tqdm import tqdm

sys.path.insert(0, str(Path(__file__).resolve().parent))
from docs_block import ROOT, DocsBlock

BLOCK = DocsBlock(ROOT / "docs" / "guide" / "line.md", "<!-- line:begin -->", "<!-- line:end -->")
SCHEMA_BLOCK = DocsBlock(ROOT / "docs" / "guide" / "line.md", "<!-- line-schema:begin -->", "<!-- line-schema:end -->")
STORED = ROOT / "docs" / "line" / "study.json"
STRATEGIES = ("first-come", "share", "look-ahead")


def _bar(total: int, desc: str) -> tqdm:
    return tqdm(total=total, desc=desc, file=sys.stderr, disable=not sys.stderr.isatty())


def study(out: Path, quick: bool) -> dict[str, Any]:
    from delta_pin.line.description import Line
    from delta_pin.line.durations import build_table, station_robot, table_error
    from delta_pin.line.simulate import simulate_line
    from delta_pin.line.sweep import line_sweep
    from delta_pin.viz.line_plots import gantt_figure, line_html, sweep_figure, tolerance_figure

    line = Line.example()
    count = 600 if quick else 2000
    line = line.replace(stream=dataclasses.replace(line.stream, count=count))
    robot = station_robot(line, line.robots[0])
    plans = line.simulation.lateral_points * line.simulation.belt_points
    with _bar(plans, "duration table") as bar:
        started = time.perf_counter()
        table = build_table(line, line.robots[0], progress=lambda done, total: bar.update(done - bar.n), robot=robot)
        build_s = time.perf_counter() - started
    tables = [table] * len(line.robots)  # three identical stations: one table
    error = table_error(table, robot, count=4 if quick else 12, seed=0)
    result: dict[str, Any] = {
        "products": count,
        "table": {"points": list(table.ret.shape[1:]), "planner_points": line.simulation.planner_points,
                  "window_m": list(table.window), "cycle_s": [float((table.ret + table.after).min()),
                                                              float((table.ret + table.after).max())],
                  "highest_rate_per_min": 60.0 / table.min_cycle, "build_s": build_s,
                  "error_points": len(error.points), "max_return_s": error.max_return_s,
                  "max_after_s": error.max_after_s, "max_cycle_s": error.max_cycle_s,
                  "max_cycle_rel": error.max_cycle_rel},
    }
    rates = [200.0 + 40.0 * k for k in range(9)] if not quick else [200.0, 360.0, 520.0]
    with _bar(len(rates) * 3 * len(STRATEGIES), "sweep") as bar:
        points = line_sweep(line, tables, rates, [1, 2, 3], STRATEGIES,
                            progress=lambda done, total: bar.update(done - bar.n))
    sweep_figure(points, out / "sweep.png")
    result["sweep"] = [p.as_dict() for p in points]

    def missed(rate: float, strategy: str, n: int) -> float:
        sub = line.replace(stream=dataclasses.replace(line.stream, count=n, rate_per_min=rate))
        return simulate_line(sub, tables, strategy=strategy).missed_fraction

    long_n = 1500 if quick else 6000
    highest = {}
    with _bar(len(STRATEGIES) * 8, "highest rate < 0.1 % missed") as bar:
        for s in STRATEGIES:
            lo, hi = 100.0, 500.0  # 100/min misses nothing on any strategy; 500/min is above capacity
            for _ in range(8):  # to 400/2⁸ ≈ 1.6 products/min
                mid = 0.5 * (lo + hi)
                lo, hi = (mid, hi) if missed(mid, s, long_n) < 0.001 else (lo, mid)
                bar.update(1)
            highest[s] = lo
    result["highest_rate_below_0.1pct"] = {"products": long_n, "resolution_per_min": 400.0 / 2**8, **highest}

    runs = {}
    for s in STRATEGIES:
        res = simulate_line(line.with_rate(300.0), tables, strategy=s)
        runs[s] = {"utilization": [r.utilization for r in res.robots], "picks": [r.picks for r in res.robots],
                   "missed_fraction": res.missed_fraction, "throughput_per_min": res.throughput_per_min,
                   "binding_robot": res.binding_robot + 1, "products_per_second": res.products_per_second,
                   "mean_wait_s": res.mean_wait_s}
        if s == "first-come":
            gantt_figure(res, out / "gantt.png", span=20.0)
            line_html(line.with_rate(300.0), res, out / "line.html")
    result["at_300_per_min"] = runs

    seeds = (1, 2, 3, 4, 5) if not quick else (1, 2)
    adv: dict[str, list[float]] = {s: [] for s in STRATEGIES}
    with _bar(len(seeds) * len(STRATEGIES), "look-ahead at 500/min") as bar:
        for seed in seeds:
            sub = line.replace(stream=dataclasses.replace(line.stream, rate_per_min=500.0, seed=seed))
            for s in STRATEGIES:
                adv[s].append(simulate_line(sub, tables, strategy=s).missed_fraction)
                bar.update(1)
    gain = [min(adv["first-come"][i], adv["share"][i]) - adv["look-ahead"][i] for i in range(len(seeds))]
    result["look_ahead_at_500_per_min"] = {"seeds": list(seeds), "missed": adv, "gain_mean": float(np.mean(gain)),
                                           "gain_min": float(np.min(gain)), "gain_max": float(np.max(gain))}

    one = line.with_robots(1).with_rate(60.0)
    rows = []
    sigmas = (0.001, 0.002, 0.003, 0.004, 0.005)
    with _bar(2 * len(sigmas), "failed picks") as bar:
        for tol in (0.003, 0.005):
            for sigma in sigmas:
                sub = one.replace(camera=dataclasses.replace(one.camera, noise=sigma),
                                  gripper=dataclasses.replace(one.gripper, tolerance=tol),
                                  stream=dataclasses.replace(one.stream, count=count, rate_per_min=60.0))
                res = simulate_line(sub, tables[:1])
                rows.append((tol, sigma, res.failed / len(res.attempts)))
                bar.update(1)
    tolerance_figure(rows, out / "tolerance.png")
    result["failed_picks"] = [{"tolerance_m": t, "noise_m": s, "failed_per_attempt": f} for t, s, f in rows]
    result["screenshot"] = _screenshot(out / "line.html", out / "line.png")
    result["windings"] = thermal_study(out, quick)
    return result


def thermal_study(out: Path, quick: bool) -> dict[str, Any]:
    """The windings' part of the study (module doc): its own table, planned with the motors' losses."""
    from delta_pin.line.description import Line
    from delta_pin.line.durations import build_table
    from delta_pin.line.simulate import simulate_line
    from delta_pin.line.windings import winding_temperatures
    from delta_pin.viz.figure_style import pyplot
    from delta_pin.viz.line_plots import windings_figure

    line = Line.example()
    count = 600 if quick else 2000
    line = line.replace(stream=dataclasses.replace(line.stream, count=count))
    with _bar(line.simulation.lateral_points * line.simulation.belt_points, "table with losses") as bar:
        table = build_table(line, line.robots[0], progress=lambda done, total: bar.update(done - bar.n),
                            thermal=True)
    tables = [table] * len(line.robots)

    def hottest(rate: float, strategy: str) -> tuple[float, Any, Any]:
        sub = line.with_rate(rate)
        res = simulate_line(sub, tables, strategy=strategy)
        windings = winding_temperatures(sub, res, tables)
        return max(float(w.steady_c.max()) for w in windings), res, windings

    at_300 = {}
    for s in STRATEGIES:
        worst, res, windings = hottest(300.0, s)
        at_300[s] = {"steady_temp_c": [[float(v) if np.isfinite(v) else None for v in w.steady_c] for w in windings],
                     "peak_from_ambient_c": [w.peak_c.tolist() for w in windings],
                     "overheating_robots": [k + 1 for k, w in enumerate(windings) if w.overheats],
                     "horizon_s": res.horizon_s}
        if s == "share":
            windings_figure(windings, out / "windings.png", s)
    limit = float(table_limit(line))
    rates = [40.0 + 20.0 * k for k in range(8)] if quick else [40.0 + 10.0 * k for k in range(27)]
    curve: dict[str, list[float | None]] = {}
    highest: dict[str, float] = {}
    with _bar(len(STRATEGIES) * (len(rates) + 8), "windings against the rate") as bar:
        for s in STRATEGIES:
            row = []
            for rate in rates:
                worst = hottest(rate, s)[0]
                row.append(worst if np.isfinite(worst) else None)
                bar.update(1)
            curve[s] = row
            lo, hi = 20.0, 300.0  # every strategy's windings stay cool at 20/min and overheat at 300/min
            for _ in range(8):  # to 280/2⁸ ≈ 1.1 products/min
                mid = 0.5 * (lo + hi)
                lo, hi = (mid, hi) if hottest(mid, s)[0] <= limit else (lo, mid)
                bar.update(1)
            highest[s] = lo
    directions = {}
    with _bar(4 * 9, "belt directions") as bar:
        for deg in (90.0, 0.0, 180.0, 270.0):  # the belt's travel in the robots' frames; 90: along +y
            turned = line.replace(belt=dataclasses.replace(line.belt, direction=float(np.radians(deg))))
            own = [build_table(turned, turned.robots[0], thermal=True)] * len(turned.robots)
            bar.update(1)

            def share_hottest(rate: float, turned: Any = turned, own: Any = own) -> float:
                sub = turned.with_rate(rate)
                windings = winding_temperatures(sub, simulate_line(sub, own, strategy="share"), own)
                return max(float(w.steady_c.max()) for w in windings)

            lo, hi = 20.0, 300.0
            for _ in range(8):
                mid = 0.5 * (lo + hi)
                lo, hi = (mid, hi) if share_hottest(mid) <= limit else (lo, mid)
                bar.update(1)
            sub = turned.with_rate(90.0)
            windings = winding_temperatures(sub, simulate_line(sub, own, strategy="share"), own)
            directions[f"{deg:g}"] = {"steady_temp_c_at_90": windings[0].steady_c.tolist(),
                                      "highest_rate_within_limit": lo, "highest_rate_per_min": 60.0 / own[0].min_cycle}
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(8, 4.5))
    for s in STRATEGIES:
        ys = [np.nan if v is None else v for v in curve[s]]
        ax.plot(rates, ys, marker="o", markersize=3, label=f"{s} (within the limit to {highest[s]:.0f}/min)")
    ax.axhline(limit, color="tab:red", linestyle="--", label=f"winding limit {limit:g} °C")
    ax.set_yscale("log")
    ax.set_xlabel("arrival rate [products/min]")
    ax.set_ylabel("hottest winding's equilibrium [°C]")
    ax.set_title("three thesis robots, example motors: the windings' equilibrium at the run's load", fontsize=10)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(out / "thermal.png", dpi=110)
    plt.close(fig)
    return {"products": count, "limit_c": limit, "at_300_per_min": at_300, "rates_per_min": rates,
            "hottest_steady_c": curve, "highest_rate_within_limit": highest,
            "resolution_per_min": 280.0 / 2**8, "share_by_direction_deg": directions}


def table_limit(line: Any) -> float:
    """The winding limit of the line's (first) motor [°C]."""
    from delta_pin.line.durations import station_motor

    motor = station_motor(line.robots[0])
    assert motor.max_winding_temp_c is not None
    return motor.max_winding_temp_c


def thermal_only(out: Path, stored: Path, quick: bool) -> int:
    """Run the windings' part alone and record it in the stored JSON (the rest of the study unchanged)."""
    out.mkdir(parents=True, exist_ok=True)
    data = json.loads(stored.read_text(encoding="utf-8"))
    data["windings"] = thermal_study(out, quick)
    stored.write_text(json.dumps(data, indent=1) + "\n", encoding="utf-8")
    sys.stdout.write(render(data) + "\n")
    return 0


def screenshot_only(out: Path, stored: Path) -> int:
    """Render OUT_DIR/line.html again (after a run whose screenshot timed out) and record it in the stored JSON."""
    data = json.loads(stored.read_text(encoding="utf-8"))
    data["screenshot"] = _screenshot(out / "line.html", out / "line.png")
    stored.write_text(json.dumps(data, indent=1) + "\n", encoding="utf-8")
    print(f"screenshot: {data['screenshot']}")
    return 0 if data["screenshot"] else 1


def _screenshot(page: Path, png: Path) -> str | None:
    exe = shutil.which("chromium") or shutil.which("chromium-browser")
    if exe is None:
        return None
    with tempfile.TemporaryDirectory() as profile:
        try:  # software WebGL on a busy machine can take minutes: a missing screenshot is reported, not fatal
            subprocess.run([exe, "--headless", "--no-sandbox", "--use-gl=swiftshader", "--enable-unsafe-swiftshader",
                            "--disable-gpu", "--no-first-run", "--hide-scrollbars",
                            "--host-resolver-rules=MAP * ~NOTFOUND", f"--user-data-dir={profile}",
                            "--window-size=1200,800", "--virtual-time-budget=3000", f"--screenshot={png}",
                            page.resolve().as_uri()], capture_output=True, timeout=900, check=False)
        except subprocess.TimeoutExpired:
            return None
    return png.name if png.exists() else None


def render(data: dict[str, Any]) -> str:
    """The block of docs/guide/line.md from the stored study."""
    t = data["table"]
    h = data["highest_rate_below_0.1pct"]
    la = data["look_ahead_at_500_per_min"]
    lines = [BLOCK.begin, "",
             f"The duration table ({t['points'][0]} × {t['points'][1]} plans at {t['planner_points']} grid points, "
             f"{t['build_s']:.0f} s here): pick window {t['window_m'][0]:.4f} … {t['window_m'][1]:.4f} m, cycle "
             f"{t['cycle_s'][0]:.4f} … {t['cycle_s'][1]:.4f} s (highest rate {t['highest_rate_per_min']:.1f} "
             f"picks/min per robot). Against {t['error_points']} direct plans at random points its largest error is "
             f"{1e3 * t['max_cycle_s']:.2f} ms on the cycle ({100 * t['max_cycle_rel']:.2f} %; return leg "
             f"{1e3 * t['max_return_s']:.2f} ms, grip and loaded leg {1e3 * t['max_after_s']:.2f} ms).", "",
             f"Highest arrival rate with < 0.1 % missed (three robots, {h['products']} products, to "
             f"{h['resolution_per_min']:.1f} products/min): "
             + ", ".join(f"{s} {h[s]:.1f}" for s in STRATEGIES) + " products/min.", "",
             "At 300 products/min:", "",
             "| strategy | missed | throughput [1/min] | utilization robot 1, 2, 3 | binding robot "
             "| products/s simulated |",
             "|---|---|---|---|---|---|"]
    for s in STRATEGIES:
        r = data["at_300_per_min"][s]
        lines.append(f"| {s} | {100 * r['missed_fraction']:.2f} % | {r['throughput_per_min']:.1f} | "
                     + ", ".join(f"{100 * u:.1f} %" for u in r["utilization"])
                     + f" | {r['binding_robot']} | {r['products_per_second']:.0f} |")
    lines += ["", f"At 500 products/min (above what three robots pick) over seeds {la['seeds'][0]} … "
                  f"{la['seeds'][-1]} the look-ahead misses " + ", ".join(
                      f"{100 * np.mean(la['missed'][s]):.2f} %" for s in STRATEGIES[2:]) + " against "
                  + ", ".join(f"{s} {100 * np.mean(la['missed'][s]):.2f} %" for s in STRATEGIES[:2])
                  + f": {100 * la['gain_mean']:.2f} points fewer than the better of the two on the same stream "
                  f"(from {100 * la['gain_min']:.2f} to {100 * la['gain_max']:.2f} over the seeds).", ""]
    w = data.get("windings")
    if w is not None:
        lines += _render_windings(w)
    return "\n".join([*lines, BLOCK.end])


def _render_windings(w: dict[str, Any]) -> list[str]:
    def temps(values: list[float | None]) -> str:
        return " / ".join("runaway" if v is None else f"{v:.0f}" for v in values)

    lines = [f"The windings (the example motor: limit {w['limit_c']:g} °C, τ_th = 20 min; every leg at minimum time). "
             f"At 300 products/min, each robot's equilibrium at the run's load, motors 1 / 2 / 3 [°C], and the "
             f"hottest winding after the {w['products']}-product run from cold:", "",
             "| strategy | robot 1 | robot 2 | robot 3 | after the run from cold | overheating robots |",
             "|---|---|---|---|---|---|"]
    for s in STRATEGIES:
        r = w["at_300_per_min"][s]
        cold = max(max(x) for x in r["peak_from_ambient_c"])
        lines.append(f"| {s} | " + " | ".join(temps(x) for x in r["steady_temp_c"])
                     + f" | {cold:.1f} °C ({r['horizon_s']:.0f} s) | "
                     + (", ".join(str(k) for k in r["overheating_robots"]) or "none") + " |")
    h = w["highest_rate_within_limit"]
    lines += ["", f"Highest arrival rate whose windings all settle within {w['limit_c']:g} °C (to "
                  f"{w['resolution_per_min']:.1f} products/min): "
              + ", ".join(f"{s} {h[s]:.1f}" for s in STRATEGIES) + " products/min.", ""]
    d = w.get("share_by_direction_deg")
    if d:
        lines += ["The robots' orientation to the belt shares the work among the motors differently (share; the belt's "
                  "direction in the robots' frames, 90° along +y):", "",
                  "| direction | robot 1's equilibrium at 90/min, motors 1 / 2 / 3 [°C] "
                  "| highest rate within the limit [1/min] | highest pick rate per robot [1/min] |",
                  "|---|---|---|---|"]
        lines += [f"| {deg}° | {temps(r['steady_temp_c_at_90'])} | {r['highest_rate_within_limit']:.1f} | "
                  f"{r['highest_rate_per_min']:.1f} |" for deg, r in d.items()]
        lines.append("")
    return lines


def render_schema() -> str:
    """The schema table of the line file, from the sections' field declarations (unit, default, range, meaning)."""
    import dataclasses as dc

    from delta_pin._config import format_number
    from delta_pin.line.description import SECTIONS

    lines = [SCHEMA_BLOCK.begin, "", "| section | key | unit | default | range | meaning |",
             "|---|---|---|---|---|---|"]
    for section, schema in SECTIONS.items():
        for f in dc.fields(schema.cls):
            spec = schema.specs[f.name]
            if f.default is not dc.MISSING:
                d = f.default
            elif f.default_factory is not dc.MISSING:
                d = f.default_factory()
            else:
                d = "required"
            if isinstance(d, tuple):
                d = "[" + ", ".join(format_number(v) for v in d) + "]" if d else "[]"
            elif isinstance(d, str) and d != "required":
                d = f'"{d}"'
            elif isinstance(d, (int, float)) and not isinstance(d, bool):
                d = format_number(d)
            elif d is None:
                d = "none"
            unit = "" if spec.unit in ("", "1") else spec.unit
            name = f"[[{section}]]" if section == "robot" else f"[{section}]"
            key, limits = f"`{f.name}`", spec.range_text() if not spec.text else ""
            if spec.suffix is not None:  # the unit-suffixed key a file may use instead, its default and range so
                key += f" or `{f.name}_{spec.suffix.text}`"
                d = f"{d} ({format_number(f.default / spec.suffix.scale)}{spec.suffix.unit})"
                limits += f" ({spec.range_text(spec.suffix)})"
            lines.append(f"| `{name}` | {key} | {unit} | `{d}` | {limits} | {spec.doc.replace('|', '/')} |")
    return "\n".join([*lines, "", SCHEMA_BLOCK.end])


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("out", type=Path, nargs="?", help="directory for the figures, animation and screenshot")
    parser.add_argument("--write", type=Path, metavar="JSON", help="store the study's numbers in this file")
    parser.add_argument("--quick", action="store_true", help="a small instance (fewer products and points)")
    parser.add_argument("--docs", action="store_true", help="write the block of docs/guide/line.md from the JSON")
    parser.add_argument("--check", action="store_true", help="with --docs: only compare (exit 1 if stale)")
    parser.add_argument("--thermal", action="store_true",
                        help="only the windings' part, recorded in --write's JSON (default the stored one)")
    parser.add_argument("--screenshot", action="store_true",
                        help="only render OUT_DIR/line.html again into OUT_DIR/line.png (recorded in --write's JSON)")
    args = parser.parse_args(argv)
    if args.docs:
        schema = SCHEMA_BLOCK.update(render_schema(), args.check, "scripts/line_study.py --docs")
        return schema or BLOCK.update(render(json.loads(STORED.read_text(encoding="utf-8"))), args.check,
                                      "scripts/line_study.py --docs")
    if args.out is None:
        parser.error("give OUT_DIR (or --docs)")
    if args.screenshot:
        return screenshot_only(args.out, args.write or STORED)
    if args.thermal:
        return thermal_only(args.out, args.write or STORED, args.quick)
    args.out.mkdir(parents=True, exist_ok=True)
    data = study(args.out, args.quick)
    text = json.dumps(data, indent=1) + "\n"
    sys.stdout.write(render(data) + "\n")
    print(f"figures in {args.out}: sweep.png, gantt.png, tolerance.png, line.html, screenshot {data['screenshot']}")
    if args.write is not None:
        args.write.parent.mkdir(parents=True, exist_ok=True)
        args.write.write_text(text, encoding="utf-8")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
