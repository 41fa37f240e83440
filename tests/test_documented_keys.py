"""The trace columns and summary keys are exactly those docs/design.md documents (section 6's column tables,
section 7's key table), both ways, for a real run of each mode and of the designs whose keys differ."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from mjsusp.laws.designs import load_design
from mjsusp.rollout import RunSpec, simulate

DESIGN = Path(__file__).parents[1] / "docs" / "design.md"
MODES = ("linear", "limited", "nonlinear")
#: (design, modes): a feedback design, passive, the semi-active skyhook (its own columns and ``law.semi_active``), a
#: levelled design (integral action: ``law.integral_end``, ``law.integral_held_time``; the complex model only)
RUNS = [
    (design, mode)
    for design, modes in (
        ("ride_quality_half", MODES),
        ("passive", MODES),
        ("skyhook", MODES),
        ("ride_quality_half_levelled", ("nonlinear",)),
        ("ride_quality_half_preview", ("linear",)),
        ("ride_quality_half_levelled_preview", ("nonlinear",)),
        ("ride_quality_half_preview_mpc", ("limited",)),
        ("ride_quality_half_levelled_mpc", ("nonlinear",)),
    )
    for mode in modes
]


def _section(number: str) -> str:
    """The text of docs/design.md's section ``number`` ("6", "6.1", "7"), to the next heading of its level."""
    text = DESIGN.read_text()
    depth = number.count(".") + 2
    heading = re.search(rf"^{'#' * depth} {re.escape(number)}\.? .*$", text, re.MULTILINE)
    assert heading, f"docs/design.md has no section {number}"
    rest = text[heading.end() :]
    following = re.search(rf"^#{{1,{depth}}} ", rest, re.MULTILINE)
    return rest[: following.start()] if following else rest


def _rows(section: str) -> list[list[str]]:
    """The cells of every table row of ``section`` whose first cell starts with a backticked name."""
    rows = []
    for line in section.splitlines():
        if line.startswith("| `"):
            rows.append([cell.strip() for cell in re.split(r"(?<!\\)\|", line.strip())[1:-1]])
    return rows


def _names(cell: str) -> list[str]:
    return re.findall(r"`([^`]+)`", cell)


def documented_columns(section: str) -> list[str]:
    """The trace columns of a section-6 table, in its order."""
    return [name for row in _rows(_section(section)) for name in _names(row[0])]


def _leaf_base(leaf: str) -> str:
    """``damper_f`` → ``damper``, ``speed_start`` → ``speed``: what a ``_r``/``_end`` of the same cell goes on."""
    return leaf.rsplit("_", 1)[0]


def _expand_key_cell(cell: str, meaning: str, columns: list[str]) -> list[str]:
    """Section 7's way of writing keys, spelled out: ``a.b_f``, ``_r`` (the same key, another ending), ``.rear``
    (the first key's group), a bare ``c`` (another key of the first key's group), ``x_f/_r`` (both), ``k_*`` with
    the endings in parentheses (``(`_start`, `_end`)``), and ``g.<column>`` for every column the meaning lists."""
    match = re.match(r"^(.*?)\s*\(((?:`[^`]+`,?\s*)+)\)\s*$", cell)
    main, endings = (match.group(1), _names(match.group(2))) if match else (cell, [])
    tokens = _names(main)
    first = tokens[0].split("/")[0]
    group = first.rsplit(".", 1)[0] if "." in first else ""
    keys: list[str] = []
    for token in tokens:
        head, *alternatives = token.split("/")
        if head.startswith("."):
            head = group + head
        elif head.startswith("_"):
            head = group + "." + _leaf_base(first.rsplit(".", 1)[-1]) + head if group else _leaf_base(first) + head
        elif "." not in head and token is not tokens[0]:
            head = f"{group}.{head}" if group else head
        names = [head] + [_leaf_base(head) + other for other in alternatives]
        for name in names:
            if name.endswith(".<column>"):
                keys += [name.replace("<column>", column) for column in columns]
            elif name.endswith("_*"):
                assert endings, f"docs/design.md section 7: {cell} has a wildcard and no endings"
                keys += [name[:-2] + ending for ending in endings]
            else:
                keys.append(name)
    return keys


def _applies(modes_cell: str, design, mode: str) -> bool:
    """Whether a key whose modes cell is ``modes_cell`` belongs to a run of ``design`` in ``mode``."""
    words = [word.strip() for word in modes_cell.replace("`", "").split(",")]
    known = {"all", "const.", *MODES, "integral action", "skyhook", "preview", "mpc"}
    assert set(words) <= known, f"docs/design.md section 7: unknown modes cell {modes_cell!r}"
    named = [word for word in words if word in ("all", "const.", *MODES)]
    in_mode = not named or any(
        word == "all" or word == mode or (word == "const." and mode != "nonlinear") for word in named
    )
    if "integral action" in words and design.integral is None:
        return False
    if "skyhook" in words and design.approach != "skyhook":
        return False
    if "preview" in words and design.preview is None:
        return False
    if "mpc" in words and design.approach != "mpc":
        return False
    return in_mode


def documented_keys(design, mode: str) -> set[str]:
    """Section 7's keys for a run of ``design`` in ``mode``, spelled out (nested keys dotted)."""
    rows = _rows(_section("7"))
    assert len(rows) > 40, "docs/design.md section 7: the key table was not found"
    keys, columns = set(), []
    for key_cell, _unit, meaning, modes_cell in rows:
        if "<column>" in key_cell:
            listed = [name for name in _names(meaning) if "," in name]
            if listed:  # the meaning lists the columns; "same columns" keeps the last list
                columns = [
                    expanded
                    for name in listed[0].split(",")
                    for head, *others in [name.strip().split("/")]
                    for expanded in [head] + [_leaf_base(head) + "_" + other.lstrip("_") for other in others]
                ]
            assert columns, f"docs/design.md section 7: no columns listed for {key_cell}"
        if _applies(modes_cell, design, mode):
            keys.update(_expand_key_cell(key_cell, meaning, columns))
    return keys


def summary_keys(summary: dict, prefix: str = "") -> set[str]:
    """The summary's keys, nested ones dotted (``energy.balance_residual``), down to its leaves."""
    keys = set()
    for key, value in summary.items():
        if isinstance(value, dict) and value:
            keys |= summary_keys(value, f"{prefix}{key}.")
        else:
            keys.add(prefix + key)
    return keys


def _covered(key: str, documented: set[str]) -> bool:
    """A key is documented by its own row or by its group's (``vehicle``, ``road_description``,
    ``law.semi_active``: a table documented as a whole)."""
    parts = key.split(".")
    return any(".".join(parts[:n]) in documented for n in range(1, len(parts) + 1))


@pytest.fixture(scope="module")
def runs():
    return {
        (design, mode): simulate(
            RunSpec(controller=design, cargo=9000.0, road="iso-C", duration=0.2, mode=mode, seed=1), progress=False
        )
        for design, mode in RUNS
    }


def test_the_documents_tables_are_read():
    assert documented_columns("6.1")[:3] == ["t", "x", "z_cg"] and len(documented_columns("6.1")) == 30
    assert len(documented_columns("6.2")) == 30 and documented_columns("6.3") == ["damping_f", "damping_r"]
    keys = documented_keys(load_design("ride_quality_half"), "nonlinear")
    spelled = ["controller", "limits.power", "rms.act_power_r", "peak.susp_defl_f", "tire_force_min.rear"]
    spelled += ["energy.damper_r", "energy.mechanical_end", "energy.rolling_r", "energy.bushings_end"]
    spelled += ["versions.python", "driving.speed_max", "driving.pitch_stability.stable", "law.integral_gain"]
    for key in spelled:
        assert key in keys, key
    assert "law.semi_active" not in keys and "law.integral_end" not in keys
    assert "law.semi_active" in documented_keys(load_design("skyhook"), "linear")
    assert "driving.distance" not in documented_keys(load_design("skyhook"), "limited")
    # the comparison sees a key too many: a group documented as a whole covers its members, nothing else does
    assert _covered("vehicle.body.sprung_mass", keys) and _covered("energy.drag", keys)
    assert not _covered("energy.bogus", keys) and not _covered("rms.speed", keys) and not _covered("law", keys)


@pytest.mark.parametrize("design, mode", RUNS)
def test_trace_columns_are_exactly_the_documented_ones(runs, design, mode):
    """Section 6: the fixed columns (6.1) in every mode, the driving columns (6.2) after them in ``nonlinear`` mode,
    a skyhook design's two (6.3) after all the others; in that order, no more and no fewer."""
    expected = documented_columns("6.1")
    if mode == "nonlinear":
        expected += documented_columns("6.2")
    if load_design(design).approach == "skyhook":
        expected += documented_columns("6.3")
    columns = list(runs[(design, mode)].columns)
    undocumented = [c for c in columns if c not in expected]
    missing = [c for c in expected if c not in columns]
    assert not undocumented and not missing, (
        f"{design} {mode}: trace columns not in docs/design.md section 6: {undocumented}; documented there but not "
        f"in the trace: {missing}"
    )
    assert columns == expected, f"{design} {mode}: the trace's columns are in another order than section 6's"


@pytest.mark.parametrize("design, mode", RUNS)
def test_summary_keys_are_exactly_the_documented_ones(runs, design, mode):
    """Section 7: every key the summary has is documented for its mode (nested keys dotted, ``rms.<column>`` for
    the columns its row lists), and every key documented for the run's mode and design is in its summary."""
    documented = documented_keys(load_design(design), mode)
    keys = summary_keys(runs[(design, mode)].summary)
    undocumented = sorted(key for key in keys if not _covered(key, documented))
    missing = sorted(key for key in documented if not any(k == key or k.startswith(key + ".") for k in keys))
    assert not undocumented and not missing, (
        f"{design} {mode}: summary keys not in docs/design.md section 7: {undocumented}; documented there for this "
        f"mode but not in the summary: {missing}"
    )
