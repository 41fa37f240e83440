"""The validity envelope of the limited and nonlinear modes: runs that leave it stop with SimulationDiverged."""

import math

import numpy as np
import pytest
from conftest import DATA

from mjsusp.core.errors import SimulationDiverged
from mjsusp.model.road import Road
from mjsusp.model.vehicle import Vehicle
from mjsusp.rollout import (
    ENVELOPE_GAP,
    ENVELOPE_PITCH,
    Chunk,
    RunSpec,
    _envelope_violations,
    _raise_first,
    prepare,
    simulate,
)

RADIUS = Vehicle().front.wheel_radius
#: Flat to x = 60 m, then a step up of 1 m (2 m) over one 5 cm grid cell, level beyond, to 200 m. The front
#: wheel (3.73 m ahead of x = 0) reaches it after 2.8 s at 20 m/s.
STEPS = {1.0: DATA / "road_step_1m.csv", 2.0: DATA / "road_step_2m.csv"}


@pytest.mark.parametrize("height", sorted(STEPS))
@pytest.mark.parametrize("mode", ["nonlinear", "limited"])
def test_a_step_in_the_road_leaves_the_envelope(height, mode):
    # Without the envelope both ran on (passive, empty, 8 s): over the 1 m step the truck turned 400° (nonlinear)
    # and 434° (limited) in pitch with tires compressed 1.0 m; over the 2 m step its hubs rose 53-59 m.
    spec = RunSpec(controller="passive", road=str(STEPS[height]), speed=20.0, duration=4.0, mode=mode)
    with pytest.raises(
        SimulationDiverged, match=r"at t = 2\.8\d+ s: front tire compression = 0\.\d+ m, beyond"
    ) as info:
        simulate(spec)
    assert f"wheel's radius {RADIUS:g} m" in str(info.value)
    assert "validity envelope" in str(info.value)


@pytest.mark.parametrize("height, mode", [(2.0, "nonlinear"), (1.0, "limited")])
def test_the_command_line_exits_3_over_a_step(cli, tmp_path, height, mode):
    result = cli(
        "simulate",
        "--road",
        str(STEPS[height]),
        "--mode",
        mode,
        "--duration",
        "4",
        "--controller",
        "ride_quality_half",
        "--cargo",
        "18000",
        "--out",
        str(tmp_path / "run"),
    )
    assert result.returncode == 3, result.stderr
    assert "front tire compression" in result.stderr and "t = 2.8" in result.stderr
    assert not (tmp_path / "run" / "summary.json").exists()


def test_each_bound_of_the_envelope_is_named_and_the_earliest_wins():
    run = prepare(RunSpec(controller="passive", road="flat", duration=1.0, mode="limited"))
    chunk = Chunk(1000, np.zeros((6, 1)))
    pitch = np.zeros(6)
    compression = np.full((6, 2), 0.02)
    assert _envelope_violations(run, chunk, pitch, compression) == []
    pitch[4] = -ENVELOPE_PITCH - 0.01
    compression[3, 1] = -ENVELOPE_GAP - 0.01  # the rear hub 0.01 m beyond the bound
    compression[5, 0] = RADIUS + 0.01
    found = _envelope_violations(run, chunk, pitch, compression)
    assert sorted(row for row, _ in found) == [3, 4, 5]
    messages = dict(found)
    assert "t = 1.0040 s: pitch = -30.6°, beyond ±30°" in messages[4]
    assert f"t = 1.0030 s: rear hub {ENVELOPE_GAP + 0.01:.3f} m above the free tire's reach" in messages[3]
    assert "left the road" in messages[3]
    assert f"t = 1.0050 s: front tire compression = {RADIUS + 0.01:.3f} m" in messages[5]
    with pytest.raises(SimulationDiverged, match="rear hub"):
        _raise_first(found)
    assert math.degrees(ENVELOPE_PITCH) == pytest.approx(30.0)


@pytest.mark.slow
@pytest.mark.parametrize("mode", ["limited", "nonlinear"])
@pytest.mark.parametrize("controller, cargo", [("passive", 0.0), ("ride_quality_half", 18000.0)])
def test_normal_runs_stay_well_inside_the_envelope(mode, controller, cargo):
    # the custom road's bumps, 7 % ramp and rough section (the driving truck to the end of the rough section)
    duration = 112.0 if mode == "limited" else 125.0
    result = simulate(
        RunSpec(controller=controller, cargo=cargo, road="custom", speed=20.0, duration=duration, mode=mode)
    )
    assert np.abs(result.column("theta")).max() < ENVELOPE_PITCH / 3
    truck = Vehicle().loaded(cargo)
    for suffix, axle, load in (
        ("f", truck.front, truck.static_axle_loads[0]),
        ("r", truck.rear, truck.static_axle_loads[1]),
    ):
        compression = load / axle.tire_stiffness - result.column(f"tire_defl_{suffix}")
        assert compression.max() < axle.wheel_radius / 3
        assert -compression.min() < ENVELOPE_GAP / 3


@pytest.mark.slow
@pytest.mark.parametrize("mode", ["limited", "nonlinear"])
@pytest.mark.parametrize("controller, cargo", [("passive", 18000.0), ("ride_quality_half", 0.0)])
def test_other_normal_runs_do_not_trip_the_envelope(mode, controller, cargo):
    # the bumps and the ramp's start (0-45 s)
    simulate(RunSpec(controller=controller, cargo=cargo, road="custom", speed=20.0, duration=45.0, mode=mode))


def test_a_truck_rolling_back_off_the_road_s_start_is_reported():
    # engine off at 3 m/s on a 7 % grade from the road's first sample: it stops and rolls back past the start
    # (the road's first height holds beyond it, but that is no road)
    x = 0.05 * np.arange(2001)
    hill = Road("hill", 0.07 * x, 0.05)
    spec = RunSpec(controller="passive", road=hill, speed=3.0, duration=10.0, mode="nonlinear", engine_off_at=0.0)
    with pytest.raises(SimulationDiverged, match=r"rolled back off the start of road hill \(0 m\) at t = \d"):
        simulate(spec)
