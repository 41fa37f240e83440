"""The semi-active skyhook design (mjsusp/laws/skyhook.py, controllers/skyhook.toml): a damper that only
dissipates."""

from __future__ import annotations

import dataclasses
import json
import math
import tomllib
from pathlib import Path

import numpy as np
import pytest
from conftest import simulate_row

from mjsusp.core.errors import InputError
from mjsusp.laws.controller import check_timestep, fixed_damping, semi_active_law
from mjsusp.laws.designs import design_from_dict, load_design
from mjsusp.laws.skyhook import DAMPING_COLUMNS, SkyhookParameters, centred, damping
from mjsusp.model import driving
from mjsusp.model.vehicle import Vehicle
from mjsusp.rollout import RunSpec, prepare, simulate, simulate_many
from mjsusp.sim import constant_kernel
from mjsusp.sim.constant_kernel import Laws
from mjsusp.sim.engine import run_recorded
from mjsusp.sim.recorders import DRIVING_TRACE_COLUMNS, TRACE_COLUMNS, trace_column_names
from mjsusp.study import pareto

SKYHOOK = load_design("skyhook")
MODES = ("linear", "limited", "nonlinear")


def _spec(mode: str, controller="skyhook", duration: float = 3.0, **kw) -> RunSpec:
    kw = {"cargo": 9000.0, "road": "iso-C", "speed": 20.0, "seed": 1} | kw
    return RunSpec(controller=controller, duration=duration, mode=mode, log_rate=1000.0, **kw)


class _Forces:
    """The damper forces MuJoCo applied at every step (the ledger's), and each chunk's coefficients."""

    def __init__(self) -> None:
        self.forces: list[np.ndarray] = []

    def record(self, run, chunk) -> None:
        first = 0 if chunk.start == 0 else 1
        if run.driving:
            force = np.column_stack([chunk.sensordata[:, driving.INDEX[f"damper_force_{s}"]] for s in "fr"])
        else:
            force = np.column_stack([chunk.columns[f"damper_force_{s}"] for s in "fr"])
        self.forces.append(force[first:])


@pytest.fixture(scope="module", params=MODES)
def run_1khz(request):
    """A skyhook run at 1 kHz (a trace row every physics step) and the damper forces MuJoCo applied."""
    spec = _spec(request.param)
    result = simulate(spec, progress=False)
    forces = _Forces()
    run_recorded(prepare(spec), [forces], False)
    return result, np.vstack(forces.forces)


def test_device_power_is_never_positive_and_its_coefficient_stays_in_range(run_1khz):
    """At every row of the 1 kHz trace: c within [b_min, b_max]; the damper's force, −c·v̂ with v̂ the centred
    suspension velocity (1.5·v_k − 0.5·v_(k−1)) at which the ledger's mid-step velocity is taken, is the force MuJoCo
    applied bit for bit, and its power at that velocity is ≤ 0."""
    result, applied = run_1khz
    assert result.spec.dt * result.spec.log_rate == pytest.approx(1.0)
    assert result.columns[-2:] == DAMPING_COLUMNS and len(result.trace) == result.spec.nstep + 1
    for side, suffix in enumerate("fr"):
        c, v = result.column(f"damping_{suffix}"), result.column(f"susp_vel_{suffix}")
        low, high = SKYHOOK.skyhook.b_min[side], SKYHOOK.skyhook.b_max[side]
        assert np.all((c >= low) & (c <= high))
        assert np.any(c == low) and np.any(c == high) and np.any((c > low) & (c < high))  # it does vary
        before = np.concatenate([[v[0]], v[:-1]])  # the run starts at rest: no earlier velocity than the first
        velocity = 1.5 * v - 0.5 * before
        force = -(c * velocity)
        np.testing.assert_array_equal(force, applied[:, side])
        assert np.all(force * velocity <= 0.0)
        np.testing.assert_array_equal(result.column(f"damper_power_{suffix}"), c * v**2)


def test_the_ledger_counts_what_the_device_dissipates(run_1khz):
    """The ledger's damper energy is Σ −F_k·v_mid·dt of the applied force; where the velocity crosses zero within a
    step v_mid and v̂ may differ in sign, and the ledger's step work comes out positive by a sliver (docs/design.md,
    section 10.14): below a millionth of what the device dissipates."""
    result, applied = run_1khz
    dt, energy = result.spec.dt, result.summary["energy"]
    for side, suffix in enumerate("fr"):
        v = result.column(f"susp_vel_{suffix}")
        work = applied[:-1, side] * 0.5 * (v[:-1] + v[1:]) * dt
        assert energy[f"damper_{suffix}"] == pytest.approx(-work.sum(), rel=1e-9)
        assert work[work > 0].sum() < 1e-6 * energy[f"damper_{suffix}"]


def test_no_actuator_force_and_nothing_drawn(run_1khz):
    result, _ = run_1khz
    summary, energy = result.summary, result.summary["energy"]
    for suffix in "fr":
        assert not result.column(f"act_force_{suffix}").any() and not result.column(f"act_power_{suffix}").any()
        assert energy[f"actuator_positive_{suffix}"] == 0.0 and energy[f"actuator_{suffix}"] == 0.0
    assert energy["actuator_drawn"] == 0.0 and energy["actuator_regenerated"] == 0.0
    eta = Vehicle().actuator.regenerating_efficiency
    assert energy["damper_recoverable"] == pytest.approx(eta * (energy["damper_f"] + energy["damper_r"]))
    assert summary["approach"] == "skyhook" and summary["weights"] is None and summary["design_cargo"] is None
    assert summary["limits"] == {"force": None, "power": None} and not np.any(summary["gain"])
    law = summary["law"]
    assert law["semi_active"] == {
        "rule": "skyhook",
        "c_sky": [50000.0, 109000.0],
        "b_min": [3000.0, 6540.0],
        "b_max": [30000.0, 65400.0],
    }
    assert law["design_cargo"] is None and law["cargo_used"] is None and not law["integral"]
    assert abs(energy["balance_residual"]) < 0.02


def test_skyhook_is_more_comfortable_than_passive_on_iso_c():
    """The shipped skyhook against passive, ISO C at 20 m/s, 9 t, the complex model: measured 0.81 of passive's Wk
    RMS at the cab over these 6 s (0.77 over 30 s, controllers/skyhook.toml)."""
    specs = [
        RunSpec(controller=c, cargo=9000.0, road="iso-C", speed=20.0, duration=6.0) for c in ("passive", "skyhook")
    ]
    passive, skyhook = simulate_many(specs, nthread=2, progress=False)
    assert skyhook.summary["comfort"] < 0.85 * passive.summary["comfort"]
    assert skyhook.summary["energy"]["actuator_drawn"] == passive.summary["energy"]["actuator_drawn"] == 0.0


def _without_versions(summary: dict) -> dict:
    return {k: v for k, v in summary.items() if k != "versions"}


def test_batched_complex_model_runs_are_bit_identical_to_single_ones():
    """A skyhook run batched with others (simulate_many, nonlinear) gives what it gives alone, bit for bit, and so do
    the others beside it (whose records the batch makes wide for the skyhook runs' coefficients)."""
    specs = [_spec("nonlinear", c, 2.0) for c in ("skyhook", "passive", "ride_quality_half")]
    specs.append(_spec("nonlinear", "skyhook", 2.0, cargo=0.0, road="rough"))
    for spec, batched in zip(specs, simulate_many(specs, nthread=2, progress=False)):
        alone = simulate(spec, progress=False)
        assert batched.columns == alone.columns == trace_column_names(prepare(spec))
        np.testing.assert_array_equal(batched.trace, alone.trace)
        assert _without_versions(batched.summary) == _without_versions(alone.summary)


@pytest.mark.parametrize("mode", ["linear", "limited"])
def test_batched_constant_speed_runs_are_bit_identical_to_single_ones(mode):
    """One compiled command serves a truck alone and a batch (mjsusp.sim.constant_kernel): skyhook, passive and LQR
    runs at different cargos give batched exactly what they give alone."""
    specs = [_spec(mode, c, 2.0) for c in ("skyhook", "passive", "ride_quality_half")]
    specs += [_spec(mode, "skyhook", 2.0, cargo=0.0), _spec(mode, "road_holding_quarter", 2.0, cargo=18000.0)]
    for spec, batched in zip(specs, simulate_many(specs, nthread=2, progress=False)):
        alone = simulate(spec, progress=False)
        assert batched.columns == alone.columns == trace_column_names(prepare(spec))
        assert batched.trace.tobytes() == alone.trace.tobytes()
        assert _without_versions(batched.summary) == _without_versions(alone.summary)


def test_trace_columns_of_a_semi_active_run():
    assert trace_column_names(prepare(_spec("linear", duration=0.1))) == TRACE_COLUMNS + DAMPING_COLUMNS
    assert trace_column_names(prepare(_spec("nonlinear", duration=0.1))) == DRIVING_TRACE_COLUMNS + DAMPING_COLUMNS
    assert trace_column_names(prepare(_spec("linear", "passive", 0.1))) == TRACE_COLUMNS
    assert trace_column_names(prepare(_spec("nonlinear", "passive", 0.1))) == DRIVING_TRACE_COLUMNS


# ------------------------------------------------------------------------------------------------- the rule


def test_the_rule_gives_the_skyhook_force_where_it_can():
    sky, low, high = 50000.0, 3000.0, 30000.0
    assert damping(sky, low, high, 0.1, 0.5) == sky * 0.1 / 0.5  # within the range: the skyhook force itself
    assert damping(sky, low, high, -0.1, -0.5) == sky * 0.1 / 0.5
    assert damping(sky, low, high, 0.1, 0.05) == high  # more than the damper can give
    assert damping(sky, low, high, 0.001, 0.5) == low
    assert damping(sky, low, high, 0.1, -0.5) == low  # the skyhook force would push along the motion
    assert damping(sky, low, high, 0.1, 0.0) == low and damping(sky, low, high, 0.0, 0.3) == low
    assert damping(sky, low, high, 0.1, 1e-300) == high  # c_sky·ż_b/v overflows: the damper's most
    assert damping(sky, low, high, math.nan, 0.2) == low and damping(sky, low, high, 0.2, math.nan) == low
    assert centred(2.0, 1.0) == 2.5


def test_the_compiled_command_sets_each_trucks_dampers_by_the_rule_on_floats():
    runs = [prepare(_spec("linear", duration=0.1, cargo=m)) for m in (0.0, 18000.0)]
    runs.append(prepare(_spec("linear", duration=0.1, controller="ride_quality_half")))
    laws = [run.law for run in runs]
    assert laws[0].semi_active.lever[0] != laws[1].semi_active.lever[0]  # the lever arms of each truck as loaded
    generator = np.random.default_rng(1)
    now, before = (generator.normal(size=(3, runs[0].truck_model.model.nsensordata)) for _ in range(2))
    now[0, laws[0].semi_active.suspension[0]] = 0.0  # v̂ = 0 at the front of the first: b_min
    before[0, laws[0].semi_active.suspension[0]] = 0.0
    models = [run.truck_model for run in runs]
    arguments = Laws(laws, [[], [], []], models, runs[0].spec.speed, runs[0].spec.dt).arguments()
    ctrl, coefficients = np.zeros((3, runs[0].truck_model.model.nu)), np.zeros((3, 2))
    constant_kernel.command(0, now, before, *arguments, ctrl, coefficients)
    for i, law in enumerate(laws):
        linear = law.K @ now[i] + law.K_previous @ before[i] + law.offset_at(0)
        semi = law.semi_active
        if semi is None:  # an LQR design's ctrl is the law's product (to the summation's rounding)
            np.testing.assert_allclose(ctrl[i], linear, rtol=1e-12, atol=1e-9)
            truck = runs[i].truck_model.truck  # its dampers keep the vehicle's coefficients
            assert coefficients[i].tolist() == [truck.front.suspension_damping, truck.rear.suspension_damping]
            continue
        heave, pitch = (centred(float(now[i, c]), float(before[i, c])) for c in (semi.heave, semi.pitch))
        for side in range(2):
            v = centred(float(now[i, semi.suspension[side]]), float(before[i, semi.suspension[side]]))
            c = damping(float(semi.sky[side]), float(semi.low[side]), float(semi.high[side]),
                        heave + float(semi.lever[side]) * pitch, v)  # fmt: skip
            assert coefficients[i, side] == c and ctrl[i, semi.dampers[side]] == -(c * v)
        others = np.delete(np.arange(ctrl.shape[1]), semi.dampers)
        np.testing.assert_allclose(ctrl[i, others], linear[others], rtol=1e-12, atol=1e-9)
    assert coefficients[0, 0] == laws[0].semi_active.low[0]


def test_the_law_and_its_timestep_check():
    run = prepare(_spec("linear", duration=0.1))
    law, tm = run.law, run.truck_model
    assert law.semi_active.parameters == SKYHOOK.skyhook and not law.gain.any() and law.power_limits is None
    assert law.semi_active.lever.tolist() == [tm.truck.cg_to_front, -tm.truck.cg_to_rear]
    with pytest.raises(ValueError, match="not a semi-active design"):
        semi_active_law(tm, load_design("passive"))
    held = fixed_damping(law, (20000.0, 40000.0))
    assert held.semi_active is None
    column = law.semi_active.suspension[0]
    assert held.K[tm.damper_front, column] == -30000.0 and held.K_previous[tm.damper_front, column] == 10000.0
    with pytest.raises(ValueError, match="needs a semi-active law"):
        fixed_damping(held, (1.0, 1.0))
    stiff = dataclasses.replace(SKYHOOK, skyhook=SkyhookParameters((5e4, 1e5), (3000.0, 6540.0), (1e8, 1e8)))
    with pytest.raises(InputError, match="dt 0.001 s is too large for skyhook"):
        simulate(dataclasses.replace(_spec("linear", duration=0.1), controller=stiff))
    check_timestep(SKYHOOK, tm, law, 0.001)  # the shipped range is fine


# ------------------------------------------------------------------------------------------- the design file


def test_the_shipped_design():
    assert SKYHOOK.approach == "skyhook" and not SKYHOOK.feedback and SKYHOOK.weights is None
    assert SKYHOOK.force_limit is None and SKYHOOK.power_limits is None
    assert SKYHOOK.skyhook.as_dict()["b_max"] == [30000.0, 65400.0]
    truck = Vehicle().loaded(9000.0)
    assert SKYHOOK.gains() is None and SKYHOOK.gain_schedule() is None and not SKYHOOK.feedback_gain(truck).any()
    assert not SKYHOOK.integral_gain().any() and not SKYHOOK.law_gains(truck)[0].any()
    for mode in MODES:
        SKYHOOK.check_mode(mode)
    assert load_design("ride_quality_half").feedback and not load_design("passive").feedback


GOOD = 'approach = "skyhook"\n[skyhook]\nc_sky = [5e4, 1e5]\nb_min = [3000.0, 6540.0]\nb_max = [30000.0, 65400.0]\n'


@pytest.mark.parametrize(
    "text, named",
    [
        (
            GOOD.replace("b_min = [3000.0, 6540.0]", "b_min = [3000.0, 70000.0]"),
            r"skyhook.b_min\[1\] = 70000 is above skyhook.b_max\[1\] = 65400",
        ),
        (GOOD.replace("c_sky = [5e4, 1e5]", "c_sky = [-5e4, 1e5]"), r"skyhook.c_sky\[0\] = -50000 is outside"),
        (
            GOOD.replace("b_max = [30000.0, 65400.0]", "b_max = [nan, 65400.0]"),
            r"skyhook.b_max\[0\] must be a finite number of N s/m, got nan",
        ),
        (GOOD.replace("b_max = [30000.0, 65400.0]", "b_max = [inf, 65400.0]"), r"skyhook.b_max\[0\] .* got inf"),
        (GOOD.replace("b_max = [30000.0, 65400.0]\n", ""), "skyhook.b_max is missing"),
        (GOOD.replace("b_min = [3000.0, 6540.0]", "b_min = 3000.0"), "skyhook.b_min must be .* got 3000.0"),
        (GOOD.replace("b_min = [3000.0, 6540.0]", "b_min = [3000.0]"), r"skyhook.b_min must be .* got \[3000.0\]"),
        (GOOD.replace("b_min = [3000.0, 6540.0]", 'b_min = ["soft", 6540.0]'), "skyhook.b_min.0. .* got 'soft'"),
        (GOOD.replace("b_min = [3000.0, 6540.0]", "b_min = [true, 6540.0]"), r"skyhook.b_min\[0\] .* got True"),
        (
            GOOD.replace("[3000.0, 6540.0]", "[0.0, 0.0]").replace("[30000.0, 65400.0]", "[0.0, 1.0]"),
            r"b_max\[0\] must be above 0",
        ),
        (GOOD.replace("b_max = [30000.0, 65400.0]", "b_max = [3e8, 65400.0]"), r"skyhook.b_max\[0\] = 3e\+08"),
        (GOOD + "c_ground = [1.0, 1.0]\n", "unknown key skyhook.c_ground"),
        ('approach = "skyhook"\n', r"needs a \[skyhook\] table"),
        ('approach = "skyhook"\nskyhook = 5\n', r"needs a \[skyhook\] table"),
        ('weights = "ride_quality"\n' + GOOD, "weights does not apply to a skyhook design"),
        ("design_cargo = 9000.0\n" + GOOD, "design_cargo does not apply"),
        (GOOD + "[power_limit]\nfront = 1000.0\n", "power_limit does not apply"),
        (GOOD.replace("skyhook", "half", 1) + 'weights = "ride_quality"\n', "needs approach = .skyhook., got 'half'"),
    ],
)
def test_a_bad_design_file_is_refused_in_one_line_naming_file_key_and_value(tmp_path, text, named):
    path = tmp_path / "mine.toml"
    path.write_text(text)
    with pytest.raises(InputError, match=named) as raised:
        load_design(path)
    message = str(raised.value)
    assert message.startswith(str(path)) and len(message.splitlines()) == 1


def test_a_bad_design_file_gives_exit_2_and_one_line_on_the_command_line(cli, tmp_path):
    path = tmp_path / "mine.toml"
    path.write_text(GOOD.replace("b_min = [3000.0, 6540.0]", "b_min = [40000.0, 6540.0]"))
    result = cli("simulate", "--controller", str(path), "--cargo", "0", "--road", "flat", "--duration", "0.1",
                 "--out", str(tmp_path / "run"))  # fmt: skip
    assert result.returncode == 2 and len(result.stderr.strip().splitlines()) == 1
    assert "skyhook.b_min[0] = 40000" in result.stderr and str(path) in result.stderr


def test_the_lqr_paths_refuse_or_skip_skyhook(cli):
    from mjsusp.design.lqr import design_gains
    from mjsusp.sim.linearise import driving_step

    with pytest.raises(InputError, match="skyhook"):
        design_gains("skyhook", "ride_quality", 0.0)
    with pytest.raises(InputError, match="semi-active"):
        driving_step(Vehicle().loaded(0.0), "skyhook")
    result = cli("gains", "--approach", "skyhook", "--weights", "ride_quality", "--cargo", "0")
    assert result.returncode == 2 and "invalid choice: 'skyhook'" in result.stderr
    candidate = pareto.Candidate(tomllib.loads(GOOD), "mine", "skyhook", "search", 0.0, (0.7,))
    assert pareto.screen(candidate, Vehicle()) == ""


def test_designs_lists_skyhook(cli):
    designs = json.loads(cli("designs", "--json").stdout)
    assert "skyhook" in designs["skyhook"].lower() and "kg" not in designs["skyhook"]


def test_a_semi_active_design_from_data_equals_its_file(tmp_path):
    """A design built from a file's data (``design_from_dict``) is the design ``load_design`` reads from that file
    on disk: a file of one's own, and the shipped controllers/skyhook.toml, read here as plain TOML."""
    path = tmp_path / "mine.toml"
    path.write_text(GOOD)
    from_data = design_from_dict(tomllib.loads(GOOD), "mine")
    assert load_design(path) == from_data
    assert from_data.skyhook == SkyhookParameters((5e4, 1e5), (3000.0, 6540.0), (3e4, 65400.0))
    shipped = Path(__file__).parents[1] / "controllers" / "skyhook.toml"
    from_file = design_from_dict(tomllib.loads(shipped.read_text()), "skyhook")
    assert load_design("skyhook") == load_design(shipped) == from_file
    assert SKYHOOK.skyhook == SkyhookParameters((50000.0, 109000.0), (3000.0, 6540.0), (30000.0, 65400.0))
    assert load_design(path) != SKYHOOK  # the file read is the one named


# ------------------------------------------------------------------------------------------------- the search


def test_the_skyhook_grid_goes_outward_from_the_shipped_design():
    points = pareto.skyhook_points(pareto.SKYHOOK_DESIGNS)
    assert points[:3] == pareto.skyhook_points(3) and len(set(points)) == pareto.SKYHOOK_DESIGNS
    shipped = pareto.skyhook_point(SKYHOOK.skyhook.c_sky)
    assert shipped == pytest.approx(math.log10(5.0))
    assert all(pareto.SKYHOOK_BOX[0] <= p <= pareto.SKYHOOK_BOX[1] for p in points)
    spaced = [shipped] + points
    assert min(abs(a - b) for i, a in enumerate(spaced) for b in spaced[:i]) >= pareto.SKYHOOK_SPACING
    distances = [abs(p - shipped) for p in points]
    assert distances[0] <= distances[-1]
    assert pareto.skyhook_damping(shipped) == pytest.approx(list(SKYHOOK.skyhook.c_sky))
    assert pareto.outward([(0.0,)], [-1.0], [1.0], 3, 0.2) == pareto.outward([(0.0,)], [-1.0], [1.0], 4, 0.2)[:3]


SKY = pareto.Settings(duration=2.0, cargos=(0.0,), roads=("iso-C",), designs=3, families=("skyhook",))


@pytest.fixture(scope="module")
def sky_search(tmp_path_factory):
    out = tmp_path_factory.mktemp("pareto_skyhook")
    return out, pareto.run(out, SKY, progress=False)


def test_the_search_evaluates_skyhook_and_marks_it_on_the_figure(sky_search, monkeypatch):
    out, rows = sky_search
    table = pareto.read_csv(out / "pareto.csv")
    assert [(r["design"], r["approach"], r["source"]) for r in table] == [
        ("passive", "passive", "passive"),
        ("skyhook", "skyhook", "shipped"),
        ("skyhook_000", "skyhook", "search"),
        ("skyhook_001", "skyhook", "search"),
        ("skyhook_002", "skyhook", "search"),
    ]
    sky = [r for r in table if r["approach"] == "skyhook"]
    assert all(r["energy_drawn"] == 0.0 and math.isfinite(r["log10_sky"]) for r in sky)
    assert [r["log10_sky"] for r in sky[1:]] == pareto.skyhook_points(3)
    assert all(math.isnan(r["log10_body"]) for r in sky)
    passive = table[0]
    assert min(r["comfort"] for r in sky) < passive["comfort"]
    assert any(r["on_front"] for r in sky) and not passive["on_front"]  # as comfortable, for no energy
    assert [r["on_front"] for r in table] == pareto.front(
        [(r["comfort"], r["energy_drawn"], r["feasible"]) for r in table]
    )
    figures = []
    monkeypatch.setattr("matplotlib.figure.Figure.savefig", lambda self, *a, **k: figures.append(self))
    pareto.write_figure(rows, out / "again.png")
    (figure,) = figures
    triangles = [line for ax in figure.axes for line in ax.get_lines() if line.get_marker() == "^"]
    assert len(triangles) == len(sky)
    assert {line.get_markeredgecolor() for line in triangles} == {pareto.SKYHOOK_COLOUR}
    assert max(line.get_markersize() for line in triangles) > min(line.get_markersize() for line in triangles)
    labels = [text.get_text() for legend in figure.legends for text in legend.get_texts()]
    assert "skyhook (shipped)" in labels and "passive" in labels and "thesis's designs" in labels
    assert (out / "pareto.png").stat().st_size > 10_000


def test_a_skyhook_front_design_file_reproduces_its_row_through_the_cli(sky_search, cli, tmp_path):
    out, _ = sky_search
    table = pareto.read_csv(out / "pareto.csv")
    row = next(r for r in table if r["on_front"] and r["source"] == "search")
    path = out / "designs" / f"{row['design']}.toml"
    candidate = next(c for c in pareto.candidates(SKY) if c.name == row["design"])
    assert load_design(path) == candidate.design() == design_from_dict(tomllib.loads(path.read_text()), row["design"])
    assert "s = log10(c_sky/b)" in path.read_text()
    summary = simulate_row(cli, path, row, tmp_path / "run")
    assert summary["comfort"] == pytest.approx(row["comfort"], rel=1e-9)
    assert summary["energy"]["actuator_drawn"] == row["energy_drawn"] == 0.0


def test_a_semi_active_design_is_keyed_by_its_rule():
    """A sweep keys a skyhook design by its rule (a search's designs do not share their stored runs); the other
    designs key as before semi-active designs existed."""
    from mjsusp.study.sweep import configuration, run_key

    base = RunSpec(controller=SKYHOOK, cargo=0.0, road="iso-C", duration=2.0)
    softer = SkyhookParameters((2e4, 4e4), SKYHOOK.skyhook.b_min, SKYHOOK.skyhook.b_max)
    other = dataclasses.replace(base, controller=dataclasses.replace(SKYHOOK, skyhook=softer))
    assert run_key(base) != run_key(other)
    assert configuration(base)["controller"]["skyhook"]["c_sky"] == (5e4, 109000.0)
    assert "skyhook" not in configuration(RunSpec())["controller"]
