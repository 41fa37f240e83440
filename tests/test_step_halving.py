"""A run whose energy ledger misses its bound is run again at half its step (mjsusp/sim/step_halving.py): the
pothole that the empty truck's tire strikes within a step (docs/design.md, section 9.4), alone, in a batch, in a
sweep, and from the command line; and the conservative power that closes a short run's ledger."""

from __future__ import annotations

import csv
import dataclasses

import mujoco
import numpy as np
import pytest
from conftest import pothole_road

from mjsusp.core.errors import InputError
from mjsusp.rollout import RunSpec, simulate, simulate_many
from mjsusp.sim.engine import _mechanical_energy
from mjsusp.sim.ledger import RESIDUAL_BOUND
from mjsusp.sim.prepare import prepare
from mjsusp.sim.spec import MIN_DT
from mjsusp.sim.step_halving import halved
from mjsusp.study.sweep import run_key, run_sweep


@pytest.fixture(scope="module")
def pothole(tmp_path_factory) -> str:
    """A road file flat but for a 0.3 m deep, 0.5 m long pothole at x = 300 m (:func:`conftest.pothole_road`)."""
    return pothole_road(tmp_path_factory.mktemp("roads"))


@pytest.fixture(scope="module")
def struck(pothole) -> RunSpec:
    """The empty truck in ``limited`` mode over the pothole, 17 s: its ledger misses at 1 ms and 0.5 ms."""
    return RunSpec(controller="passive", cargo=0.0, road=pothole, duration=17.0, mode="limited")


@pytest.fixture(scope="module")
def alone(struck):
    return simulate(struck, progress=False)


def test_a_run_that_misses_at_its_step_is_the_run_at_the_first_step_that_closes(alone, struck):
    """Measured: -6.9e-3 at 1 ms, -3.2e-3 at 0.5 ms, -6.6e-4 at 0.25 ms; the result is the 0.25 ms run, with the
    spec asked for and the coarser steps' residuals, each the residual of that step's run held there."""
    summary = alone.summary
    assert alone.spec == struck and summary["dt"] == 2.5e-4 and summary["energy"]["ledger_holds"]
    assert summary["step"]["requested"] == 1e-3 and summary["step"]["halvings"] == 2
    assert [row["dt"] for row in summary["step"]["missed"]] == [1e-3, 5e-4]
    for row in summary["step"]["missed"]:
        held = simulate(dataclasses.replace(struck, dt=row["dt"], step_halvings=0), progress=False).summary["energy"]
        assert row["balance_residual"] == held["balance_residual"] and abs(held["balance_residual"]) > RESIDUAL_BOUND
    assert abs(summary["energy"]["balance_residual"]) < RESIDUAL_BOUND
    assert alone.trace.shape[0] == 17 * 100 + 1  # the trace keeps its log rate: the same rows


def test_a_run_that_may_halve_less_ends_at_its_last_step_and_says_the_ledger_does_not_hold(struck):
    once = simulate(dataclasses.replace(struck, step_halvings=1), progress=False).summary
    assert once["dt"] == 5e-4 and once["step"]["halvings"] == 1 and not once["energy"]["ledger_holds"]
    assert once["energy"]["ledger_violations"][-1].startswith("the energy balance does not close")


def test_a_batch_halves_only_its_runs_that_miss_and_each_result_is_the_run_alone(alone, struck):
    flat = RunSpec(controller="ride_quality_half", cargo=9000.0, road="rough", duration=2.0, mode="limited")
    results = simulate_many([flat, struck], nthread=2, progress=False)
    assert results[0].summary["step"] == {"requested": 1e-3, "halvings": 0, "missed": []}
    assert np.array_equal(results[1].trace, alone.trace) and results[1].summary == alone.summary
    assert results[1].spec == struck and results[0].spec == flat


def test_a_sweep_keeps_the_halved_run_under_the_spec_asked_for_and_counts_it(struck, tmp_path, capsys):
    rows = run_sweep([struck], tmp_path)
    assert rows[0]["dt"] == 2.5e-4 and rows[0]["step_halvings"] == 2
    counted = [line for line in capsys.readouterr().err.splitlines() if "smaller step" in line]
    assert counted == [
        "1 of 1 runs ran at a smaller step than --dt, their energy ledger missing its bound at it (step_halvings and "
        "dt in results.csv)"
    ]
    with open(tmp_path / "results.csv", newline="", encoding="utf-8") as stream:
        row = next(csv.DictReader(stream))
    assert float(row["dt"]) == 2.5e-4 and row["step_halvings"] == "2"
    assert (tmp_path / "runs" / f"{run_key(struck)}.json").is_file()
    again = run_sweep([struck], tmp_path, progress=False)  # resumed: stored under the spec's own key
    assert again == rows and capsys.readouterr().err == ""  # no progress lines asked for


def test_halving_stops_at_the_spec_s_count_the_smallest_step_and_the_largest_run():
    spec = RunSpec(controller="passive", duration=2.0)
    twice = halved(spec, 2)
    assert twice.dt == 2.5e-4 and twice.step_halvings == 0 and twice.duration == spec.duration
    assert halved(spec, 4) is None  # beyond the default three
    fine = dataclasses.replace(spec, dt=2e-4, step_halvings=5)
    assert halved(fine, 1).dt == MIN_DT and halved(fine, 2) is None  # below MIN_DT
    long = dataclasses.replace(spec, duration=4000.0, speed=10.0, log_rate=10.0)  # 4 M steps; halved, 8 M: too many
    long.check()
    assert halved(long, 1) is None


@pytest.mark.parametrize("value", [-1, 11, 2.5, True, "3", None])
def test_a_bad_step_halvings_is_refused_by_name(value):
    with pytest.raises(InputError, match=r"^step-halvings must be an integer from 0 to 10, got "):
        RunSpec(step_halvings=value).check()


def test_a_numpy_step_halvings_is_the_same_spec():
    assert RunSpec(step_halvings=np.int64(2)) == RunSpec(step_halvings=2)
    RunSpec(step_halvings=np.int64(2)).check()


def test_the_command_line_refuses_a_bad_step_halvings_in_one_line(cli, tmp_path):
    for command in (["simulate", "--controller", "passive"], ["sweep", "--controllers", "passive", "--road", "flat"]):
        result = cli(*command, "--cargo", "0", "--step-halvings", "-1", "--out", str(tmp_path / "x"))
        assert result.returncode == 2
        last = result.stderr.strip().splitlines()[-1]
        assert last.endswith("step-halvings must be an integer from 0 to 10, got '-1'")


def test_the_half_step_power_is_mujoco_s_conservative_forces_on_the_motion_less_the_mass_matrix_s_rate():
    """The power :func:`_mechanical_energy` differences from MuJoCo's energies against MuJoCo's own generalised forces
    and mass matrix: the joint springs' (``qfrc_spring``) less gravity's (``qfrc_bias`` at rest) on qvel, less
    vᵀ·Ṁ·v (``mj_fullM`` at qpos ± qvel·ε)."""
    run = prepare(RunSpec(controller="passive", cargo=9000.0, duration=1.0, mode="limited"))
    model = run.truck_model.model
    data = mujoco.MjData(model)
    generator = np.random.default_rng(3)
    data.qpos[:] = 0.02 * generator.standard_normal(model.nq)
    data.qvel[:] = 0.5 * generator.standard_normal(model.nv)
    mujoco.mj_forward(model, data)
    at_rest = mujoco.MjData(model)
    at_rest.qpos[:] = data.qpos
    mujoco.mj_forward(model, at_rest)
    conservative = float(np.dot(data.qfrc_spring - at_rest.qfrc_bias, data.qvel))
    masses = []
    for sign in (1.0, -1.0):
        moved = mujoco.MjData(model)
        moved.qpos[:] = data.qpos
        mujoco.mj_integratePos(model, moved.qpos, data.qvel, sign * 1e-6)
        mujoco.mj_forward(model, moved)
        full = np.zeros((model.nv, model.nv))
        mujoco.mj_fullM(model, moved, full)
        masses.append(full)
    inertial = float(data.qvel @ ((masses[0] - masses[1]) / 2e-6) @ data.qvel)
    energy, power = _mechanical_energy(model, data)
    assert power == pytest.approx(conservative - inertial, rel=1e-6) and abs(inertial) > 1.0
    assert abs(conservative) > 100.0 and energy == pytest.approx(float(data.energy.sum()))


@pytest.mark.parametrize("mode", ["linear", "limited"])
@pytest.mark.parametrize(
    ("road", "cargo", "duration", "missed"), [("rough", 0.0, 0.2, 1e-2), ("sines", 9000.0, 0.5, 1e-3)]
)
def test_a_short_run_s_ledger_closes_with_the_euler_step_s_half_step_energy(mode, road, cargo, duration, missed):
    """The Euler step keeps E + ½·dt·Π, not E (docs/design.md, section 9.1): without the term the residual was
    -1.7e-2 on the rough road (0.2 s, empty: 1.9 J of 114 J) and -1.5e-3 on the sines road (0.5 s, 9 000 kg, where
    the pitch moves the CG about the pitch axis: the vᵀ·Ṁ·v part), with it -1e-9 and -1.8e-7; no run is halved."""
    spec = RunSpec(controller="passive", cargo=cargo, road=road, duration=duration, mode=mode)
    summary = simulate(spec, progress=False).summary
    energy = summary["energy"]
    assert summary["step"]["halvings"] == 0 and abs(energy["balance_residual"]) < 1e-6
    term = energy["half_step_end"] - energy["half_step_start"]
    without = energy["balance_residual"] - term / energy["energy_scale"]
    assert abs(without) > missed and energy["half_step_start"] == 0.0  # the run starts at rest
