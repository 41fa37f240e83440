"""The two energy ledgers, integrated at every physics step (not from the trace's rows), J.

Each force F_k held over step k works on the velocity it acts on at the step's middle, v_mid = (v_k + v_{k+1})/2,
and each ledger reports the error of its balance as a fraction of the run's energy scale, the largest of the energy
dissipated, the energy supplied, the change of the energy stored and 1 J (a scale that cannot vanish: on a flat
road at constant speed nothing is dissipated, ~1e-25 J, and a fraction of that means nothing):

    balance_residual = (ΔE_stored − (W_supplied − W_dissipated)) / max(W_dissipated, |W_supplied|, |ΔE_stored|, 1 J)

:func:`checked` holds each ledger to its promises at the run's
end: every loss ≥ 0 (to rounding, ``LOSS_TOLERANCE`` of the scale) and the residual within ``RESIDUAL_BOUND`` (1e-3,
in every mode); the summary says whether it holds (``ledger_holds``) and, if not, why (``ledger_violations``). A run
that misses is run again at half its step (:mod:`mjsusp.sim.step_halving`).

Constant speed (``linear``, ``limited``: :class:`EnergyRecorder`, :func:`constant_speed_ledger`). Nothing acts
along x; the road supplies energy from outside, the actuators from inside. With the tire force F = F_s + F_td
(spring part F_s = F_static + kt·(z_r − z_u), clipped at 0 off the road in ``limited`` mode; damper part
F_td = F − F_s) and d/dt(½·F_s²/kt) = F_s·(ż_r − ż_u), the road works on the tire spring by the trapezoid rule,
½(F_s,k + F_s,k+1)·Δz_r, and on the tire damper with the damper's force held over its step, F_td,k·Δz_r, as every
other force is:

    ΔE_mechanical + ΔE_tire_springs + Δ(½·dt·Π) = W_road + W_actuators − W_suspension_dampers − W_tire_dampers

with Π the half-step power at the run's first and last snapshot: the power of the conservative forces (gravity, the
suspension and tire springs) on the truck's motion less vᵀ·Ṁ·v. The energy that MuJoCo's semi-implicit Euler step
keeps is E + ½·dt·Π, not E (its positions move on the new velocity, v_k+1·dt, while its forces work at v_mid, and
its mass matrix is the step's start's), and with it the balance closes to within 1e-5 where the tires stay on the
road (:func:`half_step_powers`; docs/design.md, section 9.1).

The whole truck (``nonlinear``: :func:`driving_step_work`, :func:`add_cumulative_work`,
:class:`DrivingEnergyRecorder`; the forces are :mod:`mjsusp.model.driving`'s). The road is fixed and does no work; the
engine pays for everything:

    ΔE_kinetic + ΔE_potential + ΔE_tire_springs + ΔE_bushings
        = W_engine + W_actuators − (W_drag + W_rolling + W_slip + W_suspension_dampers + W_tire_dampers)

E_mechanical, E_kinetic and E_potential are MuJoCo's (gravity and the suspension springs); the tire springs'
½·F_s²/kt and the bushings' ½·k_b·excess² are added here. docs/design.md (section 9) derives both balances and
writes every term's discrete form with its summary key.

Both ledgers also count the actuators' supply (the vehicle's ``[actuator]``: η_m and η_g of
:class:`mjsusp.model.vehicle.ActuatorParameters`), outside the balance. With W_k = F_a,k·v_mid·dt an actuator's work
over
step k, its positive work is Σ max(W_k, 0) (``actuator_positive_f``/``_r``); over both actuators the supply gets
back ``actuator_regenerated`` = η_g·Σ max(−W_k, 0), and its net energy is ``actuator_drawn`` =
Σ max(W_k, 0)/η_m − actuator_regenerated. ``damper_recoverable`` = η_g·(damper_f + damper_r) is what regenerative
dampers in place of the suspension dampers would give back.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from mjsusp.model import driving
from mjsusp.model.vehicle import ActuatorParameters
from mjsusp.sim.chunk import Chunk
from mjsusp.sim.prepare import PreparedRun

#: The work terms of a driving run's ledger (J, positive as named): work done by the engine, the actuators
#: (net, and positive only) and the bushings (which store, not dissipate); then the losses.
DRIVING_WORK = (
    "engine",
    "actuator_f",
    "actuator_r",
    "actuator_positive_f",
    "actuator_positive_r",
    "bushing_f",
    "bushing_r",
)
DRIVING_LOSSES = (
    "drag",
    "rolling_f",
    "rolling_r",
    "slip_f",
    "slip_r",
    "damper_f",
    "damper_r",
    "tire_damper_f",
    "tire_damper_r",
)
#: J: the smallest energy scale of a ledger's residual (the module's docstring)
ENERGY_FLOOR = 1.0
#: The largest |balance_residual| either ledger promises. The constant-speed ledger, with the road's work and the
#: stored energy as the Euler step does them, is exact to the discrete truck: within 1e-5 on ISO C-E at 1 ms, ~1e-9
#: on 0.2 s runs, within 3e-5 over steps, potholes and a bump wherever the tire stays on the road
#: (docs/design.md, section 9.4; ``scripts/ledger_residuals.py``). Beyond it is the step's own error where a tire
#: leaves the road or strikes it within a step (into a pothole and against its far edge, ``limited``, empty:
#: 6.9e-3, 3.2e-3, 6.6e-4 at 1, 0.5, 0.25 ms) and, in the complex model, where its tire's normal turns within a
#: step as the hub passes a vertex of a rough road's polyline (ISO D at 9 000 kg, passive, 5 s: 2.9e-3, 1.5e-3,
#: 5.1e-4): both fall with the step, and a run that misses the bound is run again at half its step
#: (:mod:`mjsusp.sim.step_halving`).
RESIDUAL_BOUND = 1e-3
#: A loss below −LOSS_TOLERANCE × the energy scale is negative dissipation, not rounding.
LOSS_TOLERANCE = 1e-9
#: The actuators' supply over both actuators (J; outside the balance): the energy it gives less what it gets back,
#: and what it gets back (the module's docstring).
SUPPLY = ("actuator_drawn", "actuator_regenerated")


def supply_ledger(
    actuator: ActuatorParameters, positive: tuple[float, float], negative: tuple[float, float], dampers: float
) -> dict[str, float]:
    """The supply's summary keys from the front and rear actuators' ``positive`` work (Σ max(W_k, 0)) and
    ``negative`` work (Σ max(−W_k, 0), ≥ 0), and the suspension ``dampers``' dissipated work (J)."""
    return {
        "actuator_positive_f": positive[0],
        "actuator_positive_r": positive[1],
        "actuator_drawn": float(actuator.drawn(positive[0] + positive[1], negative[0] + negative[1])),
        "actuator_regenerated": float(actuator.regenerated(negative[0] + negative[1])),
        "damper_recoverable": float(actuator.regenerated(dampers)),
    }


class EnergyRecorder:
    """The energy ledger, integrated at every physics step (see the module's docstring)."""

    KEYS = ("damper_f", "damper_r", "tire_damper_f", "tire_damper_r", "actuator_f", "actuator_r", "road_f", "road_r")

    def __init__(self) -> None:
        self.work = dict.fromkeys(self.KEYS, 0.0)
        self.tire_energy_start: float | None = None
        self.tire_energy_end = 0.0
        self.tire_power_start = self.tire_power_end = 0.0  # Σ F_s·ż_u at the first and the last snapshot, W
        self.dt = 0.0
        self.actuator = ActuatorParameters()  # the run's supply (its vehicle's), set by record
        self.positive = [0.0, 0.0]  # front, rear: Σ max(W_k, 0), J
        self.negative = [0.0, 0.0]  # Σ max(−W_k, 0), J

    def record(self, run: PreparedRun, chunk: Chunk) -> None:
        columns = chunk.columns
        dt = run.spec.dt
        steps = np.arange(chunk.start, chunk.start + chunk.sensordata.shape[0] - 1)
        tm = run.truck_model
        self.actuator = run.spec.vehicle.actuator
        energy = power = 0.0  # the tire springs' ½·F_s²/kt (J) and power on the hubs F_s·ż_u (W), first and last row
        for axle, suffix in enumerate("fr"):
            v = columns[f"susp_vel_{suffix}"]
            v_mid = 0.5 * (v[:-1] + v[1:])
            self.work[f"damper_{suffix}"] -= float(np.dot(columns[f"damper_force_{suffix}"][:-1], v_mid)) * dt
            self.work[f"actuator_{suffix}"] += float(np.dot(columns[f"act_force_{suffix}"][:-1], v_mid)) * dt
            actuator_power = columns[f"act_force_{suffix}"][:-1] * v_mid
            self.positive[axle] += float(np.sum(np.maximum(actuator_power, 0.0))) * dt
            self.negative[axle] += float(np.sum(np.maximum(-actuator_power, 0.0))) * dt
            force = columns[f"tire_force_{suffix}"]
            kt = tm.tire_stiffness[axle]
            spring = tm.tire_preload[axle] - kt * columns[f"tire_defl_{suffix}"]
            if run.limited:  # off the road the spring is slack (0: lifted off); where the clip holds the force at 0
                spring = np.maximum(spring, 0.0)  # on the road, the damper is what takes the spring's force
            damper = (force - spring)[:-1]
            wheel = columns[f"zdot_u{suffix}"]
            wheel_mid = 0.5 * (wheel[:-1] + wheel[1:])
            self.work[f"tire_damper_{suffix}"] += float(np.dot(damper, run.road_rate[steps, axle] - wheel_mid)) * dt
            rise = np.diff(columns[f"z_r{suffix}"])
            self.work[f"road_{suffix}"] += float(np.dot(0.5 * (spring[:-1] + spring[1:]) + damper, rise))
            ends = spring[[0, -1]]
            energy = energy + 0.5 * ends**2 / kt
            power = power + ends * wheel[[0, -1]]
        if self.tire_energy_start is None:
            self.tire_energy_start, self.tire_power_start = float(energy[0]), float(power[0])
        self.tire_energy_end, self.tire_power_end = float(energy[-1]), float(power[-1])
        self.dt = dt


def half_step_powers(energy: EnergyRecorder, mechanical: Sequence[float]) -> tuple[float, float]:
    """The half-step power Π of a constant-speed run at its first and last snapshot, W: MuJoCo's (the conservative
    forces' power less vᵀ·Ṁ·v, ``mechanical``: :class:`mjsusp.sim.engine.Mechanical`) and the tire springs' on the
    hubs, Σ F_s·ż_u."""
    return mechanical[2] + energy.tire_power_start, mechanical[3] + energy.tire_power_end


def constant_speed_ledger(energy: EnergyRecorder, mechanical: Sequence[float]) -> dict[str, Any]:
    """The ledger of a constant-speed run (the module's docstring), with its balance residual."""
    work = energy.work
    dissipated = work["damper_f"] + work["damper_r"] + work["tire_damper_f"] + work["tire_damper_r"]
    half_step = [0.5 * energy.dt * power for power in half_step_powers(energy, mechanical)]
    stored = (mechanical[1] - mechanical[0]) + (energy.tire_energy_end - (energy.tire_energy_start or 0.0))
    stored += half_step[1] - half_step[0]
    supplied = work["road_f"] + work["road_r"] + work["actuator_f"] + work["actuator_r"]
    scale = energy_scale(dissipated, supplied, stored)
    residual = (stored - (supplied - dissipated)) / scale
    ledger = dict(work)
    ledger.update(
        mechanical_start=mechanical[0],
        mechanical_end=mechanical[1],
        tire_spring_start=energy.tire_energy_start,
        tire_spring_end=energy.tire_energy_end,
        half_step_start=half_step[0],
        half_step_end=half_step[1],
        dissipated=dissipated,
        energy_scale=scale,
        balance_residual=residual,
    )
    dampers = work["damper_f"] + work["damper_r"]
    ledger.update(supply_ledger(energy.actuator, tuple(energy.positive), tuple(energy.negative), dampers))
    return checked(ledger, CONSTANT_SPEED_LOSSES)


def driving_step_work(run: PreparedRun, chunk: Chunk) -> dict[str, np.ndarray]:
    """Every ledger term's work over each step of ``chunk`` (J, one entry a step; :mod:`mjsusp.model.driving`).

    Each force is held over its step and works on the velocity at the step's middle, (v_k + v_k+1)/2. The
    supply's terms (``SUPPLY``) take the actuators' work of each step with the run's vehicle's ``[actuator]``.
    """
    rows, dt = chunk.sensordata, run.spec.dt

    def column(name: str) -> np.ndarray:
        return rows[:, driving.INDEX[name]]

    def mid(name: str) -> np.ndarray:
        values = column(name)
        return 0.5 * (values[:-1] + values[1:])

    def held(name: str) -> np.ndarray:
        return column(name)[:-1]

    theta = held("theta")
    work = {
        "engine": held("drive_torque") * mid("spin_r") * dt,
        "drag": held("drag_force") * (np.cos(theta) * mid("xdot") + np.sin(theta) * mid("zdot_cg")) * dt,
    }
    thetadot_mid = mid("thetadot")
    supply = run.spec.vehicle.actuator
    drawn = regenerated = 0.0
    for axle, suffix in enumerate("fr"):
        parameters = run.truck_model.truck.front if axle == 0 else run.truck_model.truck.rear
        vx, vz = mid(f"hub_vx_{suffix}"), mid(f"hub_vz_{suffix}")
        c, s = held(f"cos_{suffix}"), held(f"sin_{suffix}")
        normal_velocity = -s * vx + c * vz  # the hub's velocity along the road normal
        tangent_velocity = c * vx + s * vz
        normal, spring = held(f"normal_{suffix}"), held(f"spring_{suffix}")
        work[f"tire_damper_{suffix}"] = -(normal - spring) * normal_velocity * dt
        wheel_rate_mid = mid(f"spin_{suffix}") - thetadot_mid
        # the slip force (implicit: at the step's end, the same on the hub and on the wheel) on the slip velocity
        traction = held(f"traction_{suffix}")
        work[f"slip_{suffix}"] = traction * (parameters.wheel_radius * wheel_rate_mid - tangent_velocity) * dt
        work[f"rolling_{suffix}"] = -held(f"rolling_torque_{suffix}") * wheel_rate_mid * dt
        deflection_rate = mid(f"defl_vel_{suffix}")
        work[f"damper_{suffix}"] = -held(f"damper_force_{suffix}") * deflection_rate * dt
        actuator = held(f"act_force_{suffix}") * deflection_rate * dt
        work[f"actuator_{suffix}"] = actuator
        work[f"actuator_positive_{suffix}"] = np.maximum(actuator, 0.0)
        work[f"bushing_{suffix}"] = held(f"bushing_force_{suffix}") * deflection_rate * dt
        negative = np.maximum(-actuator, 0.0)
        drawn = drawn + supply.drawn(work[f"actuator_positive_{suffix}"], negative)
        regenerated = regenerated + supply.regenerated(negative)
    work["actuator_drawn"], work["actuator_regenerated"] = drawn, regenerated
    return work


def add_cumulative_work(run: PreparedRun, chunk: Chunk, totals: dict[str, float]) -> None:
    """Put ``work_<term>`` columns into ``chunk.columns``: each ledger term's work from the run's start to every
    snapshot, J (``totals`` carries them from chunk to chunk)."""
    for name, steps in driving_step_work(run, chunk).items():
        cumulative = totals.get(name, 0.0) + np.concatenate([[0.0], np.cumsum(steps)])
        chunk.columns[f"work_{name}"] = cumulative
        totals[name] = float(cumulative[-1])


class DrivingEnergyRecorder:
    """The whole truck's energy ledger (see :mod:`mjsusp.model.driving`), integrated at every physics step, J.

    Work terms (positive as named, ``DRIVING_WORK``): ``engine``, ``actuator_f``/``_r`` (net work the actuators
    do), ``actuator_positive_f``/``_r`` (the part of it they deliver), ``bushing_f``/``_r`` (the bushings store,
    they do not dissipate); losses (``DRIVING_LOSSES``): ``drag``, ``rolling_f``/``_r``, ``slip_f``/``_r``,
    ``damper_f``/``_r``, ``tire_damper_f``/``_r``; outside the balance, the supply (``SUPPLY``):
    ``actuator_drawn``, ``actuator_regenerated``. It reads the chunks' ``work_*`` columns.
    """

    WORK, LOSSES = DRIVING_WORK, DRIVING_LOSSES

    def __init__(self) -> None:
        self.work = dict.fromkeys(self.WORK + self.LOSSES, 0.0)
        self.supply = dict.fromkeys(SUPPLY, 0.0)
        self.actuator = ActuatorParameters()  # the run's supply (its vehicle's), set by record
        self.stored_start: dict[str, float] | None = None
        self.stored_end: dict[str, float] = {}
        self.mechanical_start = self.mechanical_end = 0.0

    def record(self, run: PreparedRun, chunk: Chunk) -> None:
        rows = chunk.sensordata
        self.actuator = run.spec.vehicle.actuator
        for terms in (self.work, self.supply):
            for name in terms:
                terms[name] = float(chunk.columns[f"work_{name}"][-1])
        stored = self._stored(run, rows)
        energy = rows[:, driving.INDEX["energy_potential"]] + rows[:, driving.INDEX["energy_kinetic"]]
        if self.stored_start is None:
            self.stored_start = {name: float(values[0]) for name, values in stored.items()}
            self.mechanical_start = float(energy[0])
        self.stored_end = {name: float(values[-1]) for name, values in stored.items()}
        self.mechanical_end = float(energy[-1])

    @staticmethod
    def _stored(run: PreparedRun, rows: np.ndarray) -> dict[str, np.ndarray]:
        """Energy in MuJoCo's model (kinetic; gravity and suspension springs), the tire springs and the bushings."""
        index = driving.INDEX
        truck = run.truck_model.truck
        bushings = truck.vehicle.bushings
        stored = {
            "kinetic": rows[:, index["energy_kinetic"]],
            "potential": rows[:, index["energy_potential"]],
        }
        tire = bushing = 0.0
        for suffix, parameters, stiffness in (
            ("f", truck.front, bushings.stiffness_front),
            ("r", truck.rear, bushings.stiffness_rear),
        ):
            tire = tire + 0.5 * rows[:, index[f"spring_{suffix}"]] ** 2 / parameters.tire_stiffness
            bushing = bushing + 0.5 * stiffness * rows[:, index[f"bushing_excess_{suffix}"]] ** 2
        stored["tire_springs"] = np.asarray(tire)
        stored["bushings"] = np.asarray(bushing)
        return stored

    def ledger(self) -> dict[str, Any]:
        """Every term, the stored energies at start and end, and the balance residual."""
        work = self.work
        dissipated = sum(work[name] for name in self.LOSSES)
        start, end = self.stored_start or {}, self.stored_end
        stored_change = sum(end[name] - start[name] for name in end)
        supplied = work["engine"] + work["actuator_f"] + work["actuator_r"]
        scale = energy_scale(dissipated, supplied, stored_change)
        residual = (stored_change - (supplied - dissipated)) / scale
        ledger: dict[str, Any] = dict(work)
        ledger.update({f"{name}_start": value for name, value in start.items()})
        ledger.update({f"{name}_end": value for name, value in end.items()})
        ledger.update(
            road_f=0.0,
            road_r=0.0,  # the road is fixed: it does no work (the engine pays for everything)
            mechanical_start=self.mechanical_start,
            mechanical_end=self.mechanical_end,
            tire_spring_start=start.get("tire_springs"),
            tire_spring_end=end.get("tire_springs"),
            supplied=supplied,
            stored_change=stored_change,
            dissipated=dissipated,
            energy_scale=scale,
            balance_residual=residual,
        )
        ledger.update(self.supply)
        ledger["damper_recoverable"] = float(self.actuator.regenerated(work["damper_f"] + work["damper_r"]))
        return checked(ledger, self.LOSSES)


#: The losses of a constant-speed run's ledger (J, ≥ 0)
CONSTANT_SPEED_LOSSES = ("damper_f", "damper_r", "tire_damper_f", "tire_damper_r")


def energy_scale(dissipated: float, supplied: float, stored_change: float) -> float:
    """The energy a ledger's residual is a fraction of, J: the largest of the energy dissipated, |supplied|,
    |stored change| and ``ENERGY_FLOOR`` (the module's docstring)."""
    return max(dissipated, abs(supplied), abs(stored_change), ENERGY_FLOOR)


def checked(ledger: dict[str, Any], losses: tuple[str, ...]) -> dict[str, Any]:
    """``ledger`` with what it promises checked: ``ledger_holds`` (every loss ≥ 0 to rounding and
    |``balance_residual``| ≤ ``RESIDUAL_BOUND``, in both ledgers) and ``ledger_violations``, one sentence each broken
    promise."""
    scale = ledger["energy_scale"]
    violations = [
        f"{name} is {ledger[name]:.6g} J: a loss below 0 (negative dissipation)"
        for name in losses
        if not ledger[name] >= -LOSS_TOLERANCE * scale
    ]
    residual = ledger["balance_residual"]
    if not abs(residual) <= RESIDUAL_BOUND:
        violations.append(
            f"the energy balance does not close: residual {residual:.3g} of {scale:.6g} J (bound {RESIDUAL_BOUND:g}); "
            "beyond the bound is most often the time step's own error over fast contact events (a tire lifting off "
            "or crossing a rough road's kinks), which a smaller step shows (--dt, --step-halvings)"
        )
    ledger["ledger_holds"] = not violations
    ledger["ledger_violations"] = violations
    return ledger
