"""The compiled complex model (mjsusp.sim.kernel, mjsusp.sim.fleet) against the tests' scalar oracle of the model
(tests/scalar_truck.py, DrivingTruck), and a batch of trucks against each truck alone."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest
from scalar_truck import DrivingTruck

from mjsusp.model import driving
from mjsusp.model.driving import DriveCommand as Command
from mjsusp.rollout import RunSpec, prepare
from mjsusp.sim import kernel
from mjsusp.sim.fleet import Fleet, step_fleet


def _scalar_rows(spec: RunSpec) -> np.ndarray:
    run = prepare(spec)
    model = run.truck_model.model
    data = mujoco.MjData(model)
    truck = DrivingTruck(run.truck_model, run.law, driving.DriveCommand(spec.speed), spec.dt)
    truck.start(data, spec.speed)
    rows = np.zeros((spec.nstep + 1, len(driving.COLUMNS)))
    for step in range(spec.nstep + 1):
        mujoco.mj_step1(model, data)
        row = truck.apply(model, data, step)
        mujoco.mj_step2(model, data)
        truck.fill_after_step(row, data)
        rows[step] = row
    return rows


def _collect(chunks: list[np.ndarray], start: int, rows: np.ndarray) -> None:
    chunks.append(rows.copy() if start == 0 else rows[1:].copy())


def _fleet_rows(spec: RunSpec) -> np.ndarray:
    run = prepare(spec)
    fleet = Fleet([run.truck_model], [run.law], [Command(spec.speed)], spec.dt)
    chunks: list[np.ndarray] = []
    step_fleet(
        fleet, fleet.started(), spec.nstep, 700, 1, lambda _, start, rows, warnings: _collect(chunks, start, rows)
    )
    return np.vstack(chunks)


@pytest.mark.parametrize(
    "controller, cargo, road",
    [("ride_quality_half", 18000.0, "rough"), ("passive", 0.0, "custom"), ("road_holding_quarter", 9000.0, "iso-C")],
)
def test_the_compiled_forces_are_the_scalar_model_s(controller, cargo, road):
    """Same record, step for step, to rounding (the implicit slip active at 18 t; lift-off over the custom road's
    first bump is 20 s in, so the custom-road case covers the lead-in's steady cruise)."""
    spec = RunSpec(controller=controller, cargo=cargo, road=road, duration=2.0, seed=3)
    expected, got = _scalar_rows(spec), _fleet_rows(spec)
    assert got.shape == expected.shape
    scale = np.maximum(np.abs(expected).max(axis=0), 1e-9)
    worst = np.abs(got - expected).max(axis=0) / scale
    assert worst.max() < 1e-8, driving.COLUMNS[int(np.argmax(worst))]
    assert np.abs(expected[:, driving.INDEX["slip_stiffness_r"]]).max() > 0  # the implicit step was exercised


def test_a_batch_gives_each_truck_its_run_alone_bit_for_bit():
    cases = [("ride_quality_half", 18000.0, "custom", 0), ("passive", 0.0, "rough", 1), ("road_holding_quarter",
             9000.0, "iso-C", 2)]  # fmt: skip
    specs = [RunSpec(controller=c, cargo=m, road=r, duration=1.5, seed=s) for c, m, r, s in cases]
    alone = [_fleet_rows(spec) for spec in specs]
    runs = [prepare(spec) for spec in specs]
    fleet = Fleet([r.truck_model for r in runs], [r.law for r in runs], [Command(s.speed) for s in specs], 0.001)
    chunks: list[list[np.ndarray]] = [[] for _ in specs]
    step_fleet(
        fleet, fleet.started(), specs[0].nstep, 700, 2, lambda i, start, rows, _: _collect(chunks[i], start, rows)
    )
    for i, rows in enumerate(alone):
        np.testing.assert_array_equal(np.vstack(chunks[i]), rows)


@pytest.mark.parametrize("theta", [0.0, 0.05, -0.2])
def test_the_patch_rows_are_mujoco_s_jacobians(theta):
    """g = (t_x, t_z)·J_hub − r·J_ωy, written from the chassis → axle → wheel chain, is mj_jacBodyCom's."""
    run = prepare(RunSpec(controller="passive", cargo=9000.0, road="iso-D", duration=1.0, seed=1))
    tm = run.truck_model
    fleet = Fleet([tm], [run.law], [Command(20.0)], 0.001)
    data = mujoco.MjData(tm.model)
    fleet.start(0, data)
    data.qpos[tm.pitch.qpos] = theta
    data.qpos[tm.suspension_front.qpos] = 0.03
    mujoco.mj_step1(tm.model, data)
    rows = np.zeros((1, len(driving.COLUMNS)))
    fleet.forces(0, data.qpos[None], data.qvel[None], data.sensordata[None], data.energy[None], data.M[None],
                 data.ctrl[None], data.qfrc_applied[None], data.xfrc_applied[None], rows, slice(0, 1))  # fmt: skip
    for side, body in enumerate(tm.wheel_bodies):
        jacp, jacr = np.zeros((3, tm.model.nv)), np.zeros((3, tm.model.nv))
        mujoco.mj_jacBodyCom(tm.model, data, jacp, jacr, body)
        column = kernel.R_AXLE + kernel.R_AXLE_STRIDE * side
        c, s = rows[0, column + kernel.RA_COS], rows[0, column + kernel.RA_SIN]
        radius = (tm.truck.front if side == 0 else tm.truck.rear).wheel_radius
        expected = c * jacp[0] + s * jacp[2] - radius * jacr[1]
        np.testing.assert_allclose(fleet.patches[0, side], expected, atol=1e-12)
        full = np.zeros((tm.model.nv, tm.model.nv))
        mujoco.mj_fullM(tm.model, data, full)
        np.testing.assert_allclose(fleet.response[0, side], np.linalg.solve(full, expected), rtol=1e-10, atol=1e-14)


def test_simulate_many_gives_each_complex_model_run_its_single_run_s_summary():
    """One batch of trucks with different cargos, designs, roads, speeds and seeds: each truck's trace and
    summary are those of its run alone (the issue's 1e-6 asked; bit for bit measured)."""
    from mjsusp.rollout import simulate, simulate_many

    cases = [("ride_quality_half", 18000.0, "custom", 0, 20.0), ("passive", 0.0, "rough", 1, 15.0),
             ("road_holding_quarter", 9000.0, "iso-C", 2, 20.0)]  # fmt: skip
    specs = [RunSpec(controller=c, cargo=m, road=r, seed=s, speed=v, duration=2.0) for c, m, r, s, v in cases]
    for together, alone in zip(simulate_many(specs, nthread=2), [simulate(spec) for spec in specs]):
        np.testing.assert_array_equal(together.trace, alone.trace)
        assert together.summary == alone.summary
