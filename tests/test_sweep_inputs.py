"""The sweep's inputs and outputs checked before any run: the scheduler, the comma lists, the files it writes; what a
rerun says; the comfort and pitch-stability columns of results.csv; the simulate command's actuator line."""

from __future__ import annotations

import contextlib
import csv
import json
import os
import re
import socket
import threading
import time

import pytest

from mjsusp.app.commands import actuator_line
from mjsusp.core.errors import InputError
from mjsusp.model.vehicle import ActuatorParameters
from mjsusp.study import sweep
from mjsusp.study.sweep import IDENTITY_COLUMNS, TRAILING_COLUMNS, Store, connect, run_key, run_sweep

SHORT = ("--duration", "0.05", "--mode", "linear")


def read(path):
    with open(path, newline="") as handle:
        return list(csv.DictReader(handle))


def header(path):
    with open(path, newline="") as handle:
        return next(csv.reader(handle))


def one_line(text):
    lines = text.strip().splitlines()
    assert len(lines) == 1, text
    return lines[0]


@contextlib.contextmanager
def loopback_server(reply, hold=2.0):
    """A TCP server on 127.0.0.1 that is not a dask scheduler: each connection gets ``reply`` and is closed (``b""``:
    closed at once; None: held open and silent for ``hold`` s). It stops by itself after 10 s at most, and when
    the block ends."""
    server = socket.create_server(("127.0.0.1", 0))
    server.settimeout(0.05)
    stop = threading.Event()

    def serve():
        deadline = time.monotonic() + 10.0
        while not stop.is_set() and time.monotonic() < deadline:
            try:
                conn, _ = server.accept()
            except TimeoutError:
                continue
            except OSError:
                return
            with conn:
                try:
                    if reply:
                        conn.sendall(reply)
                    if reply is None:
                        stop.wait(hold)
                except OSError:
                    pass

    thread = threading.Thread(target=serve, daemon=True)
    thread.start()
    try:
        yield f"tcp://127.0.0.1:{server.getsockname()[1]}"
    finally:
        stop.set()
        thread.join(5.0)
        server.close()


# 1. the scheduler


@pytest.mark.parametrize(
    ("address", "said"),
    [
        ("not a url", "missing port number"),
        ("http://127.0.0.1:8786", "unknown address scheme 'http'"),
        ("tcp://127.0.0.1:99999", "port 99999 is not one of 1 to 65535"),
        ("", "empty"),
    ],
)
def test_an_address_that_is_not_a_schedulers_is_refused_at_once(address, said):
    started = time.monotonic()
    with pytest.raises(InputError) as caught:
        connect(address)
    message = str(caught.value)
    assert repr(address) in message and said in message and "\n" not in message
    assert time.monotonic() - started < 1.0


@pytest.mark.parametrize(
    ("reply", "said"),
    [
        (b"hello, this is not dask\n", "answered, but not as a dask scheduler"),  # a length of 7 EiB
        (b"SSH-2.0-OpenSSH_9.6\r\n", "answered, but not as a dask scheduler"),
        (b"\xff" * 64, "answered, but not as a dask scheduler"),
        (b"\x00", "as a dask scheduler"),  # less than a frame header, then closed: either message
        (b"", "closed the connection without answering as a dask scheduler"),
    ],
)
def test_a_server_that_is_not_a_dask_scheduler_is_named_in_one_line(reply, said):
    with loopback_server(reply) as address:
        started = time.monotonic()
        with pytest.raises(InputError) as caught:
            connect(address, timeout=2.0)
    message = str(caught.value)
    assert message.startswith(address) and said in message and "\n" not in message
    assert "EiB" not in message and time.monotonic() - started < 2.5


def test_a_silent_server_is_given_up_on_after_the_connect_timeout(monkeypatch):
    """dask's handshake itself waits without end for a server that accepts and says nothing."""
    monkeypatch.setattr(sweep, "CONNECT_TIMEOUT", 0.4)
    with loopback_server(None, hold=3.0) as address:
        started = time.monotonic()
        with pytest.raises(InputError, match=rf"^no dask scheduler answered at {re.escape(address)} within 0.4 s$"):
            connect(address)
        assert time.monotonic() - started < 1.5


def test_the_cli_refuses_a_bad_scheduler_with_exit_2_and_one_line(cli, tmp_path):
    base = ("sweep", "--controllers", "passive", "--cargo", "0", "--road", "flat", *SHORT)
    bad = cli(*base, "--scheduler", "not a url", "--out", str(tmp_path / "a"))
    assert bad.returncode == 2 and "'not a url' is not a dask scheduler's address" in one_line(bad.stderr)
    with loopback_server(b"hello, this is not dask\n") as address:
        bad = cli(*base, "--scheduler", address, "--out", str(tmp_path / "b"))
    line = one_line(bad.stderr)
    assert bad.returncode == 2 and line.startswith(f"mjsusp: {address} answered, but not as a dask scheduler")
    assert not (tmp_path / "b" / "runs").exists()  # refused before the runs' folder is made


def test_the_help_states_the_connect_timeout():
    from mjsusp.app.parser import build_parser

    parser = build_parser()
    (subcommands,) = [action for action in parser._actions if action.dest == "command"]
    (scheduler,) = [action for action in subcommands.choices["sweep"]._actions if action.dest == "scheduler"]
    assert f"within {sweep.CONNECT_TIMEOUT:g} s" in scheduler.help


# 2. empty items of the comma lists


@pytest.mark.parametrize(
    ("option", "value", "item"),
    [
        ("--cargo", "0,,1", "item 2 of 3"),
        ("--cargo", "0,", "item 2 of 2"),
        ("--controllers", ",passive", "item 1 of 2"),
        ("--road", "flat, ,rough", "item 2 of 3"),
        ("--speed", "20,,25", "item 2 of 3"),
        ("--seeds", "0,1,", "item 3 of 3"),
    ],
)
def test_an_empty_item_of_a_comma_list_is_refused(cli, tmp_path, option, value, item):
    options = {"--controllers": "passive", "--cargo": "0", "--road": "flat"} | {option: value}
    args = [part for pair in options.items() for part in pair]
    bad = cli("sweep", *args, *SHORT, "--out", str(tmp_path / "s"))
    line = one_line(bad.stderr)
    assert bad.returncode == 2 and f"{option} {value!r}: {item} is empty" in line
    assert not (tmp_path / "s").exists()


# 3. the files the sweep writes, checked before any run


def short_specs(controllers=("passive",), cargos=(0.0, 9000.0), mode="linear"):
    return sweep.grid(controllers, cargos, ["flat"], duration=0.05, mode=mode)


@pytest.mark.parametrize("kind", ["folder", "device", "dangling link"])
def test_a_results_file_that_cannot_be_one_is_refused_before_any_run(tmp_path, kind):
    out = tmp_path / "s"
    out.mkdir()
    results = out / "results.csv"
    if kind == "folder":
        results.mkdir()
    elif kind == "device":
        results.symlink_to(os.devnull)
    else:
        results.symlink_to(tmp_path / "nowhere.csv")
    ran = []
    with pytest.raises(InputError) as caught:
        run_sweep(short_specs(), out, progress=False, on_run=ran.append)
    assert str(results) in str(caught.value) and "results file" in str(caught.value)
    assert ran == [] and not (out / "runs").exists()


def test_the_cli_names_a_results_folder_in_one_line_and_runs_nothing(cli, tmp_path):
    (tmp_path / "s" / "results.csv").mkdir(parents=True)
    bad = cli(
        "sweep", "--controllers", "passive", "--cargo", "0", "--road", "flat", *SHORT, "--out", str(tmp_path / "s")
    )
    assert bad.returncode == 2
    assert one_line(bad.stderr) == f"mjsusp: results file {tmp_path / 's' / 'results.csv'} is a folder, not a file"
    assert not (tmp_path / "s" / "runs").exists()


def test_a_run_file_that_is_a_dangling_link_is_refused_before_any_run(tmp_path):
    specs = short_specs()
    runs = tmp_path / "runs"
    runs.mkdir()
    (runs / f"{run_key(specs[1])}.json").symlink_to(tmp_path / "nowhere.json")
    ran = []
    with pytest.raises(InputError, match="run file .* is a symbolic link to nothing"):
        run_sweep(specs, tmp_path, progress=False, on_run=ran.append)
    assert ran == [] and not (tmp_path / "results.csv").exists()


def test_a_runs_folder_that_is_a_file_is_named(tmp_path):
    (tmp_path / "runs").write_text("")
    with pytest.raises(InputError, match=r"runs folder .*runs is not a folder"):
        Store(tmp_path)


# 4. a rerun says it resumes


def test_a_rerun_says_how_many_runs_it_found_done(cli, tmp_path):
    args = ("sweep", "--controllers", "passive", "--cargo", "0,9000,18000", "--road", "flat", *SHORT)
    out = tmp_path / "s"
    first = cli(*args, "--out", str(out))
    assert first.returncode == 0, first.stderr
    assert "resumed" not in first.stderr
    stored = sorted((out / "runs").glob("*.json"))
    assert len(stored) == 3
    stored[0].unlink()
    again = cli(*args, "--out", str(out))
    assert again.returncode == 0, again.stderr
    assert [line for line in again.stderr.splitlines() if "resumed" in line] == ["resumed: 2 of 3 runs already done"]
    quiet = cli("--quiet", *args, "--out", str(out))
    assert quiet.returncode == 0 and "resumed" not in quiet.stderr  # a progress line: --quiet silences it


def test_the_api_logs_the_resume_only_with_progress_lines(tmp_path, capsys):
    specs = short_specs()
    run_sweep(specs[:1], tmp_path, progress=False)
    capsys.readouterr()
    run_sweep(specs, tmp_path, progress=False)
    assert "resumed" not in capsys.readouterr().err
    run_sweep(specs, tmp_path)
    assert "resumed: 2 of 2 runs already done\n" in capsys.readouterr().err


# 5. comfort and pitch stability


def test_results_end_with_comfort_and_pitch_stability_and_warn_once_a_design(tmp_path, capsys):
    """passive first (no performance index), so that the two columns put at the end are not merely the union's
    order; ride_quality_quarter cannot hold the truck up in pitch at any cargo (docs/design.md section 10.4)."""
    specs = [
        *sweep.grid(["passive", "ride_quality_quarter"], [0.0, 18000.0], ["flat"], duration=0.05, mode="nonlinear"),
        *short_specs(("ride_quality_quarter",), (9000.0,)),
    ]
    rows = run_sweep(specs, tmp_path, progress=False)
    columns = header(tmp_path / "results.csv")
    assert tuple(columns[:8]) == IDENTITY_COLUMNS and tuple(columns[-len(TRAILING_COLUMNS) :]) == TRAILING_COLUMNS
    before: list[str] = []  # the columns as they were: the union of the rows without the two, in their order
    for row in rows:
        before += [name for name in row if name not in before and name not in TRAILING_COLUMNS]
    assert columns[: -len(TRAILING_COLUMNS)] == before and "performance_index" in before
    table = read(tmp_path / "results.csv")
    store = Store(tmp_path)
    for spec, line in zip(specs, table):
        summary = store.get(run_key(spec))["summary"]
        assert float(line["comfort"]) == pytest.approx(summary["comfort"], rel=1e-12) and summary["comfort"] > 0
        assert line["cost"] == ("" if summary["cost"] is None else repr(summary["cost"]))
    assert [line["pitch_stability"] for line in table] == ["True", "True", "False", "False", ""]
    warnings = [line for line in capsys.readouterr().err.splitlines() if "pitch" in line]
    assert warnings == [
        "mjsusp: warning: ride_quality_quarter cannot hold the truck up in pitch with its CG above the hubs at "
        "cargo 0, 18000 kg (pitch_stability False in results.csv): there the bushings and force limits catch it"
    ]


def test_runs_stored_without_the_new_columns_get_them_from_their_summary(tmp_path, capsys):
    specs = sweep.grid(["ride_quality_quarter"], [9000.0], ["flat"], duration=0.05, mode="nonlinear")
    run_sweep(specs, tmp_path, progress=False)
    path = Store(tmp_path).path(run_key(specs[0]))
    entry = json.loads(path.read_text())
    for name in TRAILING_COLUMNS:
        del entry["row"][name]
    path.write_text(json.dumps(entry))
    capsys.readouterr()
    (row,) = run_sweep(specs, tmp_path, progress=False)
    assert row["comfort"] == entry["summary"]["comfort"] and row["pitch_stability"] is False
    assert tuple(header(tmp_path / "results.csv")[-len(TRAILING_COLUMNS) :]) == TRAILING_COLUMNS
    assert "ride_quality_quarter cannot hold the truck up in pitch" in capsys.readouterr().err  # stored runs too


# 6. the simulate command's actuator line


def test_the_actuator_line_spells_out_positive_absorbed_given_back_and_drawn():
    """The ride_quality_half nonlinear run of docs/design.md section 9.3 (9 t, rough road, 60 s)."""
    energy = {
        "actuator_f": 100_000.0,
        "actuator_r": 169_665.0,
        "actuator_positive_f": 400_000.0,
        "actuator_positive_r": 595_853.0,
        "actuator_regenerated": 290_475.2,
        "actuator_drawn": 1_132_172.0,
    }
    line = actuator_line(energy, ActuatorParameters())
    assert line == (
        "actuators: positive work 995,853 J done on the truck, 726,188 J absorbed from it, net 269,665 J; the supply "
        "(motoring efficiency 0.7, regenerating 0.4) gave 1,422,647 J for the positive work and got 290,475 J back "
        "of the absorbed: drawn 1,132,172 J"
    )
    zero = dict.fromkeys(energy, 0.0)
    assert (
        actuator_line(zero, ActuatorParameters())
        == "actuators: no work done or absorbed, nothing drawn from the supply"
    )


def joules(text):
    return float(text.replace(",", ""))


def test_simulate_prints_the_actuators_energy_as_the_summary_holds_it(cli, tmp_path):
    out = tmp_path / "run"
    result = cli(
        "simulate", "--controller", "ride_quality_half", "--cargo", "9000", "--road", "rough", "--duration", "0.3",
        "--out", str(out),
    )  # fmt: skip
    assert result.returncode == 0, result.stderr
    energy = json.loads((out / "summary.json").read_text())["energy"]
    (line,) = [line for line in result.stdout.splitlines() if line.startswith("actuators:")]
    number = r"(-?[\d,]+(?:\.\d+)?)"
    found = re.fullmatch(
        rf"actuators: positive work {number} J done on the truck, {number} J absorbed from it, net {number} J; "
        rf"the supply \(motoring efficiency 0.7, regenerating 0.4\) gave {number} J for the positive work and got "
        rf"{number} J back of the absorbed: drawn {number} J",
        line,
    )
    assert found, line
    positive, absorbed, net, given, back, drawn = (joules(value) for value in found.groups())
    exact_positive = energy["actuator_positive_f"] + energy["actuator_positive_r"]
    exact_net = energy["actuator_f"] + energy["actuator_r"]
    tolerance = {"abs": 0.51} if exact_positive >= 1000 else {"rel": 1e-3}
    assert positive == pytest.approx(exact_positive, **tolerance) and exact_positive > exact_net > 0
    assert net == pytest.approx(exact_net, **tolerance)
    assert absorbed == pytest.approx(exact_positive - exact_net, rel=1e-3, abs=0.51)
    assert given == pytest.approx(exact_positive / 0.7, rel=1e-3, abs=0.51)
    assert back == pytest.approx(energy["actuator_regenerated"], rel=1e-3, abs=0.51)
    assert drawn == pytest.approx(energy["actuator_drawn"], rel=1e-3, abs=0.51)
    assert drawn == pytest.approx(given - back, rel=1e-3, abs=1.01)  # what the line says adds up
    assert any(line.startswith("energy: dampers dissipated") for line in result.stdout.splitlines())
