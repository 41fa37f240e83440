"""The validity envelope of the limited and nonlinear modes: runs that leave it stop with SimulationDiverged."""

import dataclasses
import math
import re

import numpy as np
import pytest
from conftest import DATA

from mjsusp.core.errors import SimulationDiverged
from mjsusp.model import driving
from mjsusp.model.mjcf import hub_rest_height
from mjsusp.model.road import Road
from mjsusp.model.vehicle import BodyParameters, Vehicle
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
from mjsusp.sim.checks import ENVELOPE_ENGINE_SPEED, check_driving_chunk, overturn_violations

RADIUS = Vehicle().front.wheel_radius
RANGES_HIGH_CG = BodyParameters.__dataclass_fields__["cg_above_hubs"].metadata["bound"].high
#: Flat to x = 60 m, then a step up of 1 m (2 m) over one 5 cm grid cell, level beyond, to 200 m. The front
#: wheel (3.73 m ahead of x = 0) reaches it after 2.8 s at 20 m/s.
STEPS = {1.0: DATA / "road_step_1m.csv", 2.0: DATA / "road_step_2m.csv"}


@pytest.mark.parametrize("height", sorted(STEPS))
def test_a_step_in_the_road_leaves_the_envelope_at_constant_speed(height):
    # Without the envelope both ran on (passive, empty, 8 s): over the 1 m step the truck turned 434° (limited) in
    # pitch with tires compressed 1.0 m; over the 2 m step its hubs rose 53-59 m. The tire envelops the step (a
    # rigid ring rolling onto it: docs/design.md, "Sharp edges"), so it meets the wall one wheel radius early.
    spec = RunSpec(controller="passive", road=str(STEPS[height]), speed=20.0, duration=4.0, mode="limited")
    with pytest.raises(
        SimulationDiverged, match=r"at t = 2\.79\d+ s: front tire compression = 0\.\d+ m, beyond"
    ) as info:
        simulate(spec)
    assert f"wheel's radius {RADIUS:g} m" in str(info.value)
    assert "validity envelope" in str(info.value)


@pytest.mark.parametrize("height", sorted(STEPS))
def test_the_complex_model_stops_at_a_step_its_truck_cannot_drive(height):
    """In the complex model (8 s over the 1 m step the truck turned 400° in pitch before the validity envelope; its
    contact takes every road), the run stops where the front tire is compressed beyond its wheel's radius, at the
    step (x = 60 m at 20 m/s, its front axle 4.6 m ahead of the start: t ≈ 2.8 s)."""
    spec = RunSpec(controller="passive", road=str(STEPS[height]), speed=20.0, duration=4.0, mode="nonlinear")
    with pytest.raises(SimulationDiverged, match=r"at t = 2\.[78]\d+ s: front tire compression = 0\.\d+ m, beyond"):
        simulate(spec)


@pytest.mark.parametrize(("height", "mode", "code", "words"), [
    (2.0, "nonlinear", 3, "front tire compression"),
    (1.0, "limited", 3, "front tire compression"),
])  # fmt: skip
def test_the_command_line_stops_over_a_step(cli, tmp_path, height, mode, code, words):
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
    assert result.returncode == code, result.stderr
    assert words in result.stderr and len(result.stderr.strip().splitlines()) == 1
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
    assert messages[4].startswith("the truck turned over at t = 1.0040 s: pitch = -30.6° (-0.534 rad), beyond ±30°")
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


# ------------------------------------------------------------------------------------------- turning over


def graded_road(grade: float) -> Road:
    """Level to x = 20 m, a 20 m vertical curve (a parabola) into a constant ``grade``, to x = 200 m."""
    x = 0.05 * np.arange(4001)
    curve = 20.0
    z = np.where(x < 20.0, 0.0, (x - 20.0) ** 2 * grade / (2 * curve))
    z = np.where(x < 20.0 + curve, z, grade * curve / 2 + grade * (x - 20.0 - curve))
    return Road(f"grade{grade:g}", z, 0.05)


def tall(height: float) -> Vehicle:
    return dataclasses.replace(Vehicle(), body=dataclasses.replace(Vehicle().body, cg_above_hubs=height))


def test_a_tall_loaded_truck_turns_over_backwards_on_a_steep_grade():
    # The highest CG the vehicle file allows (2.5 m above the hubs) with 18 t just ahead of the rear axle: the CG
    # stands 0.64 m ahead of the rear axle, so the truck turns over backwards at a pitch near atan(0.64/2.5) = 14°,
    # on a 20 % grade (11.3°) plus its suspension's squat. The pitch bound (30°) would not have seen it.
    assert tall(2.5).body.cg_above_hubs == RANGES_HIGH_CG
    spec = RunSpec(
        controller="passive", cargo=18000.0, road=graded_road(0.2), speed=5.0, duration=8.0, vehicle=tall(2.5)
    )
    with pytest.raises(SimulationDiverged) as info:
        simulate(spec)
    message = str(info.value)
    assert re.fullmatch(
        r"the truck turned over at t = 7\.\d{4} s: its CG passed behind the rear tire's contact with the road, at "
        r"pitch 0\.2\d\d rad \(1[23]\.\d°; CG 2\.5 m above the hubs\)",
        message,
    ), message
    # the thesis truck's CG (0.6 m) and the empty tall truck climb the same grade
    for cargo, vehicle in ((18000.0, Vehicle()), (0.0, tall(2.5))):
        result = simulate(dataclasses.replace(spec, cargo=cargo, vehicle=vehicle))
        assert 0.2 < np.abs(result.column("theta")).max() < 0.25  # the grade's 11.3° and the squat


def test_the_command_line_exits_3_when_the_truck_turns_over(cli, tmp_path):
    road, vehicle = tmp_path / "grade.csv", tmp_path / "tall.toml"
    graded_road(0.2).to_csv(road)
    vehicle.write_text("[body]\ncg_above_hubs = 2.5\n")
    args = ("--controller", "passive", "--cargo", "18000", "--speed", "5", "--duration", "8", "--mode", "nonlinear")
    result = cli("simulate", *args, "--road", str(road), "--vehicle", str(vehicle), "--out", str(tmp_path / "run"))
    assert result.returncode == 3, result.stderr
    assert "the truck turned over at t = 7." in result.stderr and "behind the rear tire's contact" in result.stderr
    assert len(result.stderr.strip().splitlines()) == 1 and not (tmp_path / "run" / "summary.json").exists()


def driving_rows(run, count: int) -> np.ndarray:
    """``count`` rows of a driving chunk of the truck of ``run`` at rest on a level road at x = 10 m: CG between the
    contacts, tires at their static compression, engine at 1000 rpm."""
    index, tm = driving.INDEX, run.truck_model
    rows = np.zeros((count, len(driving.COLUMNS)))
    rows[:, index["x"]] = 10.0
    cg = tm.x_start + 10.0
    for suffix, offset in (("f", tm.truck.cg_to_front), ("r", -tm.truck.cg_to_rear)):
        rows[:, index[f"hub_x_{suffix}"]] = cg + offset
        rows[:, index[f"distance_{suffix}"]] = hub_rest_height(tm.truck)
        rows[:, index[f"cos_{suffix}"]] = 1.0
        rows[:, index[f"normal_{suffix}"]] = 1e4  # on the road
    rows[:, index["engine_speed"]], rows[:, index["gear"]] = 1000.0, 6.0
    return rows


def test_the_turning_over_bounds_are_exact_and_the_earliest_wins():
    run = prepare(RunSpec(controller="passive", road="flat", duration=1.0, mode="nonlinear", vehicle=tall(2.5)))
    index, chunk = driving.INDEX, Chunk(2000, np.zeros((6, 1)))
    rows = driving_rows(run, 6)
    cg = run.truck_model.x_start + rows[0, index["x"]]
    rows[1, index["hub_x_r"]] = cg  # the CG over the rear contact: not beyond it
    rows[2, index["hub_x_f"]] = cg
    rows[3, index["engine_speed"]] = ENVELOPE_ENGINE_SPEED * 2500.0  # at the bound
    assert overturn_violations(run, chunk, rows) == []
    check_driving_chunk(run, Chunk(2000, rows), 0)
    rows[4, index["hub_x_r"]] = np.nextafter(cg, np.inf)  # the CG just behind the rear contact
    rows[4, index["theta"]] = 0.25
    rows[5, index["hub_x_f"]] = cg - 1e-9  # just ahead of the front one
    rows[5, index["sin_f"]], rows[5, index["distance_f"]] = 0.1, 1e-8  # the contact lies d·sin ahead of the hub
    found = overturn_violations(run, chunk, rows)
    assert sorted(row for row, _ in found) == [4]  # 1e-8·0.1 ahead of a hub 1e-9 behind the CG: not beyond
    assert dict(found)[4] == (
        "the truck turned over at t = 2.0040 s: its CG passed behind the rear tire's contact with the road, at pitch "
        "0.250 rad (14.3°; CG 2.5 m above the hubs)"
    )
    rows[5, index["distance_f"]] = 0.0
    assert sorted(row for row, _ in overturn_violations(run, chunk, rows)) == [4, 5]
    rows[4, index["normal_r"]] = 0.0  # the rear wheel in the air: no support to turn over
    assert sorted(row for row, _ in overturn_violations(run, chunk, rows)) == [5]
    rows[4, index["normal_r"]] = 1e4
    rows[3, index["engine_speed"]] = np.nextafter(ENVELOPE_ENGINE_SPEED * 2500.0, np.inf)
    with pytest.raises(SimulationDiverged, match=r"at t = 2\.0030 s: engine speed 5000 rpm in gear 6, beyond 2 times"):
        check_driving_chunk(run, Chunk(2000, rows), 0)


def test_a_driveline_that_overruns_the_engine_leaves_the_envelope():
    # one gear of 20 (in range) at 20 m/s: 40 000 rpm, where the map gives no torque and no engine turns
    one_gear = dataclasses.replace(Vehicle(), driveline=dataclasses.replace(Vehicle().driveline, gear_ratios=(20.0,)))
    spec = RunSpec(controller="passive", road="flat", duration=1.0, mode="nonlinear", vehicle=one_gear)
    envelope = r"^the truck left the model's validity envelope at t = 0\.0000 s: engine speed 4\d{4} rpm in gear 1, "
    with pytest.raises(SimulationDiverged, match=envelope + "beyond 2 times the engine map's last speed 2500 rpm"):
        simulate(spec)
    assert simulate(dataclasses.replace(spec, vehicle=Vehicle())).summary["driving"]  # six gears: it runs


def test_a_large_pitch_in_the_limited_mode_is_turning_over():
    # a pitch rate of 3 rad/s at the start throws the loaded truck over (limited: its tires lift off); the empty
    # truck, lighter at the rear, comes back from 0.32 rad
    state = (0.0, 3.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
    spec = RunSpec(controller="passive", cargo=18000.0, road="flat", duration=2.0, mode="limited", initial_state=state)
    with pytest.raises(SimulationDiverged) as info:
        simulate(spec)
    assert re.fullmatch(
        r"the truck turned over at t = 0\.2\d{3} s: pitch = 30\.\d° \(0\.52\d rad\), beyond ±30° "
        r"\(the model's validity envelope\)",
        str(info.value),
    ), str(info.value)
    assert np.abs(simulate(dataclasses.replace(spec, cargo=0.0)).column("theta")).max() < ENVELOPE_PITCH
