"""Hostile input: sizes beyond what a machine holds, malformed files, odd output targets, damaged sweep stores.

Each case runs ``mjsusp.app.cli.main`` in this process and expects exit code 2 with one line on stderr naming the
bad value (stderr is captured at the file-descriptor level, so that MuJoCo's own warnings would show too), and
nothing simulated or written. One test runs the command line in a process of its own, to send it SIGTERM.
"""

from __future__ import annotations

import dataclasses
import errno
import hashlib
import json
import os
import shutil
import signal
import subprocess
import sys
import tempfile
import time
import warnings
from pathlib import Path

import numpy as np
import pytest

from mjsusp import rollout
from mjsusp.app import render
from mjsusp.app.cli import main
from mjsusp.core import defaults, signals
from mjsusp.core.errors import InputError
from mjsusp.design.lqr import design_gains
from mjsusp.design.weights import WeightSet
from mjsusp.laws.designs import MAX_WEIGHT
from mjsusp.model import road, road_file
from mjsusp.model.road import MAX_ROAD_LENGTH, Road
from mjsusp.model.vehicle import Vehicle
from mjsusp.rollout import MAX_SPEED, MAX_STEPS, MAX_TRACE_ROWS, MIN_DT, RunResult, RunSpec, write_atomically
from mjsusp.study import sweep
from mjsusp.study.sweep import Store, run_key, run_sweep

RUN = ("--controller", "passive", "--cargo", "0", "--road", "rough")
MJCF = ("--cargo", "0", "--road", "rough")
SWEEP = ("--controllers", "passive", "--cargo", "0", "--road", "rough")
QUICK = ("--mode", "linear", "--duration", "0.5")  # a run of a second or less


def cli(capfd, *args: str) -> tuple[int, str, str]:
    """Run the command line here; its exit code, stdout and stderr (no Python warning may escape)."""
    capfd.readouterr()
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        code = main([str(arg) for arg in args])
    out, err = capfd.readouterr()
    assert not [str(w.message) for w in caught]
    return code, out, err


def refused(capfd, *args: str, named: tuple[str, ...]) -> str:
    """Run the command line; assert exit code 2 and one line on stderr holding every string of ``named``."""
    code, _, err = cli(capfd, *args)
    lines = err.strip().splitlines()
    assert code == 2 and len(lines) == 1, err
    for text in named:
        assert text in lines[0], lines[0]
    assert "Traceback" not in err
    return lines[0]


def messages(err: str) -> list[str]:
    """The lines of stderr that are messages (not progress lines)."""
    return [line for line in err.splitlines() if line.startswith("mjsusp:")]


def nothing_written(path: Path) -> bool:
    """Whether ``path`` is absent or an empty folder."""
    return not path.exists() or (path.is_dir() and not any(path.iterdir()))


# ------------------------------------------------------------------------------------------- sizes and values

SIZES = [
    (("simulate", *RUN, "--duration", "1e9"), ("duration 1e+09 s", f"{MAX_STEPS:,}")),
    (("mjcf", *MJCF, "--duration", "1e9"), ("duration 1e+09 s", f"{MAX_STEPS:,}")),
    (("sweep", *SWEEP, "--duration", "1e9"), ("duration 1e+09 s", f"{MAX_STEPS:,}")),
    (("simulate", *RUN, "--dt", "1e-9"), ("dt 1e-09 s", f"{MIN_DT:g}")),
    (("sweep", *SWEEP, "--dt", "1e-9"), ("dt 1e-09 s", f"{MIN_DT:g}")),
    (("render", *RUN, "--dt", "1e-9"), ("dt 1e-09 s", f"{MIN_DT:g}")),
    (("mjcf", *MJCF, "--dt", "1e-9"), ("dt 1e-09 s", f"{MIN_DT:g}")),
    (("simulate", *RUN, "--dt", "1e-7"), ("dt 1e-07 s", f"{MIN_DT:g}")),
    (("simulate", *RUN, "--speed", "1e6"), ("speed 1e+06 m/s", f"{MAX_SPEED:g} m/s")),
    (("sweep", *SWEEP, "--speed", "20,1e6"), ("speed 1e+06 m/s", f"{MAX_SPEED:g} m/s")),
    (("simulate", *RUN, "--speed", "40", "--duration", "4000"), ("duration 4000 s", f"{MAX_ROAD_LENGTH / 1e3:g} km")),
    (("simulate", *RUN, "--log-rate", "1000", "--duration", "1500"), ("duration 1500 s", f"{MAX_TRACE_ROWS:,}")),
    (("simulate", *RUN, "--duration", "0.0004"), ("duration 0.0004 s", "too short")),
    (("simulate", *RUN, "--mode", "linear", "--duration", "0.0004"), ("duration 0.0004 s", "too short")),
    (("render", *RUN, "--fps", "1e6"), ("fps 1e+06", f"{render.MAX_FPS:g}")),
    (("render", *RUN, "--duration", "1000", "--fps", "240"), ("240,000 frames", f"{render.MAX_FRAMES:,}")),
    (("render", *RUN, "--slowdown", "1e300"), ("frames", f"{render.MAX_FRAMES:,}")),
    (("simulate", "--controller", "passive", "--cargo", "18000.0000001", "--road", "rough"), ("18000.0000001 kg",)),
    (("sweep", "--controllers", "passive", "--cargo", "1_0", "--road", "rough"), ("--cargo", "'1_0'")),
    (("sweep", "--controllers", "passive", "--cargo", "0", "--road", "rough,iso-Z"), ("'iso-Z'",)),
    (
        (
            "sweep",
            "--controllers",
            "passive,skyhook",
            "--cargo",
            ",".join(str(m) for m in range(0, 18000, 18)),
            "--road",
            "rough,iso-C",
            "--speed",
            ",".join(str(v) for v in range(1, 41)),
            "--seeds",
            "1,2",
        ),
        ("a sweep of 320,000 runs (2 × 1000 × 2 × 40 × 2)", f"{defaults.MAX_SWEEP_RUNS:,}"),
    ),
]


@pytest.mark.parametrize(("args", "named"), SIZES, ids=[" ".join(a[:1] + a[-2:]) for a, _ in SIZES])
def test_a_value_beyond_its_bound_exits_2_naming_it_before_anything_runs(capfd, tmp_path, args, named):
    out = tmp_path / {"mjcf": "truck.xml", "render": "truck.mp4"}.get(args[0], "out")
    refused(capfd, *args, "--out", out, named=named)
    assert nothing_written(out)


@pytest.mark.parametrize("command", ["simulate", "sweep", "render", "mjcf"])
def test_an_empty_out_exits_2(capfd, tmp_path, monkeypatch, command):
    monkeypatch.chdir(tmp_path)  # where an empty --out would have written
    options = {"sweep": SWEEP, "mjcf": MJCF}.get(command, RUN)
    refused(capfd, command, *options, *QUICK, "--out", "", named=("--out",))
    assert not any(tmp_path.iterdir())


def test_the_bounds_hold_in_the_python_api():
    for changes in (
        {"duration": 1e9},
        {"dt": 1e-9},
        {"speed": 1e6},
        {"duration": 0.0004},
        {"road": "iso-Z"},
        {"vehicle": Vehicle(body=dataclasses.replace(Vehicle().body, sprung_mass=1e300))},
    ):
        with pytest.raises(InputError):
            RunSpec(**changes).check()
    with pytest.raises(InputError, match="too long"):
        road.make_road("rough", 1e12)
    with pytest.raises(InputError, match="frames"):
        render.VideoSpec(fps=240.0).frame_times(1e6)


# --------------------------------------------------------------------------------------------------- road files

ROAD_FILES = [
    ("x,z\n0,0\n1e12,0\n", ("spans 1e+12 m", f"{MAX_ROAD_LENGTH / 1e3:g} km")),
    ("x,z\n0,0\n1e300,0\n", ("spans 1e+300 m",)),
    ("x,z\n0,0\n1_0,0\n", ("line 3", "'1_0' is not a number")),
    ("x,z\n0,0\n\u0661\u0660,0\n", ("line 3", "is not a number")),
    ("x,z\n1e15,0\n1.0000000000001e15,0\n", ("x = 1e+15 m",)),
    ("x,z\n0,0\n100,1e300\n", ("line 3", "z = 1e+300 m")),
    (b"\xff\xfe\x00\x01binary", ("not UTF-8",)),
]


@pytest.mark.parametrize(("text", "named"), ROAD_FILES)
def test_a_bad_road_file_exits_2_naming_the_file_and_the_value(capfd, tmp_path, text, named):
    path = tmp_path / "road.csv"
    path.write_bytes(text if isinstance(text, bytes) else text.encode())
    refused(capfd, "simulate", "--controller", "passive", "--cargo", "0", "--road", path, "--out", tmp_path / "o",
            named=(str(path), *named))  # fmt: skip


@pytest.mark.parametrize(
    ("bound", "value", "named"), [("MAX_ROAD_POINTS", 5, "data rows"), ("MAX_ROAD_FILE_BYTES", 20, "MiB")]
)
def test_a_road_file_with_too_many_rows_or_bytes_is_refused_unread(capfd, tmp_path, monkeypatch, bound, value, named):
    monkeypatch.setattr(road_file, bound, value)  # the bounds of a road file are road_file's (road re-exports them)
    path = tmp_path / "long.csv"
    path.write_text("x,z\n" + "".join(f"{x},0\n" for x in range(0, 700, 100)))
    refused(capfd, "mjcf", "--cargo", "0", "--road", path, "--duration", "1", "--out", tmp_path / "t.xml",
            named=(str(path), named))  # fmt: skip


# ------------------------------------------------------------------------------------------------------- sweeps


def bad_design(folder: Path) -> Path:
    """A design file whose LQR has no solution (no acceleration weight: R is singular)."""
    path = folder / "singular.toml"
    path.write_text('approach = "half"\n[weights]\naccelerations = [0.0, 0.0]\nstates = [1, 1, 1, 1, 1, 1, 1, 1]\n')
    return path


def test_a_sweep_checks_every_run_before_the_first(capfd, tmp_path):
    short = tmp_path / "short.csv"
    short.write_text("x,z\n0,0\n10,0\n")
    refused(capfd, "sweep", "--controllers", f"passive,{bad_design(tmp_path)}", "--cargo", "0", "--road", "rough",
            *QUICK, "--out", tmp_path / "a", named=("singular",))  # fmt: skip
    refused(capfd, "sweep", *SWEEP[:4], "--road", f"rough,{short}", *QUICK, "--out", tmp_path / "b",
            named=(str(short), "m long"))  # fmt: skip
    specs = sweep.grid(["passive", str(bad_design(tmp_path))], [0.0], duration=0.5, mode="linear")
    with pytest.raises(InputError, match="singular"):
        run_sweep(specs, tmp_path / "c", progress=False)
    for name in "abc":
        assert nothing_written(tmp_path / name)


@pytest.fixture(scope="module")
def finished_sweep(tmp_path_factory) -> Path:
    """A finished sweep of two quick runs."""
    folder = tmp_path_factory.mktemp("sweep") / "done"
    code = main(
        ["sweep", "--controllers", "passive", "--cargo", "0,9000", "--road", "iso-C", *QUICK, "--out", str(folder)]
    )
    assert code == 0
    return folder


def _another_run(path: Path) -> bytes:
    other = next(p for p in path.parent.glob("*.json") if p != path)
    return other.read_bytes()


DAMAGE = {
    "cut short": lambda path: path.read_bytes()[: path.stat().st_size // 2],
    "empty": lambda path: b"",
    "an empty object": lambda path: b"{}",
    "a list": lambda path: b"[1, 2]",
    "binary": lambda path: b"\xff\xfe\x00\x80",
    "another run's record": _another_run,
}


@pytest.mark.parametrize("damage", DAMAGE)
def test_a_damaged_run_file_is_named_set_aside_and_run_again(capfd, tmp_path, finished_sweep, damage):
    folder = tmp_path / "sweep"
    shutil.copytree(finished_sweep, folder)
    runs = sorted((folder / "runs").glob("*.json"))
    victim = runs[0]
    damaged = DAMAGE[damage](victim)
    victim.write_bytes(damaged)
    code, out, err = cli(capfd, "sweep", "--controllers", "passive", "--cargo", "0,9000", "--road", "iso-C",
                         *QUICK, "--out", folder)  # fmt: skip
    assert code == 0, err
    lines = messages(err)
    assert len(lines) == 1 and "warning" in lines[0] and str(victim) in lines[0] and ".json.bad" in lines[0], err
    assert victim.with_name(victim.name + ".bad").read_bytes() == damaged
    entry = json.loads(victim.read_text())
    assert entry["key"] == victim.stem and entry == json.loads((finished_sweep / "runs" / victim.name).read_text())
    assert (folder / "results.csv").read_text() == (finished_sweep / "results.csv").read_text()
    code, _, err = cli(capfd, "sweep", "--controllers", "passive", "--cargo", "0,9000", "--road", "iso-C",
                       *QUICK, "--out", folder)  # fmt: skip
    assert code == 0 and messages(err) == []  # resumed: nothing to warn of, nothing run


def test_the_store_names_what_is_wrong_with_a_run_file(tmp_path):
    messages: list[str] = []
    store = Store(tmp_path, warn=messages.append)
    store.path("k").write_text('{"key": "k", "configuration": {}, "summary": {}')
    assert not store.has("k") and "Expecting" in messages[0] and store.path("k").name in messages[0]
    assert (tmp_path / "runs" / "k.json.bad").exists() and not store.path("k").exists()
    with pytest.raises(KeyError):
        store.get("k")


# ---------------------------------------------------------------------------------------------------- sweep keys

OTHER_VALUES = {
    "controller": "ride_quality_half",
    "cargo": 9000.0,
    "road": "iso-C",
    "speed": 10.0,
    "duration": 5.0,
    "mode": "linear",
    "vehicle": Vehicle(body=dataclasses.replace(Vehicle().body, sprung_mass=8000.0)),
    "seed": 3,
    "dt": 0.0005,
    "log_rate": 50.0,
    "initial_state": (0.01, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0),
    "engine_torque": 500.0,
    "engine_off_at": 2.0,
    "step_halvings": 0,
}


def test_every_field_of_a_run_changes_its_key():
    base = RunSpec()
    assert set(OTHER_VALUES) == {f.name for f in dataclasses.fields(RunSpec)}  # a new field needs a value here
    keys = {run_key(base)} | {run_key(dataclasses.replace(base, **{n: v})) for n, v in OTHER_VALUES.items()}
    assert len(keys) == 1 + len(OTHER_VALUES)


def test_runs_stored_before_the_engine_commands_keep_their_keys():
    """A run without engine commands keys as it did before they were keyed (old sweeps resume); so does a design
    without a semi-active rule, parameters of its own or road preview (its ``skyhook``, ``parameters`` and
    ``preview`` fields enter a key only when set), and a run of the default step halvings."""
    spec = RunSpec()
    old = {
        "controller": {
            k: v for k, v in dataclasses.asdict(spec.design()).items() if k not in ("skyhook", "parameters", "preview")
        },
        "cargo": spec.cargo,
        "road": spec.road,
        "seed": 0,
        "speed": spec.speed,
        "duration": spec.duration,
        "mode": spec.mode,
        "dt": spec.dt,
        "log_rate": spec.log_rate,
        "initial_state": None,
        "vehicle": dataclasses.asdict(spec.vehicle),
        "mjsusp": sweep.__version__,
    }
    text = json.dumps(old, sort_keys=True, default=str)
    assert run_key(spec) == hashlib.sha256(text.encode()).hexdigest()[:20]


def test_road_objects_and_road_files_are_keyed_by_their_heights(tmp_path):
    z = np.zeros(2001)
    bumpy = z.copy()
    bumpy[1000] = 0.01
    key = lambda r: run_key(RunSpec(road=r, mode="linear", duration=2.0))  # noqa: E731
    assert key(Road("mine", z)) == key(Road("mine", z.copy()))
    assert key(Road("mine", z)) != key(Road("mine", bumpy))
    path = tmp_path / "road.csv"
    path.write_text("x,z\n0,0\n100,0\n")
    before = key(str(path))
    path.write_text("x,z\n0,0\n100,0.01\n")
    assert key(str(path)) != before


# ---------------------------------------------------------------------------------------------- writing results


def full_disk_for(name: str, monkeypatch) -> None:
    """Make the temporary file of ``name`` one on /dev/full: writing it fails with ENOSPC, as on a full disk."""
    real = tempfile.mkstemp

    def mkstemp(*args, **kwargs):
        handle, path = real(*args, **kwargs)
        if Path(path).name.startswith(f".{name}."):
            os.close(handle)
            handle = os.open("/dev/full", os.O_WRONLY)
        return handle, path

    monkeypatch.setattr(tempfile, "mkstemp", mkstemp)


@pytest.mark.skipif(not os.path.exists("/dev/full"), reason="needs /dev/full, a device that is always full")
@pytest.mark.parametrize("earlier_run", [True, False], ids=["over an earlier run", "into an empty folder"])
def test_a_disk_that_fills_before_the_summary_leaves_both_files_or_neither(capfd, tmp_path, monkeypatch, earlier_run):
    out = tmp_path / "out"
    if earlier_run:
        assert cli(capfd, "simulate", *RUN, *QUICK, "--out", out)[0] == 0
    before = {p.name: p.read_bytes() for p in out.iterdir()} if earlier_run else {}
    full_disk_for("summary.json", monkeypatch)
    refused(capfd, "simulate", *RUN, *QUICK, "--cargo", "9000", "--out", out,
            named=(str(out / "summary.json"), "No space left on device"))  # fmt: skip
    assert {p.name: p.read_bytes() for p in out.iterdir()} == before  # the earlier pair, no temporary files


def test_a_failed_second_rename_removes_both_files(tmp_path, monkeypatch):
    result = RunResult(RunSpec(), np.zeros((3, len(rollout.TRACE_COLUMNS))), {"controller": "passive"})
    result.write(tmp_path)
    real = os.replace

    def replace(source, target):
        if Path(target).name == "summary.json":
            raise OSError(errno.EIO, "Input/output error")
        return real(source, target)

    monkeypatch.setattr(os, "replace", replace)
    with pytest.raises(OSError) as raised:
        result.write(tmp_path)
    assert raised.value.filename == str(tmp_path / "summary.json")
    assert list(tmp_path.iterdir()) == []


def test_only_an_absent_or_regular_file_is_replaced(capfd, tmp_path):
    fifo = tmp_path / "pipe.xml"
    os.mkfifo(fifo)
    dangling = tmp_path / "dangling.xml"
    dangling.symlink_to(tmp_path / "nowhere" / "model.xml")
    for target, named in ((fifo, "not a regular file"), (tmp_path, "is a folder"), (dangling, "link to nothing")):
        refused(capfd, "mjcf", *MJCF, "--duration", "1", "--out", target, named=("--out", str(target), named))
    assert fifo.is_fifo() and dangling.is_symlink()
    with pytest.raises(InputError, match="not a regular file"):
        write_atomically(fifo, "text")
    with pytest.raises(InputError, match="not a regular file"):
        road.flat_road(10.0).to_csv(fifo)
    out = tmp_path / "out"
    out.mkdir()
    os.mkfifo(out / "summary.json")
    refused(capfd, "simulate", *RUN, *QUICK, "--out", out, named=(str(out / "summary.json"), "not a regular file"))
    assert sorted(p.name for p in out.iterdir()) == ["summary.json"] and (out / "summary.json").is_fifo()


def test_a_link_to_a_regular_file_is_written_through(capfd, tmp_path):
    target, link = tmp_path / "model.xml", tmp_path / "link.xml"
    target.write_text("old")
    link.symlink_to(target)
    code, _, err = cli(capfd, "mjcf", *MJCF, "--duration", "1", "--out", link)
    assert code == 0, err
    assert link.is_symlink() and target.read_text().startswith("<mujoco")


# ----------------------------------------------------------------------------------------- vehicle and designs


def write(path: Path, content: str | bytes) -> Path:
    path.write_bytes(content if isinstance(content, bytes) else content.encode())
    return path


FILES = [
    ("vehicle", b"\x9d\xff\x00binary", ("not TOML text",)),
    ("vehicle", "[body]\nsprung_mass = 1e300\n", ("body.sprung_mass = 1e+300",)),
    ("vehicle", "[front]\ntire_stiffness = 1e-300\n", ("front.tire_stiffness = 1e-300",)),
    ("vehicle", "[engine]\ntorques = [1e300, 1, 1, 1, 1, 1, 1, 1, 1, 1, 0]\n", ("engine.torques = 1e+300",)),
    ("controller", b"\x9d\xff\x00binary", ("not TOML text",)),
    (
        "controller",
        'approach = "half"\n[weights]\naccelerations = [1e300, 1]\nstates = [1, 1, 1, 1, 1, 1, 1, 1]\n',
        ("weights.accelerations[0] = 1e+300", f"{MAX_WEIGHT:g}"),
    ),
    (
        "controller",
        'approach = "quarter"\n[weights]\naccelerations = [1]\nstates = [1, 1, 1e20, 1]\n',
        ("weights.states[2] = 1e+20",),
    ),
]


@pytest.mark.parametrize(("option", "content", "named"), FILES)
def test_a_bad_vehicle_or_design_file_gives_one_line_naming_file_key_and_value(capfd, tmp_path, option, content, named):
    path = write(tmp_path / "bad.toml", content)
    refused(capfd, "simulate", *RUN, *QUICK, f"--{option}", path, "--out", tmp_path / "o", named=(str(path), *named))
    if option == "vehicle":
        refused(capfd, "vehicle", "--cargo", "0", "--vehicle", path, named=(str(path), *named))


def test_a_folder_as_vehicle_or_design_file_exits_2(capfd, tmp_path):
    folder = tmp_path / "design.toml"
    folder.mkdir()
    for option in ("vehicle", "controller"):
        refused(capfd, "simulate", *RUN, *QUICK, f"--{option}", folder, "--out", tmp_path / "o", named=(str(folder),))


def test_an_lqr_the_solver_cannot_weigh_is_one_input_error_and_no_warnings():
    weights = WeightSet("huge", "half", (1e200, 1e200), (1e200,) * 8)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        with pytest.raises(InputError, match="huge on the half car") as raised:
            design_gains("half", weights, 9000.0)
    assert not caught and "\n" not in str(raised.value)


# ------------------------------------------------------------------------------------------------- render files


@pytest.mark.parametrize("failure", [KeyboardInterrupt, RuntimeError])
def test_a_failed_render_leaves_no_file(capfd, tmp_path, monkeypatch, failure):
    frames = render.Film.frames

    def one_frame_then_fail(film):
        yield next(frames(film))
        raise failure("stop")

    monkeypatch.setattr(render.Film, "frames", one_frame_then_fail)
    args = ("render", *RUN, *QUICK, "--width", "64", "--height", "48", "--out", tmp_path / "truck.mp4")
    if failure is KeyboardInterrupt:
        assert cli(capfd, *args)[0] == 130
    else:
        with pytest.raises(RuntimeError, match="stop"):
            cli(capfd, *args)
    assert list(tmp_path.iterdir()) == []


def test_a_sigterm_while_ffmpeg_starts_is_held_until_it_has_started_then_delivered():
    reached = []
    previous = signal.signal(signal.SIGTERM, signal.SIG_DFL)
    try:
        with pytest.raises(SystemExit) as ended, signals.terminations_exit():
            with signals.termination_deferred():
                os.kill(os.getpid(), signal.SIGTERM)
                time.sleep(0.05)  # a handler would have run by now
                reached.append("end of block")
        assert reached == ["end of block"] and ended.value.code == 128 + signal.SIGTERM
        assert signal.getsignal(signal.SIGTERM) is signal.SIG_DFL  # each block's handlers restored
    finally:
        signal.signal(signal.SIGTERM, previous)


def test_a_sighup_ends_a_block_through_system_exit_and_a_handler_of_the_callers_stays():
    previous = signal.signal(signal.SIGHUP, signal.SIG_DFL)
    try:
        with pytest.raises(SystemExit) as ended, signals.terminations_exit():
            os.kill(os.getpid(), signal.SIGHUP)
            time.sleep(1)
        assert ended.value.code == 128 + signal.SIGHUP
        caught = []
        signal.signal(signal.SIGHUP, lambda number, frame: caught.append(number))
        with signals.terminations_exit():
            os.kill(os.getpid(), signal.SIGHUP)
            time.sleep(0.05)
        assert caught == [signal.SIGHUP]
    finally:
        signal.signal(signal.SIGHUP, previous)


@pytest.mark.slow
def test_a_render_killed_with_sigterm_removes_its_temporary_file(tmp_path):
    command = [sys.executable, "-m", "mjsusp.app.cli", "render", *RUN, "--mode", "linear", "--duration", "10",
               "--slowdown", "10", "--width", "64", "--height", "48", "--out", str(tmp_path / "truck.mp4")]  # fmt: skip
    process = subprocess.Popen(command, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    try:
        deadline = time.monotonic() + 120
        while not list(tmp_path.glob(".truck.*.mp4")):
            assert process.poll() is None and time.monotonic() < deadline, process.stderr.read()
            time.sleep(0.02)
        process.send_signal(signal.SIGTERM)
        process.wait(timeout=60)
    finally:
        if process.poll() is None:
            process.kill()
    assert process.returncode == 128 + signal.SIGTERM
    assert list(tmp_path.iterdir()) == []


# ------------------------------------------------------------------------------------------------------- --help


def test_help_states_the_bounds_the_modules_enforce(capsys):
    assert (rollout.MIN_DT, rollout.MAX_DT, rollout.MAX_STEPS, rollout.MAX_TRACE_ROWS, rollout.MAX_SPEED) == (
        defaults.MIN_DT,
        defaults.MAX_DT,
        defaults.MAX_STEPS,
        defaults.MAX_TRACE_ROWS,
        defaults.MAX_SPEED,
    )
    assert (road.MAX_ROAD_LENGTH, road.MAX_ROAD_POINTS) == (defaults.MAX_ROAD_LENGTH, defaults.MAX_ROAD_POINTS)
    assert (render.MAX_FPS, render.MAX_FRAMES) == (defaults.MAX_FPS, defaults.MAX_FRAMES)
    for command, bounds in (
        ("simulate", (MAX_STEPS, MAX_TRACE_ROWS, MAX_SPEED, MIN_DT, rollout.MAX_DT, MAX_ROAD_LENGTH / 1e3)),
        ("sweep", (MAX_STEPS, MAX_SPEED, MIN_DT)),
        ("render", (render.MAX_FPS, render.MAX_FRAMES)),
    ):
        with pytest.raises(SystemExit):
            main([command, "--help"])
        text = " ".join(capsys.readouterr().out.split())
        for bound in bounds:
            assert (f"{bound:,}" if isinstance(bound, int) else f"{bound:g}") in text, (command, bound)


@pytest.mark.parametrize("option", ["--speed", "--cargo", "--duration"])
def test_numbers_with_underscores_are_refused_on_the_command_line(cli, tmp_path, option):
    values = {"--speed": "20", "--cargo": "0", "--duration": "1"} | {option: "1_0"}
    args = [f for pair in values.items() for f in pair]
    result = cli("simulate", "--controller", "passive", "--road", "flat", *args, "--out", str(tmp_path / "run"))
    assert result.returncode == 2 and "'1_0'" in result.stderr and len(result.stderr.splitlines()) == 1


def test_a_bad_value_leaves_no_output_folder(cli, tmp_path):
    out = tmp_path / "run"
    result = cli("simulate", "--controller", "passive", "--cargo", "0", "--road", "flat", "--speed", "1e6",
                 "--out", str(out))  # fmt: skip
    assert result.returncode == 2 and not out.exists()


def test_sigterm_ends_a_command_through_system_exit(cli, monkeypatch):
    """kill (SIGTERM) unwinds the command like Ctrl-C does, so that files being written are removed."""
    from mjsusp.app import cli as cli_module
    from mjsusp.app import commands

    def killed(args):
        os.kill(os.getpid(), signal.SIGTERM)
        raise AssertionError("SIGTERM did not stop the command")

    monkeypatch.setattr(commands, "errata", killed)  # the parser sets each subcommand's run as it is built
    with pytest.raises(SystemExit) as stop:
        cli_module.main(["errata"])
    assert stop.value.code == 128 + signal.SIGTERM
    assert signal.getsignal(signal.SIGTERM) == signal.SIG_DFL  # put back after the command


@pytest.mark.parametrize(
    "option, value, named",
    [("physics_timestep", 1e-7, "too small"), ("speed", 1e6, "too high"), ("episode_length", 1e9, "too long")],
)
def test_the_environment_has_the_run_s_bounds(option, value, named):
    import mjsusp.env

    with pytest.raises(ValueError, match=named):
        mjsusp.env.load("ride_quality", **{option: value})


def test_a_sweep_refuses_a_levelled_design_in_a_constant_speed_mode_before_any_run(cli, tmp_path):
    out = tmp_path / "s"
    result = cli("sweep", "--controllers", "passive,ride_quality_half_levelled", "--cargo", "0", "--road", "rough",
                 "--duration", "1", "--mode", "limited", "--out", str(out))  # fmt: skip
    assert result.returncode == 2 and "limited" in result.stderr and not (out / "runs").exists()


def test_a_sweep_beyond_its_size_is_refused_before_any_run_is_made_or_checked(tmp_path):
    spec = RunSpec(controller="passive", cargo=0.0, road="rough", duration=1.0)
    with pytest.raises(InputError, match=f"a sweep of {defaults.MAX_SWEEP_RUNS + 1:,} runs"):
        run_sweep([spec] * (defaults.MAX_SWEEP_RUNS + 1), tmp_path / "sweep", progress=False)
    assert not (tmp_path / "sweep").exists()
    with pytest.raises(InputError, match=r"\(1 × 100001 × 1 × 1 × 1\)"):
        sweep.grid(["passive"], range(defaults.MAX_SWEEP_RUNS + 1))


@pytest.mark.parametrize(
    "value, finite", [(1, True), (-2.5, True), (0.0, True), (True, False), (float("nan"), False),
                      (float("-inf"), False), ("3", False), (None, False), ([1.0], False)],
)  # fmt: skip
def test_a_number_in_an_input_file_is_an_int_or_float_not_a_bool_and_finite(value, finite):
    from mjsusp.core.errors import is_finite_number

    assert is_finite_number(value) is finite
