import numpy as np
import pytest

from mjsusp.design.linear import half_car
from mjsusp.laws.designs import load_design, shipped_design_names
from mjsusp.model.vehicle import HORSEPOWER, Vehicle

EXPECTED = {
    "passive",
    "ride_quality_quarter",
    "road_holding_quarter",
    "heavily_road_holding_quarter",
    "ride_quality_half",
    "ride_quality_pitch_half",
    "road_holding_half",
    "heavily_road_holding_half",
}
#: the thesis's designs levelled for the truck as it drives (tests/test_levelled.py)
LEVELLED = {f"{name}_levelled" for name in EXPECTED - {"passive"}}
#: the semi-active design (tests/test_skyhook.py)
SEMI_ACTIVE = {"skyhook"}
#: the road-preview designs and their wheelbase-only twins (tests/test_preview.py)
PREVIEW = {
    f"{weights}_half{levelled}_{kind}"
    for weights in ("ride_quality", "road_holding")
    for levelled in ("", "_levelled")
    for kind in ("preview", "wheelbase")
}


#: the model-predictive designs (tests/test_mpc.py)
MPC = {
    f"{weights}_half_{kind}"
    for weights in ("ride_quality", "road_holding")
    for kind in ("mpc", "levelled_mpc", "preview_mpc")
}


def test_shipped_designs_are_the_fixed_names():
    assert set(shipped_design_names()) == EXPECTED | LEVELLED | SEMI_ACTIVE | PREVIEW | MPC


@pytest.mark.parametrize("name", sorted(EXPECTED - {"passive"}))
def test_shipped_design_contents(name):
    design = load_design(name)
    weights, approach = name.rsplit("_", 1)
    assert (design.approach, design.weights.name) == (approach, weights)
    assert design.design_cargo == 18000.0 and design.variant == "physical"
    assert design.force_limit == 70000.0
    assert design.power_limits == pytest.approx((40 * HORSEPOWER, 75 * HORSEPOWER), rel=1e-6)


@pytest.mark.parametrize("name", sorted(EXPECTED))
def test_every_shipped_design_stabilizes_the_truck_at_every_cargo(name):
    """Gains designed for 18 t, applied to the physical half car at every cargo 0…18 000 kg."""
    design = load_design(name)
    vehicle = Vehicle()
    for cargo in np.arange(0.0, 18000.1, 500.0):
        truck = vehicle.loaded(cargo)
        model = half_car(truck)
        closed = model.A - model.B @ design.feedback_gain(truck)
        worst = np.linalg.eigvals(closed).real.max()
        assert worst < -0.1, f"{name} at {cargo:g} kg: closed-loop eigenvalue with real part {worst:.3g}"


def test_quarter_design_gain_follows_the_actual_cargo():
    design = load_design("ride_quality_quarter")
    empty, full = Vehicle().loaded(0), Vehicle().loaded(18000)
    gains = design.gains()
    assert design.feedback_gain(empty)[0, 1] == pytest.approx(empty.cg_to_front * gains.front[1])
    assert design.feedback_gain(full)[0, 1] == pytest.approx(full.cg_to_front * gains.front[1])
    np.testing.assert_array_equal(design.feedback_gain(empty)[:, 5], design.feedback_gain(full)[:, 5])


def test_passive_has_no_gain():
    assert not load_design("passive").feedback_gain(Vehicle().loaded(0)).any()


def test_user_design_file(tmp_path):
    path = tmp_path / "mine.toml"
    path.write_text(
        'approach = "half"\ndesign_cargo = 9000\n[weights]\naccelerations = [1.0, 5.0]\n'
        "states = [1, 1, 1, 1, 1, 1, 1, 1]\n[force_limit]\nenabled = false\n[power_limit]\nfront = 1000.0\n"
    )
    design = load_design(path)
    assert design.name == "mine" and design.force_limit is None
    assert design.power_limits[0] == 1000.0 and design.weights.accelerations == (1.0, 5.0)
    assert design.gains().front.shape == (8,)


@pytest.mark.parametrize(
    "text, named",
    [
        ('approach = "full"\n', "approach"),
        ('approach = "half"\nweights = "comfort"\n', "comfort"),
        ('approach = "quarter"\nweights = "ride_quality_pitch"\n', "half car only"),
        ('approach = "half"\nweights = "ride_quality"\ncolour = 1\n', "colour"),
        ('approach = "half"\nweights = "ride_quality"\n[force_limit]\nmax = -5\n', "max"),
        ('approach = "half"\nweights = "ride_quality"\nvariant = "printed"\n', "variant"),
        ('approach = "half"\nweights = "ride_quality"\ndesign_cargo = -1\n', "design_cargo"),
        ('approach = "half"\n[weights]\naccelerations = [1.0]\nstates = [1, 1, 1, 1]\n', "half car has 2"),
        ('approach = "half"\nweights = "ride_quality"\n[power_limit]\nenabled = "yes"\n', "enabled"),
    ],
)
def test_invalid_design_file_names_the_problem(tmp_path, text, named):
    path = tmp_path / "bad.toml"
    path.write_text(text)
    with pytest.raises(ValueError, match=named):
        load_design(path)


def test_unknown_design_name():
    with pytest.raises(ValueError, match="unknown controller 'comfy'"):
        load_design("comfy")
    with pytest.raises(ValueError, match="not found"):
        load_design("missing.toml")
