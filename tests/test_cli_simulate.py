import json

import mujoco
import numpy as np
import pytest
from conftest import pothole_road

from mjsusp.model.driving import TRACE_EXTRA
from mjsusp.rollout import DRIVING_TRACE_COLUMNS, TRACE_COLUMNS, RunSpec, prepare


def write_road(path, x, z):
    path.write_text("x,z\n" + "".join(f"{a},{b}\n" for a, b in zip(x, z)))
    return path


def test_simulate_writes_trace_and_summary(cli, tmp_path):
    out = tmp_path / "run"
    result = cli(
        "simulate",
        "--controller",
        "ride_quality_half",
        "--cargo",
        "9000",
        "--road",
        "iso-B",
        "--speed",
        "20",
        "--duration",
        "4",
        "--seed",
        "2",
        "--log-rate",
        "50",
        "--out",
        str(out),
    )
    assert result.returncode == 0, result.stderr
    lines = (out / "trace.csv").read_text().splitlines()
    header = lines[0].split(",")
    # the fixed columns (docs/design.md), then the driving ones, then work_<term>
    assert header == list(DRIVING_TRACE_COLUMNS)
    assert header[: len(TRACE_COLUMNS) + len(TRACE_EXTRA)] == list(TRACE_COLUMNS) + list(TRACE_EXTRA)
    assert "work_engine" in header
    assert len(lines) == 1 + 201
    summary = json.loads((out / "summary.json").read_text())
    assert summary["controller"] == "ride_quality_half" and summary["seed"] == 2 and summary["road"] == "iso-B"
    assert summary["mode"] == "nonlinear" and abs(summary["energy"]["balance_residual"]) < 0.01
    assert summary["energy"]["engine"] > 0 and summary["driving"]["pitch_stability"]["stable"]
    assert "engine work" in result.stdout
    assert f"comfort (Wk RMS at the cab) {summary['comfort']:.4g} m/s^2" in result.stdout


def test_simulate_engine_off_and_limited_mode(cli, tmp_path):
    result = cli(
        "simulate",
        "--controller",
        "passive",
        "--cargo",
        "0",
        "--road",
        "flat",
        "--duration",
        "5",
        "--engine-off-at",
        "1",
        "--out",
        str(tmp_path / "off"),
    )
    assert result.returncode == 0, result.stderr
    summary = json.loads((tmp_path / "off" / "summary.json").read_text())
    assert summary["driving"]["speed_end"] < summary["driving"]["speed_start"] - 0.1
    result = cli(
        "simulate",
        "--controller",
        "passive",
        "--cargo",
        "0",
        "--road",
        "flat",
        "--duration",
        "2",
        "--mode",
        "limited",
        "--out",
        str(tmp_path / "limited"),
    )
    assert result.returncode == 0, result.stderr
    header = (tmp_path / "limited" / "trace.csv").read_text().splitlines()[0]
    assert header.split(",") == list(TRACE_COLUMNS)


def test_ride_quality_quarter_warns_that_it_cannot_hold_the_pitch(cli, tmp_path):
    result = cli(
        "simulate",
        "--controller",
        "ride_quality_quarter",
        "--cargo",
        "0",
        "--road",
        "flat",
        "--duration",
        "3",
        "--out",
        str(tmp_path / "run"),
    )
    assert result.returncode == 0, result.stderr
    assert "cannot hold the truck up in pitch" in result.stderr


@pytest.mark.parametrize(
    "args, named",
    [
        (["--mode", "linear", "--engine-torque", "300"], "engine-torque needs mode nonlinear"),
        (["--engine-off-at", "-1"], "engine-off-at"),
        (["--mode", "fast"], "--mode"),
    ],
)
def test_bad_driving_arguments_exit_2(cli, tmp_path, args, named):
    result = cli(
        "simulate",
        "--controller",
        "passive",
        "--cargo",
        "0",
        "--road",
        "flat",
        "--duration",
        "2",
        *args,
        "--out",
        str(tmp_path / "run"),
    )
    assert result.returncode == 2 and named in result.stderr and "Traceback" not in result.stderr


def test_simulate_csv_road_and_vehicle_file(cli, tmp_path):
    x = np.arange(0.0, 200.0, 0.1)
    road = write_road(tmp_path / "road.csv", x, 0.02 * np.sin(2 * np.pi * x / 10.0) * (x > 20))
    vehicle = tmp_path / "truck.toml"
    vehicle.write_text("[rear]\nsuspension_damping = 30000.0\n")
    out = tmp_path / "run"
    result = cli(
        "simulate",
        "--controller",
        "passive",
        "--cargo",
        "0",
        "--road",
        str(road),
        "--speed",
        "15",
        "--duration",
        "10",
        "--vehicle",
        str(vehicle),
        "--mode",
        "linear",
        "--out",
        str(out),
    )
    assert result.returncode == 0, result.stderr
    summary = json.loads((out / "summary.json").read_text())
    assert summary["vehicle"]["rear"]["suspension_damping"] == 30000.0 and summary["road"] == str(road)


@pytest.mark.parametrize(
    "road_text, named",
    [
        ("x,z\n0,0\n1,nan\n2,0\n", "not finite"),
        ("x,z\n0,0\n2,0\n1,0\n", "increasing"),
        ("x,z\n0,0\n50,0\n", "run needs"),
        ("a,b\n0,0\n1,0\n", "header"),
    ],
)
def test_bad_road_file_exits_2_and_writes_nothing(cli, tmp_path, road_text, named):
    road = tmp_path / "road.csv"
    road.write_text(road_text)
    out = tmp_path / "run"
    result = cli(
        "simulate",
        "--controller",
        "passive",
        "--cargo",
        "0",
        "--road",
        str(road),
        "--duration",
        "10",
        "--out",
        str(out),
    )
    assert result.returncode == 2
    assert len(result.stderr.strip().splitlines()) == 1 and named in result.stderr, result.stderr
    assert not (out / "trace.csv").exists() and not (out / "summary.json").exists()


@pytest.mark.parametrize(
    "args, named",
    [
        (["--controller", "comfy"], "comfy"),
        (["--duration", "0"], "duration"),
        (["--speed", "-2"], "speed"),
        (["--road", "/nonexistent/road.csv"], "does not exist"),
        (["--controller", "/nonexistent/design.toml"], "not found"),
        (["--dt", "0.005", "--controller", "heavily_road_holding_half"], "too large"),
        (["--seed", "-1"], "seed"),
        (["--out", "/proc/mjsusp-out"], "not writable"),
    ],
)
def test_bad_simulate_input_exits_2(cli, tmp_path, args, named):
    base = {
        "--controller": "passive",
        "--cargo": "0",
        "--road": "rough",
        "--duration": "2",
        "--out": str(tmp_path / "run"),
    }
    for key, value in zip(args[::2], args[1::2]):
        base[key] = value
    argv = [item for pair in base.items() for item in pair]
    result = cli("simulate", *argv)
    assert result.returncode == 2, result.stderr
    assert len(result.stderr.strip().splitlines()) == 1 and named in result.stderr, result.stderr
    assert "Traceback" not in result.stderr


def test_mjcf_writes_a_model_the_viewer_opens(cli, tmp_path):
    out = tmp_path / "truck.xml"
    result = cli("mjcf", "--cargo", "4500", "--road", "custom", "--out", str(out))
    assert result.returncode == 0, result.stderr
    model = mujoco.MjModel.from_xml_path(str(out))
    data = mujoco.MjData(model)
    mujoco.mj_step(model, data)
    assert model.hfield_ncol[0] > 40000 and not data.warning.number.any()
    assert {model.camera(i).name for i in range(model.ncam)} >= {"side", "chase"}
    assert cli("mjcf", "--cargo", "-1", "--road", "rough", "--out", str(out)).returncode == 2


def test_design_that_cannot_stabilize_exits_2(cli, tmp_path):
    design = tmp_path / "blind.toml"
    design.write_text('approach = "half"\n[weights]\naccelerations = [1.0, 1.0]\nstates = [0, 0, 0, 0, 0, 0, 0, 0]\n')
    result = cli(
        "simulate",
        "--controller",
        str(design),
        "--cargo",
        "0",
        "--road",
        "rough",
        "--duration",
        "2",
        "--out",
        str(tmp_path / "run"),
    )
    assert result.returncode == 2 and "stabiliz" in result.stderr and "blind" in result.stderr, result.stderr
    assert len(result.stderr.strip().splitlines()) == 1


def test_mjcf_exports_the_road_a_run_drives_where_the_wheels_envelop_it(cli, tmp_path):
    """A 0.3 m deep, 0.5 m long pothole: a run's tires see it as the wheels envelop it (docs/design.md, section
    10.17); the exported model's heightfield is that road, the run's own, not the profile as the file has it."""
    road = pothole_road(tmp_path)
    out = tmp_path / "truck.xml"
    args = ["--cargo", "9000", "--road", str(road), "--mode", "limited", "--duration", "30"]
    result = cli("mjcf", *args, "--out", str(out))
    assert result.returncode == 0, result.stderr
    exported = mujoco.MjModel.from_xml_path(str(out))
    run = prepare(RunSpec(controller="passive", cargo=9000.0, road=str(road), mode="limited", duration=30.0))
    np.testing.assert_array_equal(exported.hfield_data, run.truck_model.model.hfield_data)
    assert exported.hfield_size[0, 2] < 0.1  # the heightfield's height range: the hole as a wheel bridges it, not 0.3 m
