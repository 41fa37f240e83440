"""Sharp edges in the road (mjsusp/model/road_envelope.py, docs/design.md "Sharp edges"): a run takes the road as its
wheels envelop it where they cannot follow it, leaves the package's smooth roads as they are, and the complex model
refuses, naming the place, an edge its point contact cannot take."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from mjsusp.core.errors import InputError
from mjsusp.model.road import Road, make_road
from mjsusp.model.road_envelope import (
    EDGE_JUMP,
    contact_length,
    deflection_jumps,
    first_edge,
    footprint_average,
    hub_path,
    tire_envelope,
    unreachable_depth,
)
from mjsusp.model.vehicle import Vehicle
from mjsusp.rollout import RunSpec, prepare, simulate

RADIUS = Vehicle().front.wheel_radius
SPACING = 0.05
X = SPACING * np.arange(int(round(400.0 / SPACING)) + 1)
#: The pothole of issue 24: 0.3 m deep, 0.5 m long, vertical walls, at x = 100 m of a flat road.
POTHOLE = np.where((X > 100.0) & (X < 100.5), -0.3, 0.0)


def _write(path, z) -> str:
    path.write_text("x,z\n" + "\n".join(f"{a:.2f},{b:.3f}" for a, b in zip(X, z)) + "\n", encoding="utf-8")
    return str(path)


def _footprint(cargo: float) -> float:
    truck = Vehicle().loaded(cargo)
    return min(
        contact_length(axle.wheel_radius, load / axle.tire_stiffness)
        for axle, load in zip((truck.front, truck.rear), truck.static_axle_loads)
    )


def test_the_hub_path_is_the_rings_grey_dilation():
    """max over |u| ≤ R of z(x + u) + √(R² − u²) − R, written out, with the road's end heights held beyond it."""
    z = np.random.default_rng(3).normal(0.0, 0.05, 60)
    half = int(math.floor(RADIUS / SPACING))
    padded = np.concatenate([np.full(half, z[0]), z, np.full(half, z[-1])])
    expected = [
        max(padded[i + half + k] + math.sqrt(RADIUS**2 - (k * SPACING) ** 2) - RADIUS for k in range(-half, half + 1))
        for i in range(z.size)
    ]
    np.testing.assert_allclose(hub_path(z, SPACING, RADIUS), expected, rtol=0, atol=1e-15)
    ramp = unreachable_depth(np.linspace(0.0, 3.0, 200), SPACING, RADIUS)  # a 30 % grade: reached everywhere but
    assert ramp[20:].max() < 1e-12 < ramp[:5].max()  # where it leaves the level its start holds beyond the road


def test_a_pothole_narrower_than_the_wheel_is_bridged():
    """The ring spans the 0.5 m hole on its rims: its hub dips R − √(R² − 0.25²) = 84 mm, not 0.3 m."""
    path = hub_path(POTHOLE, SPACING, RADIUS)
    assert path.min() == pytest.approx(-(RADIUS - math.sqrt(RADIUS**2 - 0.25**2)), abs=1e-12)
    assert unreachable_depth(POTHOLE, SPACING, RADIUS).max() > 0.2
    averaged = footprint_average(path, SPACING, 0.3)  # seven samples
    assert averaged[2000] == pytest.approx(np.mean(path[1997:2004]))
    assert contact_length(0.5, 0.02) == pytest.approx(2.0 * math.sqrt(0.02))


@pytest.mark.parametrize("spec", ["rough", "custom", "sines", "flat", "iso-A", "iso-B", "iso-C", "iso-D"])
@pytest.mark.parametrize("seed", [0, 3])
def test_the_package_s_smooth_roads_are_kept_as_they_are(spec, seed):
    road = make_road(spec, 3000.0, seed)
    for cargo in (0.0, 18000.0):
        assert tire_envelope(road, RADIUS, _footprint(cargo)) is road
    assert first_edge(road, RADIUS) is None


def test_a_run_on_a_smooth_road_steps_the_road_itself():
    spec = RunSpec(controller="passive", cargo=9000.0, road="custom", duration=0.5)
    assert prepare(spec).truck_model.road is spec.make_road()


def test_rougher_iso_classes_and_potholes_are_enveloped_once_and_say_so():
    road = make_road("iso-E", 300.0, 0)
    enveloped = tire_envelope(road, RADIUS, 0.27)
    assert enveloped is not road and enveloped.enveloped and not road.enveloped
    assert enveloped.name == "iso-E" and enveloped.seed == road.seed
    assert "as a 0.413 m wheel envelops it" in enveloped.description and "0.27 m contact patch" in enveloped.description
    assert tire_envelope(enveloped, RADIUS, 0.27) is enveloped
    raw = Road("pothole", POTHOLE, enveloped=True)  # a profile taken as it is
    assert tire_envelope(raw, RADIUS, 0.27) is raw


def test_the_complex_model_s_point_contact_takes_small_edges_and_names_the_first_it_cannot():
    footprint = _footprint(0.0)
    flat = Road("flat", np.zeros(X.size))
    assert first_edge(flat, RADIUS) is None and deflection_jumps(flat, RADIUS)[0].max() == 0.0
    small = tire_envelope(Road("step", np.where(X > 100.0, 0.05, 0.0)), RADIUS, footprint)
    assert first_edge(small, RADIUS) is None
    kerb = tire_envelope(Road("step", np.where(X > 100.0, 0.2, 0.0)), RADIUS, footprint)
    edge = first_edge(kerb, RADIUS)
    assert edge is not None and 99.0 < edge.x < 100.5 and edge.jump > EDGE_JUMP
    assert edge.slope_from == pytest.approx(0.0, abs=1e-12) and edge.slope_to > 0.3
    assert first_edge(kerb, RADIUS, x_end=99.0) is None  # before the kerb, nothing


def test_the_issue_s_pothole_closes_its_ledger(cli, tmp_path):
    """Before the envelope: exit 0, residual -3.3e-2 over 10 s (limited +0.30), the tires' slip 63 kJ."""
    road = _write(tmp_path / "pothole.csv", POTHOLE)
    args = ["--controller", "passive", "--cargo", "9000", "--road", road, "--duration", "10"]
    for mode, bound in (("nonlinear", 1e-3), ("limited", 1e-2)):
        result = cli("simulate", *args, "--mode", mode, "--out", str(tmp_path / mode))
        assert result.returncode == 0, result.stderr
        summary = json.loads((tmp_path / mode / "summary.json").read_text())
        assert abs(summary["energy"]["balance_residual"]) < bound and summary["energy"]["ledger_holds"]
        assert "as a 0.413 m wheel envelops it" in summary["road_description"]
    assert summary["energy"]["road_f"] + summary["energy"]["road_r"] > 0.0  # the limited run's road did work
    driving = json.loads((tmp_path / "nonlinear" / "summary.json").read_text())["energy"]
    assert driving["slip_f"] + driving["slip_r"] < 2000.0


def test_an_edge_the_complex_model_cannot_take_is_refused_by_its_place(cli, tmp_path):
    road = _write(tmp_path / "kerb.csv", np.where(X > 100.0, 0.2, 0.0))
    args = ["--controller", "passive", "--cargo", "0", "--road", road, "--duration", "10"]
    refused = cli("simulate", *args, "--out", str(tmp_path / "nonlinear"))
    assert refused.returncode == 2 and len(refused.stderr.strip().splitlines()) == 1
    assert "road kerb.csv has an edge the complex model's tire cannot take at x = 99." in refused.stderr
    assert f"beyond the {EDGE_JUMP:g} m it takes" in refused.stderr and "--mode limited" in refused.stderr
    assert not (tmp_path / "nonlinear" / "summary.json").exists()
    assert cli("simulate", *args, "--mode", "limited", "--out", str(tmp_path / "limited")).returncode == 0


def test_a_profile_taken_as_it_is_is_refused_at_its_cliff():
    road = Road("pothole", POTHOLE, enveloped=True)
    with pytest.raises(InputError, match=r"at x = 100\.00 m: its slope changes from \+0\.000 to -6\.000"):
        simulate(RunSpec(controller="passive", cargo=9000.0, road=road, duration=10.0))


def test_only_the_road_the_truck_may_reach_is_checked():
    road = Road("late kerb", np.where(X > 300.0, 0.2, 0.0))
    prepare(RunSpec(controller="passive", road=road, duration=2.0))  # it reaches 55 m at most
    with pytest.raises(InputError, match=r"at x = 29\d\.\d\d m"):
        prepare(RunSpec(controller="passive", road=road, duration=14.0))


def test_iso_f_is_refused_in_the_complex_model_and_taken_at_constant_speed():
    with pytest.raises(InputError, match="road iso-F has an edge"):
        prepare(RunSpec(controller="passive", cargo=0.0, road="iso-F", duration=20.0))
    prepare(RunSpec(controller="passive", cargo=0.0, road="iso-F", duration=20.0, mode="limited"))
    prepare(RunSpec(controller="passive", cargo=0.0, road="iso-E", duration=20.0))
