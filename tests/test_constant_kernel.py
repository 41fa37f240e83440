"""The constant-speed command's snapshot filing (mjsusp/sim/constant_kernel.py); its law is tested through the runs
(tests/test_rollout.py, tests/test_skyhook.py: a run alone and in a batch, bit for bit)."""

from __future__ import annotations

import numpy as np

from mjsusp.sim.constant_kernel import record


def test_record_files_the_readings_and_completes_the_last_row_with_its_accelerations():
    generator = np.random.default_rng(3)
    sens, qacc = generator.normal(size=(3, 6)), generator.normal(size=(3, 2))
    before, now = np.full((3, 8), -1.0), np.full((3, 8), -2.0)
    acceleration = np.array([False, True, False, False, True, True])
    buffer = np.zeros((4, 3, 8))  # a share's chunk buffer: (rows, trucks, ns + nv)
    record(sens, qacc, buffer[1], buffer[2], acceleration)
    record(sens, qacc, before, now, acceleration)
    np.testing.assert_array_equal(now[:, :6], sens)
    assert (now[:, 6:] == -2.0).all()  # a row's accelerations come with the next step
    np.testing.assert_array_equal(before[:, :6][:, acceleration], sens[:, acceleration])
    np.testing.assert_array_equal(before[:, 6:], qacc)
    assert (before[:, :6][:, ~acceleration] == -1.0).all()
    np.testing.assert_array_equal(buffer[2, :, :6], sens)
    np.testing.assert_array_equal(buffer[1, :, 6:], qacc)
    assert not buffer[1, :, :6][:, ~acceleration].any() and not buffer[[0, 3]].any()


def test_the_command_makes_each_law_s_road_terms_at_every_step_from_one_copy_of_each_road():
    """With the sensors at 0 the command is the road's part alone: FeedbackLaw.offset, bit for bit; runs whose
    wheels see the same road share one copy of it."""
    from mjsusp.rollout import RunSpec, prepare
    from mjsusp.sim.constant_kernel import Laws, command

    runs = [
        prepare(RunSpec(controller=c, cargo=m, road="rough", duration=0.2, mode="linear", seed=4))
        for c, m in [("ride_quality_half", 0.0), ("passive", 0.0), ("ride_quality_quarter", 18000.0)]
    ]
    models, spec = [run.truck_model for run in runs], runs[0].spec
    laws = Laws([run.law for run in runs], [[], [], []], models, spec.speed, spec.dt)
    assert laws.roads.shape[0] == 2 and list(laws.road_of) == [0, 0, 1]  # the CG, so the wheels, move with cargo
    ns, nu = runs[0].truck_model.model.nsensordata, runs[0].truck_model.model.nu
    zeros, ctrl, damping = np.zeros((3, ns)), np.zeros((3, nu)), np.zeros((3, 2))
    for step in (0, 1, 57, runs[0].spec.nstep):
        command(step, zeros, zeros, *laws.arguments(), ctrl, damping)
        for n, run in enumerate(runs):
            np.testing.assert_array_equal(ctrl[n], run.law.offset[step])
            np.testing.assert_array_equal(run.law.offset_at(step), run.law.offset[step])
    assert np.abs(runs[0].law.offset).max() > 1e3  # the tires' static loads and the road's terms are in it
