"""Speed of the simulation engine, measured in one run on one machine (figures are ratios measured side by side).

Prints first a user's start-up (the package's bytecode compiled first, as an install leaves it): a 0.01 s
``passive`` simulate as a process of its own against
``python -c "import numpy, mujoco"`` (goal: at most 4 times), the same for an LQR design whose gains are in the disk
cache (``ride_quality_half``, ``limited``), numba's own start beside them (the share of it no change to the package
removes), and the first run after an install in the constant-speed modes and the complex model (a fresh numba cache:
the engine's loop compiled) against the next.
Then, each against raw ``mj_step`` in the same run (control held, nothing else in the loop):

* one run per mode (``linear``, ``limited``, ``nonlinear``) with full logging (trace, statistics, energy
  ledger), per physics step;
* the complex model batched (the loop of :func:`mjsusp.rollout.simulate_many`, runs prepared beforehand) per
  truck-step at N = 1, 8, 32, 128 trucks on 1 and 2 threads (different seeds and cargos, one batch);
* a sweep of 32 complex-model runs × 60 s end to end (``simulate_many``, both cores);
* the wall time of the 100-run gain-set study (180 s each, constant speed, both cores);
* the wall time of ``mjsusp reproduce`` (the main job), in a fresh folder.

The reference is the model ``mjsusp mjcf`` exports (its visual geoms, MuJoCo's own dampers, ``implicitfast``),
stepped as a plain loop of ``mujoco.mj_step`` gets it (MuJoCo's timers on: the bindings' clock); the raw step of
that model with the timers off (as the engine steps, :func:`mjsusp.sim.native.timers_off`) and of the model a
run steps (no visual geoms, the package's dampers, ``Euler``: the same trajectory bit for bit, timers off) are
printed beside it, and each ratio against the exported model with its timers off too. Each figure is the best
of ``--repeat`` tries; ``--short`` leaves out the last two (minutes); reproduce's line gives its CPU time too.
Usage: ``python scripts/bench.py [--repeat 2] [--duration 10] [--short | --startup]`` (``--startup``: the start-up
only).
"""

from __future__ import annotations

import argparse
import compileall
import contextlib
import dataclasses
import os
import platform
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import mujoco
import numpy as np

import mjsusp
from mjsusp.laws.designs import load_design
from mjsusp.model.mjcf import TruckModel, exported_spec
from mjsusp.rollout import RunSpec, prepare, simulate, simulate_many, simulate_prepared_many
from mjsusp.sim.native import timers_off

CARGOS = (0.0, 4500.0, 9000.0, 13500.0, 18000.0)


def best(function, repeat: int) -> float:
    """Shortest wall time of ``repeat`` calls, s."""
    times = []
    for _ in range(repeat):
        start = time.perf_counter()
        function()
        times.append(time.perf_counter() - start)
    return min(times)


def raw_step_time(spec: RunSpec, repeat: int, exported: bool, timers: bool = True, steps: int = 20_000) -> float:
    """s per raw ``mj_step`` (tire actuators at their static load, nothing else in the loop) of the model
    ``mjsusp mjcf`` exports for ``spec`` (``exported``: visual geoms, MuJoCo's own dampers, implicitfast) or of
    the model the run itself steps (no visual geoms, the package's dampers, Euler); MuJoCo's timers on or off."""
    if exported:
        truck, road = spec.vehicle.loaded(spec.cargo), spec.make_road()
        model_spec = exported_spec(truck, road, spec.mode, spec.design().force_limit, spec.dt)
        tm = TruckModel.from_model(model_spec.compile(), truck, road)
    else:
        tm = prepare(spec).truck_model
    model = tm.model
    data = mujoco.MjData(model)

    def loop() -> None:
        mujoco.mj_resetData(model, data)
        data.qvel[tm.drive.qvel] = spec.speed
        data.ctrl[[tm.tire_front, tm.tire_rear]] = tm.tire_preload
        with contextlib.nullcontext() if timers else timers_off():
            for _ in range(steps):
                mujoco.mj_step(model, data)

    return best(loop, repeat) / steps


def process_time(command: list[str], repeat: int, env: dict | None = None) -> float:
    """The shortest wall time of ``command`` as a process of its own over ``repeat`` runs, s."""
    times = []
    for _ in range(max(1, repeat)):
        start = time.perf_counter()
        subprocess.run(command, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, env=env)
        times.append(time.perf_counter() - start)
    return min(times)


#: The least a command that runs compiled code does: numba imported and one function loaded from its cache, the
#: process then ended as the ``mjsusp`` executable ends it (:func:`mjsusp.app.cli.exit_now`: Python's finalisation
#: of numba's objects skipped, ~0.2 s).
NUMBA_START = """import atexit, os, sys

import numpy, mujoco
from numba import njit


@njit(cache=True)
def one(x):
    return x + 1.0


one(1.0)
atexit._run_exitfuncs()
sys.stdout.flush()
sys.stderr.flush()
os._exit(0)
"""


def simulate_command(folder: str, controller: str, *more: str) -> list[str]:
    """``mjsusp --quiet simulate`` of 0.01 s on the flat road with no cargo, writing into ``folder``."""
    return [sys.executable, "-m", "mjsusp.app.cli", "--quiet", "simulate", "--controller", controller, "--cargo", "0",
            "--road", "flat", "--duration", "0.01", "--out", folder, *more]  # fmt: skip


def start_up(repeat: int) -> None:
    """A user's first second: a 0.01 s simulate of a design with no gains, and of an LQR design whose gains are in
    the disk cache (:mod:`mjsusp.design.gain_cache`), against ``import numpy, mujoco``; beside them numba's own start
    (its import and one function from its cache, which every run pays); and the first run's compilation of the
    engine's loops (a fresh numba cache)."""
    # the package's bytecode as an install leaves it (pip compiles it; a Python that writes no bytecode, as
    # PYTHONDONTWRITEBYTECODE asks, would compile ~60 modules' source at every start, ~0.15 s)
    compileall.compile_dir(str(Path(mjsusp.__file__).parent), quiet=1)
    baseline = process_time([sys.executable, "-c", "import numpy, mujoco"], repeat + 1)
    with tempfile.TemporaryDirectory() as folder:
        run = simulate_command(folder, "passive")
        short = process_time(run, repeat + 1)
        print(f"\nstart-up: a 0.01 s passive simulate {short:.2f} s against `import numpy, mujoco` {baseline:.2f} s "
              f"(ratio {short / baseline:.1f}; goal <= 4)")  # fmt: skip
        cached = simulate_command(folder, "ride_quality_half", "--mode", "limited")
        subprocess.run(cached, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)  # the gains kept
        lqr = process_time(cached, repeat + 1)
        print(f"  ride_quality_half, limited (its gains from the disk cache): {lqr:.2f} s (ratio {lqr / baseline:.1f})")
        floor = Path(folder) / "numba_start.py"
        floor.write_text(NUMBA_START)
        subprocess.run([sys.executable, str(floor)], check=True)  # numba's cache filled
        numba_start = process_time([sys.executable, str(floor)], repeat + 1)
        print(f"  of which numba's own start (its import and one function from its cache, the process ended as "
              f"mjsusp ends it): {numba_start:.2f} s "
              f"(ratio {numba_start / baseline:.1f}); the package's own above it: {short - numba_start:+.2f} s "
              f"(passive), {lqr - numba_start:+.2f} s (ride_quality_half)")  # fmt: skip
        for mode in ("limited", "nonlinear"):
            env = {**os.environ, "NUMBA_CACHE_DIR": str(Path(folder) / f"cache-{mode}")}
            first = process_time([*run, "--mode", mode], 1, env)
            again = process_time([*run, "--mode", mode], 1, env)
            print(f"  first {mode} run after an install (the loop compiled): {first:.1f} s, then {again:.2f} s")


def preview_speed(base: RunSpec, raws: dict[str, float], repeat: int) -> None:
    """A road-preview run against the same design without preview, per physics step, timed in turns: the 6 m
    sensor's 98 points read and weighed every step (goal: at least 0.8 of the run without preview's speed)."""
    print("\nroad preview (the 6 m sensor, 98 points a step) against the same design without it, per physics step:")
    pairs = (
        ("linear", "ride_quality_half", "ride_quality_half_preview"),
        ("nonlinear", "ride_quality_half_levelled", "ride_quality_half_levelled_preview"),
    )
    for mode, plain, ahead in pairs:
        specs = [dataclasses.replace(base, mode=mode, controller=name) for name in (plain, ahead)]
        simulate(dataclasses.replace(specs[1], duration=0.1), progress=False)  # its gains and arrays once
        times = [best(lambda spec=spec: simulate(spec, progress=False), repeat) / spec.nstep for spec in specs]
        print(f"  {mode:<9} {plain} {times[0] * 1e6:5.2f} us, {ahead} {times[1] * 1e6:5.2f} us: "
              f"{times[0] / times[1]:.2f} of its speed (goal >= 0.8); "
              f"ratio to raw mj_step {raws[mode] / times[1]:.2f}")  # fmt: skip


def _at_200_hz(name: str):
    """A shipped MPC design with its plan at horizon 20 and 200 Hz (the goal's plan)."""
    shipped = load_design(name)
    settings = dataclasses.replace(shipped.parameters.settings, horizon=20, rate=200.0, blocks=None)
    return dataclasses.replace(shipped, parameters=dataclasses.replace(shipped.parameters, settings=settings))


def mpc_speed(base: RunSpec, raws: dict[str, float], repeat: int) -> None:
    """An MPC run (horizon 20 at 200 Hz: a QP of 42 variables and 120 rows every 5 steps; and the shipped plan, 18
    moves 0.25 s ahead every step: 38 variables and 108 rows) per physics step against raw mj_step (goal >= 0.2),
    and a batch of 32 on both cores (goal >= 0.5): the levelled MPC in the complex model, whose batches share the
    cores, and the constant-speed one, whose batches' recorders bound them (an LQR batch of 32 there runs at about
    0.6)."""
    for label, design in (("horizon 20 at 200 Hz", _at_200_hz), ("the shipped plan, 18 moves at 1 kHz", load_design)):
        _mpc_speed(base, raws, repeat, label, design)


def _mpc_speed(base: RunSpec, raws: dict[str, float], repeat: int, label: str, design) -> None:
    print(f"\nMPC ({label}), per physics step, against raw mj_step:")
    for mode, name in (("limited", "ride_quality_half_mpc"), ("nonlinear", "ride_quality_half_levelled_mpc")):
        spec = dataclasses.replace(base, mode=mode, controller=design(name))
        simulate(dataclasses.replace(spec, duration=0.1), progress=False)  # its plan and the law loaded once
        one = best(lambda spec=spec: simulate(spec, progress=False), repeat) / spec.nstep
        specs = [dataclasses.replace(spec, seed=i, cargo=CARGOS[i % len(CARGOS)]) for i in range(32)]
        wall = best(lambda specs=specs: simulate_many(specs, nthread=2, progress=False), 1)
        per = wall / (32 * spec.nstep)
        print(f"  {mode:<9} {name}: one run {one * 1e6:6.2f} us, ratio {raws[mode] / one:.2f} (goal >= 0.2); "
              f"a batch of 32 on both cores {per * 1e6:6.2f} us a truck-step, ratio {raws[mode] / per:.2f} "
              "(goal >= 0.5)")  # fmt: skip


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=2)
    parser.add_argument("--duration", type=float, default=10.0, help="s of simulated time per single run")
    parser.add_argument("--short", action="store_true", help="leave out the gain study and reproduce (minutes)")
    parser.add_argument("--startup", action="store_true", help="the start-up section only")
    args = parser.parse_args()
    print(f"{platform.processor() or platform.machine()}, {os.cpu_count()} CPUs; mujoco {mujoco.__version__}, "
          f"numpy {np.__version__}, Python {platform.python_version()}")  # fmt: skip

    start_up(args.repeat)
    if args.startup:
        return

    base = RunSpec(controller="ride_quality_half", cargo=9000.0, road="rough", duration=args.duration)
    for mode in ("linear", "limited", "nonlinear"):  # the compiled loops loaded once, before any is timed
        simulate(dataclasses.replace(base, duration=0.1, mode=mode), progress=False)
    print(f"\none run with full logging ({args.duration:g} s, 1 ms), per physics step, against raw mj_step of the "
          "exported model (`mjsusp mjcf`) and of the run's own model:")  # fmt: skip
    modes = ("linear", "limited", "nonlinear")
    # every raw step measured before any run, side by side (measured after the runs, one came out 12 % slower)
    raws = {mode: raw_step_time(dataclasses.replace(base, mode=mode), args.repeat, True) for mode in modes}
    bare = {
        m: raw_step_time(dataclasses.replace(base, mode=m), args.repeat, exported=True, timers=False) for m in modes
    }
    raw_nonlinear = raws["nonlinear"]
    for mode in modes:
        spec = dataclasses.replace(base, mode=mode)
        raw, own = raws[mode], raw_step_time(spec, args.repeat, exported=False, timers=False)
        run = best(lambda spec=spec: simulate(spec, progress=False), args.repeat) / spec.nstep
        print(f"  {mode:<9} raw {raw * 1e6:5.2f} us (timers off {bare[mode] * 1e6:5.2f}, own model {own * 1e6:5.2f}), "
              f"run {run * 1e6:5.2f} us   ratio {raw / run:.2f} ({bare[mode] / run:.2f} timers off)")  # fmt: skip

    preview_speed(base, raws, args.repeat)
    mpc_speed(base, raws, args.repeat)

    print("\nthe complex model batched (runs of 4 s, prepared beforehand), per truck-step, against raw mj_step:")
    for n in (1, 8, 32, 128):
        specs = [dataclasses.replace(base, duration=4.0, seed=i, cargo=CARGOS[i % len(CARGOS)]) for i in range(n)]
        runs = [prepare(spec) for spec in specs]  # compiling each run's model (~40 ms) is not the loop's cost
        for threads in (1, 2):
            wall = best(lambda runs=runs, threads=threads: simulate_prepared_many(runs, threads, False), args.repeat)
            per = wall / (n * specs[0].nstep)
            print(f"  N = {n:3d}, {threads} thread{'s' if threads > 1 else ' '}: {per * 1e6:6.2f} us   "
                  f"ratio {raw_nonlinear / per:.2f} ({bare['nonlinear'] / per:.2f} timers off)")  # fmt: skip

    specs = [dataclasses.replace(base, duration=60.0, seed=i, cargo=CARGOS[i % len(CARGOS)]) for i in range(32)]
    wall = best(lambda: simulate_many(specs, nthread=2, progress=False), 1)
    per = wall / (32 * specs[0].nstep)
    print(f"\nsweep of 32 complex-model runs x 60 s, both cores: {wall:6.1f} s   ratio {raw_nonlinear / per:.2f} "
          f"({bare['nonlinear'] / per:.2f} timers off)")  # fmt: skip

    if args.short:
        return
    from mjsusp.study.experiments import gain_set_study

    with tempfile.TemporaryDirectory() as folder:
        start = time.perf_counter()
        rows = gain_set_study(Path(folder), variants=("physical",), progress=False)
        print(f"\ngain-set study, {len(rows)} runs x 180 s (linear, both cores): {time.perf_counter() - start:6.1f} s")
    with tempfile.TemporaryDirectory() as folder:
        start = time.perf_counter()
        command = [sys.executable, "-m", "mjsusp.app.cli", "--quiet", "reproduce", "--out", folder]
        before = resource.getrusage(resource.RUSAGE_CHILDREN)
        subprocess.run(command, check=True, stdout=subprocess.DEVNULL)
        after = resource.getrusage(resource.RUSAGE_CHILDREN)
        cpu = (after.ru_utime + after.ru_stime) - (before.ru_utime + before.ru_stime)
        print(f"mjsusp reproduce (full): {time.perf_counter() - start:6.1f} s ({cpu:.0f} s of CPU)")


if __name__ == "__main__":
    main()
