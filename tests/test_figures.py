"""The report's figures and tables: units on the axes, passive visible, legends off the data, no clipped bars,
one number format a column, no table wider than eight columns; the validation plots' titles."""

import math
import re
from pathlib import Path

import numpy as np
import pytest

from mjsusp.analysis.validate import QUANTITIES, overlay_figure
from mjsusp.rollout import RunSpec
from mjsusp.study import experiments as ex
from mjsusp.study import sections as report_sections

UNIT = re.compile(r"\((m|m/s|m/s²|rad|rad/s²|N|kN|W|kW|J|kJ|kJ/km|s|–)\)$")


class Result:
    """A stand-in for a RunResult: a spec, trace columns by name and a summary."""

    def __init__(self, columns, spec=None, summary=None):
        self.columns, self.spec, self.summary = columns, spec, summary or {}

    def column(self, name):
        return self.columns[name]


@pytest.fixture(autouse=True)
def close_figures():
    yield
    import matplotlib.pyplot as plt

    plt.close("all")


def _trace(names, t, active=True):
    rng = np.random.default_rng(0)
    columns = {"t": t}
    for name in names:
        zero = not active and name.startswith(("act_force", "act_power"))
        columns[name] = np.zeros_like(t) if zero else np.sin(t * (1 + rng.random())) * (1 + 10 * rng.random())
    return columns


def _labelled_axes(figure):
    return [axis for axis in figure.axes if axis.get_visible() and (axis.lines or axis.patches)]


def _assert_units(figure, categories: bool = False):
    """Every y axis labelled with a unit, and every x axis but one of categories (controllers) too."""
    for axis in _labelled_axes(figure):
        assert UNIT.search(axis.get_ylabel()), axis.get_ylabel()
        if axis.get_xlabel():
            assert UNIT.search(axis.get_xlabel()), axis.get_xlabel()
    if not categories:
        assert any(axis.get_xlabel() for axis in figure.axes)


def _overlaps(a, b) -> bool:
    return a.x0 < b.x1 and b.x0 < a.x1 and a.y0 < b.y1 and b.y0 < a.y1


# ---------------------------------------------------------------------------------------------- tables


def _shape(cell: str):
    """What format a cell is in: scientific with n decimals, fixed with n decimals, or not a number."""
    if re.fullmatch(r"-?\d\.(\d+)e[+-]\d+", cell):
        return "scientific", len(cell.split("e")[0].split(".")[1])
    if re.fullmatch(r"-?\d{1,3}(,\d{3})*(\.\d+)?", cell):
        return "fixed", len(cell.split(".")[1]) if "." in cell else 0
    return "other", None


def _tables(markdown: str) -> list[tuple[list[str], list[list[str]]]]:
    """The Markdown tables in a text: (header, rows of cells)."""
    tables, lines = [], markdown.splitlines()
    i = 0
    while i < len(lines):
        if lines[i].startswith("|") and i + 1 < len(lines) and lines[i + 1].startswith("|---"):
            header = [c.strip() for c in lines[i].strip("|").split("|")]
            rows = []
            i += 2
            while i < len(lines) and lines[i].startswith("|"):
                rows.append([c.strip() for c in lines[i].strip("|").split("|")])
                i += 1
            tables.append((header, rows))
        else:
            i += 1
    return tables


def _assert_one_format_a_column(markdown: str, max_columns: int = ex.MAX_COLUMNS):
    tables = _tables(markdown)
    assert tables
    for header, rows in tables:
        assert len(header) <= max_columns, header
        for j, name in enumerate(header):
            shapes = {_shape(row[j]) for row in rows if row[j] != ex.MISSING}
            numbers = {s for s in shapes if s[0] != "other"}
            assert len(numbers) <= 1, (name, [row[j] for row in rows])


def test_a_column_has_one_number_format():
    rows = [
        {"engine_J_per_km": 1.378e6, "speed_drop": 0.2901, "residual": 3.7e-13, "TI": 1546.53},
        {"engine_J_per_km": 563_055.0, "speed_drop": 0.0028, "residual": -4.6e-4, "TI": 6.63},
        {"engine_J_per_km": 0.18, "speed_drop": 0.0, "residual": None, "TI": -0.0},
    ]
    text = ex.markdown_table(rows)
    _assert_one_format_a_column(text)
    cells = ex.format_columns(rows, list(rows[0]))
    assert cells["engine_J_per_km"] == ["1,378,000", "563,055", "0"]
    assert cells["speed_drop"] == ["0.2901", "0.0028", "0.0000"]
    assert cells["residual"] == ["3.700e-13", "-4.600e-04", ex.MISSING]
    assert cells["TI"] == ["1,546.5", "6.6", "0.0"]  # two significant digits at the smallest, no "-0.0"


def test_mixed_formats_in_a_column_are_caught():
    """The check itself: the old per-cell format gave 1.378e+06 beside 563,055."""
    with pytest.raises(AssertionError):
        _assert_one_format_a_column("| x |\n|---|\n| 1.378e+06 |\n| 563,055 |")


def test_a_wide_table_is_split_keeping_every_column():
    columns = ["controller", "road", "drive", *(f"q{i}" for i in range(13))]
    groups = ex.split_columns(columns, ("controller", "road", "drive"))
    assert all(len(g) <= ex.MAX_COLUMNS and g[:3] == ["controller", "road", "drive"] for g in groups)
    assert [c for g in groups for c in g[3:]] == columns[3:]
    rows = [{c: (c if i < 3 else float(i)) for i, c in enumerate(columns)}]
    tables = _tables(ex.markdown_table(rows))
    assert len(tables) == math.ceil(13 / 5) and {c for header, _ in tables for c in header} == set(columns)
    assert all(len(header) <= ex.MAX_COLUMNS for header, _ in tables)
    with pytest.raises(ValueError):
        ex.split_columns(columns, columns[:8])


def _energy_rows():
    rows = []
    for event in ("single_bump", "ramp"):
        for axle in ("front", "rear"):
            row = {"event": event, "axle": axle, "window_s": "1.00-2.00"}
            for label in ("passive", "quarter limited", "half limited", "quarter unlimited", "half unlimited"):
                row[f"damper_J {label}"] = None if event == "ramp" and "unlimited" in label else 12_345.6
                if label != "passive":
                    row[f"actuator_positive_J {label}"] = row[f"damper_J {label}"] and 3.59
            for approach in ("quarter", "half"):
                row[f"saved_J {approach}"] = -1.5e6 if axle == "front" else 0.37
                row[f"net_cost_J {approach}"] = 2.5e-3
            rows.append(row)
    return rows


def _speed_drop_rows():
    rows = []
    for controller in ("passive", "ride_quality_half"):
        for road in ("flat", "rough"):
            for drive in ("cruise", "throttle held"):
                rows.append(
                    {
                        "controller": controller,
                        "road": road,
                        "drive": drive,
                        "engine_torque_Nm": 213.8,
                        "speed_end": 19.7,
                        "speed_mean": 19.8,
                        "distance_m": 199.0,
                        "speed_drop": 0.0 if road == "flat" else 0.29,
                        "balance_residual": 3.7e-13 if road == "flat" else -4.6e-4,
                        **{
                            k: (1.378e6 if road == "rough" else 0.18)
                            for k in (
                                "engine_J_per_km",
                                "extra_engine_J_per_km",
                                "engine_and_actuators_J_per_km",
                                "dampers_J_per_km",
                                "tire_dampers_J_per_km",
                                "actuator_positive_J_per_km",
                                "actuator_net_J_per_km",
                                "extra_engine_and_actuators_J_per_km",
                                "drag_J_per_km",
                                "rolling_J_per_km",
                                "slip_J_per_km",
                            )
                        },
                    }
                )
    return rows


def _drive_energy_rows():
    rows = []
    for event in ("single_bump", "ramp"):
        for controller in ("passive", "ride_quality_half"):
            row = {"event": event, "controller": controller, "window_m": "398-483", "speed_min": 19.84}
            for key in ("engine", "actuator_positive", "engine_and_actuators", "extra_vs_passive", "stored"):
                row[f"{key}_J"] = 4.217e6 if event == "ramp" else 156_615.0
            for label, _ in ex.ENGINE_SHARES:
                row[f"{label}_J"] = 0.41 if controller == "passive" else 86_476.0
            rows.append(row)
    return rows


def test_the_reports_tables_are_narrow_and_one_format_a_column():
    energy = _energy_rows()
    sections = [
        report_sections.energy_section(energy, ex.energy_verdicts(energy), 40.0),
        report_sections.speed_drop_section(_speed_drop_rows(), 10.0, Path("study")),
        report_sections.drive_energy_section(_drive_energy_rows(), Path("study")),
        report_sections.errata(),
    ]
    for text in sections:
        _assert_one_format_a_column(text)
    speed_drop_headers = {c for header, _ in _tables(sections[1]) for c in header}
    for column in ("speed_drop", "engine_J_per_km", "slip_J_per_km", "balance_residual"):
        assert column in speed_drop_headers


# --------------------------------------------------------------------------------------- validation plots


def _validation_result(active: bool):
    t = np.linspace(0.0, 10.0, 1001)
    columns = _trace(QUANTITIES, t, active)
    reference = {q: columns[q] * 1.01 for q in QUANTITIES}
    return Result(columns), reference


def test_a_passive_validation_plot_has_no_nan_and_units_everywhere():
    result, reference = _validation_result(active=False)
    figure = overlay_figure(result, reference, "passive 9000 kg iso-C dt 1 ms")
    titles = [axis.get_title() for axis in figure.axes] + [figure._suptitle.get_text()]
    assert not any("nan" in title.lower() for title in titles), titles
    shown = _labelled_axes(figure)
    assert len(shown) == len(QUANTITIES) - 2  # the actuator forces are zero in both: no panel
    assert "not active" in figure._suptitle.get_text() and "act_force_f" in figure._suptitle.get_text()
    _assert_units(figure)


def test_a_validation_plot_whose_reference_is_zero_says_so():
    result, reference = _validation_result(active=True)
    reference["act_force_f"] = np.zeros_like(reference["act_force_f"])
    figure = overlay_figure(result, reference, "odd case")
    titles = [axis.get_title() for axis in figure.axes]
    assert len(_labelled_axes(figure)) == len(QUANTITIES)
    assert not any("nan" in title.lower() for title in titles)
    assert any(title.startswith("act_force_f") and "n/a" in title for title in titles)
    _assert_units(figure)


# ------------------------------------------------------------------------------------------ report figures


def _event_results():
    t = np.linspace(0.0, 30.0, 3001)
    names = [name for column in ex.FIGURE_QUANTITIES for name, _, _ in column]
    return Result(_trace(names, t, active=False)), Result(_trace(names, t, active=True))


def test_event_figures_show_passive_under_active_and_both_actuators():
    passive, active = _event_results()
    figure = ex.event_figure(passive, active, "single_bump", (19.8, 24.2), "half limited")
    _assert_units(figure)
    labels = [axis.get_ylabel() for axis in figure.axes]
    assert "front actuator power (kW)" in labels and "rear actuator power (kW)" in labels
    for axis in _labelled_axes(figure):
        under, over = axis.lines
        assert under.get_label() == "passive" and over.get_label().startswith("active")
        assert under.get_linewidth() > 2 * over.get_linewidth() and under.get_zorder() < over.get_zorder()
        assert under.get_alpha() is not None and under.get_alpha() < 1.0
    figure.canvas.draw()
    (legend,) = figure.legends
    box = legend.get_window_extent()
    assert not any(_overlaps(box, axis.get_window_extent()) for axis in figure.axes)


def test_event_figures_are_written(tmp_path):
    passive, active = _event_results()
    paths = ex.event_figures({"passive": passive, "half limited": active}, tmp_path)
    assert paths and all(p.stat().st_size > 10_000 for p in paths)


def _speed_drop_results():
    results = {}
    x = np.linspace(0.0, 200.0, 201)
    for controller in ("passive", "ride_quality_half"):
        for road in ("flat", "rough"):
            for drive in ("cruise", "throttle held"):
                speed = 20.0 - (0.3 if road == "rough" else 0.01) * x / 200.0
                actuators = 0.0 if controller == "passive" else 1.1e5
                summary = {
                    "driving": {"distance": 200.0},
                    "energy": {"engine": 3.2e5, "actuator_positive_f": actuators, "actuator_positive_r": actuators},
                }
                results[(controller, road, drive)] = Result({"x": x, "speed": speed}, summary=summary)
    return results


def test_the_speed_drop_legends_are_off_the_bars():
    figure = ex.speed_drop_plot(_speed_drop_results(), "rough")
    _assert_units(figure)
    figure.canvas.draw()
    speeds, energies = figure.axes
    for axis in (speeds, energies):
        box = axis.get_legend().get_window_extent()
        assert not _overlaps(box, axis.get_window_extent())  # outside the axes: off the data
    tallest = max(p.get_y() + p.get_height() for p in energies.patches)
    assert energies.get_ylim()[1] > 1.05 * tallest
    lines = {line.get_label(): line for line in speeds.lines}
    assert lines["passive, rough"].get_linewidth() > lines["ride_quality_half, rough"].get_linewidth()


def test_the_drive_energy_stacks_are_not_clipped():
    rows = []
    for event, scale in (("single_bump", 1.0), ("ramp", 25.0)):
        for controller, stored in (("passive", -300.0), ("ride_quality_half", 2.0e6)):
            row = {"event": event, "controller": controller, "engine_J": 1.5e5 * scale}
            row["actuator_positive_J"] = 0.0 if controller == "passive" else 3e4
            for label, _ in ex.ENGINE_SHARES:
                row[f"{label}_J"] = 4e4 * scale  # the losses' stack is taller than the engine's bar
            row["stored_J"] = stored
            rows.append(row)
    figure = ex.drive_energy_plot(rows)
    _assert_units(figure, categories=True)
    for axis in figure.axes:
        low, high = axis.get_ylim()
        tops = [p.get_y() + max(p.get_height(), 0) for p in axis.patches]
        bottoms = [p.get_y() + min(p.get_height(), 0) for p in axis.patches]
        assert max(tops) < high and min(bottoms) >= low
        assert high - max(tops) > 0.05 * (high - low)  # headroom
        negative = [p for p in axis.patches if p.get_height() < 0]
        assert all(p.get_y() == 0.0 for p in negative)  # a negative share hangs from zero
    figure.canvas.draw()
    (legend,) = figure.legends
    assert not any(_overlaps(legend.get_window_extent(), axis.get_window_extent()) for axis in figure.axes)


def test_the_speed_figure_shows_the_passive_truck_under_the_active_one():
    x = np.linspace(0.0, 2000.0, 2001)
    results = {}
    for label, controller in (("passive, 0 kg", "passive"), ("ride_quality_half, 0 kg", "ride_quality_half")):
        spec = RunSpec(controller=controller, cargo=0.0, road="custom", mode="nonlinear")
        results[label] = Result({"x": x, "speed": 20.0 + 0 * x, "gear": 6.0 + 0 * x}, spec=spec)
    figure = ex.speed_plot(results)
    _assert_units(figure)
    passive, active = figure.axes[0].lines
    assert passive.get_linewidth() > active.get_linewidth() and passive.get_zorder() < active.get_zorder()
    figure.canvas.draw()
    box = figure.axes[0].get_legend().get_window_extent()
    assert not _overlaps(box, figure.axes[0].get_window_extent())
    assert math.isclose(figure.axes[1].lines[0].get_linewidth(), passive.get_linewidth())


def test_each_section_of_the_constant_speed_studies_leads_with_its_heading():
    """sections 3a, 3b and 3d from rows of the studies' shape (mjsusp/study/sections.py)."""
    gain_rows = [
        {"variant": "physical", "approach": "half", "weights": "ride_quality", "model_cargo": m, "gains_cargo": g,
         "EI_R_hp2s": 1000.0 + m / 10 - g / 100, "EI_F_hp2s": 900.0 - g / 100, "EI_R_printed_hp2s": None}
        for m in (0.0, 18000.0) for g in (0.0, 18000.0)
    ]  # fmt: skip
    text = report_sections.gain_set_section(gain_rows, 20.0)
    assert text.startswith("## 3a. Gain-set study") and "20 s on the rough road" in text
    assert "holds in 2 of 2 model/scenario/variant cases" in text  # the 18 t gains have the lowest EI everywhere
    ride_rows = [
        {"controller": c, "cargo": m, "ZI": z, "TI": t}
        for c, m, z, t in (("ride_quality_quarter", 0.0, 1.0, 1.0), ("ride_quality_half", 0.0, 2.0, 2.0),
                           ("ride_quality_quarter", 18000.0, 1.0, 3.0), ("ride_quality_half", 18000.0, 2.0, 1.0))
    ]  # fmt: skip
    text = report_sections.ride_section(ride_rows, 40.0)
    assert text.startswith("## 3b. Ride indices") and "lower TI at 18000 kg" in text
    figures = report_sections.figures_section([Path("study/figures/event_ramp.png")], Path("study"))
    assert figures.startswith("## 3d. Figures") and figures.endswith("![event_ramp](figures/event_ramp.png)")
