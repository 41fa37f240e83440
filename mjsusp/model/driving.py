"""The complex non-linear half car of chapter 4 (``mode="nonlinear"``): the truck drives itself over the road.

MuJoCo integrates the plane motion (x, z and pitch of the chassis, not taken as small), the suspensions and the
wheels' spin; every physics step this module computes the forces that chapter 4 adds and applies them:

* **Tires** (§4.2.3, §4.2.6, §4.2.8): in the road's local frame under each hub (the heightfield's own
  segment there: slope s, tangent t = (1, s)/√(1+s²), normal n = (−s, 1)/√(1+s²)). The normal force is the tire
  spring-damper on the hub's distance d from the road along n, N = max(0, F_s − bt·ḋ) with the spring part
  F_s = F_static + kt·(r − d), and N = 0 wherever F_s ≤ 0 (the hub beyond the free tire's reach): it pushes,
  it never pulls, and off the road its damper does not push either (max(0, F_s − bt·ḋ) alone pushed a wheel
  coming down across the gap: up to 1.8 kN front and 3.8 kN rear over the custom road's first 33 s, empty,
  passive, 20 m/s, measured at every step). §4.2.3's code instead drops the force in
  *compression* (``if state <= 0 then p.e = 0 // no restoring force in compression``), which would let the
  wheel sink through the road; this module follows the physical reading (erratum ``tire_liftoff_sense``). The
  longitudinal force is eqs 4-8/4-9 with Appendix N's regularisation: κ = (r·ω − v_t)/max(|v_t|, v_min),
  clipped to ±1, F = μ·N·κ/κ_max, saturated at ±μ·N. It acts at the contact patch: a force along t at the hub
  and the moment −r·F on the wheel.
* **Rolling resistance** (eq 4-7): F_roll = C1 + C2·N + C3·N/P + C4·N²/P (while the tire is on the road), a
  moment −r·F_roll on the wheel against its spin (the tire's hysteresis; ±1 regularised below v_min).
* **Driveline** (§4.2.4, eq 4-6, Figure 4.6): a PD cruise controller on the chassis speed along its own x
  axis commands the engine torque, clipped to [0, full-load torque at the engine speed]; the gearbox shifts
  on engine speed; the wheel torque r_G·r_FD·T_e turns the rear wheels (``drive_torque`` motor), its reaction
  on the axle.
* **Drag** (eq 4-5): ½·C_D·A·ρ·v² against the chassis's x axis, at the CG.
* **Bushings** (Figure 7.9): past the travel limit the suspension spring stiffens by the bushing stiffness.
* **Active suspension**: the LQR law of :mod:`mjsusp.laws.controller` on the half-car state, the tire deflections
  taken under the wheels where they are; the design's force and power limits.

Slip, implicitly
----------------
Below the saturation the slip force is a damper on the slip velocity, k = ∂F/∂v_slip = μ·N/(κ_max·max(|v_t|,
v_min)) N s/m, on the wheel's inertia referred to its rim (58 kg front, 110 kg rear): at the static loads k·dt/m
is 0.05–0.06 for an empty truck at 20 m/s, 0.22 at the rear with 18 t, and 1.0–4.5 below v_min, where an explicit
step (stable below 2) fails. So every step takes the slip force implicitly, as backward Euler linearised about the
step's start: F = F0 + k·(v_slip,end − v_slip,start), one force at the contact patch, along t on the hub and −r·F
on the wheel. MuJoCo steps with F0 (``mj_step2``); an extra force δF at the patch would have changed the step's
end by dt·M⁻¹·g·δF (g the patch's Jacobian along t, M the mass matrix of the step's start, as MuJoCo's own step
used them; the model has no velocity-dependent joint or actuator force, so ``implicitfast`` is M·Δv = dt·f and the
superposition is exact), which gives δF from a 2 × 2 solve (the wheels couple through the chassis), and the step's
velocities and positions are moved by its share (:func:`mjsusp.sim.kernel.finish`). The slip loss is then that
F's work on the slip velocity, F·v_slip,mid·dt: with F = k·v_slip,end it is k·v_end·(v_start + v_end)/2·dt a step,
whose sum (for a constant k) cannot fall below −k·v_slip,first²·dt/4: it is a loss.

The earlier treatment set the spin joint's ``dof_damping`` to r²·k for MuJoCo's ``implicitfast`` where k·dt
was large, with F0 given back through ``qfrc_applied``: the implicit change of the force reached the wheel as a
moment but never the hub as a force. With 18 t on the rough road (ride_quality_half, 10 s) that booked
slip_r = −2677 J, and on a coast-down (18 t, flat road, engine off from 20 m/s, seconds 2–10) the wheels' and
the chassis's momenta showed 2.8 N (0.1 %) less resistance than drag + rolling resistance. Now (measured the
same way): slip_r = +859 J, the ledger's residual 8.8e-5, and the coast-down's resistance equals drag + rolling
to 5e-7. Recovering F afterwards from the new spin alone would leave the hub without it; a force from
predicted velocities needs the truck's response to a patch force, M⁻¹·g, which is this same solve. It costs
about a quarter more time a step (the 18 t rough run's 10 s: 0.36–0.39 s before, 0.45–0.52 s after, here).

Energy ledger
-------------
Every force is held over its step; its work is force × (velocity at the step's start + at its end)/2 × dt,
on the velocity it acts on (MuJoCo's semi-implicit step then balances kinetic energy to second order). The
ledger lists engine work, actuator work, the losses of drag, rolling, slip (the implicit slip force's work on
the slip velocity), suspension and tire dampers, and the change of MuJoCo's kinetic + gravity +
suspension-spring energy, of the tire springs' ½·F_s²/kt and of the bushings' ½·k_b·excess²; its residual is
reported as a fraction of the run's largest energy flow (at least 1 J). docs/design.md (section 9.2) writes the
balance and every term.
"""

from __future__ import annotations

from dataclasses import dataclass

from mjsusp.model.force_laws import (  # noqa: F401 (slip_force, bushing_excess and RPM are importable from here)
    RPM,
    bushing_excess,
    engine_rpm,
    map_torque,
    road_point,
    rolling_force,
    shifted_gear_on,
    slip_force,
)
from mjsusp.model.mjcf import JointAddress, TruckModel
from mjsusp.model.vehicle import EngineParameters, Vehicle

#: Per-step record of a driving run, one row a physics step (state at the step's start, forces over the step).
ROW = (
    "x",
    "z_cg",
    "theta",
    "xdot",
    "zdot_cg",
    "thetadot",
    "xddot",
    "zddot_cg",
    "thetaddot",
    "speed",
    "engine_torque",
    "engine_speed",
    "gear",
    "drive_torque",
    "drag_force",
    "energy_potential",
    "energy_kinetic",
)
AXLE_ROW = (
    "hub_x",
    "hub_z",
    "hub_vx",
    "hub_vz",
    "z_road",
    "cos",
    "sin",
    "distance",
    "normal",
    "spring",
    "traction",
    "slip",
    "rolling_torque",
    "spin",
    "slip_stiffness",
    "defl",
    "defl_vel",
    "damper_force",
    "act_force",
    "bushing_force",
    "bushing_excess",
)
COLUMNS = ROW + tuple(f"{name}_{suffix}" for suffix in "fr" for name in AXLE_ROW)
INDEX = {name: i for i, name in enumerate(COLUMNS)}
#: The driving quantities a trace carries after the fixed columns (docs/design.md, section 6.2).
TRACE_EXTRA = (
    "speed",
    "engine_torque",
    "engine_speed",
    "gear",
    "drive_torque",
    "drag_force",
    "traction_f",
    "traction_r",
    "slip_f",
    "slip_r",
    "bushing_force_f",
    "bushing_force_r",
)


def full_load_torque(engine: EngineParameters, speed_rpm: float) -> float:
    """The map's torque at ``speed_rpm`` (linear between points; the first below the map, 0 above it), N m
    (:func:`mjsusp.model.force_laws.map_torque`)."""
    return map_torque(engine.speeds, engine.torques, len(engine.speeds), speed_rpm)


def engine_speed(vehicle: Vehicle, gear: int, wheel_speed: float) -> float:
    """Engine speed in ``gear`` (0-based) at ``wheel_speed`` rad/s of the driven wheels, rpm."""
    line = vehicle.driveline
    return engine_rpm(line.gear_ratios[gear], line.final_drive, wheel_speed)


def starting_gear(vehicle: Vehicle, wheel_speed: float) -> int:
    """The highest gear (0-based) whose engine speed at ``wheel_speed`` rad/s is at least the downshift speed."""
    for gear in range(len(vehicle.driveline.gear_ratios) - 1, -1, -1):
        if engine_speed(vehicle, gear, wheel_speed) >= vehicle.driveline.downshift_speed:
            return gear
    return 0


def shifted_gear(vehicle: Vehicle, gear: int, wheel_speed: float, demand: float) -> int:
    """The gear after one shift decision, ``demand`` the engine torque the driver asks (N m, unclipped):
    :func:`mjsusp.model.force_laws.shifted_gear_on` with the vehicle's gearbox, shift speeds and engine map."""
    line, engine = vehicle.driveline, vehicle.engine
    return shifted_gear_on(
        line.gear_ratios, len(line.gear_ratios), line.final_drive, line.upshift_speed, line.downshift_speed,
        line.light_load_share, engine.speeds, engine.torques, len(engine.speeds), gear, wheel_speed, demand,
    )  # fmt: skip


def rolling_resistance(normal: float, vehicle: Vehicle) -> float:
    """Eq 4-7's magnitude for a tire of ``vehicle`` on the road (:func:`mjsusp.model.force_laws.rolling_force`), N."""
    tire = vehicle.tire
    return rolling_force(tire.rolling_c1, tire.rolling_c2, tire.rolling_c3, tire.rolling_c4, tire.pressure, normal)


def drag_force(vehicle: Vehicle, speed: float) -> float:
    """Eq 4-5, signed against ``speed`` (m/s), N."""
    aero = vehicle.aero
    return 0.5 * aero.drag_coefficient * aero.frontal_area * aero.air_density * speed * abs(speed)


@dataclass(frozen=True)
class DriveCommand:
    """What drives the truck.

    Attributes
    ----------
    set_speed : float
        The cruise controller's set speed, m/s.
    engine_torque : float or None
        A fixed engine torque (throttle held) instead of the cruise controller, N m (clipped to the map).
    engine_off_at : float or None
        Time from which the engine gives no torque, s (None: never).
    """

    set_speed: float
    engine_torque: float | None = None
    engine_off_at: float | None = None


@dataclass(frozen=True, slots=True)
class AxleAddresses:
    """One axle of a compiled truck, looked up once (:func:`axle_addresses`).

    ``name``/``suffix`` are ``"front"``/``"f"`` or ``"rear"``/``"r"``. Columns of ``sensordata``: ``hub_x``,
    ``hub_z``, ``hub_vx``, ``hub_vz`` (the hub's world position and velocity, ``wheel_*_pos``, ``wheel_*_linvel``),
    ``suspension_pos``, ``suspension_vel`` (deflection m, its rate m/s), ``tire_force``, ``actuator_force``,
    ``damper_force`` (N). In the model: ``suspension`` (the slide joint), ``spin`` (``qvel`` address of the wheel's
    spin joint), ``body`` (the wheel, whose origin is the hub), the actuator ids ``actuator`` (active suspension),
    ``damper`` and ``tire``. Numbers: the tire's ``kt`` (N/m), ``bt`` (N s/m) and static load ``preload`` (N), the
    wheel's ``radius`` (m) and ``spin_inertia`` (kg m²), the suspension's ``travel`` to its bushing (m) and the
    ``bushing``'s stiffness (N/m).
    """

    name: str
    suffix: str
    hub_x: int
    hub_z: int
    hub_vx: int
    hub_vz: int
    suspension_pos: int
    suspension_vel: int
    tire_force: int
    actuator_force: int
    damper_force: int
    suspension: JointAddress
    spin: int
    body: int
    actuator: int
    damper: int
    tire: int
    kt: float
    bt: float
    preload: float
    radius: float
    spin_inertia: float
    travel: float
    bushing: float


def axle_addresses(truck_model: TruckModel) -> tuple[AxleAddresses, AxleAddresses]:
    """The front and the rear axle's addresses in ``truck_model``."""
    truck, sensors = truck_model.truck, truck_model.sensors
    bushings = truck.vehicle.bushings

    def column(name: str, component: int = 0) -> int:
        return sensors[name].start + component

    axles = []
    for i, (name, suffix) in enumerate((("front", "f"), ("rear", "r"))):
        parameters = truck.front if i == 0 else truck.rear
        axles.append(
            AxleAddresses(
                name=name,
                suffix=suffix,
                hub_x=column(f"wheel_{name}_pos"),
                hub_z=column(f"wheel_{name}_pos", 2),
                hub_vx=column(f"wheel_{name}_linvel"),
                hub_vz=column(f"wheel_{name}_linvel", 2),
                suspension_pos=column(f"suspension_{name}_pos"),
                suspension_vel=column(f"suspension_{name}_vel"),
                tire_force=column(f"tire_{name}_force"),
                actuator_force=column(f"actuator_{name}_force"),
                damper_force=column(f"damper_{name}_force"),
                suspension=truck_model.suspension_front if i == 0 else truck_model.suspension_rear,
                spin=(truck_model.spin_front if i == 0 else truck_model.spin_rear).qvel,
                body=truck_model.wheel_bodies[i],
                actuator=truck_model.actuator_front if i == 0 else truck_model.actuator_rear,
                damper=truck_model.damper_front if i == 0 else truck_model.damper_rear,
                tire=truck_model.tire_front if i == 0 else truck_model.tire_rear,
                kt=parameters.tire_stiffness,
                bt=parameters.tire_damping,
                preload=truck_model.tire_preload[i],
                radius=parameters.wheel_radius,
                spin_inertia=parameters.wheel_inertia,
                travel=bushings.travel_front if i == 0 else bushings.travel_rear,
                bushing=bushings.stiffness_front if i == 0 else bushings.stiffness_rear,
            )
        )
    return axles[0], axles[1]
