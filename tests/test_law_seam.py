"""The seam for control laws (mjsusp/laws/family.py): a law family written entirely in this file, a bang-bang law on
the body's heave velocity with a state of its own, runs in all three modes, alone and in a batch, and the engine
applies exactly what it commands; the shipped families sit in the registry once each."""

from __future__ import annotations

import dataclasses
import pickle

import numpy as np
import pytest
from numba import cfunc, njit

from mjsusp.core.errors import InputError
from mjsusp.laws import passive, registry
from mjsusp.laws.design_file import ControllerDesign, number
from mjsusp.laws.designs import load_design
from mjsusp.laws.family import LAW_ENTRY, LAW_STEP, LawArrays, LawFamily, centred, passive_damper, views
from mjsusp.rollout import RunSpec, simulate, simulate_many

MODES = ("linear", "limited", "nonlinear")

# -------------------------------------------------------------------------------------- the family, defined here

#: params: the force (N), the sensordata column of ż_cg, then the passive dampers' (mjsusp.laws.passive's layout)
FORCE, HEAVE_VELOCITY, DAMPERS = 0, 1, 2
#: state: the body's last heave direction (+1, −1; 0 before the first step) and the number of switches
DIRECTION, SWITCHES = 0, 1


@njit(LAW_STEP, cache=True, nogil=True)
def bang_bang_step(step, dt, sensors, before, road, params, state, out):
    """−F·sign(ż_cg) on both actuators (the body's centred heave velocity), counting the switches."""
    column = int(params[HEAVE_VELOCITY])
    velocity = centred(sensors[column], before[column])
    direction = 1.0 if velocity >= 0.0 else -1.0
    if state[DIRECTION] != 0.0 and direction != state[DIRECTION]:
        state[SWITCHES] += 1.0
    state[DIRECTION] = direction
    out[0] = -params[FORCE] * direction
    out[1] = -params[FORCE] * direction
    for side in range(2):
        base = DAMPERS + passive.DAMPER_STRIDE * side
        v = int(params[base + passive.VELOCITY_F])
        out[2 + side] = passive_damper(params[base + passive.K_NOW_F], params[base + passive.K_BEFORE_F], sensors[v],
                                       before[v])  # fmt: skip
        out[4 + side] = params[base + passive.DAMPING_F]


@cfunc(LAW_ENTRY, cache=True)
def bang_bang_entry(step, dt, sensors, before, road, sizes, params, state, out):
    bang_bang_step(step, dt, *views(sensors, before, road, sizes, params, state, out))


def bang_bang_parse(data: dict, name: str, source: str) -> ControllerDesign:
    table = data.get("bang_bang")
    if not isinstance(table, dict) or set(table) != {"force"}:
        raise InputError(f"{source}: a bang_bang design needs a [bang_bang] table with force (N)")
    force = number(table, "force", f"{source}: bang_bang", 1.0)
    return ControllerDesign(name=name, approach="bang_bang", power_limits=None, parameters=force)


def bang_bang_arrays(law, truck_model, dt: float) -> LawArrays:
    head = [law.parameters, float(truck_model.sensors["heave_vel"].start)]
    return LawArrays(np.concatenate([head, passive.damper_params(law, truck_model)]), np.zeros(2))


def bang_bang_summary(arrays: LawArrays, state: np.ndarray, dt: float) -> dict:
    return {"switches": int(state[SWITCHES])}


BANG_BANG = registry.register(
    LawFamily(
        name="bang_bang",
        approaches=("bang_bang",),
        step=bang_bang_step,
        entry=bang_bang_entry,
        arrays=bang_bang_arrays,
        parse=bang_bang_parse,
        keys=("bang_bang",),
        end_summary=bang_bang_summary,
    )
)

# -------------------------------------------------------------------------------------- what it must do


@pytest.fixture(scope="module")
def design_file(tmp_path_factory):
    path = tmp_path_factory.mktemp("law") / "bang_bang.toml"
    path.write_text('approach = "bang_bang"\n\n[bang_bang]\nforce = 3000.0\n', encoding="utf-8")
    return str(path)


def _spec(design_file: str, mode: str, **changes) -> RunSpec:
    fields = dict(controller=design_file, cargo=9000.0, road="iso-C", duration=2.0, mode=mode, seed=5, log_rate=1000.0)
    return RunSpec(**{**fields, **changes})


@pytest.mark.parametrize("mode", MODES)
def test_a_family_defined_in_a_test_file_runs_through_the_seam(design_file, mode):
    """The engine applies the law's command at every step: each actuator's force is ±3 kN against the body's heave
    velocity (the trace's every physics step), and the ledger books it as actuator work."""
    result = simulate(_spec(design_file, mode))
    front, rear = result.column("act_force_f"), result.column("act_force_r")
    assert set(np.unique(front)) == {-3000.0, 3000.0}
    np.testing.assert_array_equal(front, rear)
    heave = result.column("zdot_cg")
    moving = np.abs(heave) > 1e-3  # the trace's velocity is the step's instant's; the law's is centred likewise
    agree = np.mean(np.sign(front[moving]) == -np.sign(heave[moving]))
    assert agree > 0.97
    energy = result.summary["energy"]
    power = result.column("act_power_f")
    assert energy["actuator_f"] == pytest.approx(float(np.sum(power[:-1]) * result.spec.dt), rel=0.02, abs=20.0)
    assert abs(energy["balance_residual"]) < 1e-2
    # the law's own state, at the run's end (its family's end_summary)
    assert result.summary["law"]["switches"] == int(np.count_nonzero(np.diff(np.sign(front)))) > 5


@pytest.mark.parametrize("mode", MODES)
def test_the_family_in_a_batch_with_the_shipped_ones_gives_each_run_its_run_alone(design_file, mode):
    controllers = [design_file, "passive", "ride_quality_half", "skyhook", design_file]
    if mode == "nonlinear":
        controllers.append("ride_quality_half_levelled")
    specs = [_spec(c, mode, cargo=cargo) for c, cargo in zip(controllers, (0.0, 9000.0, 18000.0, 4000.0, 18000.0, 9e3))]
    for spec, batched in zip(specs, simulate_many(specs, nthread=2, progress=False)):
        alone = simulate(spec, progress=False)
        np.testing.assert_array_equal(batched.trace, alone.trace)
        assert batched.summary["energy"] == alone.summary["energy"]
        assert batched.summary["law"] == alone.summary["law"]


def test_the_registry_holds_each_shipped_family_once_and_refuses_a_taken_approach():
    names = [family.name for family in registry.FAMILIES]
    assert names[:3] == ["passive", "lqr", "skyhook"] and len(set(names)) == len(names)
    assert registry.family_for("half") is registry.family_for("quarter") and registry.register(BANG_BANG) is BANG_BANG
    with pytest.raises(ValueError, match="already"):
        registry.register(dataclasses.replace(BANG_BANG, name="again"))
    for name in ("passive", "ride_quality_half", "skyhook", "road_holding_quarter_levelled"):
        design = load_design(name)
        assert design.approach in registry.family_for(design.approach).approaches
    assert registry.entries()[registry.index_of(BANG_BANG)] == bang_bang_entry.address
    some = registry.entries([registry.FAMILIES[0], BANG_BANG])  # a batch's: the others' are not compiled
    assert some[0] == registry.FAMILIES[0].address != 0 and some[registry.index_of(BANG_BANG)] == BANG_BANG.address
    others = [some[i] for i, f in enumerate(registry.FAMILIES) if f not in (registry.FAMILIES[0], BANG_BANG)]
    assert len(others) >= 3 and not any(others)
    copy = pickle.loads(pickle.dumps(registry.FAMILIES[0]))  # an address is this process's alone: not carried
    assert "_compiled_entry" in vars(registry.FAMILIES[0]) and "_compiled_entry" not in vars(copy)
    assert copy.name == "passive"


def test_a_design_file_of_the_family_is_checked_by_the_family(tmp_path):
    path = tmp_path / "bad.toml"
    path.write_text('approach = "bang_bang"\n\n[bang_bang]\nforce = -1.0\n', encoding="utf-8")
    with pytest.raises(InputError, match="force must be a positive number"):
        load_design(str(path))
    path.write_text('approach = "half"\nweights = "ride_quality"\n\n[bang_bang]\nforce = 1.0\n', encoding="utf-8")
    with pytest.raises(InputError, match=r'a \[bang_bang\] table needs approach = "bang_bang"'):
        load_design(str(path))


def test_a_law_batch_carries_each_trucks_law_and_one_trucks_rows_are_its_own():
    """LawBatch stacks each truck's params and state; truck_law runs truck n's family on its sensors and the road
    given, writing that road into its row; one_truck's rows are views of the batch's."""
    from mjsusp.laws.batch import LawBatch, one_truck, truck_law
    from mjsusp.sim.prepare import prepare

    runs = [prepare(_spec(c, "linear", duration=0.1)) for c in ("passive", "ride_quality_half", "skyhook")]
    batch = LawBatch([r.law for r in runs], [r.truck_model for r in runs], runs[0].spec.dt)
    assert [f.name for f in batch.families] == ["passive", "lqr", "skyhook"] and batch.variable_damping
    assert batch.params.shape[0] == 3 and batch.params[0, : passive.NPARAMS].tolist() == list(
        passive.damper_params(runs[0].law, runs[0].truck_model)
    )
    generator = np.random.default_rng(3)
    ns = runs[0].truck_model.model.nsensordata
    now, before = generator.normal(size=ns), generator.normal(size=ns)
    laws = batch.arguments()
    out = truck_law(laws, 0, 0, 0.001, now, before, 0.01, -0.02, 0.1, 0.2, 0.0)
    assert batch.road[0, 0].tolist() == [0.01, -0.02, 0.1, 0.2] and out[0] == out[1] == 0.0
    column = int(batch.params[0, passive.VELOCITY_F])
    assert out[2] == passive_damper(batch.params[0, passive.K_NOW_F], batch.params[0, passive.K_BEFORE_F],
                                    now[column], before[column])  # fmt: skip
    lqr_out = truck_law(laws, 1, 0, 0.001, now, before, 0.0, 0.0, 0.0, 0.0, 0.0)
    law = runs[1].law  # the LQR's force is its law's product on the sensors (the road at 0: its terms alone)
    rows = [runs[1].truck_model.actuator_front, runs[1].truck_model.actuator_rear]
    expected = (
        law.K[rows] @ now
        + law.K_previous[rows] @ before
        + law.gain[:, [2, 6]] @ (2 * [law.offset_coefficients[rows[0], 2]])
    )
    np.testing.assert_allclose(lqr_out[:2], np.clip(expected, -np.inf, np.inf), rtol=1e-9)
    single = one_truck(laws, 2)
    single[3][0, 0] = 7.0  # the state row is the batch's own
    assert batch.state[2, 0] == 7.0 and single[1].tolist() == [batch.family[2]]
