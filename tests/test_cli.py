import dataclasses
import json

import pytest

from mjsusp.design.lqr import design_gains


def test_gains_json_is_the_fixed_interface(cli):
    result = cli("gains", "--approach", "half", "--weights", "ride_quality", "--cargo", "0", "--json")
    assert result.returncode == 0, result.stderr
    record = json.loads(result.stdout)
    assert set(record) == {"approach", "weights", "cargo", "variant", "front", "rear"}
    assert (record["approach"], record["weights"], record["cargo"], record["variant"]) == (
        "half",
        "ride_quality",
        0.0,
        "physical",
    )
    assert len(record["front"]) == len(record["rear"]) == 8
    assert record["front"] == pytest.approx(design_gains("half", "ride_quality", 0.0).front.tolist(), rel=1e-12)


def test_gains_quarter_thesis_variant(cli):
    result = cli(
        "gains",
        "--approach",
        "quarter",
        "--weights",
        "road_holding",
        "--cargo",
        "4500",
        "--variant",
        "thesis",
        "--json",
    )
    record = json.loads(result.stdout)
    assert len(record["front"]) == 4
    assert record["front"][0] == pytest.approx(-486017, abs=1)  # Table 5.5


def test_gains_table_side_by_side(cli):
    result = cli("gains", "--table", "--approach", "half", "--weights", "ride_quality", "--variant", "thesis")
    assert result.returncode == 0, result.stderr
    lines = result.stdout.splitlines()
    assert lines[0].startswith("Table 6.2")
    assert len(lines) == 2 + 16
    rear_g8 = next(line for line in lines if line.startswith("Rear G8"))
    assert "20,390 [23,390] ≠" in rear_g8  # the misprint, flagged
    assert sum("≠" in line for line in lines) == 1


def test_gains_table_physical_has_no_printed_column(cli):
    result = cli("gains", "--table", "--approach", "quarter", "--weights", "heavily_road_holding")
    assert result.returncode == 0 and "[" not in result.stdout and len(result.stdout.splitlines()) == 10


def test_vehicle_command(cli, tmp_path):
    result = cli("vehicle", "--cargo", "9000", "--json", "--coupling-band", "0.01")
    figures = json.loads(result.stdout)
    assert figures["pitch_inertia"] == pytest.approx(39586.99073, rel=1e-9)
    assert figures["status"] == "Coupled" and figures["coupling_band"] == 0.01
    text = cli("vehicle", "--cargo", "7000").stdout
    assert "dynamic index DI" in text and "Decoupled" in text


@pytest.mark.parametrize(
    "args, named",
    [
        (["gains", "--approach", "half", "--weights", "ride_quality", "--cargo", "-5"], "cargo mass -5"),
        (["gains", "--approach", "half", "--weights", "ride_quality", "--cargo", "20000"], "cargo mass 20000"),
        (["gains", "--approach", "half", "--weights", "comfort", "--cargo", "0"], "comfort"),
        (["gains", "--approach", "full", "--weights", "ride_quality", "--cargo", "0"], "full"),
        (["gains", "--approach", "quarter", "--weights", "ride_quality_pitch", "--cargo", "0"], "ride_quality_pitch"),
        (["gains", "--approach", "half", "--weights", "ride_quality"], "--cargo"),
        (["gains", "--approach", "half", "--weights", "ride_quality", "--cargo", "lots"], "lots"),
        (["vehicle", "--cargo", "0", "--vehicle", "/nonexistent/truck.toml"], "not found"),
        (["nonsense"], "nonsense"),
    ],
)
def test_bad_input_exits_2_with_one_line(cli, args, named):
    result = cli(*args)
    assert result.returncode == 2
    assert len(result.stderr.strip().splitlines()) == 1, result.stderr
    assert named in result.stderr and "Traceback" not in result.stderr


@pytest.mark.parametrize(
    "text, named",
    [
        ("[front]\nsuspension_stiffness = -1\n", "front.suspension_stiffness"),
        ("[front\n", "not valid TOML"),
        ("[front]\nsprings = 2\n", "front.springs"),
    ],
)
def test_bad_vehicle_file_exits_2(cli, tmp_path, text, named):
    path = tmp_path / "truck.toml"
    path.write_text(text)
    result = cli("gains", "--approach", "half", "--weights", "ride_quality", "--cargo", "0", "--vehicle", str(path))
    assert result.returncode == 2 and named in result.stderr and len(result.stderr.strip().splitlines()) == 1


@pytest.mark.parametrize(
    "text, named",
    [
        ("[tire]\nfriction_coefficient = -0.7\n", "tire.friction_coefficient"),
        ("[engine]\nspeeds = [800, 2000]\ntorques = [1000, 'x']\n", "engine.torques"),
        ("[driveline]\ngear_ratios = [0.65, 3.49]\n", "driveline.gear_ratios"),
        ("[cruise]\nproportional_gain = 0\n", "cruise.proportional_gain"),
        ("[aero]\nfrontal_area = nan\n", "aero.frontal_area"),
        ("[bushings]\nstiffness_rear = -1e7\n", "bushings.stiffness_rear"),
        ("[body]\ncg_above_hubs = -0.6\n", "body.cg_above_hubs"),
    ],
)
def test_invalid_complex_model_constants_exit_2(cli, tmp_path, text, named):
    path = tmp_path / "truck.toml"
    path.write_text(text)
    result = cli(
        "simulate",
        "--controller",
        "passive",
        "--cargo",
        "0",
        "--road",
        "flat",
        "--duration",
        "1",
        "--vehicle",
        str(path),
        "--out",
        str(tmp_path / "run"),
    )
    assert result.returncode == 2 and named in result.stderr and len(result.stderr.strip().splitlines()) == 1
    assert not (tmp_path / "run" / "summary.json").exists()


def test_vehicle_file_changes_cli_gains(cli, tmp_path):
    path = tmp_path / "truck.toml"
    path.write_text("[rear]\nsuspension_stiffness = 2000000\n")
    result = cli(
        "gains", "--approach", "quarter", "--weights", "ride_quality", "--cargo", "0", "--json", "--vehicle", str(path)
    )
    record = json.loads(result.stdout)
    assert record["rear"][0] == pytest.approx(-1577157 - 420000, rel=0.01)


def test_errata_listing(cli):
    result = cli("errata")
    assert result.returncode == 0 and "front_unsprung_heave_damping" in result.stdout


def test_cli_and_python_share_their_defaults():
    """The README's Python block and the CLI with the same arguments give the same run."""
    from mjsusp import rollout
    from mjsusp.app import cli, commands
    from mjsusp.core import defaults

    args = cli.build_parser().parse_args(
        ["simulate", "--controller", "ride_quality_half", "--cargo", "9000", "--road", "iso-C", "--duration", "30",
         "--out", "run"]
    )  # fmt: skip
    from_cli = commands.run_spec(args)
    from_python = rollout.RunSpec(controller="ride_quality_half", cargo=9000.0, road="iso-C", duration=30.0)
    assert from_cli == from_python
    assert from_python.mode == "nonlinear" and rollout.MODES == defaults.MODES


def test_version_is_the_package_s(cli):
    import mjsusp

    result = cli("--version")
    assert result.returncode == 0 and result.stdout.strip() == f"mjsusp {mjsusp.__version__}"


def test_designs_lists_every_shipped_design_with_its_cargo(cli):
    from mjsusp.core.resources import controllers_dir

    result = cli("designs", "--json")
    designs = json.loads(result.stdout)
    assert set(designs) == {path.stem for path in controllers_dir().glob("*.toml")}
    assert "18,000 kg" in designs["ride_quality_pitch_half"] and "kg" not in designs["passive"]


def test_simulate_help_names_every_road_design_and_default(cli):
    from mjsusp.model.road import ROAD_SPECS
    from mjsusp.model.road_registry import ROADS

    text = " ".join(cli("simulate", "--help").stdout.split())
    for road in ROAD_SPECS:
        assert road in text or (road.startswith("iso-") and "iso-A … iso-H" in text)
    assert "ride_quality_pitch_half" in text and "(default 180)" in text and "(default nonlinear)" in text
    assert set(ROADS) - {"iso-A … iso-H", "FILE.csv"} == {r for r in ROAD_SPECS if not r.startswith("iso")}


@pytest.mark.parametrize("command", [["--help"], ["errata"], ["vehicle", "--cargo", "0"], ["designs"]])
def test_light_commands_import_neither_mujoco_nor_python_control(command):
    """Start-up stays fast: the light commands leave MuJoCo, python-control and scipy unloaded."""
    import subprocess
    import sys

    probe = (
        "import sys; from mjsusp.app.cli import main\n"
        "try:\n    main(sys.argv[1:])\nexcept SystemExit:\n    pass\n"
        "heavy = sorted(m for m in ('mujoco', 'control', 'scipy', 'dm_control', 'matplotlib') if m in sys.modules)\n"
        "print('HEAVY', heavy, file=sys.stderr)"
    )
    result = subprocess.run([sys.executable, "-c", probe, *command], capture_output=True, text=True, timeout=120)
    assert "HEAVY []" in result.stderr, result.stderr


def test_importing_the_environment_is_silent_without_a_display():
    import os
    import subprocess
    import sys

    env = {k: v for k, v in os.environ.items() if k not in ("DISPLAY", "WAYLAND_DISPLAY", "MUJOCO_GL")}
    result = subprocess.run(
        [sys.executable, "-c", "import mjsusp.env"], capture_output=True, text=True, env=env, timeout=120
    )
    assert result.returncode == 0 and result.stderr == "", result.stderr


def test_a_bug_is_not_reported_as_bad_input(cli, monkeypatch):
    """Only InputError becomes exit 2; a ValueError from inside (numpy's, say) shows as the bug it is."""
    from mjsusp.app import commands

    def broken(args):
        raise ValueError("operands could not be broadcast together")

    monkeypatch.setattr(commands, "errata", broken)  # the parser sets each subcommand's run as it is built
    with pytest.raises(ValueError, match="broadcast"):
        cli("errata")


def test_gains_come_back_from_the_cache_without_python_control(tmp_path, monkeypatch):
    import subprocess
    import sys

    from mjsusp.design.gain_cache import cached_gains, gains_key
    from mjsusp.model.vehicle import Vehicle

    monkeypatch.setenv("MJSUSP_CACHE", str(tmp_path))
    first = cached_gains("quarter", "road_holding", 4500.0, "thesis", None)
    assert first["front"] == pytest.approx(design_gains("quarter", "road_holding", 4500.0, "thesis").front.tolist())
    assert len(list(tmp_path.glob("gains-*.json"))) == 1
    heavier = Vehicle(body=dataclasses.replace(Vehicle().body, sprung_mass=8000.0))
    assert gains_key("quarter", "road_holding", 4500.0, "thesis", heavier) != gains_key(
        "quarter", "road_holding", 4500.0, "thesis", None
    )
    probe = (
        "import sys, json; from mjsusp.app.cli import main\n"
        "main(['gains', '--approach', 'quarter', '--weights', 'road_holding', '--cargo', '4500', '--variant',"
        " 'thesis', '--json'])\n"
        "print('control' in sys.modules, file=sys.stderr)"
    )
    result = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True, timeout=120)
    assert result.stderr.strip() == "False" and json.loads(result.stdout) == first
    (next(tmp_path.glob("gains-*.json"))).write_text("{truncated")  # a damaged entry is recomputed, not trusted
    assert cached_gains("quarter", "road_holding", 4500.0, "thesis", None) == first


def test_gains_of_the_driving_plant_with_integral_action(cli):
    from mjsusp.design.lqr import design_gains

    result = cli("gains", "--approach", "half", "--weights", "ride_quality", "--cargo", "18000", "--plant", "driving",
                 "--integral", "--json")  # fmt: skip
    record = json.loads(result.stdout)
    expected = design_gains("half", "ride_quality", 18000.0, plant="driving", integral=True)
    assert record["plant"] == "driving" and record["front"] == pytest.approx(expected.front.tolist(), rel=1e-12)
    assert record["front"] != pytest.approx(design_gains("half", "ride_quality", 18000.0).front.tolist(), rel=1e-3)
    assert "integral" in record
