"""The simulation of the MuJoCo truck, one thing a module; :mod:`mjsusp.sim.rollout` is the interface scripts use.

Imports go one way: :mod:`~mjsusp.sim.spec` (what to run) → :mod:`~mjsusp.sim.prepare` (the compiled truck, the
control law, the road inputs) → :mod:`~mjsusp.sim.recorders`, :mod:`~mjsusp.sim.ledger`, :mod:`~mjsusp.sim.checks`
and :mod:`~mjsusp.sim.engine` (the stepping loops, the one place that steps MuJoCo) → :mod:`~mjsusp.sim.output`
(results and their files).
"""

from mjsusp.core.files import output_file, write_atomically
from mjsusp.sim.checks import (
    ENVELOPE_GAP,
    ENVELOPE_PITCH,
    MAX_DEFLECTION,
    check_chunk,
    check_driving_chunk,
    envelope_violations,
    mujoco_warnings_collected,
)
from mjsusp.sim.engine import CHUNK_STEPS, PROGRESS_STEPS, run_batch, run_recorded, run_steps
from mjsusp.sim.ledger import (
    DRIVING_LOSSES,
    DRIVING_WORK,
    DrivingEnergyRecorder,
    EnergyRecorder,
    add_cumulative_work,
    constant_speed_ledger,
    driving_step_work,
)
from mjsusp.sim.output import RunResult, run_summary, summarize, versions
from mjsusp.sim.prepare import PreparedRun, clear_caches, prepare
from mjsusp.sim.recorders import (
    DRIVING_TRACE_COLUMNS,
    STATISTICS,
    TRACE_COLUMNS,
    Chunk,
    ChunkRecorder,
    DrivingSummaryRecorder,
    StatisticsRecorder,
    TraceRecorder,
    driving_columns,
    snapshot_columns,
    trace_columns,
)
from mjsusp.sim.spec import (
    DRIVING_ROAD_SLACK,
    MAX_DT,
    MAX_SPEED,
    MAX_STEPS,
    MAX_TRACE_ROWS,
    MIN_DT,
    MODES,
    ROAD_MARGIN,
    RunSpec,
)

__all__ = [
    "CHUNK_STEPS",
    "DRIVING_LOSSES",
    "DRIVING_ROAD_SLACK",
    "DRIVING_TRACE_COLUMNS",
    "DRIVING_WORK",
    "ENVELOPE_GAP",
    "ENVELOPE_PITCH",
    "MAX_DEFLECTION",
    "MAX_DT",
    "MAX_SPEED",
    "MAX_STEPS",
    "MAX_TRACE_ROWS",
    "MIN_DT",
    "MODES",
    "PROGRESS_STEPS",
    "ROAD_MARGIN",
    "STATISTICS",
    "TRACE_COLUMNS",
    "Chunk",
    "ChunkRecorder",
    "DrivingEnergyRecorder",
    "DrivingSummaryRecorder",
    "EnergyRecorder",
    "PreparedRun",
    "RunResult",
    "RunSpec",
    "StatisticsRecorder",
    "TraceRecorder",
    "add_cumulative_work",
    "check_chunk",
    "check_driving_chunk",
    "clear_caches",
    "constant_speed_ledger",
    "driving_columns",
    "driving_step_work",
    "envelope_violations",
    "mujoco_warnings_collected",
    "output_file",
    "prepare",
    "run_batch",
    "run_recorded",
    "run_steps",
    "run_summary",
    "snapshot_columns",
    "summarize",
    "trace_columns",
    "versions",
    "write_atomically",
]
