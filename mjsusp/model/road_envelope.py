"""The road as a tire sees it: the envelope of a profile by the rolling wheel, and the edges the complex model's point
contact cannot take (docs/design.md, "Sharp edges").

Both tire laws touch the road at one point under the hub (docs/design.md, section 10.2). A real tire cannot follow a
feature shorter than its contact patch or sharper than its radius: it bridges a pothole narrower than itself and
climbs a step along an arc about its corner. So the road a run's point contact sees is the road *enveloped* by the
wheel. First the path of the hub of a rigid ring of the wheel's radius R rolling over the profile, lowered by R:

    h_ring(x) = max over |u| ≤ R of [h(x + u) + √(R² − u²)] − R

a grey dilation of the profile with the ring's lower arc as its (non-flat) structuring element (:func:`hub_path`,
``scipy.ndimage.grey_dilation``): the rigid-wheel (geometric) filter with which the enveloping models of Zegelaar
(*The dynamic response of tyres to brake torque variations and road unevennesses*, TU Delft, 1998) and Schmeitz
(*A semi-empirical three-dimensional model of the pneumatic tyre rolling over arbitrarily uneven road surfaces*,
TU Delft, 2004) begin. Then its moving average over the tire's static contact patch, 2·√(2·R·δ) long with δ the
static deflection (:func:`footprint_average`, :func:`contact_length`; 0.22-0.45 m for the thesis truck's tires),
a fixed footprint that rounds the kinks the ring leaves where it bridges a hole or first touches a step. The
simplification: a rigid ring of the unloaded radius and a footprint of fixed length stand for the deformable tire
(Schmeitz's tandem of elliptical cams is not modelled), and one profile serves both axles: the smaller wheel's, which
reaches furthest into a hole, over the shorter patch.

Where it applies (:func:`tire_envelope`). Where the ring reaches every point of a road, the road is the road the tire
sees and is kept as it is, bit for bit: the envelope applies only to a road with a point the ring cannot reach by
more than ``ENVELOPE_TOLERANCE`` (3 mm; :func:`unreachable_depth`, the grey closing of the profile less the profile).
On the 0.05 m grid the ring's discrete closing reaches the package's smooth roads to within 0.2 mm (custom), 0.8 mm
(iso-C) and 2.3 mm (iso-D; 100 km, seeds 0-4: the grid's own error, their curvature being below 1/R), and rough,
sines and flat exactly, so those roads and their runs are unchanged. ISO classes E to H, whose band runs to
3 cycles/m at amplitudes a wheel cannot follow, lie beyond its reach (E: 3.7 mm over 300 m, 11 mm over 100 km; H:
0.22-0.34 m) and are enveloped. A road that needs the envelope gets it whole (on a straight stretch the ring's path
stands R·(sec α − 1) above the road, as a rigid wheel's hub does: 4.5 mm on a 15 % grade, nothing below 6 %, which
the grid does not resolve), once: the result is ``Road.enveloped``, not a road to envelope again.

Measured over a 0.3 m deep, 0.5 m long pothole with vertical walls at x = 100 m (a road file; ``mjsusp simulate
--controller passive --cargo 9000 --road pothole.csv --duration 10``, ``balance_residual`` of the complex model /
``--mode limited``): the road as it is -3.3e-2 / +3.0e-1 (the tires' slip 63 kJ); the ring's path -1.6e-3 / -7.9e-3;
that averaged over the patch -5.6e-4 / +7.1e-3 (slip 1.0 kJ); the closing (the surface the ring touches, which
keeps the rims it pivots on as kinks) -5.4e-3 / +2.6e-2.

What the complex model's point contact cannot take (:func:`first_edge`, ``EDGE_JUMP``). Its tire takes its deflection
along the normal of the heightfield segment under the hub, d = (z_hub − z_road)·cos α, so where the slope changes
from α₁ to α₂ the deflection jumps by about r·(cos α₁ − cos α₂), r the wheel's radius, without the hub moving: the
tire spring's energy, ½·F_s²/kt in the ledger, changes by about the wheel load times that jump with no work done.
Smaller steps do not help: the jump is geometric (a 10 cm step, empty: -1.35e-2, -1.38e-2, -1.28e-2 at 1, 0.5 and
0.25 ms). The jump that counts is the largest change of r·cos α within one wheel diameter of road, the ring's reach,
so that a kink split over two nodes counts once (:func:`deflection_jumps`). Measured (passive, 20 m/s, 1 ms, 10 s, a
step up or down or a pothole at x = 100 m, enveloped; the larger |``balance_residual``| of up and down at 0 / 9 000 /
18 000 kg, and the jump empty / loaded): steps of 2 cm 2.9e-4 / 7.7e-5 / 2.6e-5 (1.3 / 0.7 mm), 5 cm 2.9e-3 /
1.4e-3 / 8.0e-4 (8.0 / 4.2 mm), 10 cm 1.35e-2 / 5.3e-3 / 5.6e-3 (27.9 / 15.9 mm), 12 cm 1.6e-2 / 7.5e-3 (38.9 /
22.3 mm), 15 cm 2.3e-2 / 1.1e-2 (51 / 33 mm), 20 cm 3.3e-2 / 1.9e-2 / 2.0e-2 (79 / 53 mm); potholes (deep × long) of
0.3 × 0.3 m at most 2.5e-4 (2.6 / 1.3 mm), 0.3 × 0.5 m 1.0e-3 / 5.6e-4 / 7.9e-4 (21.6 / 11.5 mm), 0.3 × 0.6 m
7.1e-3 / 2.9e-3 (44 / 26 mm), 0.3 × 1.0 m 2.6e-2 / 3.2e-2 / 2.2e-2 (133 / 98 mm), 0.05 × 0.5 m 1.5e-3 / 3.8e-4 /
7.9e-5 (8.0 / 4.2 mm), 0.1 × 0.8 m 8.4e-3 / 6.3e-3 / 2.6e-3 (27.9 / 15.9 mm); a smooth bump 0.3 m high and 2 m long
(0.15·(1 − cos πs)), which launches the truck, 1.1e-2 / 2.0e-2 (39 mm). So a run of the complex model refuses a road
whose jump exceeds ``EDGE_JUMP`` = 2.5 cm: every edge measured below it kept a 10 s run's ledger within 7.5e-3, and
22 of the 27 beyond it broke the ledger's 1 % bound (``sim.ledger.RESIDUAL_BOUND``; the other 5 within 2.2e-3 to
8.7e-3). ISO class E makes at most 1.5 cm (100 km); class F 2.0-4.4 cm, refused empty and, loaded, over a few km
(of its complex-model runs, 20 s at 0 / 9 000 / 18 000 kg and seeds 0 and 1, 5 of 6 left the validity envelope or
broke the ledger's bound, with the envelope or without); G and H 6.7-23 cm; the smooth roads at most 7 mm (iso-D,
100 km). The constant-speed modes' tire is vertical and has no such jump: they take every road. There the steps
above closed within 5.1e-3, and the potholes, on a road otherwise flat that dissipates little, within 1.8e-2
(0.3 × 0.3 m, empty: 7 J of 405 J); that error, of the road's work at the kinks of its rate, halves with the step
(1.8e-2, 1.2e-2, 5.7e-3 at 1, 0.5 and 0.25 ms).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from mjsusp.model.road_grid import Road

#: m: a road the rigid ring reaches everywhere to within this is kept as it is (see the module's docstring)
ENVELOPE_TOLERANCE = 3e-3
#: m: the largest jump of the complex model's point-contact deflection, r·Δcos α within one wheel diameter of road
#: (the module's docstring: every edge measured below it kept a 10 s run's ledger within 7.5e-3)
EDGE_JUMP = 0.025


def ring(radius: float, spacing: float) -> np.ndarray:
    """The ring's lower arc on the grid, √(R² − u²) − R at u = k·spacing, |u| ≤ R (m; 0 under the hub, < 0 beside
    it): the structuring element of :func:`hub_path` and :func:`unreachable_depth`."""
    if not (math.isfinite(radius) and radius > 0 and math.isfinite(spacing) and spacing > 0):
        raise ValueError(f"the ring needs a positive radius and spacing, got {radius!r} and {spacing!r}")
    half = int(math.floor(radius / spacing + 1e-9))
    u = spacing * np.arange(-half, half + 1)
    return np.sqrt(np.maximum(radius * radius - u * u, 0.0)) - radius


def hub_path(z: np.ndarray, spacing: float, radius: float) -> np.ndarray:
    """The path of the hub of a rigid ring of ``radius`` rolling over the heights ``z`` (m, every ``spacing`` m),
    lowered by the radius: max over |u| ≤ R of z(x + u) + √(R² − u²) − R, a grey dilation (the road's end heights
    hold beyond it)."""
    import scipy.ndimage  # on first use: its import takes a while

    return scipy.ndimage.grey_dilation(np.asarray(z, dtype=float), structure=ring(radius, spacing), mode="nearest")


def unreachable_depth(z: np.ndarray, spacing: float, radius: float) -> np.ndarray:
    """How far below the surface a rigid ring of ``radius`` touches each height of ``z`` lies (m, ≥ 0): the grey
    closing of the profile (the hub path's erosion by the same ring) less the profile. 0 wherever the ring reaches."""
    import scipy.ndimage

    z = np.asarray(z, dtype=float)
    return scipy.ndimage.grey_closing(z, structure=ring(radius, spacing), mode="nearest") - z


def footprint_average(z: np.ndarray, spacing: float, length: float) -> np.ndarray:
    """The moving average of the heights ``z`` (every ``spacing`` m) over a contact patch of ``length`` m: over the
    odd number of samples nearest it, at least 3 (the road's end heights hold beyond it)."""
    import scipy.ndimage

    samples = 2 * max(1, int(round(0.5 * length / spacing))) + 1
    return scipy.ndimage.uniform_filter1d(np.asarray(z, dtype=float), samples, mode="nearest")


def contact_length(radius: float, deflection: float) -> float:
    """The length of a tire's contact patch, m: the chord 2·√(2·R·δ) that a flat road cuts from a ring of ``radius``
    R pressed ``deflection`` δ into it (its static load over its stiffness)."""
    return 2.0 * math.sqrt(2.0 * radius * max(deflection, 0.0))


def tire_envelope(road: Road, radius: float, footprint: float, tolerance: float = ENVELOPE_TOLERANCE) -> Road:
    """``road`` as the point contact of a wheel of ``radius`` m with a contact patch ``footprint`` m long sees it:
    where the ring cannot reach some point of it by more than ``tolerance`` m, the ring's hub path less its radius
    (:func:`hub_path`) averaged over the patch (:func:`footprint_average`); else ``road`` itself (the same object,
    so that its runs and their caches are those of the road as it is). An ``enveloped`` road is taken as it is.

    The envelope keeps the road's name and seed, says in its description how far it moved the road and where,
    and is ``enveloped``.
    """
    if road.enveloped or _within_the_ring(road.z, road.spacing, radius):
        return road
    depth = unreachable_depth(road.z, road.spacing, radius)
    if not float(depth.max()) > tolerance:
        return road
    z = footprint_average(hub_path(road.z, road.spacing, radius), road.spacing, footprint)
    raised = z - road.z
    where = int(np.argmax(np.abs(raised)))
    description = (
        f"{road.description}; as a {radius:g} m wheel envelops it (the hub path of a rigid ring, less its radius, "
        f"averaged over a {footprint:.2g} m contact patch): moved by up to {raised[where]:+.3g} m, at "
        f"x = {road.x0 + where * road.spacing:g} m"
    )
    return replace(road, z=z, description=description.lstrip("; "), enveloped=True)


def _within_the_ring(z: np.ndarray, spacing: float, radius: float) -> bool:
    """Whether no height of ``z`` stands above the ring's arc about any other within one radius of it: then the
    ring's hub path is the road itself, it reaches every point, and scipy need not be loaded (a short run on a
    smooth road starts sooner)."""
    lift = -ring(radius, spacing)  # R − √(R² − u²), by offset
    half = lift.size // 2
    return all(np.abs(z[k:] - z[:-k]).max(initial=0.0) <= lift[half + k] for k in range(1, half + 1))


@dataclass(frozen=True)
class Edge:
    """A change of the road's slope the complex model's point contact cannot take (:func:`first_edge`).

    Attributes
    ----------
    x : float
        Where the road is steepest within the change, m (the start of that grid segment).
    slope_from, slope_to : float
        The road's slope where it is flattest and where steepest within one wheel diameter, in the order of x.
    jump : float
        r·(cos α_flattest − cos α_steepest), m: how far the point contact's deflection jumps over the change.
    """

    x: float
    slope_from: float
    slope_to: float
    jump: float


def deflection_jumps(road: Road, radius: float, x_end: float = math.inf) -> tuple[np.ndarray, np.ndarray, int]:
    """How far the complex model's point contact, under a hub ``radius`` m above ``road``, jumps over each stretch of
    one wheel diameter of it before ``x_end`` m: r·(largest − smallest cos α of its segments), m, one a stretch (the
    i-th starts at the i-th segment); with the segments' slopes and the stretch's length in segments."""
    last = road.z.size - 1 if not math.isfinite(x_end) else int(math.ceil((x_end - road.x0) / road.spacing)) + 1
    z = road.z[: max(2, min(road.z.size, last + 1))]
    slope = np.diff(z) / road.spacing
    cosine = 1.0 / np.sqrt(1.0 + slope * slope)
    width = min(cosine.size, max(2, int(round(2.0 * radius / road.spacing))))  # segments in one wheel diameter
    if not radius * (cosine.max() - cosine.min()) > 0.0:
        return np.zeros(cosine.size - width + 1), slope, width
    windows = np.lib.stride_tricks.sliding_window_view(cosine, width)  # a view: windows[i] = cosine[i : i + width]
    return radius * (windows.max(axis=1) - windows.min(axis=1)), slope, width


def first_edge(road: Road, radius: float, x_end: float = math.inf, bound: float = EDGE_JUMP) -> Edge | None:
    """The first change of ``road``'s slope, before ``x_end`` m, over which a point contact under a hub ``radius``
    m above the road jumps by more than ``bound`` m (:func:`deflection_jumps`; the module's docstring says why and
    where the bound comes from); None if there is none."""
    jumps, slope, width = deflection_jumps(road, radius, x_end)
    beyond = jumps > bound
    if not beyond.any():
        return None
    start = int(np.argmax(beyond))
    window = 1.0 / np.sqrt(1.0 + slope[start : start + width] ** 2)
    flattest, steepest = int(np.argmax(window)), int(np.argmin(window))
    first, second = sorted((flattest, steepest))
    return Edge(
        x=road.x0 + (start + steepest) * road.spacing,
        slope_from=float(slope[start + first]),
        slope_to=float(slope[start + second]),
        jump=float(radius * (window[flattest] - window[steepest])),
    )
