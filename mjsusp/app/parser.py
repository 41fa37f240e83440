"""The ``mjsusp`` command line's arguments: :func:`build_parser`, every subcommand's options, their types and help.

It imports nothing heavy, so that ``--help`` starts fast: the roads and the experiments come from their light
registries (:mod:`mjsusp.model.road_registry`, :mod:`mjsusp.study.registry`); what each subcommand does is in
:mod:`mjsusp.app.commands`, set as its ``run``.
"""

from __future__ import annotations

import argparse

from mjsusp import __version__
from mjsusp.app import commands
from mjsusp.core import defaults
from mjsusp.core.errors import UsageError
from mjsusp.core.parse import plain_float
from mjsusp.model.road_registry import roads_help
from mjsusp.model.vehicle import EQ_2_1_COUPLING_BAND
from mjsusp.study.registry import NAMES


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


def _step_halvings(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        value = -1
    if not 0 <= value <= defaults.MAX_STEP_HALVINGS:
        raise argparse.ArgumentTypeError(
            f"step-halvings must be an integer from 0 to {defaults.MAX_STEP_HALVINGS}, got {text!r}"
        )
    return value


def _add_step_halvings(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--step-halvings",
        type=_step_halvings,
        default=defaults.STEP_HALVINGS,
        metavar="N",
        help="where a run's energy ledger misses its bound (1e-3) at --dt, run it again at half the step, at most N "
        f"times (default {defaults.STEP_HALVINGS}; 0: never; docs/design.md section 9.4)",
    )


def _shipped_names() -> list[str]:
    """The names of the designs in controllers/ (for the help text, which every command builds: no file read)."""
    from mjsusp.core.resources import controllers_dir

    return sorted(path.stem for path in controllers_dir().glob("*.toml"))


def _roads_help() -> str:
    return roads_help().replace("%", "%%")  # argparse formats help with %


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


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of every subcommand (it imports nothing heavy: ``--help`` starts fast)."""
    from mjsusp.design.weights import APPROACHES

    parser = _Parser(prog="mjsusp", description="Active suspension of a heavy truck in MuJoCo.")
    parser.add_argument("--version", action="version", version=f"mjsusp {__version__}")
    parser.add_argument("--quiet", action="store_true", help="no progress lines or bars on stderr")
    subcommands = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)

    vehicle = subcommands.add_parser("vehicle", help="the loaded truck of Appendix A")
    vehicle.add_argument("--cargo", type=_cargo, required=True, help="cargo mass, kg")
    vehicle.add_argument(
        "--coupling-band",
        type=float,
        default=EQ_2_1_COUPLING_BAND,
        help="half-width of the decoupled band around DI = 1 (default 0.2, eq 2-1; Appendix A's column: 0.01)",
    )
    _add_vehicle(vehicle)
    vehicle.add_argument("--json", action="store_true")
    vehicle.set_defaults(run=commands.vehicle)

    gains = subcommands.add_parser("gains", help="LQR gains, u = -G x")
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
    gains.set_defaults(run=commands.gains)

    designs = subcommands.add_parser("designs", help="the shipped controller designs, one line each")
    designs.add_argument("--json", action="store_true")
    designs.set_defaults(run=commands.designs)

    simulate = subcommands.add_parser("simulate", help="one rollout: DIR/trace.csv and DIR/summary.json")
    _add_run_arguments(simulate, controller_required=True)
    _add_step_halvings(simulate)
    simulate.add_argument("--out", metavar="DIR", required=True)
    simulate.set_defaults(run=commands.simulate)

    mjcf = subcommands.add_parser("mjcf", help="write a self-contained MJCF model of the truck on its road")
    _add_run_arguments(mjcf, controller_required=False)
    mjcf.add_argument("--out", metavar="FILE.xml", required=True)
    mjcf.set_defaults(run=commands.mjcf)

    sweep = subcommands.add_parser(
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
    _add_step_halvings(sweep)
    _add_vehicle(sweep)
    sweep.add_argument(
        "--scheduler",
        metavar="ADDRESS",
        help="a dask.distributed scheduler, e.g. tcp://host:8786; checked before any run: it must answer as one "
        "within 5 s (mjsusp.study.sweep.CONNECT_TIMEOUT)",
    )
    sweep.add_argument("--out", metavar="DIR", required=True)
    sweep.set_defaults(run=commands.sweep)

    reproduce = subcommands.add_parser("reproduce", help="the thesis's study end to end: DIR/report.md")
    reproduce.add_argument("--out", metavar="DIR", required=True)
    reproduce.add_argument("--quick", action="store_true", help="shorter runs, fewer cases (under 3 minutes)")
    reproduce.add_argument(
        "--scheduler",
        metavar="ADDRESS",
        help="run the sweeps (the gain-set study, the design search of 'what active suspension can achieve') on a "
        "dask.distributed scheduler",
    )
    reproduce.set_defaults(run=commands.reproduce)

    experiment = subcommands.add_parser(
        "experiment", help="one experiment of the study: DIR/NAME.md (each but pareto a section of reproduce's report)"
    )
    experiment.add_argument(
        "name",
        choices=NAMES,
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
    experiment.set_defaults(run=commands.experiment)

    validate = subcommands.add_parser("validate", help="cross-validate the MuJoCo truck against the linear model")
    validate.add_argument("--quick", action="store_true", help="a subset (seconds), as the tests run it")
    validate.add_argument("--json", action="store_true")
    validate.add_argument("--out", metavar="DIR", help="write validation.csv, validation.json and plots/*.png")
    validate.set_defaults(run=commands.validate)

    render = subcommands.add_parser("render", help="off-screen video of a rollout (MP4), or one frame (PNG)")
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
    render.set_defaults(run=commands.render)

    errata = subcommands.add_parser("errata", help="the thesis's errata and how the package handles each")
    errata.set_defaults(run=commands.errata)
    return parser
