"""What each subcommand of ``mjsusp`` does, one function a subcommand (``vehicle``, ``simulate``, …): it takes the
parsed arguments (:func:`mjsusp.app.parser.build_parser`), prints its one-line result and returns the exit code.

Each imports what it needs when it runs, so that a light command (``--help``, ``errata``) loads no simulator.
"""

from __future__ import annotations

import argparse
import json
import sys
import tempfile
from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING

from mjsusp.core import defaults
from mjsusp.core.errors import InputError, UsageError
from mjsusp.model.vehicle import ActuatorParameters, load_vehicle

if TYPE_CHECKING:
    from mjsusp.sim.rollout import RunSpec


def vehicle(args: argparse.Namespace) -> int:
    """``mjsusp vehicle``: the loaded truck of Appendix A (masses kg, lengths m, loads N), a table or JSON."""
    truck = load_vehicle(args.vehicle).loaded(args.cargo, coupling_band=args.coupling_band)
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


def gains(args: argparse.Namespace) -> int:
    """``mjsusp gains``: LQR gains (u = -G x) at one design cargo (kg), or the five-cargo table."""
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


def run_spec(args: argparse.Namespace) -> RunSpec:
    """The run the arguments of ``simulate``, ``mjcf`` and ``render`` ask for (not checked yet: ``RunSpec.check``)."""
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
        step_halvings=getattr(args, "step_halvings", defaults.STEP_HALVINGS),  # simulate's (mjcf and render: none)
    )


def simulate(args: argparse.Namespace) -> int:
    """``mjsusp simulate``: one rollout into ``--out`` (trace.csv, summary.json) and its figures, a line a group: ride,
    energy, the actuators and their supply (:func:`actuator_line`), and the drive (``nonlinear``)."""
    from mjsusp.sim import rollout

    spec = run_spec(args)
    spec.check()  # every bad value named before the output folder is made
    _check_writable_dir(args.out)
    result = rollout.simulate(spec)
    result.write(args.out)
    rms, energy = result.summary["rms"], result.summary["energy"]
    print(
        f"{result.summary['controller']} {spec.mode}, cargo {spec.cargo:g} kg, {result.summary['road']}: "
        f"comfort (Wk RMS at the cab) {result.summary['comfort']:.4g} m/s^2, RMS heave acceleration "
        f"{rms['zddot_cg']:.4g} m/s^2, RMS pitch acceleration {rms['thetaddot']:.4g} rad/s^2"
    )
    print(
        f"energy: dampers dissipated {_joules(energy['damper_f'] + energy['damper_r'])}, balance residual "
        f"{energy['balance_residual']:.2e}"
    )
    print(actuator_line(energy, spec.vehicle.actuator))
    if "driving" in result.summary:
        drive = result.summary["driving"]
        print(
            f"speed {drive['speed_start']:.4g} -> {drive['speed_end']:.4g} m/s (min {drive['speed_min']:.4g}) over "
            f"{drive['distance']:.5g} m; engine work {_joules(energy['engine'])}, drag {_joules(energy['drag'])}, "
            f"rolling {_joules(energy['rolling_f'] + energy['rolling_r'])}, slip "
            f"{_joules(energy['slip_f'] + energy['slip_r'])}"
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
    if result.summary["step"]["halvings"]:
        print(f"mjsusp: {halving_note(result.summary)}", file=sys.stderr)
    for violation in energy.get("ledger_violations", ()):  # the ledger did not keep a promise (summary.json says)
        print(f"mjsusp: warning: the energy ledger does not hold: {violation}", file=sys.stderr)
    print(f"wrote {Path(args.out) / 'trace.csv'} and {Path(args.out) / 'summary.json'}")
    return 0


def halving_note(summary: dict) -> str:
    """What a run whose step was halved says of it (its summary's ``step``: :mod:`mjsusp.sim.step_halving`)."""
    missed = summary["step"]["missed"]
    coarse = [f"{row['dt']:g} s (residual {row['balance_residual']:.3g})" for row in missed]
    return (
        f"the energy ledger missed its bound at dt {' and '.join(coarse)}: the run is the one at {summary['dt']:g} s "
        f"(residual {summary['energy']['balance_residual']:.3g}; --step-halvings 0 keeps --dt)"
    )


def _joules(value: float) -> str:
    """An energy as the summary lines print it: whole joules with thousands separated, or 4 digits below 1 kJ."""
    return f"{value:,.0f} J" if abs(value) >= 1000.0 else f"{value:.4g} J"


def actuator_line(energy: dict, actuator: ActuatorParameters) -> str:
    """``simulate``'s line on the actuators' energy (summary.json's ``energy``; docs/design.md section 9.3): the work
    they did on the truck (positive work, ``actuator_positive_f + _r``), the work they took from it (absorbed:
    positive less net), the net work (``actuator_f + _r``); what the supply gave for the positive work (it over the
    motoring efficiency), what it got back of the absorbed (``actuator_regenerated``) and the difference, drawn
    (``actuator_drawn``). Each step counts on its own, so that drawn exceeds the net work wherever the actuators
    give and take back."""
    positive = energy.get("actuator_positive_f", 0.0) + energy.get("actuator_positive_r", 0.0)
    net = energy["actuator_f"] + energy["actuator_r"]
    absorbed = max(positive - net, 0.0)
    if positive == 0.0 and net == 0.0:
        return "actuators: no work done or absorbed, nothing drawn from the supply"
    given = positive / actuator.motoring_efficiency
    return (
        f"actuators: positive work {_joules(positive)} done on the truck, {_joules(absorbed)} absorbed from it, "
        f"net {_joules(net)}; the supply (motoring efficiency {actuator.motoring_efficiency:g}, regenerating "
        f"{actuator.regenerating_efficiency:g}) gave {_joules(given)} for the positive work and got "
        f"{_joules(energy.get('actuator_regenerated', 0.0))} back of the absorbed: drawn "
        f"{_joules(energy.get('actuator_drawn', 0.0))}"
    )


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


def mjcf(args: argparse.Namespace) -> int:
    """``mjsusp mjcf``: a self-contained MJCF model of the loaded truck on its road (as a run's tires see it:
    enveloped where the wheels cannot follow it, docs/design.md section 10.17), in ``--out``."""
    from mjsusp.core.files import output_file, write_atomically
    from mjsusp.model.mjcf import exported_spec, to_xml
    from mjsusp.sim.prepare import tire_road

    spec = run_spec(args)
    spec.check()
    truck = spec.vehicle.loaded(spec.cargo)
    out = output_file(args.out, "--out")  # absent or a regular file: never a folder or a device (/dev/null)
    _check_writable_dir(str(out.parent))
    road = tire_road(truck, spec.make_road())  # the road as a run's tires see it (enveloped where they must)
    model_spec = exported_spec(truck, road, spec.mode, spec.design().force_limit, spec.dt)
    write_atomically(out, to_xml(model_spec))
    print(f"wrote {out} (open it with: python -m mujoco.viewer --mjcf={out})")
    return 0


def _split(text: str, kind: Callable[[str], object], what: str) -> list:
    """The comma-separated values of option ``--what``, each read by ``kind``; InputError naming the option for none
    at all, an empty item (two commas, a comma at an end: never dropped silently) or one that is not a ``kind``."""
    items = [item.strip() for item in text.split(",")]
    if not any(items):
        raise InputError(f"--{what} needs at least one value")
    for index, item in enumerate(items, 1):
        if not item:
            raise InputError(f"--{what} {text!r}: item {index} of {len(items)} is empty (a comma too many?)")
    for item in items:
        if kind is not str and "_" in item:  # int() and float() would read '1_0' as 10
            raise InputError(f"--{what} {item!r} is not a number")
    try:
        return [kind(item) for item in items]
    except ValueError:
        raise InputError(f"--{what} {text!r}: expected comma-separated values") from None


def sweep(args: argparse.Namespace) -> int:
    """``mjsusp sweep``: every combination of the comma-separated values, run into ``--out`` (resumable)."""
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
        step_halvings=args.step_halvings,
    )
    check_specs(specs)  # every bad value named before anything runs
    _check_writable_dir(args.out)
    rows = run_sweep(specs, args.out, scheduler=args.scheduler)
    print(f"{len(rows)} runs; wrote {Path(args.out) / 'results.csv'}")
    return 0


def reproduce(args: argparse.Namespace) -> int:
    """``mjsusp reproduce``: every study of the report into ``--out`` and ``report.md``."""
    from mjsusp.study.reproduce import reproduce as reproduce_study

    _check_writable_dir(args.out)
    path = reproduce_study(Path(args.out), quick=args.quick, scheduler=args.scheduler)
    print(f"wrote {path}")
    return 0


def experiment(args: argparse.Namespace) -> int:
    """``mjsusp experiment NAME``: one registered study into ``--out`` and its section in ``NAME.md``."""
    from mjsusp.core.files import write_atomically
    from mjsusp.study.reproduce import run_experiment

    _check_writable_dir(args.out)
    section = run_experiment(args.name, Path(args.out), quick=args.quick, scheduler=args.scheduler)
    path = Path(args.out) / f"{args.name}.md"
    write_atomically(path, section + "\n")
    print(f"wrote {path} and the tables and figures beside it")
    return 0


def validate(args: argparse.Namespace) -> int:
    """``mjsusp validate``: the MuJoCo truck against the linear model; exit 1 when a check breaks its bound."""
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


def render(args: argparse.Namespace) -> int:
    """``mjsusp render``: an off-screen video of a rollout (MP4), or the frame at ``--frame`` s (PNG)."""
    from mjsusp.app.gl import GLBackendError  # mjsusp.app.render picks MUJOCO_GL before it imports mujoco

    try:
        from mjsusp.app import render as rendering

        video = rendering.VideoSpec(
            camera=args.camera,
            width=args.width,
            height=args.height,
            fps=args.fps,
            slowdown=args.slowdown,
            start=args.start,
            strip=args.strip,
        )
        spec = run_spec(args)
        if args.frame is None:
            path = rendering.render_video(spec, args.out, video, compare=args.compare)
            what = f"{len(video.frame_times(spec.duration))} frames at {video.fps:g} fps"
        else:
            path = rendering.render_png(spec, args.out, args.frame, video, compare=args.compare)
            what = f"the frame at t = {args.frame:g} s"
    except GLBackendError as error:
        raise InputError(str(error)) from None
    print(f"wrote {path} ({what}, {video.width}x{video.height}, {video.camera} camera, MUJOCO_GL={rendering.BACKEND})")
    return 0


def errata(args: argparse.Namespace) -> int:
    """``mjsusp errata``: the thesis's errata and how the package handles each."""
    from mjsusp.design.errata import ERRATA

    for item in ERRATA:
        print(f"{item.key} ({item.where})\n  printed: {item.printed}\n  correct: {item.correct}\n  {item.handling}")
    return 0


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


def designs(args: argparse.Namespace) -> int:
    """``mjsusp designs``: the shipped controller designs, one line each (or JSON)."""
    shipped = _shipped_designs()
    if args.json:
        print(json.dumps(shipped, indent=2))
        return 0
    width = max(len(name) for name in shipped)
    for name, what in shipped.items():
        print(f"{name:<{width}}  {what}")
    return 0
