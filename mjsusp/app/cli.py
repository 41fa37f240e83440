"""The ``mjsusp`` command line. Exit 0 on success, 2 on bad input with one line on stderr."""

from __future__ import annotations

import argparse
import json
import sys
import tempfile
from collections.abc import Callable, Sequence
from pathlib import Path

from mjsusp import __version__
from mjsusp.core import defaults
from mjsusp.core.errors import InputError, SimulationDiverged
from mjsusp.core.parse import plain_float
from mjsusp.model.vehicle import EQ_2_1_COUPLING_BAND, load_vehicle


class UsageError(InputError):
    """A user mistake on the command line."""


class _Parser(argparse.ArgumentParser):
    def error(self, message: str) -> None:  # one line, exit code 2, no usage dump
        raise UsageError(f"{self.prog}: {message}")


def _cargo(text: str) -> float:
    try:
        return plain_float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"cargo must be a number of kg, got {text!r}") from None


def _add_vehicle(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--vehicle", metavar="FILE", help="vehicle TOML file (default: the thesis's truck)")


def _cmd_vehicle(args: argparse.Namespace) -> int:
    vehicle = load_vehicle(args.vehicle)
    truck = vehicle.loaded(args.cargo, coupling_band=args.coupling_band)
    figures = truck.as_dict()
    if args.json:
        print(json.dumps(figures, indent=2))
        return 0
    labels = [
        ("cargo", "cargo mass Mc", "kg"),
        ("sprung_mass", "sprung mass Ms", "kg"),
        ("pitch_inertia", "pitch inertia J", "kg m^2"),
        ("cg_to_front", "CG to front axle a", "m"),
        ("cg_to_rear", "CG to rear axle b (xG)", "m"),
        ("sprung_mass_front", "front sprung mass Msf", "kg"),
        ("sprung_mass_rear", "rear sprung mass Msr", "kg"),
        ("radius_of_gyration", "radius of gyration k", "m"),
        ("static_axle_load_front", "static front axle load", "N"),
        ("static_axle_load_rear", "static rear axle load", "N"),
    ]
    for key, label, unit in labels:
        print(f"{label:<28}{figures[key]:>14.6g} {unit}")
    print(
        f"{'dynamic index DI':<28}{figures['dynamic_index']:>14.6g}   {figures['status']}"
        f" (decoupled where |DI - 1| <= {args.coupling_band:g})"
    )
    return 0


def _cmd_gains(args: argparse.Namespace) -> int:
    from mjsusp.design.gain_cache import cached_gains

    vehicle = load_vehicle(args.vehicle) if args.vehicle else None
    if args.table:
        from mjsusp.design.gain_table import gain_table

        columns, text = gain_table(args.approach, args.weights, args.variant, vehicle)
        if args.json:
            print(json.dumps([g.as_dict() for g in columns], indent=2))
        else:
            print(text)
        return 0
    if args.cargo is None:
        raise UsageError("mjsusp gains: --cargo KG is required (or --table for the five-cargo table)")
    record = cached_gains(
        args.approach, args.weights, args.cargo, args.variant, vehicle, plant=args.plant, integral=args.integral
    )
    if args.json:
        print(json.dumps(record))
    else:
        for side in ("front", "rear"):
            values = "  ".join(f"{v:,.1f}" for v in record[side])
            print(f"{side:<6}{values}")
    return 0


def _run_spec(args: argparse.Namespace):
    from mjsusp.sim.rollout import RunSpec

    return RunSpec(
        controller=args.controller,
        cargo=args.cargo,
        road=args.road,
        speed=args.speed,
        duration=args.duration,
        mode=args.mode,
        vehicle=load_vehicle(args.vehicle),
        seed=args.seed,
        dt=args.dt,
        log_rate=args.log_rate,
        engine_torque=args.engine_torque,
        engine_off_at=args.engine_off_at,
    )


def _cmd_simulate(args: argparse.Namespace) -> int:
    from mjsusp.sim.rollout import simulate

    spec = _run_spec(args)
    spec.check()  # every bad value named before the output folder is made
    _check_writable_dir(args.out)
    result = simulate(spec)
    result.write(args.out)
    rms, energy = result.summary["rms"], result.summary["energy"]
    print(
        f"{result.summary['controller']} {spec.mode}, cargo {spec.cargo:g} kg, {result.summary['road']}: "
        f"comfort (Wk RMS at the cab) {result.summary['comfort']:.4g} m/s^2, RMS heave acceleration "
        f"{rms['zddot_cg']:.4g} m/s^2, RMS pitch acceleration {rms['thetaddot']:.4g} rad/s^2; "
        f"damper work {energy['damper_f'] + energy['damper_r']:.6g} J, actuator work "
        f"{energy['actuator_f'] + energy['actuator_r']:.6g} J (drawn from the supply "
        f"{energy.get('actuator_drawn', 0.0):.6g} J), balance residual {energy['balance_residual']:.2e}"
    )
    if "driving" in result.summary:
        drive = result.summary["driving"]
        print(
            f"speed {drive['speed_start']:.4g} -> {drive['speed_end']:.4g} m/s (min {drive['speed_min']:.4g}) over "
            f"{drive['distance']:.5g} m; engine work {energy['engine']:.6g} J, drag {energy['drag']:.6g} J, rolling "
            f"{energy['rolling_f'] + energy['rolling_r']:.6g} J, slip {energy['slip_f'] + energy['slip_r']:.6g} J"
        )
        stability = drive["pitch_stability"]
        if not stability["stable"]:
            print(
                f"mjsusp: warning: {result.summary['controller']} cannot hold the truck up in pitch with its CG "
                f"{spec.vehicle.body.cg_above_hubs:g} m above the hubs (closed-loop pitch stiffness "
                f"{stability['pitch_stiffness']:.4g} N m/rad < overturning {stability['overturning_stiffness']:.4g}); "
                "the bushings and force limits catch it",
                file=sys.stderr,
            )
    print(f"wrote {Path(args.out) / 'trace.csv'} and {Path(args.out) / 'summary.json'}")
    return 0


def _check_writable_dir(path: str) -> None:
    """Make the output folder now and try a file in it, so that a run is not lost at the end."""
    if not path.strip():  # Path("") is the current folder: a forgotten value would write there
        raise InputError(f"--out needs a folder, got {path!r}")
    folder = Path(path)
    try:
        folder.mkdir(parents=True, exist_ok=True)
        with tempfile.TemporaryFile(dir=folder):
            pass
    except OSError as error:
        raise InputError(f"--out {path} is not writable ({error.strerror})") from None
    except ValueError as error:  # a NUL in the name
        raise InputError(f"--out {path!r} is not a folder's name ({error})") from None


def _cmd_mjcf(args: argparse.Namespace) -> int:
    from mjsusp.core.files import output_file, write_atomically
    from mjsusp.model.mjcf import exported_spec, to_xml

    spec = _run_spec(args)
    spec.check()
    truck = spec.vehicle.loaded(spec.cargo)
    out = output_file(args.out, "--out")  # absent or a regular file: never a folder or a device (/dev/null)
    _check_writable_dir(str(out.parent))
    model_spec = exported_spec(truck, spec.make_road(), spec.mode, spec.design().force_limit, spec.dt)
    write_atomically(out, to_xml(model_spec))
    print(f"wrote {out} (open it with: python -m mujoco.viewer --mjcf={out})")
    return 0


def _split(text: str, kind: Callable[[str], object], what: str) -> list:
    items = [item.strip() for item in text.split(",") if item.strip()]
    if not items:
        raise InputError(f"--{what} needs at least one value")
    for item in items:
        if kind is not str and "_" in item:  # int() and float() would read '1_0' as 10
            raise InputError(f"--{what} {item!r} is not a number")
    try:
        return [kind(item) for item in items]
    except ValueError:
        raise InputError(f"--{what} {text!r}: expected comma-separated values") from None


def _cmd_sweep(args: argparse.Namespace) -> int:
    from mjsusp.study.sweep import check_specs, grid, run_sweep

    specs = grid(
        _split(args.controllers, str, "controllers"),
        _split(args.cargo, float, "cargo"),
        _split(args.road, str, "road"),
        _split(args.speed, float, "speed"),
        _split(args.seeds, int, "seeds") if args.seeds else [None],
        duration=args.duration,
        mode=args.mode,
        vehicle=load_vehicle(args.vehicle),
        dt=args.dt,
        log_rate=args.log_rate,
    )
    check_specs(specs)  # every bad value named before anything runs
    _check_writable_dir(args.out)
    rows = run_sweep(specs, args.out, scheduler=args.scheduler)
    print(f"{len(rows)} runs; wrote {Path(args.out) / 'results.csv'}")
    return 0


def _cmd_reproduce(args: argparse.Namespace) -> int:
    from mjsusp.study.reproduce import reproduce

    _check_writable_dir(args.out)
    path = reproduce(Path(args.out), quick=args.quick, scheduler=args.scheduler)
    print(f"wrote {path}")
    return 0


def _cmd_experiment(args: argparse.Namespace) -> int:
    from mjsusp.core.files import write_atomically
    from mjsusp.study.reproduce import run_experiment

    _check_writable_dir(args.out)
    section = run_experiment(args.name, Path(args.out), quick=args.quick, scheduler=args.scheduler)
    path = Path(args.out) / f"{args.name}.md"
    write_atomically(path, section + "\n")
    print(f"wrote {path} and the tables and figures beside it")
    return 0


def _cmd_validate(args: argparse.Namespace) -> int:
    from mjsusp.analysis.validate import format_table, run_suite, write_results

    out = Path(args.out) if args.out else None
    if out is not None:
        _check_writable_dir(args.out)
    checks = run_suite(quick=args.quick, plots=out / "plots" if out is not None else None)
    if out is not None:
        write_results(checks, out)
    if args.json:
        print(json.dumps([dict(vars(c), passed=c.passed) for c in checks], indent=1))
    else:
        print(format_table(checks))
    broken = [c for c in checks if not c.passed]
    print(f"{len(checks) - len(broken)} of {len(checks)} checks within their bounds", file=sys.stderr)
    return 1 if broken else 0


def _cmd_render(args: argparse.Namespace) -> int:
    from mjsusp.app.gl import GLBackendError  # mjsusp.app.render picks MUJOCO_GL before it imports mujoco

    try:
        from mjsusp.app import render

        video = render.VideoSpec(
            camera=args.camera,
            width=args.width,
            height=args.height,
            fps=args.fps,
            slowdown=args.slowdown,
            start=args.start,
            strip=args.strip,
        )
        spec = _run_spec(args)
        if args.frame is None:
            path = render.render_video(spec, args.out, video, compare=args.compare)
            what = f"{len(video.frame_times(spec.duration))} frames at {video.fps:g} fps"
        else:
            path = render.render_png(spec, args.out, args.frame, video, compare=args.compare)
            what = f"the frame at t = {args.frame:g} s"
    except GLBackendError as error:
        raise InputError(str(error)) from None
    print(f"wrote {path} ({what}, {video.width}x{video.height}, {video.camera} camera, MUJOCO_GL={render.BACKEND})")
    return 0


def _cmd_errata(args: argparse.Namespace) -> int:
    from mjsusp.design.errata import ERRATA

    for item in ERRATA:
        print(f"{item.key} ({item.where})\n  printed: {item.printed}\n  correct: {item.correct}\n  {item.handling}")
    return 0


def _positive(text: str) -> float:
    try:
        value = plain_float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number, got {text!r}") from None
    return value


def _seed(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"seed must be a non-negative integer, got {text!r}") from None
    if value < 0:
        raise argparse.ArgumentTypeError(f"seed must be a non-negative integer, got {text!r}")
    return value


def _shipped_names() -> list[str]:
    """The names of the designs in controllers/ (for the help text, which every command builds: no file read)."""
    from mjsusp.core.resources import controllers_dir

    return sorted(path.stem for path in controllers_dir().glob("*.toml"))


def _shipped_designs() -> dict[str, str]:
    """The designs in controllers/, one line each: the file's first comment line and the cargo its gains are for."""
    import tomllib

    from mjsusp.core.resources import controllers_dir

    designs = {}
    for path in sorted(controllers_dir().glob("*.toml")):
        text = path.read_text(encoding="utf-8")
        first = text.splitlines()[:1]
        line = first[0].lstrip("# ").strip() if first and first[0].startswith("#") else ""
        cargo = tomllib.loads(text).get("design_cargo")
        if cargo is not None:
            line += f" Gains fixed at {cargo:,.0f} kg of cargo, whatever the truck carries."
        designs[path.stem] = line
    return designs


def _roads_help() -> str:
    return "; ".join(f"{name}: {what}" for name, what in defaults.ROADS.items()).replace("%", "%%")  # argparse


def _add_run_arguments(parser: argparse.ArgumentParser, controller_required: bool) -> None:
    parser.add_argument(
        "--controller",
        required=controller_required,
        default=defaults.CONTROLLER,
        help=f"a shipped design ({', '.join(_shipped_names())}; `mjsusp designs` says what each is) or a design "
        "TOML file" + ("" if controller_required else f" (default {defaults.CONTROLLER})"),
    )
    parser.add_argument(
        "--cargo", type=_cargo, required=True, help="cargo mass, kg (0 to 18000 for the thesis's truck)"
    )
    parser.add_argument("--road", required=True, help=_roads_help())
    parser.add_argument(
        "--speed",
        type=_positive,
        default=defaults.SPEED,
        help=f"set speed, m/s: cruise control's in nonlinear mode, the constant speed otherwise "
        f"(default {defaults.SPEED:g}); at most {defaults.MAX_SPEED:g}",
    )
    parser.add_argument(
        "--duration",
        type=_positive,
        default=defaults.DURATION,
        help=f"s (default {defaults.DURATION:g}); at most {defaults.MAX_STEPS:,} steps of --dt, "
        f"{defaults.MAX_TRACE_ROWS:,} trace rows and {defaults.MAX_ROAD_LENGTH / 1e3:g} km of road",
    )
    parser.add_argument(
        "--mode",
        choices=defaults.MODES,
        default=defaults.MODE,
        help="linear: the LQR's design plant at constant speed; limited: that with tire lift-off "
        "and the design's limits; nonlinear: the complex model (the truck drives itself: engine, "
        f"cruise control, tire slip, drag, rolling resistance, bushings, limits) (default {defaults.MODE})",
    )
    parser.add_argument(
        "--engine-torque",
        type=_positive,
        metavar="N_M",
        help="nonlinear mode: hold this engine torque instead of cruise control, N m (default: cruise control)",
    )
    parser.add_argument(
        "--engine-off-at",
        type=_positive,
        metavar="S",
        help="nonlinear mode: the engine gives no torque from this time on, s (default: never)",
    )
    _add_vehicle(parser)
    parser.add_argument("--seed", type=_seed, default=defaults.SEED, help="seed of a generated road (default 0)")
    parser.add_argument(
        "--dt",
        type=_positive,
        default=defaults.DT,
        help=f"physics timestep, s, {defaults.MIN_DT:g} to {defaults.MAX_DT:g} (default {defaults.DT:g})",
    )
    parser.add_argument(
        "--log-rate",
        type=_positive,
        default=defaults.LOG_RATE,
        help=f"trace rows per second, Hz; must divide the physics rate (default {defaults.LOG_RATE:g})",
    )


def _cmd_designs(args: argparse.Namespace) -> int:
    designs = _shipped_designs()
    if args.json:
        print(json.dumps(designs, indent=2))
        return 0
    width = max(len(name) for name in designs)
    for name, what in designs.items():
        print(f"{name:<{width}}  {what}")
    return 0


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of every subcommand (it imports nothing heavy: ``--help`` starts fast)."""
    from mjsusp.design.weights import APPROACHES

    parser = _Parser(prog="mjsusp", description="Active suspension of a heavy truck in MuJoCo.")
    parser.add_argument("--version", action="version", version=f"mjsusp {__version__}")
    parser.add_argument("--quiet", action="store_true", help="no progress lines or bars on stderr")
    commands = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)

    vehicle = commands.add_parser("vehicle", help="the loaded truck of Appendix A")
    vehicle.add_argument("--cargo", type=_cargo, required=True, help="cargo mass, kg")
    vehicle.add_argument(
        "--coupling-band",
        type=float,
        default=EQ_2_1_COUPLING_BAND,
        help="half-width of the decoupled band around DI = 1 (default 0.2, eq 2-1; Appendix A's column: 0.01)",
    )
    _add_vehicle(vehicle)
    vehicle.add_argument("--json", action="store_true")
    vehicle.set_defaults(run=_cmd_vehicle)

    gains = commands.add_parser("gains", help="LQR gains, u = -G x")
    gains.add_argument("--approach", choices=APPROACHES, required=True)
    gains.add_argument(
        "--weights",
        required=True,
        help="ride_quality, road_holding, heavily_road_holding, ride_quality_pitch (half only)",
    )
    gains.add_argument("--cargo", type=_cargo, help="design cargo mass, kg")
    gains.add_argument(
        "--variant", choices=defaults.VARIANTS, default=defaults.VARIANT, help=f"(default {defaults.VARIANT})"
    )
    gains.add_argument(
        "--plant",
        choices=defaults.PLANTS,
        default=defaults.PLANT,
        help="standard: the thesis's linear models; driving: linearised about steady cruise with the CG "
        "cg_above_hubs above the hubs (the complex model's truck) (default standard)",
    )
    gains.add_argument(
        "--integral",
        action="store_true",
        help="LQI: integral action on each suspension deflection (levelling); the record adds 'integral'",
    )
    gains.add_argument("--table", action="store_true", help="the five-cargo table (Tables 5.3/5.5/6.2/6.4)")
    _add_vehicle(gains)
    gains.add_argument("--json", action="store_true")
    gains.set_defaults(run=_cmd_gains)

    designs = commands.add_parser("designs", help="the shipped controller designs, one line each")
    designs.add_argument("--json", action="store_true")
    designs.set_defaults(run=_cmd_designs)

    simulate = commands.add_parser("simulate", help="one rollout: DIR/trace.csv and DIR/summary.json")
    _add_run_arguments(simulate, controller_required=True)
    simulate.add_argument("--out", metavar="DIR", required=True)
    simulate.set_defaults(run=_cmd_simulate)

    mjcf = commands.add_parser("mjcf", help="write a self-contained MJCF model of the truck on its road")
    _add_run_arguments(mjcf, controller_required=False)
    mjcf.add_argument("--out", metavar="FILE.xml", required=True)
    mjcf.set_defaults(run=_cmd_mjcf)

    sweep = commands.add_parser(
        "sweep",
        help="a grid of runs (resumable), locally or on a dask cluster",
        description=f"Every combination of the comma-separated values, at most {defaults.MAX_SWEEP_RUNS:,} runs; "
        "each run is stored when its batch ends, and a rerun simulates only what is not stored yet.",
    )
    sweep.add_argument("--controllers", required=True, help="comma-separated designs or design files")
    sweep.add_argument("--cargo", required=True, help="comma-separated cargo masses, kg")
    sweep.add_argument("--road", required=True, help=f"comma-separated roads ({_roads_help()})")
    sweep.add_argument(
        "--speed",
        default=f"{defaults.SPEED:g}",
        help=f"comma-separated speeds, m/s (default {defaults.SPEED:g}); at most {defaults.MAX_SPEED:g}",
    )
    sweep.add_argument("--seeds", default="", help="comma-separated road seeds (default 0)")
    sweep.add_argument(
        "--duration",
        type=_positive,
        default=defaults.DURATION,
        help=f"s (default {defaults.DURATION:g}); at most {defaults.MAX_STEPS:,} steps of --dt, "
        f"{defaults.MAX_TRACE_ROWS:,} trace rows and {defaults.MAX_ROAD_LENGTH / 1e3:g} km of road",
    )
    sweep.add_argument("--mode", choices=defaults.MODES, default=defaults.MODE, help=f"(default {defaults.MODE})")
    sweep.add_argument(
        "--dt",
        type=_positive,
        default=defaults.DT,
        help=f"s, {defaults.MIN_DT:g} to {defaults.MAX_DT:g} (default {defaults.DT:g})",
    )
    sweep.add_argument(
        "--log-rate", type=_positive, default=defaults.LOG_RATE, help=f"Hz (default {defaults.LOG_RATE:g})"
    )
    _add_vehicle(sweep)
    sweep.add_argument("--scheduler", metavar="ADDRESS", help="a dask.distributed scheduler, e.g. tcp://host:8786")
    sweep.add_argument("--out", metavar="DIR", required=True)
    sweep.set_defaults(run=_cmd_sweep)

    reproduce = commands.add_parser("reproduce", help="the thesis's study end to end: DIR/report.md")
    reproduce.add_argument("--out", metavar="DIR", required=True)
    reproduce.add_argument("--quick", action="store_true", help="shorter runs, fewer cases (under 3 minutes)")
    reproduce.add_argument(
        "--scheduler",
        metavar="ADDRESS",
        help="run the sweeps (the gain-set study, the design search of 'what active suspension can achieve') on a "
        "dask.distributed scheduler",
    )
    reproduce.set_defaults(run=_cmd_reproduce)

    experiment = commands.add_parser(
        "experiment", help="one experiment of the study: DIR/NAME.md (each but pareto a section of reproduce's report)"
    )
    experiment.add_argument(
        "name",
        choices=defaults.EXPERIMENTS,
        help="gain-sets, ride-indices, energy, figures: the thesis's experiments at constant speed; speed-drop, "
        "drive-energy, levelled: its questions in the complex model; pareto: the design search (LQR and skyhook "
        "designs, comfort against energy drawn); achievable: the least energy drawn for a comfort gain, from that "
        "search (DIR/pareto.csv when there is one)",
    )
    experiment.add_argument("--out", metavar="DIR", required=True)
    experiment.add_argument("--quick", action="store_true")
    experiment.add_argument(
        "--scheduler",
        metavar="ADDRESS",
        help="run the experiment's sweep (gain-sets, pareto, achievable) on a dask.distributed scheduler",
    )
    experiment.set_defaults(run=_cmd_experiment)

    validate = commands.add_parser("validate", help="cross-validate the MuJoCo truck against the linear model")
    validate.add_argument("--quick", action="store_true", help="a subset (seconds), as the tests run it")
    validate.add_argument("--json", action="store_true")
    validate.add_argument("--out", metavar="DIR", help="write validation.csv, validation.json and plots/*.png")
    validate.set_defaults(run=_cmd_validate)

    render = commands.add_parser("render", help="off-screen video of a rollout (MP4), or one frame (PNG)")
    _add_run_arguments(render, controller_required=True)
    render.set_defaults(duration=defaults.RENDER_DURATION)
    for action in render._actions:  # a video's own default length
        if action.dest == "duration":
            action.help = f"s (default {defaults.RENDER_DURATION:g})"
    render.add_argument("--camera", default="chase", help="chase (behind and above) or side (default chase)")
    render.add_argument("--compare", metavar="CONTROLLER", help="a second run under this controller, stacked below")
    render.add_argument("--width", type=int, default=640, help="frame width, px (default 640)")
    render.add_argument("--height", type=int, default=480, help="frame height, px (default 480)")
    render.add_argument(
        "--fps",
        type=_positive,
        default=30.0,
        help=f"frames per second of video (default 30); at most {defaults.MAX_FPS:g}, and "
        f"{defaults.MAX_FRAMES:,} frames a video",
    )
    render.add_argument(
        "--slowdown", type=_positive, default=1.0, help="video seconds per simulated second (default 1: real time)"
    )
    render.add_argument("--start", type=float, default=0.0, help="simulated time of the first frame, s (default 0)")
    render.add_argument("--strip", action="store_true", help="plot heave acceleration and actuator forces below")
    render.add_argument("--frame", type=float, metavar="T", help="write only the frame at simulated time T s (PNG)")
    render.add_argument("--out", metavar="FILE.mp4", required=True, help="FILE.mp4, or FILE.png with --frame")
    render.set_defaults(run=_cmd_render)

    errata = commands.add_parser("errata", help="the thesis's errata and how the package handles each")
    errata.set_defaults(run=_cmd_errata)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line; return the exit code (0 done, 1 a validation bound broken, 2 bad input, 3 diverged).

    Only :class:`mjsusp.core.errors.InputError` (a user mistake) and an ``OSError`` on a file the user named become
    exit code 2 with one line; any other exception is a bug and propagates with its traceback.
    """
    from mjsusp.core.signals import terminations_exit

    with terminations_exit():  # SIGTERM and SIGHUP as SystemExit: files being written are removed (kill included)
        return _main(argv)


def _main(argv: Sequence[str] | None) -> int:
    try:
        args = build_parser().parse_args(argv)
        if args.quiet:
            from mjsusp.core import progress

            progress.configure(quiet=True)
        run: Callable[[argparse.Namespace], int] = args.run
        return run(args)
    except SimulationDiverged as error:  # a numerical failure: exit code 3
        print(f"mjsusp: {error}", file=sys.stderr)
        return 3
    except OSError as error:  # a file the user named cannot be read or written
        print(f"mjsusp: {error.strerror}: {error.filename}", file=sys.stderr)
        return 2
    except InputError as error:  # a user mistake; any other exception is a bug and shows as one
        message = str(error).splitlines()[0] if str(error) else type(error).__name__
        if not message.startswith("mjsusp"):
            message = f"mjsusp: {message}"
        print(message, file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("mjsusp: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
