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
