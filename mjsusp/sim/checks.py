"""Whether a run is still the model it claims to be: divergence, the validity envelope, MuJoCo's warnings.

Each stepping loop checks every chunk before its recorders see it (:func:`check_chunk` for the constant-speed
modes, :func:`check_driving_chunk` for the complex model) and raises SimulationDiverged naming the earliest bad
quantity and its time: a value that is not finite, a suspension deflection beyond ``MAX_DEFLECTION``, the validity
envelope of the ``limited`` and ``nonlinear`` modes (:func:`envelope_violations`: pitch beyond 30°, "the truck
turned over"; a tire compressed beyond the wheel's radius; a hub more than 2 m beyond the free tire's reach), in the
``nonlinear`` mode also the truck turning over an axle (:func:`overturn_violations`: its CG behind the rear tire's
contact or ahead of the front one's) and an engine beyond twice its map's last speed (``ENVELOPE_ENGINE_SPEED``), a
driving truck past the road's ends, or warnings MuJoCo raised (:func:`mujoco_warnings_collected` keeps them off
stderr).
"""

from __future__ import annotations

import contextlib
import math
import threading
from collections.abc import Iterator

import mujoco
import numpy as np

from mjsusp.core.errors import SimulationDiverged
from mjsusp.model import driving
from mjsusp.model.mjcf import hub_rest_height
from mjsusp.sim.native import SharedSetting
from mjsusp.sim.prepare import PreparedRun
from mjsusp.sim.recorders import Chunk
from mjsusp.sim.spec import ROAD_MARGIN

MAX_DEFLECTION = 1.0  # m: a suspension or tire deflection beyond this means the simulation diverged


def check_chunk(run: PreparedRun, chunk: Chunk, warnings: int) -> None:
    """Raise SimulationDiverged naming the first bad quantity and its time.

    Every mode: a sensor that is not finite, or a suspension deflection beyond ``MAX_DEFLECTION``. The
    ``limited`` mode (whose tires lift off) also has the validity envelope of :func:`envelope_violations`:
    pitch, tire compression, a hub far above the road. The ``linear`` mode is the linear plant the designs
    were made on, a tire that pulls the road included, and has none.
    """
    tm, dt = run.truck_model, run.spec.dt
    s = chunk.sensordata
    finite = np.isfinite(s).all(axis=1) if not np.isfinite(s.sum()) else None  # the sum: one pass when all is well
    if finite is not None and not finite.all():
        row = int(np.argmax(~finite))
        column = int(np.argmax(~np.isfinite(s[row])))
        model = tm.model
        sensor = int(np.searchsorted(model.sensor_adr, column, side="right")) - 1  # the sensor holding it
        adr, dim = int(model.sensor_adr[sensor]), int(model.sensor_dim[sensor])
        value = s[row, adr : adr + dim]
        _diverged((chunk.start + row) * dt, model.sensor(sensor).name, value[0] if dim == 1 else value.tolist(), dt)
    found = []
    for axle in run.axles:
        values = s[:, axle.suspension_pos]
        bad = np.abs(values) > MAX_DEFLECTION
        if bad.any():
            row = int(np.argmax(bad))
            name = f"suspension_{axle.name}_pos"
            found.append((row, _diverged_message((chunk.start + row) * dt, name, float(values[row]), dt)))
    if run.limited:
        rest = hub_rest_height(tm.truck)
        index = np.arange(chunk.start, chunk.start + s.shape[0])
        compression = np.column_stack(
            [
                axle.preload / axle.kt - (s[:, axle.hub_z] - rest - run.road_start[index, i])
                for i, axle in enumerate(run.axles)
            ]
        )
        found += envelope_violations(run, chunk, s[:, tm.sensors["pitch_pos"].start], compression)
    raise_first(found)
    _check_warnings(chunk, dt, warnings)


#: The validity envelope of the ``limited`` and ``nonlinear`` modes (:func:`envelope_violations`): the pitch bound,
#: rad. The steepest public roads climb about 35 % (19°), and the suspension's travel adds about 3° of pitch (±0.1 m
#: at each axle to the bushings, over the 3.73 m wheelbase); on the custom road's 7 % ramp and bumps the truck
#: pitches at most 6° (0 and 18 t, passive and ride_quality_half, both modes, measured at every step), and a 0.3 m
#: high, 2 m long bump at 20 m/s, which launches the empty truck, pitches it 20° (nonlinear). Beyond 30° a truck can
#: only be turning over, where its body would strike the road (the model has no body contact) and the tire law, which
#: takes the road under each hub along its normal, no longer describes a wheel on a road. A truck whose CG stands high
#: above its hubs turns over below 30° (:func:`overturn_violations`: 13° for the highest CG allowed with 18 t).
ENVELOPE_PITCH = math.radians(30.0)
#: m: a hub this far beyond the free tire's reach (its gap to the road) means the truck has left the road. The
#: custom road's bumps throw an empty truck's wheel at most 0.26 m off the road at 20 m/s; the 0.3 m × 2 m bump
#: throws its rear hub 1.15 m up (nonlinear; 0.52 m limited), a flight the model still takes (its ledger closes
#: to 0.8 % over 15 s, empty, with the contact along the normal of the segment under the hub; 4.0e-4 over 10 s
#: with the nearest-point contact, :func:`mjsusp.model.force_laws.road_contact`); without the envelope, a 2 m step
#: in the road threw the truck's hubs 58-60 m up within 8 s (all measured at every step).
ENVELOPE_GAP = 2.0
#: The engine's speed at most this many times its map's last speed (``nonlinear`` mode). The map ends where the
#: governor cuts the torque to 0 (2500 rpm by default; a diesel's overrun ends a few hundred rpm beyond it), and the
#: model has neither engine braking nor a rev limit to hold the engine below it: beyond twice that speed no engine
#: turns, and the truck is coasting on a driveline that would have broken (gear_ratios = [3000] ran at 6e6 rpm). The
#: default truck's sixth gear reaches it at 77 m/s, beyond MAX_SPEED (40 m/s).
ENVELOPE_ENGINE_SPEED = 2.0


def envelope_violations(
    run: PreparedRun, chunk: Chunk, pitch: np.ndarray, compression: np.ndarray
) -> list[tuple[int, str]]:
    """The first row of ``chunk`` at which the truck leaves each bound of its validity envelope, with the message.

    The envelope (``limited`` and ``nonlinear`` modes): |pitch| ≤ ``ENVELOPE_PITCH`` (30°: the truck does not
    turn over); each tire's compression (its free radius less the hub's distance from the road, m) at most the
    wheel's radius (beyond it the hub is at or below the road's surface: a step or a landing the tire law cannot
    take, e.g. a 1 m step in the road); each hub at most ``ENVELOPE_GAP`` (2 m) beyond the free tire's reach
    (else the truck has left the road, as over a 2 m step in the road).

    Parameters
    ----------
    pitch : numpy.ndarray
        (rows,) rad.
    compression : numpy.ndarray
        (rows, 2): front and rear tire compression, m (negative: the gap to the road).
    """
    dt, truck = run.spec.dt, run.truck_model.truck
    found = []

    def add(bad: np.ndarray, describe) -> None:
        if bad.any():
            row = int(np.argmax(bad))
            found.append(
                (
                    row,
                    f"the truck left the model's validity envelope at t = {(chunk.start + row) * dt:.4f} s: "
                    + describe(row),
                )
            )

    beyond = np.abs(pitch) > ENVELOPE_PITCH
    if beyond.any():
        row = int(np.argmax(beyond))
        found.append(
            (
                row,
                f"the truck turned over at t = {(chunk.start + row) * dt:.4f} s: pitch = "
                f"{math.degrees(pitch[row]):.1f}° ({pitch[row]:.3f} rad), beyond ±{math.degrees(ENVELOPE_PITCH):g}° "
                "(the model's validity envelope)",
            )
        )
    for axle, (name, parameters) in enumerate((("front", truck.front), ("rear", truck.rear))):
        values, radius = compression[:, axle], parameters.wheel_radius
        add(
            values > radius,
            lambda row, values=values, name=name, radius=radius: (
                f"{name} tire compression = {values[row]:.3f} m, "
                f"beyond the wheel's radius {radius:g} m (the hub at or below the road's surface)"
            ),
        )
        add(
            -values > ENVELOPE_GAP,
            lambda row, values=values, name=name: (
                f"{name} hub {-values[row]:.3f} m above the free tire's reach of "
                f"the road, beyond {ENVELOPE_GAP:g} m (the truck left the road)"
            ),
        )
    return found


def overturn_violations(run: PreparedRun, chunk: Chunk, rows: np.ndarray) -> list[tuple[int, str]]:
    """The first row of a driving ``chunk`` (rows of :data:`mjsusp.model.driving.COLUMNS`) at which the truck turns
    over an axle, with the message: its CG passes, horizontally, behind the rear tire's contact with the road or
    ahead of the front one's (each contact the foot of the hub's normal onto the road, hub + d·(sin, −cos)), while
    that tire is on the road (a wheel in the air is no support: a truck in flight has the pitch bound alone).

    With its CG ``cg_above_hubs`` above the hubs, the truck standing on its tires turns over backwards once its
    pitch reaches atan(b/h) against the road, b the CG's distance ahead of the rear axle: its weight then turns it
    further over instead of back (67° for the thesis truck, 47° with 18 t; 14° with 18 t and the highest CG the
    vehicle file allows, 2.5 m). The pitch bound (``ENVELOPE_PITCH``) does not see it while it lies below 30°.
    """
    index, dt = driving.INDEX, run.spec.dt
    cg = run.truck_model.x_start + rows[:, index["x"]]
    found = []
    for suffix, name, sign in (("r", "behind the rear", -1.0), ("f", "ahead of the front", 1.0)):
        contact = (
            rows[:, index[f"hub_x_{suffix}"]] + rows[:, index[f"distance_{suffix}"]] * rows[:, index[f"sin_{suffix}"]]
        )
        beyond = (sign * (cg - contact) > 0.0) & (rows[:, index[f"normal_{suffix}"]] > 0.0)  # on the road: a support
        if beyond.any():
            row = int(np.argmax(beyond))
            pitch = float(rows[row, index["theta"]])
            found.append(
                (
                    row,
                    f"the truck turned over at t = {(chunk.start + row) * dt:.4f} s: its CG passed {name} tire's "
                    f"contact with the road, at pitch {pitch:.3f} rad ({math.degrees(pitch):.1f}°; CG "
                    f"{run.truck_model.truck.vehicle.body.cg_above_hubs:g} m above the hubs)",
                )
            )
    return found


def raise_first(found: list[tuple[int, str]]) -> None:
    """Raise SimulationDiverged with the message of the earliest row in ``found`` (row, message), if any."""
    if found:
        raise SimulationDiverged(min(found)[1])


def _diverged(t: float, name: str, value: object, dt: float) -> None:
    """Raise SimulationDiverged for ``name`` = ``value`` at time ``t`` s."""
    raise SimulationDiverged(_diverged_message(t, name, value, dt))


def _diverged_message(t: float, name: str, value: object, dt: float) -> str:
    return f"simulation diverged at t = {t:.4f} s: {name} = {value!s} (dt {dt:g} s; try a smaller --dt)"


def _check_warnings(chunk: Chunk, dt: float, warnings: int) -> None:
    """Raise SimulationDiverged if MuJoCo raised ``warnings`` over ``chunk``."""
    if warnings:
        raise SimulationDiverged(
            f"simulation diverged before t = {(chunk.start + chunk.sensordata.shape[0] - 1) * dt:.4f} s: "
            f"MuJoCo raised {warnings} warning(s) (unstable accelerations; try a smaller --dt)"
        )


_COLLECTORS: list[list[str]] = []  # the lists of the blocks collecting MuJoCo's warnings now, in any thread
_COLLECTING = threading.Lock()
_HANDLER = SharedSetting(mujoco.get_mju_user_warning, mujoco.set_mju_user_warning)


def _collect(message: str) -> None:
    for messages in list(_COLLECTORS):  # MuJoCo calls it from the thread that stepped, whichever block it is in
        messages.append(str(message).strip())


@contextlib.contextmanager
def mujoco_warnings_collected() -> Iterator[list[str]]:
    """Collect MuJoCo's warnings (which it would print to stderr) into a list while the block runs.

    Blocks may run at once in several threads: MuJoCo's handler is the package's while any is open
    (:class:`mjsusp.sim.native.SharedSetting`), and each block's list gets every warning raised meanwhile (the
    runs' own checks count each truck's warnings)."""
    messages: list[str] = []
    with _COLLECTING:
        _COLLECTORS.append(messages)
    try:
        with _HANDLER.held(_collect):
            yield messages
    finally:
        with _COLLECTING:
            del _COLLECTORS[next(i for i, m in enumerate(_COLLECTORS) if m is messages)]


def check_driving_chunk(run: PreparedRun, chunk: Chunk, warnings: int) -> None:
    """Raise SimulationDiverged naming the first bad quantity and its time, or where the truck leaves the road.

    A value that is not finite; then the earliest of: a suspension deflection beyond ``MAX_DEFLECTION``, the
    validity envelope of :func:`envelope_violations` (pitch beyond 30°, a tire compressed beyond the wheel's
    radius, a hub more than 2 m beyond the free tire's reach), the truck turning over an axle
    (:func:`overturn_violations`), the engine beyond ``ENVELOPE_ENGINE_SPEED`` times its map's last speed, the front
    hub past the road's last sample or
    the rear hub more than ``ROAD_MARGIN`` before its first (the road's end heights hold beyond it, but that is
    no road).
    """
    rows, dt = chunk.sensordata, run.spec.dt
    index = driving.INDEX
    finite = np.isfinite(rows)
    if not finite.all():
        row = int(np.argmax(~finite.all(axis=1)))
        name = driving.COLUMNS[int(np.argmax(~finite[row]))]
        _diverged((chunk.start + row) * dt, name, rows[row, index[name]], dt)
    found = []
    for suffix in "fr":
        deflection = rows[:, index[f"defl_{suffix}"]]
        bad = np.abs(deflection) > MAX_DEFLECTION
        if bad.any():
            row = int(np.argmax(bad))
            found.append((row, _diverged_message((chunk.start + row) * dt, f"susp_defl_{suffix}", deflection[row], dt)))
    tm = run.truck_model
    rest = hub_rest_height(tm.truck)
    compression = np.column_stack(
        [
            rest + tm.tire_preload[axle] / tm.tire_stiffness[axle] - rows[:, index[f"distance_{suffix}"]]
            for axle, suffix in enumerate("fr")
        ]
    )
    found += envelope_violations(run, chunk, rows[:, index["theta"]], compression)
    found += overturn_violations(run, chunk, rows)
    engine = run.truck_model.truck.vehicle.engine
    ceiling = ENVELOPE_ENGINE_SPEED * engine.speeds[-1]
    overspeed = rows[:, index["engine_speed"]] > ceiling
    if overspeed.any():
        row = int(np.argmax(overspeed))
        found.append(
            (
                row,
                f"the truck left the model's validity envelope at t = {(chunk.start + row) * dt:.4f} s: engine speed "
                f"{rows[row, index['engine_speed']]:.0f} rpm in gear {int(rows[row, index['gear']])}, beyond "
                f"{ENVELOPE_ENGINE_SPEED:g} times the engine map's last speed {engine.speeds[-1]:g} rpm (the "
                "driveline's ratios are too high for the speed)",
            )
        )
    road_x, road = tm.road_x, tm.road.name
    beyond = rows[:, index["hub_x_f"]] > road_x[-1]
    if beyond.any():
        row = int(np.argmax(beyond))
        found.append(
            (
                row,
                f"the truck reached the end of road {road} ({road_x[-1]:g} m) at t = {(chunk.start + row) * dt:.4f} s: "
                "use a longer road or a shorter duration",
            )
        )
    before = rows[:, index["hub_x_r"]] < road_x[0] - ROAD_MARGIN
    if before.any():
        row = int(np.argmax(before))
        found.append(
            (
                row,
                f"the truck rolled back off the start of road {road} ({road_x[0]:g} m) at "
                f"t = {(chunk.start + row) * dt:.4f} s",
            )
        )
    raise_first(found)
    _check_warnings(chunk, dt, warnings)
