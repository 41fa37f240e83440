"""MuJoCo's step called from compiled code (mjsusp.sim.native), the lockstep loops' shares and threads
(mjsusp.sim.lockstep)."""

from __future__ import annotations

import ctypes
import ctypes.util
import dataclasses
import json
import threading

import mujoco
import numpy as np
import pytest

from mjsusp.core.errors import SimulationDiverged
from mjsusp.rollout import RunSpec, _simulate_batch, prepare, simulate, simulate_many, simulate_prepared_many
from mjsusp.sim.checks import mujoco_warnings_collected
from mjsusp.sim.lockstep import STOP, Share, Stopped, _stage_all, run_in_lockstep, shares_of
from mjsusp.sim.native import (
    F_QVEL,
    F_XFRC,
    FIELDS,
    STEP1,
    STEP2,
    DataFields,
    step_functions,
    time_callback,
    timers_off,
    view,
    view3,
)


def _model(mode: str = "nonlinear") -> mujoco.MjModel:
    return prepare(RunSpec(controller="passive", cargo=9000.0, road="iso-C", duration=1.0, mode=mode)).truck_model.model


@pytest.mark.parametrize("mode", ["linear", "limited", "nonlinear"])
def test_compiled_steps_are_mujoco_s_step_bit_for_bit(mode):
    model = _model(mode)
    ours, theirs = mujoco.MjData(model), mujoco.MjData(model)
    for data in (ours, theirs):
        data.qvel[0] = 20.0
        data.ctrl[:] = np.linspace(-500.0, 500.0, model.nu)
        mujoco.mj_forward(model, data)
    fields = DataFields([model], [ours])
    functions = step_functions()
    for _ in range(300):
        _stage_all(functions[STEP1], fields.models, fields.datas)
        _stage_all(functions[STEP2], fields.models, fields.datas)
        mujoco.mj_step(model, theirs)
    assert ours.time == theirs.time == pytest.approx(0.3)
    for name in ("qpos", "qvel", "qacc", "sensordata", "energy"):
        np.testing.assert_array_equal(getattr(ours, name), getattr(theirs, name), err_msg=name)


def test_views_read_and_write_the_data_s_own_memory():
    model = _model()
    data = mujoco.MjData(model)
    fields = DataFields([model], [data])
    assert fields.fields.shape == (1, len(FIELDS))
    assert fields.sizes[F_QVEL] == model.nv and fields.sizes[F_XFRC] == model.nbody
    qvel = view(fields.fields[0, F_QVEL], model.nv)
    qvel[0] = np.arange(model.nv) + 0.5
    np.testing.assert_array_equal(data.qvel, np.arange(model.nv) + 0.5)
    data.xfrc_applied[2, 4] = 7.0
    assert view3(fields.fields[0, F_XFRC], model.nbody, 6)[0, 2, 4] == 7.0
    assert fields.staging("xfrc_applied").shape == (1, model.nbody, 6)


@pytest.mark.parametrize(
    "trucks, nthread, sizes", [(1, 0, [1]), (5, 2, [2, 3]), (64, 2, [32, 32]), (3, 8, [1, 1, 1]), (7, 1, [7])]
)
def test_shares_are_contiguous_even_and_cover_every_truck(trucks, nthread, sizes):
    shares = shares_of(trucks, nthread)
    assert [s.stop - s.start for s in shares] == sizes
    assert shares[0].start == 0 and shares[-1].stop == trucks
    assert all(a.stop == b.start for a, b in zip(shares, shares[1:]))


def test_a_warning_raised_in_a_compiled_step_on_another_thread_is_collected():
    """MuJoCo calls the warning handler from the compiled loop, off the main thread and without the GIL held."""
    model = _model()
    data = mujoco.MjData(model)
    data.qvel[:] = np.nan
    fields = DataFields([model], [data])
    with mujoco_warnings_collected() as messages:
        worker = threading.Thread(target=_stage_all, args=(step_functions()[STEP1], fields.models, fields.datas))
        worker.start()
        worker.join()
    assert fields.warnings() == [1]
    assert messages and "qvel" in messages[0].lower()


def test_a_diverging_run_among_good_ones_on_two_threads_is_reported_with_its_time():
    good = prepare(RunSpec(controller="ride_quality_half", cargo=0.0, road="rough", duration=2.0, mode="linear"))
    broken = dataclasses.replace(good, law=dataclasses.replace(good.law, K=good.law.K * 300.0))
    with pytest.raises(SimulationDiverged, match=r"diverged (at|before) t = \d+\.\d+ s"):
        _simulate_batch([good, good, broken, good], 2, False)


def test_a_batch_on_two_threads_is_its_runs_alone_in_every_mode():
    """Three designs in each of the three modes, a batch of three a mode (one share of one truck, one of two) on two
    threads: each run's trace, columns and whole summary are its run alone's, bit for bit, and a batch on one
    thread's."""
    specs = [
        RunSpec(controller=c, cargo=m, road="custom", duration=1.5, mode=mode, seed=i)
        for i, (c, m) in enumerate([("passive", 0.0), ("skyhook", 9000.0), ("ride_quality_half", 18000.0)])
        for mode in ("linear", "limited", "nonlinear")
    ]
    together = simulate_many(specs, nthread=2, progress=False)
    one_thread = simulate_many(specs, nthread=1, progress=False)
    for spec, two, one in zip(specs, together, one_thread):
        alone = simulate(spec, progress=False)
        assert two.spec == alone.spec and two.columns == alone.columns
        assert two.trace.shape == alone.trace.shape == (spec.nstep // spec.log_every + 1, len(alone.columns))
        assert two.trace.tobytes() == alone.trace.tobytes() == one.trace.tobytes(), (spec.controller, spec.mode)
        summary = json.dumps(alone.summary, sort_keys=True)
        assert json.dumps(two.summary, sort_keys=True) == summary == json.dumps(one.summary, sort_keys=True)
        assert np.abs(alone.column("z_cg")).max() > 0.0  # the road moved the truck


class _CountingShare(Share):
    """A share whose 'step' writes each row's step number, to follow the buffers' turns."""

    class _Fields:
        def warnings(self) -> list[int]:
            return [0]

    def __init__(self) -> None:
        super().__init__(0, self._Fields(), [(np.full((1, 6, 1), -1.0),) for _ in range(2)])
        self.stepped: list[int] = []

    def step(self, start: int, count: int, buffers: tuple[np.ndarray, ...]) -> None:
        first = 0 if start == 0 else 1
        buffers[0][0, first : count + 1, 0] = np.arange(start + first, start + count + 1)
        self.stepped.append(start)

    def deliver(self, start: int, count: int, slot: int, take_chunk) -> None:
        take_chunk(start, self.buffers[slot][0][0, : count + 1, 0].copy())


def test_lockstep_hands_on_every_chunk_in_order_with_the_last_row_carried_across_the_two_buffers():
    share, chunks = _CountingShare(), []
    run_in_lockstep([share], 13, 5, lambda start, rows: chunks.append((start, rows)))
    assert [start for start, _ in chunks] == [0, 5, 10]
    for start, rows in chunks:
        np.testing.assert_array_equal(rows, np.arange(start, min(start + 5, 13) + 1))


def test_a_failing_recorder_stops_the_stepping_after_the_chunk_in_flight():
    share = _CountingShare()

    def fail(start: int, rows: np.ndarray) -> None:
        raise RuntimeError(f"recorder failed at {start}")

    with pytest.raises(RuntimeError, match="recorder failed at 0"):
        run_in_lockstep([share], 50, 5, fail)
    assert share.stepped == [0, 5]  # the first chunk, and the one stepping while it was handed on


def test_prepared_runs_stepped_together_are_each_run_alone_and_a_mixed_batch_is_refused():
    specs = [RunSpec(controller="passive", cargo=m, road="iso-C", duration=0.5, seed=1) for m in (0.0, 18000.0)]
    runs = [prepare(spec) for spec in specs]
    for spec, together in zip(specs, simulate_prepared_many(runs, 2, False)):
        np.testing.assert_array_equal(together.trace, simulate(spec, progress=False).trace)
    other = prepare(dataclasses.replace(specs[0], duration=0.6))
    with pytest.raises(ValueError, match="run 1 cannot be stepped with run 0"):
        simulate_prepared_many([runs[0], other])
    assert simulate_prepared_many([]) == []


def test_warnings_are_collected_by_blocks_open_in_two_threads_and_the_handler_comes_back():
    before = mujoco.get_mju_user_warning()
    model = _model()
    data = mujoco.MjData(model)
    data.qvel[:] = np.nan
    fields = DataFields([model], [data])
    entered, leave = threading.Event(), threading.Event()
    seen: list[list[str]] = []

    def beside():
        with mujoco_warnings_collected() as messages:
            entered.set()
            leave.wait(5)
        seen.append(messages)

    worker = threading.Thread(target=beside)
    worker.start()
    entered.wait(5)
    with mujoco_warnings_collected() as mine:
        _stage_all(step_functions()[STEP1], fields.models, fields.datas)
    leave.set()
    worker.join()
    assert mine and seen[0] == mine  # both blocks were open when MuJoCo warned
    assert mujoco.get_mju_user_warning() is before


def test_setting_stop_stops_a_run_in_lockstep_before_its_next_chunk():
    share = _CountingShare()
    STOP.set()
    try:
        with pytest.raises(Stopped, match="stopped at step 5 of 50"):
            run_in_lockstep([share], 50, 5, lambda start, rows: None)
    finally:
        STOP.clear()
    assert share.stepped == [0]  # the chunk in flight ends; no other starts


def test_timers_are_off_inside_and_what_was_there_is_back_after_nested_and_concurrent_blocks():
    before = time_callback()
    inner_open, release = threading.Event(), threading.Event()

    def other_thread():
        with timers_off():
            inner_open.set()
            release.wait(5.0)

    with timers_off():
        assert time_callback() is None
        worker = threading.Thread(target=other_thread)
        worker.start()
        assert inner_open.wait(5.0)
        with timers_off():
            assert time_callback() is None
    assert time_callback() is None  # the other thread's block is still open
    release.set()
    worker.join()
    assert time_callback() == before


def test_mujoco_counts_its_steps_but_times_nothing_with_the_timers_off_and_the_lockstep_steps_with_them_off():
    model = _model("limited")
    data = mujoco.MjData(model)
    with timers_off():
        mujoco.mj_step(model, data)
    assert data.timer[mujoco.mjtTimer.mjTIMER_STEP].number == 1
    assert data.timer[mujoco.mjtTimer.mjTIMER_STEP].duration == 0.0

    class _TimedShare(_CountingShare):
        def step(self, start: int, count: int, buffers: tuple[np.ndarray, ...]) -> None:
            super().step(start, count, buffers)
            seen.append(time_callback())

    before, seen = time_callback(), []
    run_in_lockstep([_TimedShare()], 13, 5, lambda *_: None)
    assert seen == [None, None, None]
    assert time_callback() == before


def test_without_mujoco_s_timer_symbol_the_block_runs_as_the_timers_are(monkeypatch):
    """The real lookup of ``mjcb_time`` (``native._time_pointer``): in the bindings' library it is found, and the
    block sets it to NULL (MuJoCo then times nothing) and puts the clock back; run again on a library without the
    symbol (the C library stands in for such a MuJoCo) it finds nothing, and the block leaves the real pointer and
    MuJoCo's timing as they are."""
    from mjsusp.sim import native

    model = _model("limited")
    data = mujoco.MjData(model)
    step = mujoco.mjtTimer.mjTIMER_STEP
    real = ctypes.c_void_p.in_dll(native._library(), "mjcb_time")  # the pointer itself, not through the module
    clock = real.value
    assert clock is not None and time_callback() == clock  # the bindings' clock is there
    with native.timers_off():
        assert real.value is None
        mujoco.mj_step(model, data)
    assert data.timer[step].number == 1 and data.timer[step].duration == 0.0 and real.value == clock
    libc = ctypes.util.find_library("c")
    if libc is None:
        pytest.skip("no C library to stand in for a MuJoCo without mjcb_time")
    monkeypatch.setattr(native, "_library", lambda: ctypes.CDLL(libc))
    monkeypatch.setattr(native, "_time_pointer", native._time_pointer.__wrapped__)  # its lookup again, uncached
    assert native._time_pointer() is None and time_callback() is None
    ran = []
    with native.timers_off():
        ran.append(real.value)
        mujoco.mj_step(model, data)
    assert ran == [clock]  # the timers stayed on inside the block
    assert data.timer[step].number == 2 and data.timer[step].duration > 0.0  # and MuJoCo timed the step
    monkeypatch.undo()
    assert time_callback() == clock and real.value == clock


def test_a_shared_setting_is_set_by_the_first_block_and_put_back_by_the_last():
    from mjsusp.sim.native import SharedSetting

    store, writes = {"value": "theirs"}, []

    def put(value):
        writes.append(value)
        store["value"] = value

    setting = SharedSetting(lambda: store["value"], put)
    with setting.held("ours"):
        with setting.held("ours"):
            assert store["value"] == "ours"
        assert store["value"] == "ours"
    assert store["value"] == "theirs" and writes == ["ours", "theirs"]
