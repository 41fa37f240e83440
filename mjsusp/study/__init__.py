"""The thesis's experiments on the MuJoCo truck, with its printed numbers beside ours (``mjsusp reproduce``).

* :mod:`mjsusp.study.registry`: every study, in report.md's order, with its title, settings and run; reproduce
  (:mod:`mjsusp.study.reproduce`), ``mjsusp experiment NAME`` and the command line read it.
* :mod:`mjsusp.study.constant_speed`: gain sets, ride indices, energy by event and their figures (``linear``
  and ``limited`` modes).
* :mod:`mjsusp.study.complex_model`: speed drop and engine energy by event (``nonlinear`` mode).
* :mod:`mjsusp.study.levelled`, :mod:`mjsusp.study.achievable`, :mod:`mjsusp.study.pareto`: the levelled designs as
  the truck drives, what active suspension can achieve, the comfort-energy design search.
* :mod:`mjsusp.study.sections`: report.md's sections 3a-3f, its gain tables and errata.
* :mod:`mjsusp.study.figures`: matplotlib set-up and the passive/active line styles.
* :mod:`mjsusp.study.tables`: report.md's Markdown tables.

:mod:`mjsusp.study.experiments` gathers the studies' functions; docs/design.md, section 2.
"""

SPEED = 20.0  # m/s, the thesis's
EVENT_SETTLE = 4.0  # s after an event's end over which its energy is counted
