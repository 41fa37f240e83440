"""The actuators' supply (the vehicle's ``[actuator]``): energy drawn and regenerated, in both energy ledgers."""

import csv
import dataclasses
import json

import numpy as np
import pytest

from mjsusp.core.errors import InputError
from mjsusp.model.vehicle import ActuatorParameters, Vehicle, load_vehicle, vehicle_to_toml
from mjsusp.rollout import RunSpec, simulate, simulate_many
from mjsusp.study.sweep import grid, run_sweep

MODES = ("linear", "limited", "nonlinear")


def vehicle(motoring: float, regenerating: float) -> Vehicle:
    return dataclasses.replace(Vehicle(), actuator=ActuatorParameters(motoring, regenerating))


def spec(controller: str, mode: str, supply: Vehicle | None = None, **changes) -> RunSpec:
    fields = dict(controller=controller, cargo=9000.0, road="rough", speed=20.0, duration=2.0, mode=mode)
    return RunSpec(**(fields | changes), vehicle=supply or Vehicle())


def positive(energy: dict) -> float:
    return energy["actuator_positive_f"] + energy["actuator_positive_r"]


def net(energy: dict) -> float:
    return energy["actuator_f"] + energy["actuator_r"]


@pytest.fixture(scope="module")
def runs():
    """ride_quality_half and passive in every mode, with the default supply and with η = 1/1 and 0.5/0."""
    supplies = {"default": Vehicle(), "ideal": vehicle(1.0, 1.0), "half": vehicle(0.5, 0.0)}
    keys = [(c, m, s) for c in ("ride_quality_half", "passive") for m in MODES for s in supplies]
    results = simulate_many([spec(c, m, supplies[s]) for c, m, s in keys], progress=False)
    return dict(zip(keys, results))


def test_defaults_and_their_meaning():
    actuator = Vehicle().actuator
    assert (actuator.motoring_efficiency, actuator.regenerating_efficiency) == (0.7, 0.4)
    assert actuator.drawn(7.0, 5.0) == pytest.approx(10.0 - 2.0) and actuator.regenerated(5.0) == pytest.approx(2.0)
    ideal = ActuatorParameters(1.0, 1.0)
    assert ideal.drawn(7.0, 5.0) == 2.0  # an ideal supply draws the net work


@pytest.mark.parametrize("mode", MODES)
def test_ideal_supply_draws_the_net_work(runs, mode):
    energy = runs[("ride_quality_half", mode, "ideal")].summary["energy"]
    assert positive(energy) > 0 and positive(energy) > net(energy)  # the actuators both give and take
    assert energy["actuator_drawn"] == pytest.approx(net(energy), rel=1e-9, abs=1e-9 * positive(energy))
    assert energy["actuator_regenerated"] == pytest.approx(positive(energy) - net(energy), rel=1e-9)


@pytest.mark.parametrize("mode", MODES)
def test_lossy_supply_draws_more_than_the_positive_work(runs, mode):
    half = runs[("ride_quality_half", mode, "half")].summary["energy"]
    assert half["actuator_drawn"] == pytest.approx(2.0 * positive(half), rel=1e-12)  # η = 0.5/0
    assert half["actuator_regenerated"] == 0.0
    energy = runs[("ride_quality_half", mode, "default")].summary["energy"]
    assert energy["actuator_drawn"] > positive(energy)


@pytest.mark.parametrize("mode", MODES)
def test_regenerated_is_at_most_eta_g_of_the_negative_work(runs, mode):
    energy = runs[("ride_quality_half", mode, "default")].summary["energy"]
    negative = positive(energy) - net(energy)  # Σ max(−W_k, 0) over both actuators
    eta_g = Vehicle().actuator.regenerating_efficiency
    assert 0.0 < energy["actuator_regenerated"] <= eta_g * negative * (1 + 1e-9)
    drawn = positive(energy) / Vehicle().actuator.motoring_efficiency - energy["actuator_regenerated"]
    assert energy["actuator_drawn"] == pytest.approx(drawn, rel=1e-12)


@pytest.mark.parametrize("mode", MODES)
def test_passive_draws_nothing_and_its_dampers_could_give_back(runs, mode):
    for supply in ("default", "ideal", "half"):
        result = runs[("passive", mode, supply)]
        energy = result.summary["energy"]
        assert energy["actuator_drawn"] == energy["actuator_regenerated"] == 0.0 and positive(energy) == 0.0
        eta_g = result.spec.vehicle.actuator.regenerating_efficiency
        dampers = energy["damper_f"] + energy["damper_r"]
        assert dampers > 0 and energy["damper_recoverable"] == pytest.approx(eta_g * dampers, rel=1e-12)
    active = runs[("ride_quality_half", mode, "default")].summary["energy"]
    assert active["damper_recoverable"] == pytest.approx(0.4 * (active["damper_f"] + active["damper_r"]), rel=1e-12)


@pytest.mark.parametrize("mode", MODES)
def test_the_supply_counts_every_physics_step(mode):
    """From a trace of every physics step: W_k = F_k·(v_k + v_k+1)/2·dt, each step's sign on its own."""
    result = simulate(spec("ride_quality_half", mode, duration=1.0, log_rate=1000.0))
    dt = result.spec.dt
    parts = {"positive": 0.0, "negative": 0.0}
    for axle in "fr":
        force, velocity = result.column(f"act_force_{axle}"), result.column(f"susp_vel_{axle}")
        work = force[:-1] * 0.5 * (velocity[:-1] + velocity[1:]) * dt
        parts["positive"] += float(np.sum(np.maximum(work, 0.0)))
        parts["negative"] += float(np.sum(np.maximum(-work, 0.0)))
    energy = result.summary["energy"]
    actuator = Vehicle().actuator
    assert positive(energy) == pytest.approx(parts["positive"], rel=1e-6)  # the trace's 10 digits
    assert energy["actuator_drawn"] == pytest.approx(actuator.drawn(parts["positive"], parts["negative"]), rel=1e-6)
    assert energy["actuator_regenerated"] == pytest.approx(actuator.regenerated(parts["negative"]), rel=1e-6)


def test_driving_trace_carries_the_supply_cumulatively(runs):
    result = runs[("ride_quality_half", "nonlinear", "default")]
    energy = result.summary["energy"]
    for name in ("actuator_drawn", "actuator_regenerated"):
        column = result.column(f"work_{name}")
        assert column[0] == 0.0 and column[-1] == pytest.approx(energy[name], rel=1e-9)
    assert np.all(np.diff(result.column("work_actuator_regenerated")) >= 0.0)
    assert result.columns[-2:] == ("work_actuator_drawn", "work_actuator_regenerated")


@pytest.mark.parametrize(
    "text, named",
    [
        ("[actuator]\nmotoring_efficiency = 1.2\n", "actuator.motoring_efficiency"),
        ("[actuator]\nmotoring_efficiency = 0\n", "actuator.motoring_efficiency"),
        ("[actuator]\nregenerating_efficiency = -0.1\n", "actuator.regenerating_efficiency"),
        ("[actuator]\nregenerating_efficiency = 'half'\n", "actuator.regenerating_efficiency"),
        ("[actuator]\nregenerating_efficiency = nan\n", "actuator.regenerating_efficiency"),
        ("[actuator]\nefficiency = 0.5\n", "actuator.efficiency"),
    ],
)
def test_bad_actuator_keys_exit_2_naming_the_key(cli, tmp_path, text, named):
    path = tmp_path / "truck.toml"
    path.write_text(text)
    with pytest.raises(InputError) as error:
        load_vehicle(path)
    assert named in str(error.value) and str(path) in str(error.value) and "\n" not in str(error.value)
    args = ("--controller", "passive", "--cargo", "0", "--road", "flat", "--duration", "1", "--vehicle", str(path))
    result = cli("simulate", *args, "--mode", "linear", "--out", str(tmp_path / "run"))
    assert result.returncode == 2 and named in result.stderr and len(result.stderr.strip().splitlines()) == 1


def test_actuator_section_reads_back_and_is_optional(tmp_path):
    path = tmp_path / "truck.toml"
    path.write_text("[actuator]\nmotoring_efficiency = 1\nregenerating_efficiency = 0\n")
    assert load_vehicle(path).actuator == ActuatorParameters(1.0, 0.0)
    path.write_text("[actuator]\nregenerating_efficiency = 0.6\n")
    assert load_vehicle(path).actuator == ActuatorParameters(0.7, 0.6)
    path.write_text(vehicle_to_toml(vehicle(0.9, 0.5)))
    assert load_vehicle(path) == vehicle(0.9, 0.5)
    with pytest.raises(InputError, match="actuator.motoring_efficiency"):
        ActuatorParameters(motoring_efficiency=2.0)


def test_simulate_writes_the_supply_into_the_summary(cli, tmp_path):
    path = tmp_path / "truck.toml"
    path.write_text("[actuator]\nmotoring_efficiency = 0.8\nregenerating_efficiency = 0.3\n")
    args = ("--controller", "ride_quality_half", "--cargo", "9000", "--road", "rough", "--duration", "1")
    result = cli("simulate", *args, "--mode", "limited", "--vehicle", str(path), "--out", str(tmp_path / "run"))
    assert result.returncode == 0, result.stderr
    summary = json.loads((tmp_path / "run" / "summary.json").read_text())
    assert summary["vehicle"]["actuator"] == {"motoring_efficiency": 0.8, "regenerating_efficiency": 0.3}
    energy = summary["energy"]
    negative = positive(energy) - net(energy)
    assert energy["actuator_regenerated"] == pytest.approx(0.3 * negative, rel=1e-9)
    assert energy["actuator_drawn"] == pytest.approx(positive(energy) / 0.8 - 0.3 * negative, rel=1e-9)


def test_sweep_results_carry_the_supply(tmp_path):
    specs = grid(["passive", "ride_quality_half"], [9000.0], ["rough"], duration=1.0, mode="limited")
    specs += grid(["ride_quality_half"], [9000.0], ["rough"], duration=1.0, mode="nonlinear")
    run_sweep(specs, tmp_path, progress=False)
    with open(tmp_path / "results.csv") as handle:
        table = list(csv.DictReader(handle))
    new = (
        "energy_actuator_positive_f",
        "energy_actuator_positive_r",
        "energy_actuator_drawn",
        "energy_actuator_regenerated",
        "energy_damper_recoverable",
        "actuator_motoring_efficiency",
        "actuator_regenerating_efficiency",
    )
    assert all(name in table[0] for name in new)
    passive, limited, driving = table
    assert float(passive["energy_actuator_drawn"]) == 0.0 and float(passive["energy_damper_recoverable"]) > 0
    for row in (limited, driving):
        drawn, positive_work = float(row["energy_actuator_drawn"]), float(row["energy_actuator_positive_r"])
        assert drawn > positive_work > 0 and float(row["actuator_motoring_efficiency"]) == 0.7
