"""``delta-pin line``: a picking line — several robots along one belt, a random product stream, who picks what."""

from __future__ import annotations

import argparse
import csv
import sys
from pathlib import Path
from typing import TYPE_CHECKING, Any

from ._budget import Budget, add_budget_options
from ._inputs import input_file
from ._outputs import Outputs
from ._parallel import check_workers
from ._progress import progress_bar, progress_callback
from ._subcommand import Subparsers
from ._usage import UsageError
from ._values import check_count, check_range
from ._writers import json_text

if TYPE_CHECKING:  # the library is imported inside the handler, so that --help stays fast
    from ..line.description import Line
    from ..line.results import LineResult
    from ..line.sweep import SweepPoint

NAME = "line"
STRATEGY_CHOICES = ("first-come", "share", "look-ahead", "all")

#: Memory per product of one run [bytes]: its reach times per robot (16 B each) and its events (~7 of 48 B).
PRODUCT_BYTES = 400

#: What simulating one product at one robot costs, in the budget's samples (the time of one counted planning
#: sample): measured 180–460 µs per product and robot (look-ahead at overload the most) against 32 µs per planning
#: sample of the same machine, i.e. 6–14; an upper bound, as the planner's costs are.
SIMULATION_SAMPLES_PER_PRODUCT = 20

#: Most simulations of one sweep.
MAX_SWEEP_RUNS = 10_000

EVENT_COLUMNS = ("time_s", "product", "robot", "event", "position_m")


def register(subparsers: Subparsers) -> None:
    p = subparsers.add_parser(
        NAME, help="simulate a picking line: robots along a belt, a product stream, throughput and missed products",
        description="A picking line: N robots along one conveyor belt, products arriving at random (Poisson or "
                    "regular, seeded) and seen by a camera upstream, each robot's pick → place → return timed by the "
                    "project's conveyor planner (a table per robot over the product's lateral position and the "
                    "pick's position, interpolated), an assignment strategy (first-come, share, look-ahead), and a "
                    "discrete-event simulation: throughput, missed and failed picks, per-robot utilization, the "
                    "binding robot. LINE.toml describes the line (default: the packaged example, three thesis "
                    "robots on a 0.5 m/s belt). SI units.")
    p.add_argument("line", type=Path, nargs="?", metavar="LINE.toml",
                   help="the line file (default: the packaged example line)")
    p.add_argument("--strategy", choices=STRATEGY_CHOICES, default=None,
                   help="assignment strategy (default: the file's); all: each of the three")
    p.add_argument("--rate", type=float, default=None, metavar="R",
                   help="arrival rate [products/min] instead of the file's")
    p.add_argument("--products", type=int, default=None, metavar="N",
                   help="products in the run instead of the file's (1 … 1,000,000)")
    p.add_argument("--seed", type=int, default=None, metavar="S", help="the stream's seed instead of the file's")
    p.add_argument("--sweep", action="append", default=[], metavar="SPEC",
                   help="sweep the arrival rate (arrival=LO:HI:N, products/min) and/or the robot count (robots=LO:HI, "
                        "the line's first robots); repeatable, the runs are their product × the strategies")
    where = p.add_mutually_exclusive_group()
    where.add_argument("--workers", type=int, default=1, metavar="N",
                       help="processes of a local Dask cluster for a sweep, at most one per CPU of this process "
                            "(default 1: in this process)")
    where.add_argument("--scheduler", metavar="ADDRESS", help="an existing Dask scheduler, e.g. tcp://host:8786")
    p.add_argument("-o", "--output", type=Path, metavar="runs.csv",
                   help="CSV: one row per run (rate, robots, strategy, missed and failed fractions, throughput)")
    p.add_argument("--events", type=Path, metavar="events.csv",
                   help="CSV: the event log of the run (time, product, robot, event, position); one strategy only")
    p.add_argument("--plot", type=Path, metavar="FILE.png",
                   help="figure: per-robot timeline (a run), or missed fraction against arrival rate (a sweep)")
    p.add_argument("--html", type=Path, metavar="FILE.html",
                   help="the run animated in the viewer: the robots on one belt, products as boxes (one strategy)")
    p.add_argument("--thermal", nargs="?", const="ambient", choices=("ambient", "steady"), default=None,
                   help="each robot's winding temperatures pick by pick (its motor's thermal data), from the ambient "
                        "(default) or from the equilibrium of the run's load (steady); the robots that overheat")
    p.add_argument("--thermal-plot", type=Path, metavar="FILE.png",
                   help="figure: each robot's winding temperatures over the run (implies --thermal)")
    p.add_argument("--json", action="store_true", help="print one JSON object on stdout instead of a table")
    add_budget_options(p)
    p.set_defaults(func=run)


def parse_sweep(specs: list[str], robots: int) -> tuple[list[float] | None, list[int] | None]:
    """(rates [1/min] or None, robot counts or None) of ``--sweep`` values; UsageError naming a bad one."""
    rates: list[float] | None = None
    counts: list[int] | None = None
    for spec in specs:
        key, _, value = spec.partition("=")
        parts = value.split(":")
        if key == "arrival" and len(parts) == 3:
            try:
                lo, hi, n = float(parts[0]), float(parts[1]), int(parts[2])
            except ValueError:
                raise UsageError(f"--sweep {spec}: arrival=LO:HI:N needs two numbers and a count") from None
            check_range("--sweep arrival LO", lo, 0.0, 1e5, unit="products/min")
            check_range("--sweep arrival HI", hi, 0.0, 1e5, unit="products/min")
            check_count("--sweep arrival N", n, 1, 1000)
            if hi < lo:
                raise UsageError(f"--sweep {spec}: HI {hi:g} is below LO {lo:g}")
            rates = [lo + (hi - lo) * i / (n - 1) for i in range(n)] if n > 1 else [lo]
        elif key == "robots" and len(parts) == 2:
            try:
                lo_n, hi_n = int(parts[0]), int(parts[1])
            except ValueError:
                raise UsageError(f"--sweep {spec}: robots=LO:HI needs two counts") from None
            check_count("--sweep robots LO", lo_n, 1, robots)
            check_count("--sweep robots HI", hi_n, lo_n, robots)
            counts = list(range(lo_n, hi_n + 1))
        else:
            raise UsageError(f"--sweep {spec}: expected arrival=LO:HI:N or robots=LO:HI")
    return rates, counts


def _line(args: argparse.Namespace) -> Line:
    import dataclasses

    from ..line.description import MAX_PRODUCTS, Line

    check_range("--rate", args.rate, 0.0, 1e5, unit="products/min")
    check_count("--products", args.products, 1, MAX_PRODUCTS)
    check_count("--seed", args.seed, 0, 2**63 - 1)
    path = input_file(args.line, "LINE")
    line = Line.from_toml(path) if path is not None else Line.example()
    for k, station in enumerate(line.robots):
        for name in ("params", "motor"):
            value = getattr(station, name)
            if value:
                input_file(Path(value), f"robot {k + 1} {name}")
    stream = line.stream
    changes = {k: v for k, v in (("rate_per_min", args.rate), ("count", args.products), ("seed", args.seed))
               if v is not None}
    return line.replace(stream=dataclasses.replace(stream, **changes)) if changes else line


def run(args: argparse.Namespace) -> int:
    from ..line.description import STRATEGIES

    outputs = Outputs()
    csv_file = outputs.add(args.output, "-o/--output", "csv")
    events = outputs.add(args.events, "--events", "csv")
    plot = outputs.add(args.plot, "--plot", "figure")
    html = outputs.add(args.html, "--html", "html")
    heat_plot = outputs.add(args.thermal_plot, "--thermal-plot", "figure")
    thermal = args.thermal or ("ambient" if heat_plot is not None else None)
    if args.scheduler is None:
        check_workers("--workers", args.workers, cluster="--scheduler")
    line = _line(args)
    rates, counts = parse_sweep(args.sweep, len(line.robots))
    sweeping = rates is not None or counts is not None
    strategies = list(STRATEGIES) if args.strategy == "all" or (sweeping and args.strategy is None) else \
        [args.strategy or line.simulation.strategy]
    if (events is not None or html is not None) and (sweeping or len(strategies) > 1):
        raise UsageError("--events and --html show one run: give one --strategy and no --sweep")
    for rate in rates or []:  # each point's line checked before the tables are planned (the stream's span)
        line.with_rate(rate)
    if not sweeping and (args.workers > 1 or args.scheduler is not None):
        raise UsageError("--workers and --scheduler run a sweep's points on Dask: give --sweep (one run is one "
                         "process)")
    if thermal is not None and sweeping:
        raise UsageError("--thermal and --thermal-plot follow the runs of one line: not with --sweep")
    if heat_plot is not None and len(strategies) > 1:
        raise UsageError("--thermal-plot shows one run: give one --strategy")
    runs = len(rates or [0]) * len(counts or [0]) * len(strategies)
    if runs > MAX_SWEEP_RUNS:
        raise UsageError(f"the sweep has {runs} runs, more than {MAX_SWEEP_RUNS}: fewer points or strategies")
    from ..cycle.cost import PLAN_SAMPLES_PER_POINT

    n, sim = line.stream.count, line.simulation
    plans = _plans(line)
    # the duration tables' two legs per plan on the planner's grid, then every run's products at every robot
    samples = (plans * 2.0 * sim.planner_points * PLAN_SAMPLES_PER_POINT
               + float(runs) * n * len(line.robots) * SIMULATION_SAMPLES_PER_PRODUCT)
    Budget.from_args(args).check(f"the duration tables ({plans} plans) and {runs} run(s) of {n} products on "
                                 f"{len(line.robots)} robots", samples=samples,
                                 memory_bytes=float(n) * (PRODUCT_BYTES + 16 * len(line.robots)),
                                 advice="fewer --products or a coarser table")
    if sweeping and (args.scheduler is not None or args.workers > 1):
        from ..design.parallel import require

        require("distributed")
    with outputs:
        tables = _tables(line, thermal=thermal is not None)
        if sweeping:
            points = _sweep(line, tables, rates, counts, strategies, args)
            rows = [p.as_dict() for p in points]
            if plot is not None:
                from ..viz.line_plots import sweep_figure

                outputs.write(plot, lambda path: sweep_figure(points, path))
            summary: dict[str, Any] = {"runs": rows}
        else:
            results = [_simulate(line, tables, s) for s in strategies]
            rows = [_row(line, r) for r in results]
            first = results[0]
            if events is not None:
                outputs.write(events, lambda path: write_events(first, path))
            if plot is not None:
                from ..viz.line_plots import gantt_figure

                outputs.write(plot, lambda path: gantt_figure(first, path))
            if html is not None:
                from ..viz.line_plots import line_html

                outputs.write(html, lambda path: line_html(line, first, path))
            summary = {"runs": [r.summary() for r in results]}
            if thermal is not None:
                from ..line.windings import winding_temperatures

                heat = [winding_temperatures(line, r, tables, thermal) for r in results]
                for run_summary, robots in zip(summary["runs"], heat, strict=True):
                    run_summary["windings"] = [dict(robot=k + 1, **w.as_dict()) for k, w in enumerate(robots)]
                    run_summary["overheating_robots"] = [k + 1 for k, w in enumerate(robots) if w.overheats]
                if heat_plot is not None:
                    from ..viz.line_plots import windings_figure

                    outputs.write(heat_plot, lambda path: windings_figure(heat[0], path, first.strategy))
        if csv_file is not None:
            outputs.write(csv_file, lambda path: write_runs(rows, path))
    summary["line"] = _describe(line)
    summary["duration_tables"] = [_table_summary(t) for t in dict.fromkeys(tables)]
    sys.stdout.write(json_text(summary) if args.json else _text(summary, sweeping))
    return 0


def _plans(line: Line) -> int:
    """The plans of the line's duration tables: one per distinct robot, place point and grid point."""
    from ..line.durations import table_key

    distinct = {table_key(s): len(s.place_points) for s in line.robots}
    return sum(distinct.values()) * line.simulation.lateral_points * line.simulation.belt_points


def _tables(line: Line, thermal: bool) -> tuple[Any, ...]:
    from ..line.durations import build_tables

    with progress_bar("duration tables", _plans(line), "plan") as update:
        return build_tables(line, progress=progress_callback(update), thermal=thermal)


def _simulate(line: Line, tables: Any, strategy: str) -> LineResult:
    from ..line.simulate import simulate_line

    with progress_bar(f"line ({strategy})", line.stream.count, "product") as update:
        return simulate_line(line, tables, strategy=strategy, progress=progress_callback(update))


def _sweep(line: Line, tables: Any, rates: list[float] | None, counts: list[int] | None, strategies: list[str],
           args: argparse.Namespace) -> list[SweepPoint]:
    from ..line.sweep import line_sweep

    total = len(rates or [0]) * len(counts or [0]) * len(strategies)
    with progress_bar("line sweep", total, "run") as update:
        return line_sweep(line, tables, rates, counts, strategies, workers=args.workers, scheduler=args.scheduler,
                          progress=progress_callback(update))


def _row(line: Line, r: LineResult) -> dict[str, Any]:
    return {"rate_per_min": line.stream.rate_per_min, "robots": len(line.robots), "strategy": r.strategy,
            "missed_fraction": r.missed_fraction, "failed_fraction": r.failed_fraction,
            "throughput_per_min": r.throughput_per_min, "utilization": [x.utilization for x in r.robots],
            "products_per_second": r.products_per_second}


def _number(v: float) -> str:
    return repr(float(v) + 0.0)


def write_runs(rows: list[dict[str, Any]], path: Path) -> None:
    """One row per run; ``utilization`` as one column per robot (empty where a run has fewer)."""
    most = max(len(r["utilization"]) for r in rows)
    columns = ["rate_per_min", "robots", "strategy", "missed_fraction", "failed_fraction", "throughput_per_min",
               "products_per_second", *(f"utilization_{k + 1}" for k in range(most))]
    with open(path, "w", encoding="utf-8", newline="") as file:
        out = csv.writer(file, lineterminator="\n")
        out.writerow(columns)
        for r in rows:
            u = r["utilization"]
            out.writerow([_number(r["rate_per_min"]), r["robots"], r["strategy"], _number(r["missed_fraction"]),
                          _number(r["failed_fraction"]), _number(r["throughput_per_min"]),
                          _number(r["products_per_second"]), *(_number(x) for x in u), *([""] * (most - len(u)))])


def write_events(result: LineResult, path: Path) -> None:
    """The event log: time [s], product (0-based), robot (1-based; empty: none), event, position along the line
    [m] (the product's, where the belt has carried it)."""
    from ..line.results import EVENTS

    with open(path, "w", encoding="utf-8", newline="") as file:
        out = csv.writer(file, lineterminator="\n")
        out.writerow(EVENT_COLUMNS)
        for t, product, robot, code, position in result.events:
            out.writerow([_number(t), int(product), "" if robot < 0 else int(robot) + 1, EVENTS[int(code)],
                          _number(position)])


def _describe(line: Line) -> dict[str, Any]:
    return {"belt_speed_m_s": line.belt.speed, "belt_direction_rad": line.belt.direction,
            "robots_m": [r.position for r in line.robots],
            "rate_per_min": line.stream.rate_per_min, "arrivals": line.stream.arrivals, "products": line.stream.count,
            "seed": line.stream.seed, "camera_noise_m": line.camera.noise, "tolerance_m": line.gripper.tolerance}


def _table_summary(t: Any) -> dict[str, Any]:
    return {"window_m": list(t.window), "lateral_m": [float(t.u[0]), float(t.u[-1])],
            "points": list(t.ret.shape[1:]), "places": t.places,
            "cycle_s": [float((t.ret.min(axis=0) + t.after.min(axis=0)).min()),
                        float((t.ret.max(axis=0) + t.after.max(axis=0)).max())],
            "highest_rate_per_min": 60.0 / t.min_cycle}


def _windings_line(w: dict[str, Any]) -> str:
    def temps(values: list[float | None]) -> str:
        return " / ".join("runaway" if v is None else f"{v:.1f}" for v in values)

    verdict = "overheats" if w["overheats"] else "within its limit"
    return (f"  robot {w['robot']} windings (from {w['start']}): peak {temps(w['peak_temp_c'])} °C, at this load "
            f"{temps(w['steady_temp_c'])} °C (limit {w['max_temp_c']:g} °C): {verdict}")


def _text(s: dict[str, Any], sweeping: bool) -> str:
    ln = s["line"]
    lines = [f"line: {len(ln['robots_m'])} robots at {', '.join(f'{p:g}' for p in ln['robots_m'])} m on a "
             f"{ln['belt_speed_m_s']:g} m/s belt; {ln['products']} products ({ln['arrivals']}, seed {ln['seed']})"]
    lines += [f"duration table: pick window {t['window_m'][0]:.4f} … {t['window_m'][1]:.4f} m, cycle "
              f"{t['cycle_s'][0]:.4f} … {t['cycle_s'][1]:.4f} s, highest rate {t['highest_rate_per_min']:.1f} picks/min"
              for t in s["duration_tables"]]
    if sweeping:
        lines.append("rate [1/min]  robots  strategy     missed   failed  throughput [1/min]")
        # four significant figures, not one decimal: a swept rate of 0.01/min must not print as 0.0
        lines += [f"{r['rate_per_min']:12.4g}  {r['robots']:6d}  {r['strategy']:<11}  {r['missed_fraction']:7.4f}  "
                  f"{r['failed_fraction']:7.4f}  {r['throughput_per_min']:10.4g}" for r in s["runs"]]
        return "\n".join(lines) + "\n"
    for r in s["runs"]:
        lines.append(f"{r['strategy']}: {r['arrival_rate_per_min']:.4g} arrivals/min, throughput "
                     f"{r['throughput_per_min']:.4g} picks/min, missed {100 * r['missed_fraction']:.2f} %, failed "
                     f"picks {100 * r['failed_fraction']:.2f} %, mean wait {r['mean_wait_s']:.3f} s, binding robot "
                     f"{r['binding_robot']}")
        lines += [f"  robot {x['robot']}: {x['picks']} picks"
                  + (f" (at its places: {', '.join(str(n) for n in x['placed'])})" if len(x["placed"]) > 1 else "")
                  + f", {x['failed']} failed, utilization {100 * x['utilization']:.1f} %, idle {x['idle_s']:.1f} s"
                  for x in r["robots"]]
        lines += [_windings_line(w) for w in r.get("windings", [])]
    return "\n".join(lines) + "\n"
