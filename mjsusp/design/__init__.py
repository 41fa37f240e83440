"""Controller design from the linear models: half-car and quarter-car plants, weight sets, LQR and LQI gains,
the design files, the thesis's errata and printed gain tables, the gain cache, pitch stability.

Imports :mod:`mjsusp.model` and :mod:`mjsusp.core` (docs/design.md, section 2).
"""
