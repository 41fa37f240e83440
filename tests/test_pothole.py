"""Sharp edges in the road (mjsusp/model/road_envelope.py, docs/design.md "Sharp edges"): a run takes the road as its
wheels envelop it where they cannot follow it, leaves the package's smooth roads as they are, and the complex
model's tire pushes from the road's nearest point (mjsusp.model.force_laws.road_contact), so that its ledger closes
over every kink."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from mjsusp.core.errors import SimulationDiverged
from mjsusp.model.force_laws import road_contact, road_point
from mjsusp.model.road import Road, make_road
from mjsusp.model.road_envelope import (
    contact_length,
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


def _nearest(z: np.ndarray, x0: float, spacing: float, hub_x: float, hub_z: float) -> float:
    """The hub's distance to the polyline, by brute force: every segment's nearest point, the end levels held."""
    x = x0 + spacing * np.arange(z.size)
    ax, az, bx, bz = x[:-1], z[:-1], x[1:], z[1:]
    share = np.clip(((hub_x - ax) * (bx - ax) + (hub_z - az) * (bz - az)) / ((bx - ax) ** 2 + (bz - az) ** 2), 0, 1)
    px, pz = ax + share * (bx - ax), az + share * (bz - az)
    ends = [np.hypot(hub_x - min(hub_x, x[0]), hub_z - z[0]), np.hypot(hub_x - max(hub_x, x[-1]), hub_z - z[-1])]
    return float(min(np.hypot(hub_x - px, hub_z - pz).min(), *ends))


def test_the_tire_takes_the_road_s_nearest_point_and_pushes_along_its_normal():
    """On a straight segment under the hub, the segment's normal distance (z_hub − z_road)·cos α; everywhere the
    distance to the polyline (brute force over every segment), and the normal (−s, c) its gradient (central
    differences), so that the spring's force is that of a potential; beyond the road's ends its end levels."""
    rng = np.random.default_rng(7)
    z = np.concatenate([np.zeros(20), np.linspace(0.0, 0.3, 6), np.full(20, 0.3), np.zeros(10)])  # a ramp, a drop
    x0, spacing, last = 5.0, 0.05, z.size - 2
    inverse = 1.0 / spacing
    hub = (x0 + 0.3, 0.45)  # over the level start: straight below
    distance, c, s = road_contact(z, x0, inverse, last, *hub, 0.5)
    assert (distance, c, s) == pytest.approx((0.45, 1.0, 0.0), abs=1e-15)
    ramp_x = x0 + 21.5 * spacing
    height, slope = road_point(z, x0, inverse, last, ramp_x)
    on_ramp = road_contact(z, x0, inverse, last, ramp_x, height + 0.01, 0.5)  # near the ramp's middle
    cosine = 1.0 / math.sqrt(1.0 + slope**2)
    assert on_ramp == pytest.approx((0.01 * cosine, cosine, slope * cosine), rel=1e-12)
    for _ in range(200):
        hub_x, hub_z = x0 + rng.uniform(-0.4, 2.6), rng.uniform(0.32, 0.75)
        distance, c, s = road_contact(z, x0, inverse, last, hub_x, hub_z, 0.5)
        if distance > 0.5:  # beyond the reach: the nearest point within it
            continue
        assert distance == pytest.approx(_nearest(z, x0, spacing, hub_x, hub_z), rel=1e-12, abs=1e-15)
        h = 1e-7
        grad_x = (_nearest(z, x0, spacing, hub_x + h, hub_z) - _nearest(z, x0, spacing, hub_x - h, hub_z)) / (2 * h)
        grad_z = (_nearest(z, x0, spacing, hub_x, hub_z + h) - _nearest(z, x0, spacing, hub_x, hub_z - h)) / (2 * h)
        assert (-s, c) == pytest.approx((grad_x, grad_z), abs=1e-6)
        assert c * c + s * s == pytest.approx(1.0, rel=1e-14)
    far_left = road_contact(z, x0, inverse, last, x0 - 10.0, 0.4, 0.5)  # rolled back off the start
    assert far_left == pytest.approx((0.4, 1.0, 0.0), abs=1e-15)


def test_the_contact_s_distance_is_continuous_where_the_segment_normal_s_jumps():
    """A hub 0.45 m above a 20 % ramp's foot, moving across it: the segment-normal distance jumps by
    0.45·(1 − cos α) = 8.8 mm at the kink; the nearest point's distance changes by the hub's own motion."""
    z = np.concatenate([np.zeros(20), 0.2 * 0.05 * np.arange(1, 21)])
    x0, inverse, last = 0.0, 20.0, z.size - 2
    kink = 19 * 0.05
    before, after = kink - 1e-9, kink + 1e-9
    old = [(0.45 + 0.0) * 1.0, 0.45 / math.sqrt(1.04)]
    assert old[0] - old[1] == pytest.approx(0.45 * (1 - 1 / math.sqrt(1.04)), rel=1e-12)
    new = [road_contact(z, x0, inverse, last, x, 0.45, 0.5)[0] for x in (before, after)]
    assert abs(new[1] - new[0]) < 1e-8 < 8e-3 < old[0] - old[1]


@pytest.mark.parametrize(("road", "cargo"), [("step", 0.0), ("pothole", 9000.0), ("bump", 18000.0)])
def test_the_complex_model_s_ledger_closes_over_edges_the_segment_normal_broke(tmp_path, road, cargo):
    """10 s, passive, 20 m/s, 1 ms (road_envelope's docstring): a 20 cm step up, a 0.3 m deep, 1 m long pothole and
    a 0.3 m high, 2 m long bump (0.15·(1 − cos πs)) that launches the truck; with the segment-normal contact their
    residuals were up to 3.3e-2, 2.6e-2 and 2.0e-2 (and such roads were refused); now within 1e-3 (measured 6.2e-4
    at most)."""
    z = {
        "step": np.where(X > 100.0, 0.2, 0.0),
        "pothole": np.where((X > 100.0) & (X < 101.0), -0.3, 0.0),
        "bump": np.where((X > 100.0) & (X < 102.0), 0.15 * (1 - np.cos(np.pi * (X - 100.0))), 0.0),
    }[road]
    spec = RunSpec(controller="passive", cargo=cargo, road=_write(tmp_path / f"{road}.csv", z), duration=10.0)
    energy = simulate(spec, progress=False).summary["energy"]
    assert abs(energy["balance_residual"]) < 1e-3 and energy["ledger_holds"]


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


def test_a_kerb_the_complex_model_once_refused_now_runs_from_the_command_line(cli, tmp_path):
    """A 20 cm kerb, empty: exit 2 before the nearest-point contact (its point contact's jump beyond 2.5 cm); now the
    run writes its summary, its ledger closed, as the constant-speed run does."""
    road = _write(tmp_path / "kerb.csv", np.where(X > 100.0, 0.2, 0.0))
    args = ["--controller", "passive", "--cargo", "0", "--road", road, "--duration", "10"]
    for mode in ("nonlinear", "limited"):
        result = cli("simulate", *args, "--mode", mode, "--out", str(tmp_path / mode))
        assert result.returncode == 0, result.stderr
    summary = json.loads((tmp_path / "nonlinear" / "summary.json").read_text())
    assert abs(summary["energy"]["balance_residual"]) < 1e-3 and summary["energy"]["ledger_holds"]


def test_a_profile_taken_as_it_is_is_driven_over_its_cliffs():
    """The pothole's vertical walls taken as they are (no envelope; refused before the nearest-point contact): the
    tire's nearest point is each rim in turn, the hub passes over the hole as a ring would (measured: residual
    -5.7e-5, the tires' slip 1.2 kJ, 19.9 m/s at the end)."""
    road = Road("pothole", POTHOLE, enveloped=True)
    summary = simulate(RunSpec(controller="passive", cargo=9000.0, road=road, duration=10.0)).summary
    energy = summary["energy"]
    assert abs(energy["balance_residual"]) < 1e-3 and energy["ledger_holds"]
    assert energy["slip_f"] + energy["slip_r"] < 2000.0


def test_iso_f_is_driven_until_the_empty_truck_turns_over():
    """ISO F (refused in the complex model before the nearest-point contact): the empty passive truck turns over
    (the validity envelope's pitch bound; at t = 8.2 s on this 20 s road), which the constant-speed modes' truck
    does not."""
    with pytest.raises(SimulationDiverged, match=r"turned over at t = 8\.2\d+ s"):
        simulate(RunSpec(controller="passive", cargo=0.0, road="iso-F", duration=20.0))
    prepare(RunSpec(controller="passive", cargo=0.0, road="iso-F", duration=20.0, mode="limited"))
