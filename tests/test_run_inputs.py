"""What a script hands the run API (RunSpec, simulate, simulate_many): every bad value is one InputError naming it,
every number from Python or numpy alike is the number it is, and simulate_many holds its results and one batch."""

from __future__ import annotations

import dataclasses
import gc
import json
import tracemalloc
import weakref

import numpy as np
import pytest

from mjsusp.core.errors import InputError
from mjsusp.sim import rollout
from mjsusp.sim.spec import plain_number

RunSpec, simulate, simulate_many, prepare = rollout.RunSpec, rollout.simulate, rollout.simulate_many, rollout.prepare

QUICK = {"mode": "linear", "duration": 0.2, "road": "rough"}  # a run of 200 steps, 21 trace rows
DRIVING = {"mode": "nonlinear", "duration": 0.2, "road": "rough"}


def refused(match: str, call, *args, **kwargs) -> str:
    """Assert ``call`` raises one InputError (a ValueError) of one line matching ``match``; return its message."""
    with pytest.raises(InputError, match=match) as error:
        call(*args, **kwargs)
    message = str(error.value)
    assert "\n" not in message and type(error.value) is InputError
    return message


def same_result(a, b) -> bool:
    """Bit for bit: the trace's bytes, its columns and the summary's JSON."""
    return (
        a.trace.tobytes() == b.trace.tobytes()
        and a.columns == b.columns
        and json.dumps(a.summary, sort_keys=True) == json.dumps(b.summary, sort_keys=True)
    )


# ------------------------------------------------------------------------------------------------ RunSpec's numbers

NUMBER_FIELDS = [  # (field, its name in the message, the mode it needs)
    ("cargo", "cargo", "linear"),
    ("speed", "speed", "linear"),
    ("duration", "duration", "linear"),
    ("dt", "dt", "linear"),
    ("log_rate", "log-rate", "linear"),
    ("seed", "seed", "linear"),
    ("engine_torque", "engine-torque", "nonlinear"),
    ("engine_off_at", "engine-off-at", "nonlinear"),
]
NOT_NUMBERS = [True, False, np.True_, "1", b"1", float("nan"), float("-inf"), float("inf"), np.float64("nan"), 1j,
               [1.0], np.zeros(2), object()]  # fmt: skip


@pytest.mark.parametrize("field, named, mode", NUMBER_FIELDS)
@pytest.mark.parametrize("value", NOT_NUMBERS, ids=repr)
def test_a_number_field_that_is_no_finite_number_is_one_input_error_naming_the_field(field, named, mode, value):
    spec = RunSpec(**{**QUICK, "mode": mode, field: value})
    message = refused(rf"^{named} ", spec.check)
    assert "got" in message


def test_a_bool_cargo_is_refused_before_it_runs():
    # cargo=True once ran as 1 kg on a model cached for cargo 1 and closed its energy balance to 4.8e13 J
    refused(r"^cargo must be a finite number of kg, got True$", simulate, RunSpec(**QUICK, cargo=True))
    refused(r"cargo mass 18000.5 kg is outside 0..18000 kg", RunSpec(**QUICK, cargo=18000.5).check)
    refused(r"^seed must be a non-negative integer or None, got -1$", RunSpec(**QUICK, seed=-1).check)
    refused(r"^seed must be a non-negative integer or None, got 1.0$", RunSpec(**QUICK, seed=np.float64(1.0)).check)


@pytest.mark.parametrize(
    "value, plain",
    [(np.float64(1.5), 1.5), (np.float32(0.5), 0.5), (np.int64(2), 2), (np.uint8(7), 7), (np.array(3.25), 3.25),
     (np.array(4), 4), (2, 2), (2.5, 2.5)],
    ids=repr,
)  # fmt: skip
def test_numpy_numbers_are_the_python_numbers_they_are(value, plain):
    got = plain_number(value)
    assert got == plain and type(got) is type(plain)
    for kept in (True, np.True_, "1", None, 1j, np.zeros(2)):
        assert plain_number(kept) is kept


def test_a_spec_of_numpy_numbers_is_the_spec_of_python_numbers_and_runs_the_same():
    python = RunSpec(
        **QUICK, cargo=9000.0, speed=20, seed=3, dt=0.001, log_rate=100, initial_state=(0.01,) + (0.0,) * 7
    )
    numpy = RunSpec(
        **QUICK | {"duration": np.float64(0.2)}, cargo=np.float64(9000.0), speed=np.int64(20), seed=np.int64(3),
        dt=np.float64(0.001), log_rate=np.int32(100), initial_state=np.array([0.01] + [0.0] * 7),
    )  # fmt: skip
    assert numpy == python and hash(numpy) == hash(python)
    assert type(numpy.seed) is int and type(numpy.cargo) is float and type(numpy.initial_state) is tuple
    a, b = simulate(python), simulate(numpy)
    assert same_result(a, b)
    assert json.loads(json.dumps(b.summary))["seed"] == 3  # an np.int64 seed would not be JSON


@pytest.mark.parametrize(
    "state, problem",
    [("abcdefgh", "got str 'abcdefgh'"), (5, "got int 5"), ((0.0,) * 7, "got 7 values"),
     (np.zeros(9), "got 9 values"), ((0.0,) * 7 + (float("nan"),), "got nan at index 7"),
     ((0.0,) * 6 + (float("inf"), 0.0), "got inf at index 6"), ((True,) * 8, "got True at index 0"),
     (("0",) * 8, "got '0' at index 0"), (np.zeros((8, 1)), r"got \[0.0\] at index 0"),
     (np.zeros(8, complex), "got 0j at index 0"), ((x for x in range(8)), "got generator"),
     (np.array(0.0), "got ndarray array")],
    ids=repr,
)  # fmt: skip
def test_an_initial_state_that_is_not_8_finite_numbers_is_one_input_error_naming_it(state, problem):
    spec = RunSpec(**QUICK, initial_state=state)
    refused(
        rf"^initial_state must be None or 8 finite numbers \(the half-car state of eq 6-23\), {problem}", spec.check
    )


def test_an_initial_state_as_a_list_or_array_is_its_tuple():
    for state in ([0.0] * 8, np.zeros(8), np.zeros(8, np.float32), tuple(np.zeros(8))):
        spec = RunSpec(**QUICK, initial_state=state)
        spec.check()
        assert spec.initial_state == (0.0,) * 8 and all(type(v) is float for v in spec.initial_state)


@pytest.mark.parametrize(
    "changes, named",
    [({"controller": 5}, "controller must be a design's name, a design TOML path or a ControllerDesign, got int 5"),
     ({"controller": None}, "controller must be .* got NoneType None"),
     ({"mode": None}, "mode must be one of linear, limited, nonlinear, got None"),
     ({"mode": np.array(["linear"])}, "mode must be one of"),
     ({"road": 5}, "road must be a road's name, a CSV path or a Road, got int 5"),
     ({"vehicle": "truck.toml"}, "vehicle must be a Vehicle, got str")],
)  # fmt: skip
def test_the_other_fields_of_a_wrong_type_are_one_input_error_naming_them(changes, named):
    refused(named, prepare, RunSpec(**QUICK | changes))


# ----------------------------------------------------------------------------------------------------- simulate


@pytest.mark.parametrize(
    "value, named",
    [("passive", r"^simulate takes a RunSpec, got str 'passive'$"), (None, "got NoneType None"),
     ({"controller": "passive"}, "got dict"), (RunSpec, "got type")],
)  # fmt: skip
def test_simulate_takes_a_runspec_and_names_what_it_got(value, named):
    refused(named, simulate, value)


def test_simulate_names_simulate_prepared_for_a_prepared_run_and_simulate_prepared_a_spec():
    spec = RunSpec(**QUICK)
    refused(
        r"simulate takes a RunSpec, got PreparedRun .* \(a prepared run: simulate_prepared\)", simulate, prepare(spec)
    )
    refused(r"simulate_prepared takes a PreparedRun .* got RunSpec", rollout.simulate_prepared, spec)
    refused(r"simulate_prepared_many takes PreparedRuns: item 0 is RunSpec", rollout.simulate_prepared_many, [spec])


# ------------------------------------------------------------------------------------------------ simulate_many


@pytest.fixture(scope="module")
def quick_specs():
    """Runs of three batch groups, interleaved: two constant-speed groups and the complex model."""
    return [
        RunSpec(**QUICK, controller="passive", cargo=0.0),
        RunSpec(**DRIVING, controller="ride_quality_half", cargo=9000.0),
        RunSpec(**QUICK | {"road": "iso-C"}, controller="ride_quality_half", cargo=9000.0, seed=2),
        RunSpec(**QUICK, controller="ride_quality_half", cargo=18000.0),
        RunSpec(**DRIVING, controller="passive", cargo=0.0, seed=1),
        RunSpec(**QUICK, controller="skyhook", cargo=4000.0),
        RunSpec(**DRIVING, controller="skyhook", cargo=18000.0),
        RunSpec(**QUICK | {"road": "iso-C"}, controller="passive", cargo=3000.0, seed=2),
        RunSpec(**QUICK, controller="passive", cargo=6000.0),
    ]


@pytest.fixture(scope="module")
def alone(quick_specs):
    return [simulate(spec) for spec in quick_specs]


def test_simulate_many_takes_a_generator_and_any_iterable(quick_specs, alone):
    for given in ((spec for spec in quick_specs), tuple(quick_specs), iter(quick_specs)):
        results = simulate_many(given, nthread=2, progress=False)
        assert len(results) == len(alone) and all(same_result(a, b) for a, b in zip(results, alone))
    assert simulate_many(iter([]), progress=False) == []


@pytest.mark.parametrize(
    "given, named",
    [(lambda s: [s, "passive"], r"^simulate_many takes RunSpecs: item 1 is str 'passive'$"),
     (lambda s: (x for x in [s, s, None]), "item 2 is NoneType None"),
     (lambda s: [s, dataclasses.replace(s, cargo=True)], r"^run 1 of simulate_many: cargo must be a finite number"),
     (lambda s: [s, RunSpec(**QUICK, controller="comfy")], r"^run 1 of simulate_many: unknown controller 'comfy'"),
     (lambda s: s, r"got one RunSpec \(simulate runs one\)"),
     (lambda s: "passive", "simulate_many takes an iterable of RunSpecs, got str 'passive'"),
     (lambda s: 5, "simulate_many takes an iterable of RunSpecs, got int 5"),
     (lambda s: {"a": s}, "got dict")],
)  # fmt: skip
def test_simulate_many_names_the_item_that_is_no_runspec_or_is_bad(given, named):
    refused(named, simulate_many, given(RunSpec(**QUICK)), progress=False)


@pytest.mark.parametrize("nthread", [-1, 1.5, "2", True, None])
def test_simulate_many_refuses_a_bad_thread_count(nthread):
    refused(r"^nthread must be a non-negative integer \(0: all CPUs\), got", simulate_many, [], nthread)
    refused(r"^nthread must be a non-negative integer", rollout.simulate_prepared_many, [], nthread)


def test_the_batches_are_bounded_and_cover_every_run_once_in_their_groups_order(quick_specs, monkeypatch):
    specs = quick_specs * 3
    whole = rollout.run_batches(specs)
    assert sorted(i for part in whole for i in part) == list(range(len(specs)))
    assert len(whole) == 3  # a group a batch: the groups are small
    monkeypatch.setattr(rollout, "MAX_BATCH_RUNS", 4)
    monkeypatch.setattr(rollout, "MAX_DRIVING_BATCH", 2)
    parts = rollout.run_batches(specs)
    assert sorted(i for part in parts for i in part) == list(range(len(specs)))
    for part in parts:
        assert len({rollout._batch_key(specs[i]) for i in part}) == 1 and part == sorted(part)
        assert len(part) <= (2 if specs[part[0]].mode == "nonlinear" else 4)
    assert [len(p) for p in parts] == [4, 4, 4, 2, 2, 1, 2, 2, 3, 3]  # 12 runs, 9 and 6, as evenly as can be
    monkeypatch.setattr(rollout, "MAX_BATCH_STEPS", 2 * RunSpec(**QUICK).nstep)  # two of these runs a batch
    assert max(len(p) for p in rollout.run_batches(specs) if specs[p[0]].mode != "nonlinear") == 2


def test_results_in_small_batches_are_the_results_alone_in_order_and_each_batch_is_freed_first(
    quick_specs, alone, monkeypatch
):
    monkeypatch.setattr(rollout, "MAX_BATCH_RUNS", 2)
    monkeypatch.setattr(rollout, "MAX_DRIVING_BATCH", 2)
    earlier: list[weakref.ref] = []
    batches = []
    for name in ("_simulate_batch", "_simulate_driving_batch"):
        step = getattr(rollout, name)

        def stepped(runs, nthread, progress, step=step):
            gc.collect()
            assert all(ref() is None for ref in earlier), "a batch before this one is still held"
            batches.append([run.spec for run in runs])
            results = step(runs, nthread, progress)
            earlier.extend(weakref.ref(run) for run in runs)
            return results

        monkeypatch.setattr(rollout, name, stepped)
    results = simulate_many(quick_specs, nthread=2, progress=False)
    assert [len(b) for b in batches] == [2, 2, 2, 1, 2]  # 4 constant-speed runs on the rough road, 3 driving, 2
    assert all(same_result(a, b) for a, b in zip(results, alone))


# ---------------------------------------------------------------------------------------- simulate_many's memory


def test_a_results_bytes_are_its_trace_rows_times_its_columns_times_8_and_the_overhead(quick_specs, alone):
    for spec, result in zip(quick_specs, alone):
        rows = spec.nstep // spec.log_every + 1
        assert result.trace.shape[0] == rows
        widest = 62 if spec.mode == "nonlinear" else 32  # the mode's columns and skyhook's two damping columns
        assert rollout.result_bytes(spec) == rows * widest * 8 + rollout.RESULT_OVERHEAD_BYTES
        assert result.trace.nbytes <= rollout.result_bytes(spec) - rollout.RESULT_OVERHEAD_BYTES
    long = RunSpec(mode="nonlinear", duration=1000.0)  # 100 001 rows × 62 columns: 49.6 MB
    assert rollout.result_bytes(long) == 100_001 * 62 * 8 + rollout.RESULT_OVERHEAD_BYTES


def test_results_hold_no_more_than_their_bytes_say():
    spec = RunSpec(**QUICK, controller="ride_quality_half", cargo=9000.0)
    simulate_many([spec] * 2, progress=False)  # its road and model made and cached
    gc.collect()
    tracemalloc.start()
    try:
        results = simulate_many([spec] * 20, progress=False)
        gc.collect()
        held, _ = tracemalloc.get_traced_memory()
    finally:
        tracemalloc.stop()
    assert len(results) == 20 and held <= 20 * rollout.result_bytes(spec)


def test_results_beyond_the_bound_are_refused_before_any_run_naming_the_bytes_and_the_bound(monkeypatch):
    spec = RunSpec(**QUICK)
    monkeypatch.setattr(rollout, "MAX_RESULTS_BYTES", 3 * rollout.result_bytes(spec))
    monkeypatch.setattr(rollout, "prepare", lambda *a, **k: pytest.fail("a run was prepared"))
    refused(r"^simulate_many of 4 runs would return 8.55e-05 GB of results .* at most 6.4128e-05 GB", simulate_many,
            [spec] * 4)  # fmt: skip
    monkeypatch.undo()
    monkeypatch.setattr(rollout, "prepare", lambda *a, **k: pytest.fail("a run was prepared"))
    message = refused(r"^simulate_many of 200 runs would return 9.92 GB of results", simulate_many,
                      [RunSpec(mode="nonlinear", duration=1000.0)] * 200)  # fmt: skip
    assert "at most 4 GB" in message and "sweep" in message
