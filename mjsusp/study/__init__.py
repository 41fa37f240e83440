"""The thesis's experiments on the MuJoCo truck, with its printed numbers beside ours (``mjsusp reproduce``).

* :mod:`mjsusp.study.constant_speed`: gain sets, ride indices, energy by event and their figures (``linear``
  and ``limited`` modes).
* :mod:`mjsusp.study.complex_model`: speed drop and engine energy by event (``nonlinear`` mode).
* :mod:`mjsusp.study.figures`: matplotlib set-up and the passive/active line styles.
* :mod:`mjsusp.study.tables`: report.md's Markdown tables.

:mod:`mjsusp.study.experiments` gathers their names; docs/design.md, section 2.
"""

SPEED = 20.0  # m/s, the thesis's
EVENT_SETTLE = 4.0  # s after an event's end over which its energy is counted
