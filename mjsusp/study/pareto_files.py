"""The design search's files: ``pareto.csv`` written and read back, and a design file for every design on a front
(``DIR/designs/<design>.toml``, which ``mjsusp simulate --controller`` runs as the row's design).
"""

from __future__ import annotations

import csv
import io
import json
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from mjsusp.core.files import write_atomically
from mjsusp.study.pareto_space import Candidate

COLUMNS = (
    "design", "approach", "source", "cargo", "road", "speed", "duration", "seed", "mode", "comfort",
    "comfort_vs_passive", "energy_drawn", "dtlc", "dtlc_f", "dtlc_r", "sws", "sws_f", "sws_r", "feasible",
    "on_front", "reason", "log10_body", "log10_wheel", "log10_pitch", "log10_sky",
)  # fmt: skip


def design_toml(candidate: Candidate, comment: str = "") -> str:
    """A design file for ``candidate`` that :func:`mjsusp.laws.designs.load_design` reads back as the same design."""
    if candidate.text is not None:
        return candidate.text
    lines = [f"# {line}" for line in comment.splitlines()]
    tables = {k: v for k, v in candidate.data.items() if isinstance(v, dict)}
    for key, value in candidate.data.items():
        if key not in tables:
            lines.append(f"{key} = {_toml_value(value)}")
    for key, table in tables.items():
        lines += ["", f"[{key}]"] + [f"{k} = {_toml_value(v)}" for k, v in table.items()]
    return "\n".join(lines) + "\n"


def _toml_value(value: Any) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, str):
        return json.dumps(value)
    if isinstance(value, float):
        return repr(value)  # the shortest text that reads back as the same double
    if isinstance(value, int):
        return str(value)
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(_toml_value(v) for v in value) + "]"
    raise TypeError(f"no TOML form for {value!r}")


def write_csv(rows: Sequence[dict[str, Any]], path: Path) -> None:
    text = io.StringIO()
    writer = csv.DictWriter(text, fieldnames=COLUMNS, lineterminator="\n", extrasaction="ignore")
    writer.writeheader()
    for row in rows:
        writer.writerow({k: (repr(v) if isinstance(v, float) else v) for k, v in row.items()})
    write_atomically(path, text.getvalue())


def read_csv(path: Path) -> list[dict[str, Any]]:
    """``pareto.csv`` back as rows of numbers and booleans."""
    numbers = {"cargo", "speed", "duration", "comfort", "comfort_vs_passive", "energy_drawn", "dtlc", "dtlc_f"}
    numbers |= {"dtlc_r", "sws", "sws_f", "sws_r", "log10_body", "log10_wheel", "log10_pitch", "log10_sky"}
    rows = []
    with open(path, encoding="utf-8", newline="") as stream:
        for raw in csv.DictReader(stream):
            row: dict[str, Any] = dict(raw)
            for key in numbers:
                row[key] = float(row[key])
            row["seed"] = int(row["seed"])
            row["feasible"] = row["feasible"] == "True"
            row["on_front"] = row["on_front"] == "True"
            rows.append(row)
    return rows


def write_designs(rows: Sequence[dict[str, Any]], chosen: Sequence[Candidate], folder: Path) -> list[Path]:
    """``folder/<design>.toml`` for every design on a front."""
    by_name = {(c.name, c.cargo): c for c in chosen}
    written = []
    for row in rows:
        if not row["on_front"]:
            continue
        candidate = by_name[(row["design"], row["cargo"])]
        path = folder / f"{candidate.name}.toml"
        if path in written:
            continue
        sky = candidate.approach == "skyhook"
        coordinates = "s = log10(c_sky/b)" if sky else "(b, w[, p])"
        unit = "decades of the passive damping b" if sky else "decades about the thesis's ride-quality weights"
        where = f"grid point {coordinates} = {candidate.point} ({unit}; mjsusp/study/pareto.py)"
        comment = (
            f"Found by mjsusp experiment pareto: family {candidate.approach}, {where}.\n"
            f"On the comfort-energy front at {row['cargo']:g} kg on {row['road']} at {row['speed']:g} m/s."
        )
        folder.mkdir(parents=True, exist_ok=True)
        write_atomically(path, design_toml(candidate, comment))
        written.append(path)
    return written
