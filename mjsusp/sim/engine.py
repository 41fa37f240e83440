"""The runs' side of the engine: a run alone or many stepped in lockstep (:mod:`mjsusp.sim.lockstep`, the one
place that steps MuJoCo), their chunks checked and recorded.

Every mode steps in lockstep with its forces compiled over the trucks, one call a physics step, the same call for
one truck alone as for a batch, so that a run's record does not depend on the batch it shares (bit for bit). A
batch is split into even shares, one a thread (``nthread``), each stepping its trucks without the GIL.

Constant speed (``linear``, ``limited``): every physics step the loop reads the sensors at the step's start
(``mj_step1``), sets every actuator's ctrl (:func:`mjsusp.sim.constant_kernel.command`: the law's product, its
power limit, a semi-active law's dampers, slack tires), finishes the step (``mj_step2``) and copies the sensor
readings into a preallocated chunk buffer: a consistent snapshot of the state at the step's start, its
accelerations (frame-acceleration sensors, equal to ``qacc``) and its actuator forces (:func:`run_steps`;
:func:`run_batch` steps many runs of one road, speed, duration and step together). The complex model
(``nonlinear``) steps the same way with its forces from :mod:`mjsusp.sim.kernel` (:mod:`mjsusp.sim.fleet`;
:func:`run_recorded`, :func:`run_driving_batch`). Each chunk is checked (:mod:`mjsusp.sim.checks`), turned into
the trace's columns and handed to the run's recorders (:mod:`mjsusp.sim.recorders`, :mod:`mjsusp.sim.ledger`); a
semi-active law's damper coefficient of every step goes beside its snapshot (``Chunk.damping``).
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from typing import NamedTuple

import mujoco
import numpy as np

from mjsusp.laws.family import uncached
from mjsusp.model import driving
from mjsusp.model.driving import DriveCommand
from mjsusp.model.mjcf import hub_rest_height
from mjsusp.sim import constant_kernel
from mjsusp.sim.checks import check_chunk, check_driving_chunk, mujoco_warnings_collected
from mjsusp.sim.constant_kernel import Laws
from mjsusp.sim.fleet import Fleet, step_fleet
from mjsusp.sim.ledger import add_cumulative_work
from mjsusp.sim.lockstep import Share, constant_steps, driving_steps, run_in_lockstep, shares_of
from mjsusp.sim.native import DataFields, step_functions
from mjsusp.sim.prepare import PreparedRun
from mjsusp.sim.recorders import Chunk, ChunkRecorder, driving_columns, snapshot_columns

CHUNK_STEPS = 4096  # physics steps per recorder call
PROGRESS_STEPS = 50_000  # runs longer than this show a progress bar


def _initial_state(run: PreparedRun, model: mujoco.MjModel, data: mujoco.MjData) -> None:
    """Static equilibrium (or the spec's initial state about it) over the road's start, at the run's speed."""
    mujoco.mj_resetData(model, data)
    z_front, z_rear = run.road_start[0]
    run.truck_model.set_initial_state(data, z_front, z_rear, run.spec.speed, run.spec.initial_state)


def _slack_tires(run: PreparedRun) -> list[tuple[int, int, float, float, float]]:
    """A run with tire lift-off (``limited``): for each tire its actuator, the sensordata column of its hub's
    height, kt (N/m), the static load (N) and the hub's height above the road beyond which the tire is free
    (rest height + static load/kt, m). Other runs: none.

    The tire actuator's force is ctrl − kt·length clipped at 0, with ctrl = kt·z_road + bt·(ż_road − ż_u) +
    the static load: the clip alone lets the damper push a hub that comes down across the gap to the road
    (measured before this rule: up to 1.16 kN front and 2.88 kN rear with the hub beyond the free tire's reach,
    passive, empty, 20 m/s, the custom road's first 33 s at every step). Where the hub is beyond it (the spring
    part ≤ 0) the loop sets ctrl to kt·z_road + the static load: the force is then the slack spring's, ≤ 0, and
    the force range makes it exactly 0, damper and all.
    """
    if not run.limited or run.driving:
        return []
    rest = hub_rest_height(run.truck_model.truck)
    return [(axle.tire, axle.hub_z, axle.kt, axle.preload, rest + axle.preload / axle.kt) for axle in run.axles]


def _acceleration_columns(model: mujoco.MjModel) -> np.ndarray:
    """Which sensordata columns are computed at the acceleration stage (bool, nsensordata): the actuator forces."""
    return np.repeat(model.sensor_needstage == mujoco.mjtStage.mjSTAGE_ACC, model.sensor_dim)


class Mechanical(NamedTuple):
    """A constant-speed run's mechanical energy (MuJoCo's potential + kinetic) at its start and end, J, and its
    half-step power there, W (:func:`_mechanical_energy`)."""

    start: float
    end: float
    power_start: float
    power_end: float


def _mechanical_energy(model: mujoco.MjModel, data: mujoco.MjData) -> tuple[float, float]:
    """MuJoCo's potential (gravity and joint springs) + kinetic energy of ``data`` now (its position and velocity
    stages current), J: computed here, for the run's model leaves it off at every step; and its half-step power, W:

        Π = −d(E_potential + 2·E_kinetic)/dt along qvel with the velocities held = F_conservative·v − vᵀ·Ṁ·v

    (central differences of ``mj_energyPos`` and ``mj_energyVel`` at qpos ± qvel·``POWER_PROBE_TIME``, on a copy).
    MuJoCo's semi-implicit Euler step keeps E + ½·dt·Π (with the tire springs' power added: the ledger's
    :func:`mjsusp.sim.ledger.half_step_powers`), not E, to the step's order: its positions move on the new
    velocity while its forces work at the step's middle (the conservative forces' term), and its mass matrix is
    the step's start's while the configuration moves (the vᵀ·Ṁ·v term: the truck's pitch moves its axles and, with
    cargo, its CG about the pitch axis; docs/design.md, section 9.1)."""
    mujoco.mj_energyPos(model, data)
    mujoco.mj_energyVel(model, data)
    energy = float(data.energy.sum())
    probe, shift = mujoco.MjData(model), POWER_PROBE_TIME
    held = []  # E_potential + 2·E_kinetic at qpos ± shift·qvel, qvel held
    for sign in (1.0, -1.0):
        probe.qpos[:] = data.qpos
        probe.qvel[:] = data.qvel
        mujoco.mj_integratePos(model, probe.qpos, data.qvel, sign * shift)
        mujoco.mj_fwdPosition(model, probe)
        mujoco.mj_energyPos(model, probe)
        mujoco.mj_energyVel(model, probe)
        held.append(probe.energy[0] + 2.0 * probe.energy[1])
    return energy, -(held[0] - held[1]) / (2.0 * shift)


#: s: the time along the motion over which :func:`_mechanical_energy` differences the energies (gravity is linear
#: and the springs quadratic in the slide joints, so the central difference is exact for them; the pitch hinge's
#: trigonometry leaves O(shift²))
POWER_PROBE_TIME = 1e-4


class ConstantShare(Share):
    """Constant-speed runs that one thread steps (:func:`mjsusp.sim.lockstep.run_in_lockstep`), each on an ``MjData``
    of its own, the law compiled over them (:class:`mjsusp.sim.constant_kernel.Laws`): started at static
    equilibrium, step 0's command set and its snapshot filed."""

    def __init__(self, runs: Sequence[PreparedRun], first: int, chunk_steps: int) -> None:
        self.runs = list(runs)
        models = [run.truck_model.model for run in self.runs]
        datas = [mujoco.MjData(model) for model in models]
        f = DataFields(models, datas)
        # a snapshot: the readings at a step's start, then the step's accelerations; beside it, a semi-active law's
        # damper coefficients (front, rear) over its step
        buffers = [
            (np.empty((len(datas), chunk_steps + 1, models[0].nsensordata + models[0].nv)),
             np.zeros((len(datas), chunk_steps + 1, 2)))
            for _ in range(2)
        ]  # fmt: skip
        super().__init__(first, f, buffers)
        spec = self.runs[0].spec
        self.laws = Laws([r.law for r in self.runs], [_slack_tires(r) for r in self.runs],
                         [r.truck_model for r in self.runs], spec.speed, spec.dt)  # fmt: skip
        self.law = self.laws.arguments()
        self.acceleration = _acceleration_columns(models[0])
        self.staging = (f.staging("sensordata"), f.staging("qacc"), f.staging("ctrl"))
        for run, model, data in zip(self.runs, models, datas):
            _initial_state(run, model, data)
            mujoco.mj_step1(model, data)
        sens, _, commands = self.staging
        sens[:] = [data.sensordata for data in datas]
        # the run starts at rest: no earlier velocity than the first
        snapshots, damping = self.buffers[0]
        first_damping = np.zeros((len(datas), 2))
        constant_kernel.command(0, sens, sens.copy(), *self.law, commands, first_damping)
        damping[:, 0] = first_damping
        for model, data, ctrl, row in zip(models, datas, commands, snapshots[:, 0]):
            data.ctrl[:] = ctrl
            mujoco.mj_forward(model, data)  # with the first command: the first snapshot complete
            row[:] = np.concatenate([data.sensordata, data.qacc])
        self.energy_start = [_mechanical_energy(model, data) for model, data in zip(models, datas)]

    def step(self, start: int, count: int, buffers: tuple[np.ndarray, ...]) -> None:
        """Steps ``start`` … ``start + count`` into the snapshot rows 0 … ``count``."""
        f = self.fields
        constant_steps(start, count, step_functions(), f.models, f.datas, f.fields, f.sizes, self.staging, *buffers,
                       self.acceleration, self.law)  # fmt: skip

    def deliver(self, start: int, count: int, slot: int, take_chunk) -> None:
        """Each run's chunk to ``take_chunk(run, chunk, warnings)``."""
        snapshots, damping = self.buffers[slot]
        for n, (run, warnings) in enumerate(zip(self.runs, self.warnings[slot])):
            varies = run.family.variable_damping
            chunk = Chunk(start, snapshots[n, : count + 1], damping=damping[n, : count + 1] if varies else None)
            take_chunk(self.first + n, chunk, warnings)

    def law_ends(self) -> list[dict | None]:
        """What each run's law says of its state now (its family's ``end_summary``; None where it has none)."""
        return [self.laws.law_batch.end_summary(n) for n in range(len(self.runs))]

    def energy_end(self) -> list[tuple[float, float]]:
        """Each run's mechanical energy (MuJoCo's potential + kinetic) now, J, and its half-step power, W
        (:func:`_mechanical_energy`)."""
        f = self.fields
        return [_mechanical_energy(model, data) for model, data in zip(f.mj_models, f.mj_datas)]


def run_steps(
    run: PreparedRun, recorders: Sequence[ChunkRecorder], progress: bool | None = None, law_ends: list | None = None
) -> Mechanical:
    """Step one constant-speed run to its end, feeding every chunk to ``recorders``.

    Returns the mechanical energy (MuJoCo's potential + kinetic) at the start and at the end, J, with its half-step
    power there (:class:`Mechanical`); ``law_ends``, if given, gets what the law says of its state
    at the end (:func:`run_batch`).
    """
    return run_batch([run], [tuple(recorders)], 1, progress, law_ends)[0]


class _Progress:
    """A batch's progress: a note while the engine's compiled loop is compiled (once after an install, tens of
    seconds; numba keeps it in its cache), its time once the first chunk is in, and the bar of the steps from
    then on (so that the compilation does not skew its estimate of the time left)."""

    def __init__(self, loop, nstep: int, progress: bool | None) -> None:
        self.nstep, self.progress, self.bar = nstep, progress, None
        self.started = time.perf_counter()
        self.compiling = progress is not False and _needs_compiling(loop)
        if self.compiling:
            from mjsusp.core.progress import log

            log("compiling the engine's loop for this machine (once after an install; numba keeps it in its cache)")

    def update(self, steps: int) -> None:
        """``steps`` more steps of the batch done."""
        if self.compiling:
            from mjsusp.core.progress import log

            log(f"compiled in {time.perf_counter() - self.started:.1f} s")
            self.compiling = False
        if self.bar is None:
            self.bar = _progress(self.nstep, self.progress) or False
        if self.bar:
            self.bar.update(steps)

    def close(self) -> None:
        if self.bar:
            self.bar.close()


def _needs_compiling(loop) -> bool:
    """Whether the compiled ``loop`` (a numba dispatcher with ``cache=True``) is neither in this process nor in
    numba's cache: its first call compiles it."""
    return not loop.overloads and uncached(getattr(loop, "_cache", None))


def _progress(nstep: int, progress: bool | None):
    """The bar of a run's (or a batch's) steps, labelled with the section running it (mjsusp.core.progress)."""
    if progress is False or (progress is None and nstep < PROGRESS_STEPS):
        return None
    from mjsusp.core.progress import bar

    return bar(nstep, "simulate", unit="step", unit_scale=True)


def run_batch(
    runs: list[PreparedRun],
    recorders: list[tuple[ChunkRecorder, ...]],
    nthread: int = 0,
    progress: bool | None = None,
    law_ends: list | None = None,
) -> list[Mechanical]:
    """Step constant-speed runs that share road, speed, duration, timestep and mode together, in lockstep on
    ``nthread`` threads (0: all CPUs), feeding each run's chunks to its ``recorders``. Each run's records are
    bit-identical to its run alone.

    Returns each run's mechanical energy (MuJoCo's potential + kinetic) at the start and at the end, J, with its
    half-step power there (:class:`Mechanical`). ``law_ends``, if given, is extended with what each
    run's law says of its state at the end (its family's ``end_summary``, None where it has none).
    """
    with mujoco_warnings_collected():
        shares = [ConstantShare(runs[part], part.start, CHUNK_STEPS) for part in shares_of(len(runs), nthread)]
        bar = _Progress(constant_steps, runs[0].spec.nstep * len(runs), progress)

        def take(i: int, chunk: Chunk, warnings: int) -> None:
            run = runs[i]
            check_chunk(run, chunk, warnings)
            chunk.columns = snapshot_columns(run, chunk)
            for recorder in recorders[i]:
                recorder.record(run, chunk)
            bar.update(chunk.size - 1)

        run_in_lockstep(shares, runs[0].spec.nstep, CHUNK_STEPS, take)
        bar.close()
    if law_ends is not None:
        law_ends.extend(end for share in shares for end in share.law_ends())
    return [
        Mechanical(start[0], end[0], start[1], end[1])
        for share in shares
        for start, end in zip(share.energy_start, share.energy_end())
    ]


def run_recorded(
    run: PreparedRun, recorders: Sequence[ChunkRecorder], progress: bool | None = None
) -> dict[str, list[float]] | None:
    """Step any prepared run to its end (constant-speed or driving), feeding every chunk to ``recorders``.

    Returns a driving run's integrators at its end (:meth:`mjsusp.sim.fleet.Fleet.integrators`), None for a law
    without integral action or a constant-speed run.
    """
    if run.driving:
        return run_driving_batch([run], [tuple(recorders)], 1, progress)[0]
    run_steps(run, recorders, progress)
    return None


def _command(run: PreparedRun) -> DriveCommand:
    spec = run.spec
    return DriveCommand(spec.speed, spec.engine_torque, spec.engine_off_at)


def _driving_chunk(run: PreparedRun, start: int, rows: np.ndarray) -> Chunk:
    """A driving run's chunk from the fleet's records: the rows of ``driving.COLUMNS``, and a semi-active run's
    dampers' coefficients, which a wide record carries after them (:mod:`mjsusp.sim.kernel`)."""
    width = len(driving.COLUMNS)
    damping = rows[:, width:] if run.family.variable_damping else None
    return Chunk(start, rows[:, :width], damping=damping)


def _record_driving(
    run: PreparedRun, chunk: Chunk, warnings: int, totals: dict[str, float], recorders: Sequence[ChunkRecorder]
) -> None:
    """Check a chunk of a driving run, make its columns and cumulative work, hand it to the recorders."""
    check_driving_chunk(run, chunk, warnings)
    chunk.columns = driving_columns(run, chunk)
    add_cumulative_work(run, chunk, totals)
    for recorder in recorders:
        recorder.record(run, chunk)


def run_driving_batch(
    runs: list[PreparedRun],
    recorders: list[tuple[ChunkRecorder, ...]],
    nthread: int = 0,
    progress: bool | None = None,
) -> list[dict[str, list[float]] | None]:
    """Step complex-model runs of one step count and timestep together, in lockstep on ``nthread`` threads (0: all
    CPUs), feeding each run's chunks to its ``recorders``; roads, cargos, designs, speeds and seeds may differ.
    Each run's records are bit-identical to its run alone.

    Row k holds the state at step k's start and the forces over step k; the runs take one physics step past
    their end so that their last rows have their accelerations too. Returns each run's integrators at its end
    (None without integral action).
    """
    fleet = Fleet([run.truck_model for run in runs], [run.law for run in runs], [_command(r) for r in runs],
                  runs[0].spec.dt)  # fmt: skip
    datas = fleet.started()
    nstep = runs[0].spec.nstep
    bar = _Progress(driving_steps, nstep * len(runs), progress)
    totals: list[dict[str, float]] = [{} for _ in runs]

    def take(i: int, start: int, rows: np.ndarray, warnings: int) -> None:
        _record_driving(runs[i], _driving_chunk(runs[i], start, rows), warnings, totals[i], recorders[i])
        bar.update(rows.shape[0] - 1)

    with mujoco_warnings_collected():
        step_fleet(fleet, datas, nstep, CHUNK_STEPS, nthread, take)
    bar.close()
    return [fleet.integrators(i) for i in range(len(runs))]
