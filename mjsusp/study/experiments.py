"""The thesis's experiments and their figures, by name: the studies of :mod:`mjsusp.study`, gathered here.

The constant-speed studies are in :mod:`mjsusp.study.constant_speed`, the complex model's in
:mod:`mjsusp.study.complex_model`, report.md's tables in :mod:`mjsusp.study.tables` (docs/design.md, section 2).
Which experiments there are, and their settings, is :mod:`mjsusp.study.registry`'s.
"""

from __future__ import annotations

from mjsusp.study import EVENT_SETTLE, SPEED
from mjsusp.study.complex_model import (
    ENGINE_SHARES,
    EVENT_SETTLE_DISTANCE,
    LOADED_CARGO,
    SPEED_DROP_CONTROLLERS,
    drive_energy_figure,
    drive_energy_plot,
    drive_energy_study,
    speed_drop_figure,
    speed_drop_plot,
    speed_drop_study,
    speed_figure,
    speed_plot,
)
from mjsusp.study.constant_speed import (
    FIGURE_QUANTITIES,
    PRINTED_EI_R,
    PRINTED_RIDE_INDICES,
    design_at,
    energy_study,
    energy_verdicts,
    event_figure,
    event_figures,
    event_windows,
    gain_set_study,
    gain_set_verdicts,
    ride_index_crossover,
    ride_indices_study,
)
from mjsusp.study.figures import ACTIVE_STYLE, PASSIVE_STYLE
from mjsusp.study.tables import (
    MAX_COLUMNS,
    MISSING,
    column_format,
    format_columns,
    markdown_table,
    split_columns,
    transposed_table,
    write_report,
)

__all__ = [
    "ACTIVE_STYLE",
    "ENGINE_SHARES",
    "EVENT_SETTLE",
    "EVENT_SETTLE_DISTANCE",
    "FIGURE_QUANTITIES",
    "LOADED_CARGO",
    "MAX_COLUMNS",
    "MISSING",
    "PASSIVE_STYLE",
    "PRINTED_EI_R",
    "PRINTED_RIDE_INDICES",
    "SPEED",
    "SPEED_DROP_CONTROLLERS",
    "column_format",
    "design_at",
    "drive_energy_figure",
    "drive_energy_plot",
    "drive_energy_study",
    "energy_study",
    "energy_verdicts",
    "event_figure",
    "event_figures",
    "event_windows",
    "format_columns",
    "gain_set_study",
    "gain_set_verdicts",
    "markdown_table",
    "ride_index_crossover",
    "ride_indices_study",
    "speed_drop_figure",
    "speed_drop_plot",
    "speed_drop_study",
    "speed_figure",
    "speed_plot",
    "split_columns",
    "transposed_table",
    "write_report",
]
