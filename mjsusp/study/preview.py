"""What road preview buys (``mjsusp experiment preview``; report section "What preview buys").

For each shipped preview family (``ride_quality_half_preview`` and ``road_holding_half_preview`` at constant speed,
in ``linear`` mode; their ``_levelled_`` twins in the complex model) the same design at every preview time of
``PREVIEW_TIMES`` (the distance the sensor sees ahead of the front axle ÷ the design speed; ``None``: no preview,
the family's plain design; 0: wheelbase preview only), at each cargo and road; and a row set at the shipped distance
with the sensor's noise at ``NOISES``. The runs go through the sweep (:func:`mjsusp.study.sweep.run_sweep`: cached,
resumable, batched) under ``DIR/preview_runs``.

Each row's ``cost`` is the summary's (the design's own quadratic cost per second over every physics step);
``cost_predicted`` is the cost the closed loop alone predicts on the road's spectrum
(:func:`mjsusp.design.road_response.expected_cost`): on an ISO road the white road velocity of its band, on the
rough road its band-limited white height; empty for the complex model (whose truck is not the linear half car:
its CG above the hubs, its tires in the road's frame) and for noisy sensors. ``energy_drawn`` is the actuators'
supply's net draw (J); ``dtlc_*`` the dynamic tire load coefficients; ``sws_*`` the RMS suspension working space
(m).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np

from mjsusp.laws.designs import ControllerDesign, load_design
from mjsusp.sim.spec import RunSpec

#: s ahead of the front axle; None: no preview (the family's plain design), 0: wheelbase preview only
PREVIEW_TIMES: tuple[float | None, ...] = (None, 0.0, 0.05, 0.1, 0.2, 0.3, 0.5, 1.0)
NOISES = (0.0, 0.001, 0.003, 0.01)  # m RMS of the sensor's height error, at the shipped distance
#: the shipped preview families: (family, mode)
FAMILIES = (
    ("ride_quality_half_preview", "linear"),
    ("road_holding_half_preview", "linear"),
    ("ride_quality_half_levelled_preview", "nonlinear"),
    ("road_holding_half_levelled_preview", "nonlinear"),
)
SPEED = 20.0  # m/s
COLUMNS = (
    "family", "preview_time", "distance", "noise", "cargo", "road", "mode", "seed", "duration", "comfort", "cost",
    "cost_predicted", "energy_drawn", "dtlc_f", "dtlc_r", "sws_f", "sws_r",
)  # fmt: skip
FOLDER = "preview_runs"


def design_at(family: str, time: float | None, noise: float = 0.0) -> ControllerDesign:
    """``family``'s design with the sensor ``time`` s ahead at its design speed (None: without preview, the design
    the family adds preview to) and ``noise`` m RMS."""
    base = load_design(family)
    if time is None:
        return replace(base, name=base.name.removesuffix("_preview"), preview=None)
    preview = replace(base.preview, distance=time * base.preview.speed, noise=noise)
    label = f"{base.name}_{time:g}s" + (f"_noise{noise * 1e3:g}mm" if noise else "")
    return replace(base, name=label, preview=preview)


def grid(
    cargos: Sequence[float], roads: Sequence[str], duration: float, families: Sequence[tuple[str, str]] = FAMILIES
) -> list[dict[str, Any]]:
    """The study's rows before they run: each family's preview times at every cargo and road, then its noise rows
    at the shipped distance (the first cargo and road … the middle cargo and the first road)."""
    rows = []
    for family, mode in families:
        for cargo in cargos:
            for road in roads:
                for time in PREVIEW_TIMES:
                    rows.append(dict(family=family, mode=mode, cargo=float(cargo), road=road, time=time, noise=0.0))
        shipped = load_design(family).preview
        middle = float(cargos[len(cargos) // 2])
        for noise in NOISES[1:]:
            rows.append(
                dict(family=family, mode=mode, cargo=middle, road=roads[0], time=shipped.time, noise=noise)
            )  # fmt: skip
    for row in rows:
        row["design"] = design_at(row["family"], row["time"], row["noise"])
        row["spec"] = RunSpec(
            controller=row["design"], cargo=row["cargo"], road=row["road"], mode=row["mode"], duration=duration,
            speed=SPEED,
        )  # fmt: skip
    return rows


def road_velocity_psd(road: str, speed: float):
    """The one-sided velocity PSD (m²/s² per Hz) a wheel meets at ``speed`` on a generated road, and its band
    (Hz); None for a road without a stated spectrum."""
    from mjsusp.model.iso8608 import ISO_8608_GD, ISO_8608_N0
    from mjsusp.model.road_profiles import ISO_BAND, ROUGH_CUTOFF, ROUGH_RMS

    if road.startswith("iso-") and road[4:] in ISO_8608_GD:
        level = (2 * math.pi * ISO_8608_N0) ** 2 * ISO_8608_GD[road[4:]] * speed
        return (lambda f: np.full_like(f, level)), (ISO_BAND[0] * speed, ISO_BAND[1] * speed)
    if road == "rough":  # flat height PSD rms²/cutoff up to the cutoff
        height = ROUGH_RMS**2 / ROUGH_CUTOFF
        return (lambda f: (2 * math.pi * f) ** 2 * height / speed), (1e-3, ROUGH_CUTOFF * speed)
    return None


def predicted_cost(row: dict[str, Any], gain: Sequence[Sequence[float]]) -> float | None:
    """The row's cost predicted from the closed loop alone (None where it does not apply: the module's docstring)."""
    from mjsusp.design.road_response import cost_matrix, expected_cost
    from mjsusp.model.road_grid import DEFAULT_SPACING
    from mjsusp.model.vehicle import Vehicle

    spectrum = road_velocity_psd(row["road"], SPEED)
    if row["mode"] != "linear" or row["noise"] > 0 or spectrum is None:
        return None
    design, truck = row["design"], Vehicle().loaded(row["cargo"])
    register = design.preview_register(truck)
    extra = {} if register is None else {"feedforward": register.feedforward, "offsets": register.offsets}
    M = cost_matrix(design.weights, truck)
    psd, band = spectrum
    return expected_cost(truck, np.asarray(gain), M, SPEED, psd, band, spacing=DEFAULT_SPACING, **extra)


def _row(planned: dict[str, Any], record: dict[str, Any]) -> dict[str, Any]:
    summary, figures = record["summary"], record["row"]
    preview = summary["law"].get("preview")
    return {
        "family": planned["family"],
        "preview_time": "none" if planned["time"] is None else preview["time"],
        "distance": "" if preview is None else preview["distance"],
        "noise": planned["noise"],
        "cargo": planned["cargo"],
        "road": planned["road"],
        "mode": planned["mode"],
        "seed": summary["seed"],
        "duration": summary["duration"],
        "comfort": summary["comfort"],
        "cost": summary["cost"],
        "cost_predicted": predicted_cost(planned, summary["gain"]),
        "energy_drawn": summary["energy"]["actuator_drawn"],
        "dtlc_f": figures["dtlc_f"],
        "dtlc_r": figures["dtlc_r"],
        "sws_f": figures["sws_rms_f"],
        "sws_r": figures["sws_rms_r"],
    }


def preview_study(
    out: str | Path,
    cargos: Sequence[float] = (0.0, 9000.0, 18000.0),
    roads: Sequence[str] = ("iso-C", "rough"),
    duration: float = 60.0,
    scheduler: str | None = None,
    progress: bool | None = None,
    families: Sequence[tuple[str, str]] = FAMILIES,
) -> list[dict[str, Any]]:
    """Run the study into ``out`` (``preview.csv``, ``preview.png``, the runs in ``preview_runs/``); its rows."""
    from mjsusp.study.preview_report import preview_figure
    from mjsusp.study.sweep import Store, run_key, run_sweep, write_results

    out = Path(out)
    planned = grid(cargos, roads, duration, families)
    run_sweep([row["spec"] for row in planned], out / FOLDER, scheduler=scheduler, progress=progress)
    store = Store(out / FOLDER)
    rows = [_row(p, store.get(run_key(p["spec"]))) for p in planned]
    write_results(rows, out / "preview.csv")  # each row's keys are COLUMNS, in order
    preview_figure(rows, out / "preview.png")
    return rows
