"""The studies, registered in one place: ``mjsusp experiment NAME`` runs one, ``mjsusp reproduce`` those of the report.

Each :class:`Study` has its name, its title (its progress lines), its settings (full and ``--quick``), the function
that runs it and returns its report section, and whether report.md holds it; :data:`STUDIES` is in the report's
order (its sections 3a, 3b, … are the studies with ``in_report``, in turn). A new study is one entry here.

Kept light: a study's function imports its study when it runs, so that the command line's parser reads the names
without loading numpy or MuJoCo.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from mjsusp.core.errors import InputError
from mjsusp.design.thesis_tables import CARGOS
from mjsusp.study import pareto_settings


@dataclass
class Session:
    """One command's studies: where they write, full or ``--quick``, the dask scheduler and progress bars; and the
    results one study leaves for the next (reproduce runs the energy study once for sections 3c, 3d and 3g)."""

    out: Path
    quick: bool = False
    scheduler: str | None = None  # a dask.distributed scheduler's address, for the studies that sweep
    progress: bool | None = None  # progress bars on stderr (None: where stderr is a terminal)
    shared: dict[str, Any] = field(default_factory=dict)

    def settings(self, name: str) -> Any:
        """Study ``name``'s settings for this session: its ``quick`` ones or its ``full`` ones."""
        found = study(name)
        return found.quick if self.quick else found.full

    def once(self, key: str, make: Callable[[], Any]) -> Any:
        """``make()``'s result, made the first time ``key`` is asked for and kept for the session."""
        if key not in self.shared:
            self.shared[key] = make()
        return self.shared[key]


@dataclass(frozen=True)
class Study:
    """One study: its name (``mjsusp experiment NAME``), its title as it runs, its ``full`` and ``quick`` settings
    (its study function's keyword arguments, or a design search's :class:`~mjsusp.study.pareto_settings.Settings`),
    the function that runs it in a :class:`Session` and returns its report section (Markdown), whether report.md
    holds it, and whether reproduce runs it in a thread beside the others (``beside``: most of the work; reproduce
    starts it before them, so its section leads the registry for the log to read in order; the log says it runs
    in the background and its lines begin with its number)."""

    name: str
    title: str
    run: Callable[[Session], str]
    full: Mapping[str, Any] | pareto_settings.Settings = field(default_factory=dict)
    quick: Mapping[str, Any] | pareto_settings.Settings = field(default_factory=dict)
    in_report: bool = True
    beside: bool = False


# ------------------------------------------------------------------------------------------- the studies' runs


def _gain_sets(session: Session) -> str:
    from mjsusp.study import experiments as ex
    from mjsusp.study.sections import gain_set_section

    settings = session.settings("gain-sets")
    rows = ex.gain_set_study(
        session.out / "gain_set_study", scheduler=session.scheduler, progress=session.progress, **settings
    )
    return gain_set_section(rows, settings["duration"])


def _ride_rows(session: Session) -> list[dict[str, Any]]:
    """The ride-index study's rows (Table 6.5 at constant speed), run once a session."""
    from mjsusp.study import experiments as ex

    def run() -> list[dict[str, Any]]:
        return ex.ride_indices_study(session.out, progress=session.progress, **session.settings("ride-indices"))

    return session.once("ride-indices", run)


def _energy_runs(session: Session) -> tuple[list[dict[str, Any]], Any]:
    """The energy study's rows and runs (chapter 7 at constant speed), run once a session."""
    from mjsusp.study import experiments as ex

    def run() -> tuple[list[dict[str, Any]], Any]:
        return ex.energy_study(session.out, progress=session.progress, **session.settings("energy"))

    return session.once("energy", run)


def _ride_indices(session: Session) -> str:
    from mjsusp.study.sections import ride_section

    return ride_section(_ride_rows(session), session.settings("ride-indices")["duration"])


def _energy(session: Session) -> str:
    from mjsusp.study import experiments as ex
    from mjsusp.study.sections import energy_section

    rows, _ = _energy_runs(session)
    return energy_section(rows, ex.energy_verdicts(rows), session.settings("energy")["duration"])


def _figures(session: Session) -> str:
    from mjsusp.study import experiments as ex
    from mjsusp.study.sections import figures_section

    _, results = _energy_runs(session)
    return figures_section(ex.event_figures(results, session.out / "figures"), session.out)


def _speed_drop(session: Session) -> str:
    from mjsusp.study import experiments as ex
    from mjsusp.study.sections import speed_drop_section

    settings = session.settings("speed-drop")
    rows, _ = ex.speed_drop_study(session.out / "speed_drop", progress=session.progress, **settings)
    return speed_drop_section(rows, settings["duration"], session.out)


def _drive_energy(session: Session) -> str:
    from mjsusp.study import experiments as ex
    from mjsusp.study.sections import drive_energy_section

    settings = session.settings("drive-energy")
    rows, _ = ex.drive_energy_study(session.out / "drive_energy", progress=session.progress, **settings)
    return drive_energy_section(rows, session.out)


def _levelled(session: Session) -> str:
    """Section 3g (:mod:`mjsusp.study.levelled`) beside the constant-speed rows of 3b and 3c."""
    from mjsusp.study.levelled import levelled_section, levelled_study

    ride, (energy, _) = _ride_rows(session), _energy_runs(session)
    settings = session.settings("levelled")
    rows = levelled_study(session.out / "levelled", progress=session.progress, **settings)[:3]
    return levelled_section(*rows, ride, energy, settings["duration"])


def _achievable(session: Session) -> str:
    from mjsusp.study.achievable import study as achievable_study
    from mjsusp.study.achievable_report import section

    settings = session.settings("achievable")
    return section(achievable_study(session.out, settings, session.scheduler, session.progress))


def _preview(session: Session) -> str:
    from mjsusp.study.preview import preview_study
    from mjsusp.study.preview_report import section

    settings = session.settings("preview")
    out = session.out / "preview"
    rows = preview_study(out, scheduler=session.scheduler, progress=session.progress, **settings)
    return section(rows, session.out, out / "preview.png", settings["duration"])


def _mpc(session: Session) -> str:
    from mjsusp.study.mpc import mpc_study
    from mjsusp.study.mpc_report import section

    out = session.out / "mpc"
    rows = mpc_study(out, scheduler=session.scheduler, progress=session.progress, **session.settings("mpc"))
    return section(rows, session.out, out / "mpc.png")


def _pareto(session: Session) -> str:
    from mjsusp.study.pareto import pareto_experiment

    return pareto_experiment(session.out, session.settings("pareto"), session.scheduler, session.progress)


# ------------------------------------------------------------------------------------------------ the registry

#: Every study, in report.md's order; the design search (pareto), not in the report, comes last: reproduce leaves
#: it to ``mjsusp experiment pareto`` (its own smaller search feeds section 3h)
STUDIES: dict[str, Study] = {
    s.name: s
    for s in (
        Study(
            "gain-sets",
            "gain-set study",
            _gain_sets,
            full=dict(duration=180.0, cargos=CARGOS),
            quick=dict(
                duration=20.0,
                cargos=(0.0, 18000.0),
                variants=("physical",),
                scenarios=(("quarter", "ride_quality"), ("half", "ride_quality")),
            ),
            beside=True,
        ),
        Study(
            "ride-indices",
            "ride indices",
            _ride_indices,
            full=dict(duration=120.0, cargos=CARGOS),
            quick=dict(duration=40.0, cargos=(0.0, 18000.0)),
        ),
        Study("energy", "energy by event", _energy, full=dict(duration=120.0), quick=dict(duration=40.0)),
        Study("figures", "event figures", _figures),  # the energy study's runs, at its settings
        Study(
            "speed-drop",
            "forward-speed drop",
            _speed_drop,
            full=dict(duration=60.0),
            quick=dict(duration=10.0, controllers=("passive", "ride_quality_half")),
        ),
        Study(
            "drive-energy",
            "engine energy by event",
            _drive_energy,
            quick=dict(controllers=("passive", "ride_quality_half")),
        ),
        Study(
            "levelled",
            "Table 6.5 and chapter 7 as the truck drives (levelled designs)",
            _levelled,
            full=dict(duration=120.0, cargos=CARGOS),
            quick=dict(duration=40.0, cargos=(0.0, 18000.0)),
        ),
        Study(
            "achievable",
            "what active suspension can achieve",
            _achievable,
            full=pareto_settings.REPRODUCE,
            quick=pareto_settings.QUICK,
        ),
        Study(
            "preview",
            "what preview buys",
            _preview,
            full=dict(duration=60.0, cargos=(0.0, 9000.0, 18000.0), roads=("iso-C", "rough")),
            quick=dict(duration=30.0, cargos=(9000.0,), roads=("iso-C",)),
        ),
        Study(
            "mpc",
            "MPC within the actuators' limits",
            _mpc,
            full=dict(duration=60.0),
            quick=dict(
                duration=20.0,
                cases=(("custom", 18000.0), ("iso-C", 9000.0)),
                horizons=(1, 20),
                rates=(200.0,),
                families=(
                    ("ride_quality_half_mpc", "ride_quality_half", "limited"),
                    ("ride_quality_half_preview_mpc", "ride_quality_half_preview", "limited"),
                    ("ride_quality_half_levelled_mpc", "ride_quality_half_levelled", "nonlinear"),
                ),
            ),
            in_report=False,
        ),
        Study(
            "pareto",
            "comfort against energy (design search)",
            _pareto,
            full=pareto_settings.FULL,
            quick=pareto_settings.QUICK,
            in_report=False,
        ),
    )
}

#: The names of ``mjsusp experiment NAME``, in the registry's order
NAMES: tuple[str, ...] = tuple(STUDIES)


def study(name: str) -> Study:
    """The registered study called ``name``.

    Raises
    ------
    InputError
        No study has that name; the message lists the names there are.
    """
    if name not in STUDIES:
        raise InputError(f"unknown experiment {name!r} (expected one of {', '.join(NAMES)})")
    return STUDIES[name]


def report_studies() -> list[Study]:
    """The studies report.md holds, in its order (section 3a first)."""
    return [s for s in STUDIES.values() if s.in_report]
