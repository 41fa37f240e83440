"""The road as a tire sees it: the envelope of a profile by the rolling wheel (docs/design.md, "Sharp edges").

Both tire laws touch the road at one point (docs/design.md, section 10.2): the constant-speed tire under the hub,
the complex model's at the road's nearest point. A real tire cannot follow a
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

The complex model's contact (:func:`mjsusp.model.force_laws.road_contact`) takes the distance from the hub to the
nearest point of the road's polyline and pushes along the normal from that point: the tire spring's energy is a
function of the hub's position alone, and the contact is conservative over every kink of the enveloped road. It
first took the distance along the normal of the segment under the hub, (z_hub − z_road)·cos α, which where the
slope changes from α₁ to α₂ jumps by about r·(cos α₁ − cos α₂) without the hub moving: 10 s runs (passive, 20 m/s,
1 ms, a step up or down or a pothole at x = 100 m, enveloped; empty / 9 000 / 18 000 kg) missed the ledger by up to
2.9e-3 over 5 cm steps, 1.35e-2 / 5.3e-3 / 5.6e-3 over 10 cm steps, 3.3e-2 over 20 cm ones, 2.6e-2 over a 0.3 m
deep, 1 m long pothole, and a run refused every road whose jump exceeded 2.5 cm. With the nearest point the same
runs close within 6.2e-4 (steps of 2-20 cm, up and down), 4.1e-4 (potholes 0.05-0.3 m deep, 0.3-1 m long) and
4.0e-4 (a smooth bump 0.3 m high and 2 m long, 0.15·(1 − cos πs), which launches the truck), and the complex model
takes every road: one its truck cannot drive leaves the validity envelope (:mod:`mjsusp.sim.checks`: over a 1 m
or 2 m step the front tire is compressed beyond its wheel's radius at t = 2.8 s, over a 0.3 m step the empty truck
turns over, on ISO F to H the truck turns over or leaves the road), with exit 3. What remains of the ledger's
error is the step's: ISO D at 9 000 kg (ride_quality_half_levelled, 20 s) -2.1e-3 at 1 ms, -1.9e-4 at 0.5 ms,
3.3e-5 at 0.25 ms. The constant-speed modes' tire is vertical, at the hub's x: there the steps, potholes and bump above
close within 1e-4 in ``linear`` mode and in ``limited`` mode where the tire stays on the road; where it lifts off,
the step's error at the lift-off and the strike leaves up to 8.9e-4 over steps down and 5.9e-3 over potholes at
1 ms (the 0.3 × 0.5 m pothole, empty: 6.9e-3, 3.2e-3, 6.6e-4 at 1, 0.5, 0.25 ms; docs/design.md, section 9.4):
a run that misses the ledger's bound halves its step until it closes (:mod:`mjsusp.sim.step_halving`).
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np

from mjsusp.model.road_grid import Road

#: m: a road the rigid ring reaches everywhere to within this is kept as it is (see the module's docstring)
ENVELOPE_TOLERANCE = 3e-3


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
