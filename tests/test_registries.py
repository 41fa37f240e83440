"""The registries: every road (mjsusp/model/road_registry.py) and every study (mjsusp/study/registry.py) in one
place, read by the command line, make_road, reproduce and ``mjsusp experiment``."""

import argparse
import re
import subprocess
import sys
from pathlib import Path

import pytest

from mjsusp.core.errors import InputError
from mjsusp.model.road import ROAD_SPECS, make_road
from mjsusp.model.road_registry import ROADS, road_kind, roads_help
from mjsusp.study import registry

# ---------------------------------------------------------------------------------------------------- roads


@pytest.mark.parametrize("label", list(ROADS))
def test_every_registered_road_is_made_under_its_name(label, tmp_path):
    kind = ROADS[label]
    if not kind.names:  # road files: any path ending .csv
        path = tmp_path / "two.csv"
        path.write_text("x,z\n0,0\n150,0.01\n")
        assert road_kind(path) is kind and road_kind(str(path)) is kind
        assert make_road(path, 100.0).name == "two.csv"
        return
    assert label == (kind.names[0] if len(kind.names) == 1 else f"{kind.names[0]} … {kind.names[-1]}")
    for name in kind.names:
        assert road_kind(name) is kind
        road = make_road(name, 100.0, seed=1)
        assert road.name == name and road.length >= 100.0


def test_the_road_names_are_every_registered_name_once_in_the_message_s_order():
    names = [name for kind in ROADS.values() for name in kind.names]
    assert sorted(ROAD_SPECS) == sorted(names) and len(set(ROAD_SPECS)) == len(ROAD_SPECS)
    assert ROAD_SPECS[:4] == ("rough", "custom", "sines", "flat")
    assert ROAD_SPECS[4:] == tuple(f"iso-{c}" for c in "ABCDEFGH")


@pytest.mark.parametrize("spec", ["bumpy", "iso-c", "Rough", "iso-"])
def test_an_unknown_road_is_refused_with_every_name(spec):
    with pytest.raises(InputError, match=re.escape(", ".join(ROAD_SPECS))):
        road_kind(spec)


def test_a_path_is_a_road_file_whatever_its_name():
    assert not ROADS["FILE.csv"].names and road_kind(Path("rough")) is ROADS["FILE.csv"]
    assert road_kind("ROAD.CSV") is ROADS["FILE.csv"] and road_kind("rough") is ROADS["rough"]


def test_the_help_gives_each_road_its_line_in_the_registry_s_order(cli):
    text = roads_help()
    places = [text.index(f"{label}: {kind.description}") for label, kind in ROADS.items()]
    assert places == sorted(places) and text.count("; ") == len(ROADS) - 1
    shown = " ".join(cli("simulate", "--help").stdout.split())
    for label, kind in ROADS.items():
        assert f"{label}: {kind.description}" in shown


def test_the_registries_load_neither_numpy_nor_a_study():
    probe = (
        "import sys; import mjsusp.model.road_registry, mjsusp.study.registry\n"
        "print(sorted(m for m in sys.modules if m == 'numpy' or m.startswith('mjsusp.study.') or m == 'mjsusp.sim'))"
    )
    result = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True, timeout=120)
    assert result.stdout.strip() == "['mjsusp.study.pareto_settings', 'mjsusp.study.registry']", result.stderr


# -------------------------------------------------------------------------------------------------- studies


def test_every_study_has_its_name_a_title_settings_and_a_run():
    assert registry.NAMES == tuple(registry.STUDIES)
    for name, study in registry.STUDIES.items():
        assert study.name == name and study.title and callable(study.run)
        assert type(study.full) is type(study.quick)
        assert registry.study(name) is study
    assert [s.name for s in registry.report_studies()] == [s.name for s in registry.STUDIES.values() if s.in_report]
    assert "pareto" in registry.NAMES and not registry.STUDIES["pareto"].in_report
    assert registry.report_studies()[0].beside  # the gain-set study runs beside the others
    beside = [s.beside for s in registry.report_studies()]
    assert beside == sorted(beside, reverse=True)  # reproduce starts them first: they lead, for its log's order


def test_an_unknown_study_is_refused_with_every_name():
    with pytest.raises(InputError, match=re.escape(", ".join(registry.NAMES))):
        registry.study("gain_sets")


def test_a_session_takes_quick_or_full_settings_and_makes_a_shared_result_once(tmp_path):
    quick, full = registry.Session(tmp_path, quick=True), registry.Session(tmp_path)
    assert quick.settings("energy") == {"duration": 40.0} and full.settings("energy") == {"duration": 120.0}
    made = []
    for _ in range(3):
        assert quick.once("rows", lambda: made.append(1) or len(made)) == 1
    assert made == [1] and full.shared == {}


def _experiment_choices(parser: argparse.ArgumentParser) -> tuple:
    (subcommands,) = [a for a in parser._actions if isinstance(a, argparse._SubParsersAction)]
    (name,) = [a for a in subcommands.choices["experiment"]._actions if a.dest == "name"]
    return tuple(name.choices)


def test_the_command_line_s_experiments_are_the_registry_s(cli):
    from mjsusp.app.cli import build_parser

    assert _experiment_choices(build_parser()) == registry.NAMES
    text = " ".join(cli("experiment", "--help").stdout.split())
    for name in registry.NAMES:  # the help's prose names each
        assert re.search(rf"\b{re.escape(name)}\b", text.split("positional arguments:")[-1]), name


@pytest.fixture
def fake_studies(monkeypatch):
    """The registry with studies that only say their name, and reproduce's fixed parts stubbed."""
    from mjsusp.study import reproduce

    ran: list[str] = []

    def section_of(name):
        def run(session):
            ran.append(name)
            (session.out / f"{name}.txt").write_text(str(session.settings(name)))
            return f"## {name}"

        return run

    studies = {
        name: registry.Study(name, f"study {name}", section_of(name), {"full": 1}, {"quick": 1}, in_report, beside)
        for name, in_report, beside in (("a", True, False), ("b", True, True), ("c", False, False), ("d", True, False))
    }
    monkeypatch.setattr(registry, "STUDIES", studies)
    monkeypatch.setattr(registry, "NAMES", tuple(studies))
    monkeypatch.setattr(reproduce, "gain_tables", lambda: "GAIN TABLES")
    monkeypatch.setattr(reproduce, "errata", lambda: "ERRATA")
    return ran


def test_reproduce_writes_the_report_s_studies_in_the_registry_s_order(fake_studies, tmp_path, capsys):
    from mjsusp.study.reproduce import reproduce

    text = reproduce(tmp_path, quick=True, progress=False).read_text()
    assert re.findall(r"^## \w+$", text, re.M) == ["## a", "## b", "## d"] and "GAIN TABLES" in text
    assert sorted(fake_studies) == ["a", "b", "d"] and (tmp_path / "a.txt").read_text() == "{'quick': 1}"
    log = capsys.readouterr().err
    for number, name in enumerate("abd", start=1):
        assert f"[{number}/3] study {name} done in" in log
    assert "3 experiments done" in log


def test_run_experiment_runs_one_study_at_its_settings(fake_studies, tmp_path):
    from mjsusp.study.reproduce import run_experiment

    assert run_experiment("c", tmp_path, progress=False) == "## c" and fake_studies == ["c"]
    assert (tmp_path / "c.txt").read_text() == "{'full': 1}"
    with pytest.raises(InputError, match="expected one of a, b, c, d"):
        run_experiment("e", tmp_path)
