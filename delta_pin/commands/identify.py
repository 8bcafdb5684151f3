"""``delta-pin identify``: masses, rotor inertias and motor friction from a measured motion and its torques, or an
excitation."""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path
from typing import Any

from ._budget import Budget, add_budget_options
from ._inputs import input_file
from ._outputs import Outputs, move_into, output_dir, staged_dir
from ._progress import progress_bar, progress_callback
from ._robot import add_robot_options, robot_params
from ._subcommand import Subparsers
from ._usage import UsageError
from ._values import check_count, check_range
from ._writers import fixed, json_text, write_csv

BYTES_PER_SAMPLE = 3000
"""Memory of one data sample [bytes]: its CSV row parsed (13 floats, and Python's list of the row's strings,
about 1 kB), its joint motion (33 floats), its rows of the identification regressor (27 floats) and the
least-squares copies (×3): about 2 kB, rounded up."""

CHUNK_BYTES = 60e6
"""The regressor's chunk (2000 samples × 15 × 100 floats ≈ 24 MB, twice) and the models."""

EXCITE_COLUMNS = ("t", "x", "y", "z", "vx", "vy", "vz", "ax", "ay", "az", "theta1", "theta2", "theta3",
                  "dtheta1", "dtheta2", "dtheta3", "ddtheta1", "ddtheta2", "ddtheta3", "tau1", "tau2", "tau3")
"""The excitation CSV: both identification layouts at once (the motor angles as encoder angles), and the
nominal model's torques with its friction, so that it is itself an identification file."""


def register(subparsers: Subparsers) -> None:
    p = subparsers.add_parser(
        "identify", help="identify masses, rotor inertias and motor friction from measured torques",
        description="Dynamic identification: fits the arm and platform masses (m1, mp) of --mass-model, each "
                    "motor's rotor inertia about its shaft (I_motor + dI_motor; with --no-rotor the forearm-rod "
                    "mass m2 instead) and each motor's viscous and Coulomb friction to the motor torques of "
                    "DATA.csv by weighted least squares with physical bounds, and writes them as a parameter file "
                    "that every command accepts. DATA columns: t, x, y, z, vx, vy, vz, ax, ay, az, tau1, tau2, tau3 "
                    "(SI), or t, theta1..3 [rad, encoder] (with dtheta1..3 and ddtheta1..3, else differentiated), "
                    "tau1..3; a delta-pin control log as written, its controllers' runs pooled (or --controller). "
                    "With --excite, writes an excitation trajectory instead (Fourier series in the motor angles, "
                    "optimized for the regressor's condition number).")
    p.add_argument("data", nargs="?", type=Path, metavar="DATA.csv", help="the measured motion and torques")
    p.add_argument("-o", "--output", type=Path, required=True, metavar="IDENTIFIED.toml",
                   help="the identified parameter file (.toml); with --excite the excitation (.csv)")
    p.add_argument("--no-friction", action="store_true", help="keep the robot's friction instead of identifying it")
    p.add_argument("--no-rotor", action="store_true",
                   help="keep the robot's rotor inertias (I_motor, dI_motor) and identify m2 instead (the rotor and "
                        "the three masses cannot all be told apart)")
    p.add_argument("--controller", metavar="NAME",
                   help="of a delta-pin control --controller all log, the controller whose run to use (default: "
                        "every run, pooled)")
    p.add_argument("--min-speed", type=float, default=0.05, metavar="RAD_S",
                   help="leave out samples where a motor turns slower [rad/s]: Coulomb friction is indeterminate "
                        "near rest (default 0.05)")
    p.add_argument("--json", action="store_true", help="print the result as one JSON object")
    p.add_argument("--report", type=Path, metavar="DIR",
                   help="write figures (measured vs identified torques, residuals, parameters with ±3 standard "
                        "errors) and summary.md/json into DIR (new, empty, or with --force)")
    p.add_argument("--force", action="store_true",
                   help="write the report into a non-empty DIR (its files of the same name are replaced)")
    ex = p.add_argument_group("excitation (--excite)")
    ex.add_argument("--excite", action="store_true", help="write an optimized excitation trajectory to -o (.csv)")
    ex.add_argument("--period", type=float, default=2.0, metavar="S", help="base period [s] (default 2)")
    ex.add_argument("--harmonics", type=int, default=4, metavar="K", help="harmonics, 2–10 (default 4)")
    ex.add_argument("--cycles", type=int, default=1, metavar="N", help="periods written (default 1)")
    ex.add_argument("--iterations", type=int, default=300, metavar="N",
                    help="optimizer evaluations, 0–100000 (default 300)")
    ex.add_argument("--seed", type=int, default=0, metavar="S", help="the random start (default 0)")
    p.add_argument("--motor", type=Path, metavar="FILE.toml",
                   help="the motor whose reflected rotor inertia (gear_ratio² · rotor_inertia) commands given "
                        "--motor add: the rotor inertias written are what exceeds it (at least 0). With --excite: "
                        "its envelope (default: the example motor)")
    ex.add_argument("--dt", type=float, default=1e-3, metavar="S", help="sample step of the CSV [s] (default 0.001)")
    add_robot_options(p)
    add_budget_options(p)
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    budget = Budget.from_args(args)
    if args.force and args.report is None:
        raise UsageError("--force applies to --report DIR (a file output is replaced, as every -o is)")
    if args.excite:
        return _excite(args, budget)
    if args.data is None:
        raise UsageError("give DATA.csv to identify from, or --excite to write an excitation trajectory")
    check_range("--min-speed", args.min_speed, 0.0, 1e3, unit="rad/s", low_open=False)
    data_path = input_file(args.data, "DATA")
    assert data_path is not None
    motor_path = input_file(args.motor, "--motor")
    outputs = Outputs()
    toml = outputs.add(args.output, "-o/--output", "toml")
    assert toml is not None
    report = None
    if args.report is not None:
        from ..viz.identify_plots import REPORT_FILES

        report = output_dir(args.report, "--report", force=args.force, writes=REPORT_FILES)
    params = robot_params(args)
    with data_path.open("rb") as handle:
        rows = sum(chunk.count(b"\n") for chunk in iter(lambda: handle.read(1 << 20), b""))
    budget.check(f"DATA {data_path} ({rows} lines)", samples=rows,
                 memory_bytes=rows * BYTES_PER_SAMPLE + CHUNK_BYTES, advice="fewer samples in DATA")
    from ..errors import InvalidParametersError
    from ..identify import identify, load_data, min_samples, moving_mask
    from ..motor import MotorParams

    motor = MotorParams.from_toml(motor_path) if motor_path is not None else None
    robot = params if motor is None else motor.apply_to(params)  # the robot the data see: the motor's rotor too
    friction, rotor = not args.no_friction, not args.no_rotor
    try:
        with progress_bar(f"reading {data_path}", None, "row"):
            data = load_data(data_path, robot, min_samples=min_samples(friction, rotor), controller=args.controller)
    except UnicodeDecodeError:
        raise InvalidParametersError(f"DATA {data_path} is not a UTF-8 text (CSV) file", "data", str(data_path)) \
            from None
    with staged_dir(report) as scratch, outputs:
        with progress_bar("identifying", None, "step"):  # no count to show: the elapsed time
            result = identify(robot, data.joints, data.tau, args.mass_model, friction=friction, rotor=rotor,
                              rotor_min=0.0 if motor is None else motor.reflected_inertia, min_speed=args.min_speed)
        written = _written(result.params, params, motor, rotor)
        summary = {**result.summary(), "layout": data.layout, "differentiated": data.differentiated or None,
                   "runs": list(data.runs) or None,
                   "motor_reflected_inertia_kgm2": None if motor is None else motor.reflected_inertia,
                   "written_motor_inertias_kgm2": written.motor_inertias.tolist(),
                   "output": str(toml.path), "report": None if report is None else str(report)}
        text = _file_text(result, written, data_path, data, motor)
        outputs.write(toml, lambda path: path.write_text(text, encoding="utf-8"))
        if scratch is not None and report is not None:
            from ..viz.identify_plots import write_report

            with progress_bar("drawing the report", None, "figure"):
                write_report(result, data.t, data.joints, data.tau, moving_mask(data.joints, args.min_speed),
                             json_text(summary, indent=2), scratch, given=robot)
            move_into(scratch, report)  # last: everything else is written
    if rotor and all(b for n, b in zip(result.names, result.at_bound, strict=True) if n.startswith("rotor")):
        print(f"delta-pin identify: note: every rotor inertia is at its bound "
              f"{fixed(0.0 if motor is None else motor.reflected_inertia, '.4g')} kg·m²: the data show no rotor "
              f"beyond it, or the {args.mass_model} layout's arm is heavier about its shaft than the robot's (then "
              "the residual is large, and --no-rotor, which keeps the rotor and identifies m2, fits better)",
              file=sys.stderr)
    if args.json:
        print(json_text(summary, indent=2))
        return 0
    values = ", ".join(f"{n} = {fixed(float(v), '.4g')} ± {fixed(float(s), '.2g')}"
                       for n, v, s in zip(result.names, result.values, result.se, strict=True))
    runs = f"; runs {', '.join(data.runs)} pooled" if len(data.runs) > 1 else ""
    print(f"{result.samples} samples ({data.layout} layout{runs}), mass model {result.mass_model}: {values}; "
          f"condition number {fixed(result.condition_number, '.3g')}; residual RMS "
          f"{' / '.join(fixed(float(v), '.3g') for v in result.rms)} N·m; wrote {toml.path}"
          + ("" if report is None else f" and the report in {report}"))
    return 0


def _written(identified: Any, given: Any, motor: Any, rotor: bool) -> Any:
    """The robot the file holds: the identified one, less the motor file's reflected inertia (which commands given
    that --motor add back); without the rotor identified, the given robot's own rotor inertias."""
    import numpy as np

    from ..identify import ROTORS
    from ..identify.family import field_overrides

    if motor is None:
        return identified
    if not rotor:
        return identified.replace(I_motor=given.I_motor, dI_motor=given.dI_motor)
    beyond = np.maximum(identified.motor_inertias - motor.reflected_inertia, 0.0)  # ≥ 0: the fit's bound
    return identified.replace(**field_overrides(ROTORS, beyond))


def _file_text(result: Any, written: Any, data_path: Path, data: Any, motor: Any) -> str:
    from ..identify import Identification

    assert isinstance(result, Identification)
    runs = f", runs {', '.join(data.runs)} pooled" if len(data.runs) > 1 else \
        (f", run {data.runs[0]}" if data.runs else "")
    header = [f"# identified by delta-pin identify from {data_path.name} ({result.samples} samples, {data.layout} "
              f"layout{', ' + data.differentiated + ' differentiated' if data.differentiated else ''}{runs}) for "
              f"--mass-model {result.mass_model}",
              f"# identified: {', '.join(result.names)}; fixed by choice: {', '.join(result.fixed)}",
              f"# condition number {result.condition_number:.4g}; residual RMS per motor "
              f"{', '.join(f'{v:.4g}' for v in result.rms)} N·m"]
    if result.rotor:
        header.append("# the rotor inertias (I_motor + dI_motor) are each motor's whole inertia about its shaft "
                      "beyond the arm's layout" + ("" if motor is None else
                                                   f", less the --motor file's reflected {motor.reflected_inertia:.6g}"
                                                   " kg·m² (commands given that --motor add it back)"))
    return "\n".join(header) + "\n" + written.to_toml()


def _excite(args: argparse.Namespace, budget: Budget) -> int:
    import numpy as np

    if args.data is not None:
        raise UsageError("--excite writes an excitation trajectory; it takes no DATA.csv")
    if args.report is not None:
        raise UsageError("--report belongs to an identification, not to --excite")
    if args.controller is not None:
        raise UsageError("--controller picks a run of DATA; --excite takes no DATA")
    check_range("--period", args.period, 1e-3, 1e3, unit="s", low_open=False)
    check_count("--harmonics", args.harmonics, 2, 10)
    check_count("--cycles", args.cycles, 1, 1000)
    check_count("--iterations", args.iterations, 0, 100_000)
    check_count("--seed", args.seed, 0, 2**32 - 1)
    check_range("--dt", args.dt, 0.0, args.period * args.cycles, unit="s")
    motor_path = input_file(args.motor, "--motor")
    outputs = Outputs()
    csv = outputs.add(args.output, "-o/--output", "csv")
    assert csv is not None
    params = robot_params(args)
    from ..motion import uniform_count, uniform_times
    from ..motor import MotorParams

    motor = MotorParams.from_toml(motor_path) if motor_path is not None else MotorParams.example()
    duration = args.period * args.cycles
    samples = uniform_count(duration, args.dt)
    budget.check(f"the excitation of {duration:g} s at dt = {args.dt:g} s", samples=samples,
                 memory_bytes=samples * BYTES_PER_SAMPLE + CHUNK_BYTES, advice="a larger --dt")
    from ..identify import model_torques, optimize_excitation

    with progress_bar("excitation", args.iterations, "evaluation") as update:
        result = optimize_excitation(params, args.mass_model, motor=motor, period=args.period,
                                     harmonics=args.harmonics, cycles=args.cycles, iterations=args.iterations,
                                     seed=args.seed, rotor=not args.no_rotor, progress=progress_callback(update))
    exc = result.excitation
    t = uniform_times(duration, args.dt)
    theta, theta_dot, theta_ddot = exc.motor_states(t)
    joints = exc.evaluate(t)
    tau = model_torques(params, args.mass_model, joints)
    table = np.column_stack([t, joints.p, joints.v, joints.a, params.encoder_angles(theta), theta_dot, theta_ddot,
                             tau])
    with outputs:
        outputs.write(csv, lambda path: write_csv(path, list(EXCITE_COLUMNS), table))
    summary = {"condition_number": result.condition_number, "start_condition_number": result.start_condition_number,
               "evaluations": result.evaluations, "samples": len(t), "duration_s": duration,
               "harmonics": exc.harmonics, "peak_speed_rad_s": result.peak_speed.tolist(),
               "peak_envelope_fraction": result.peak_torque_fraction,
               "workspace_z_m": [float(joints.p[:, 2].min()), float(joints.p[:, 2].max())], "output": str(csv.path)}
    if args.json:
        print(json_text(summary, indent=2))
        return 0
    print(f"excitation of {fixed(duration, '.4g')} s ({exc.harmonics} harmonics, {len(t)} samples): condition number "
          f"{fixed(result.condition_number, '.3g')} (start {fixed(result.start_condition_number, '.3g')}); peak speed "
          f"{' / '.join(fixed(float(v), '.3g') for v in result.peak_speed)} rad/s; "
          f"{fixed(100 * result.peak_torque_fraction, '.3g')} % of the envelope; wrote {csv.path}")
    return 0 if math.isfinite(result.condition_number) else 2
