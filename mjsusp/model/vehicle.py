"""The truck: its parameters (thesis Table 1.2), the vehicle TOML file, and the truck loaded with cargo.

The loaded truck follows the thesis's Appendix A. The cargo is a uniform block of the bed's length ``d`` and
height ``h`` whose centre of gravity lies ``X1`` ahead of the rear axle. Its own pitch inertia
``Mc·(d² + h²)/12`` is never written in the thesis, but Appendix A's inertia column needs it (without it
J(18 000 kg) would be 26 269 kg m², not the printed 55 699 kg m²).

Every key of the vehicle file has a physical range, stated beside its default with the reason (a :class:`Bound`
in the field's metadata; :func:`vehicle_ranges` lists them): the span of the trucks of this class, from a light
truck to a heavy one, with room for a sensible study on either side, and every default inside. A value beyond
it, from a vehicle file or a Vehicle built in Python and run (:func:`check_vehicle`), is an InputError naming the
key, the value and the range. A list (the engine map, the gear ratios) has a bound on its length too, checked
before any of its items. Some keys must also fit together: the engine map's speeds increase and its lists are of
one length, the gear ratios decrease, the downshift speed lies below the upshift speed, the cargo's CG between
the axles.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from mjsusp.core.errors import InputError, shown
from mjsusp.core.files import read_input_toml

GRAVITY = 9.81  # m/s^2, as in Appendix A
HORSEPOWER = 745.69987158227022  # W, mechanical horsepower

#: Half-width of the band of the dynamic index within which Appendix A's status column calls the truck
#: "Decoupled" (DI 0.9926…1.0078 decoupled, 0.9845 and 1.0150 coupled).
THESIS_COUPLING_BAND = 0.01
#: Half-width of eq 2-1's band (Krtolica and Hrovat: 0.8·Ms·a·b < J < 1.2·Ms·a·b), the literature's criterion.
EQ_2_1_COUPLING_BAND = 0.20

#: The most points the engine map may have. A measured full-load curve has a point every 50-100 rpm (the default
#: 11, a dynamometer's log at 10 rpm steps from 500 to 3000 rpm 251); 1000 is a point every 10 rpm over the whole
#: range of engine speeds. The compiled step looks the map up by a linear search, at least twice a step
#: (:func:`mjsusp.model.force_laws.map_torque`), so a longer map would slow every run for no precision.
MAX_ENGINE_POINTS = 1000
#: The most gears the gearbox may have: a truck's has up to 18 forward gears (Eaton Fuller's 18-speed), 16 with
#: a splitter and a range group (ZF, Scania), two or three more with crawler gears; 32 leaves room. The shift logic
#: steps one gear at a time, at most once every ``shift_interval``.
MAX_GEARS = 32


@dataclass(frozen=True)
class Bound:
    """A vehicle key's physical range, ``low`` … ``high`` in ``unit`` (``low`` itself excluded where ``above``,
    ``high`` where ``below``), and ``why``. A list's items each lie in it, and the list holds ``shortest`` …
    ``longest`` items (else None)."""

    low: float
    high: float
    unit: str
    why: str
    above: bool = False
    below: bool = False
    shortest: int | None = None
    longest: int | None = None

    def holds(self, value: float) -> bool:
        """Whether ``value`` lies in the range (both ends exact; nan lies in none)."""
        low = self.low < value if self.above else self.low <= value
        return low and (value < self.high if self.below else value <= self.high)

    @property
    def text(self) -> str:
        """The range as a message shows it: ``[0.25, 1] m``, ``(0, 1]``."""
        unit = f" {self.unit}" if self.unit else ""
        return f"{'(' if self.above else '['}{shown(self.low)}, {shown(self.high)}{')' if self.below else ']'}{unit}"


def _key(low: float, high: float, unit: str, why: str, default: Any = dataclasses.MISSING, **more: Any) -> Any:
    """A field of a vehicle section with its default and its :class:`Bound`."""
    return field(default=default, metadata={"bound": Bound(low, high, unit, why, **more)})


_CG_TO_AXLE = "wheelbases of a van's 2.5 m to a long rigid truck's 7-8 m, the CG 0.3 m or more from an axle"
_TRAVEL = "a stiff suspension's few cm to an off-road truck's ~0.3 m, below MAX_DEFLECTION (1 m)"
_BUMP_STOP = "a soft rubber bump stop to ten times the stiffest suspension spring allowed"

# The axles' ranges, one for front and rear (the half car lumps an axle's left and right wheels).
_AXLE_BOUNDS = {
    "unsprung_mass": (20.0, 5000.0, "kg", "a car's axle with its two wheels (~70 kg) to a heavy tandem's (2-3 t)"),
    "suspension_stiffness": (
        2e4,
        2e7,
        "N/m",
        "half a car axle's two coil springs (~40 kN/m) to four times a loaded tandem's leaf springs",
    ),
    "suspension_damping": (
        100.0,
        5e5,
        "N s/m",
        "all but undamped to many times critical (the thesis truck 10 and 21.8 kN s/m)",
    ),
    "tire_stiffness": (
        2e5,
        2e7,
        "N/m",
        "half a car axle's two tires (~400 kN/m) to twice a tandem's eight truck tires (~8 MN/m)",
    ),
    "tire_damping": (10.0, 2e4, "N s/m", "a tire's own damping is small: ten times the thesis truck's 1500-2000 N s/m"),
    "wheel_inertia": (0.5, 500.0, "kg m^2", "a car axle's two wheels (~2 kg m^2) to an off-road truck's"),
    "wheel_radius": (
        0.25,
        1.0,
        "m",
        "a light truck's 16-inch tire (~0.35 m) to a large off-road tire (~0.65 m), with room",
    ),
}


def _axle(name: str) -> Any:
    return _key(*_AXLE_BOUNDS[name])


@dataclass(frozen=True)
class BodyParameters:
    """The sprung body without cargo."""

    sprung_mass: float = _key(
        500.0, 1e5, "kg", "a light van's body to well beyond a heavy truck's (10-15 t) without its cargo", 7257.4
    )
    pitch_inertia: float = _key(  # about the empty truck's CG
        100.0, 2e6, "kg m^2", "those masses with radii of gyration of 0.45-4.5 m (the thesis truck's 1.66 m)", 20010.63
    )
    cg_to_front: float = _key(0.3, 6.0, "m", _CG_TO_AXLE, 2.31)  # a0
    cg_to_rear: float = _key(0.3, 6.0, "m", _CG_TO_AXLE, 1.42)  # b0
    # m, Table 1.2's AC = BD: the CG's height above the hubs, used by the complex model (mode="nonlinear") only;
    # 0 puts the pitch axis at the hubs' height, as the linear models have it. 2.5 m: a CG 3 m above the road
    # (a loaded high-sided or tank truck's stands 1.5-2.5 m up) on 0.5 m hubs.
    cg_above_hubs: float = _key(
        0.0, 2.5, "m", "0 (the linear models' pitch axis) to a CG 3 m above the road, above any loaded truck's", 0.6
    )


@dataclass(frozen=True)
class AxleParameters:
    """One axle's suspension unit, unsprung mass and tire (the half-car lumps left and right)."""

    unsprung_mass: float = _axle("unsprung_mass")  # kg
    suspension_stiffness: float = _axle("suspension_stiffness")  # N/m
    suspension_damping: float = _axle("suspension_damping")  # N s/m
    tire_stiffness: float = _axle("tire_stiffness")  # N/m
    tire_damping: float = _axle("tire_damping")  # N s/m
    wheel_inertia: float = _axle("wheel_inertia")  # kg m^2
    wheel_radius: float = _axle("wheel_radius")  # m


FRONT_AXLE = AxleParameters(276.29, 490000.0, 10000.0, 1680000.0, 1500.0, 10.0, 0.413)
REAR_AXLE = AxleParameters(449.45, 1580000.0, 21800.0, 3360000.0, 2000.0, 18.76, 0.413)


@dataclass(frozen=True)
class CargoParameters:
    """The cargo bed and the cargo block it carries."""

    bed_length: float = _key(0.5, 15.0, "m", "a pick-up's bed (~1.5 m) to a semitrailer's 13.6 m deck", 3.9)  # d
    bed_height: float = _key(0.1, 4.5, "m", "a flat load to a box as high as road height limits (4-4.5 m)", 2.1)  # h
    cg_from_rear_axle: float = _key(  # X1; it must also lie inside the wheelbase (at most 12 m)
        0.0, 12.0, "m", "ahead of the rear axle and behind the front one", 0.32, above=True, below=True
    )
    max_mass: float = _key(
        0.0, 1e5, "kg", "a heavy rigid truck carries ~30 t, a heavy-haul combination 40-60 t", 18000.0, above=True
    )


# The complex model of chapter 4 (``mode="nonlinear"``). Where the thesis gives no number the default is chosen
# and says so; each is a key of the vehicle file.


@dataclass(frozen=True)
class TireParameters:
    """Longitudinal tire forces: slip friction (eqs 4-8, 4-9, Appendix N) and rolling resistance (eq 4-7).

    Both axles share them (Table 1.2 gives μ = 0.7 and k_max = 0.3 for front and rear alike). The thesis gives
    neither Appendix N's low-speed threshold nor eq 4-7's constants or the tire pressure: the defaults are
    chosen. ``slip_speed_min`` is Appendix N's ``vmin``: below it the slip ratio divides by it instead of the
    speed. The rolling constants give a coefficient F_roll/F_z of 0.0060 at 50 kN and 0.0080 at 200 kN
    (an axle's load, empty front to loaded rear) at 758 kPa (110 psi), typical of truck tires. Their ranges let
    the coefficient reach ~0.3 (a tire on loose sand) each; a road tire's is 0.004-0.012.
    """

    friction_coefficient: float = _key(  # μ, Table 1.2
        0.05, 1.5, "", "glazed ice (~0.05) to a dry high-grip surface (~1.2)", 0.7
    )
    slip_saturation: float = _key(  # k_max, Table 1.2
        0.01, 1.0, "", "a slip ratio: a road tire's peak friction lies at 0.05-0.3, and the law clips it at 1", 0.3
    )
    slip_speed_min: float = _key(  # Appendix N's vmin (chosen)
        0.05, 5.0, "m/s", "a low-speed floor on the slip ratio's divisor, far below cruise speeds", 1.0
    )
    pressure: float = _key(  # 110 psi (chosen)
        5e4, 1.5e6, "Pa", "an off-road tire's ~100 kPa to a truck tire's ~900 kPa, with room", 758_423.0
    )
    rolling_c1: float = _key(0.0, 1e4, "N", "a constant drag up to 0.05 of a heavy axle's load (200 kN)", 0.0)
    rolling_c2: float = _key(0.0, 0.3, "", "times F_z: a road tire's 0.004-0.012, loose sand's ~0.3", 0.004)
    rolling_c3: float = _key(0.0, 1e5, "Pa", "times F_z/P: 1e5 Pa is 0.13 of F_z at 758 kPa", 1000.0)
    rolling_c4: float = _key(0.0, 1.0, "Pa/N", "times F_z^2/P: 1 Pa/N is 0.26 of F_z at 200 kN and 758 kPa", 0.01)


@dataclass(frozen=True)
class EngineParameters:
    """Full-load torque against engine speed, linear between the points (Figure 4.5's International DT 530).

    Figure 4.5 is not in the text; the thesis gives its peak torque (1288 N m) and power (310 hp). The default
    map has them: 1288 N m from 1200 to 1400 rpm, 310 hp (231 kW) at 2100 rpm, the governor cutting the torque
    to 0 at 2500 rpm. Below the first speed the first torque holds (a torque converter lets the engine pull
    from rest); above the last there is none. The map has 2 … ``MAX_ENGINE_POINTS`` points.
    """

    speeds: tuple[float, ...] = _key(  # rpm
        100.0, 1e4, "rpm", "below any idle (500-900 rpm) to above a petrol engine's red line (~7000 rpm)",
        (600.0, 800.0, 1000.0, 1200.0, 1400.0, 1600.0, 1800.0, 2000.0, 2100.0, 2300.0, 2500.0),
        shortest=2, longest=MAX_ENGINE_POINTS,
    )  # fmt: skip
    torques: tuple[float, ...] = _key(  # N m
        0.0, 1e4, "N m", "0 (the governor's cut-off) to well beyond the largest truck diesels' ~3700 N m",
        (700.0, 950.0, 1150.0, 1288.0, 1288.0, 1260.0, 1190.0, 1100.0, 1052.0, 850.0, 0.0),
        shortest=2, longest=MAX_ENGINE_POINTS,
    )  # fmt: skip

    def __post_init__(self) -> None:
        _check_length("engine.speeds", self.speeds, _bound(EngineParameters, "speeds"))
        _check_length("engine.torques", self.torques, _bound(EngineParameters, "torques"))
        if len(self.speeds) != len(self.torques):
            raise InputError(
                f"engine.speeds and engine.torques must be lists of one length, got {len(self.speeds)} and "
                f"{len(self.torques)} items"
            )
        if any(b <= a for a, b in zip(self.speeds, self.speeds[1:])):
            raise InputError(f"engine.speeds must increase strictly, got {list(self.speeds)!r}")

    @property
    def peak_torque(self) -> float:
        """N m."""
        return max(self.torques)

    @property
    def peak_power(self) -> float:
        """W, at the map's points."""
        return max(t * n * math.pi / 30.0 for n, t in zip(self.speeds, self.torques))


@dataclass(frozen=True)
class DrivelineParameters:
    """Gearbox and final drive (eq 4-6: T_w = r_G·r_FD·T_e), driving the rear wheels.

    The thesis gives no ratios. The defaults are a six-speed automatic of the kind the International 4700
    carries (3.49 … 0.65) with a 4.33 final drive: 1301 rpm in sixth at 20 m/s. It shifts one gear at a
    time, instantly, at most once every ``shift_interval`` s (``mjsusp.model.driving.shifted_gear``): up above
    ``upshift_speed``, or early when the next gear stays above ``downshift_speed`` and gives the torque asked
    with at most ``light_load_share`` of its full-load torque; down below ``downshift_speed``, or when the
    engine cannot give the torque asked (kick-down). The shift logic sees the torque asked through a
    first-order low-pass of ``demand_time_constant`` s, so that the cruise controller's short answers to a
    bump do not shift gears. The driveline's inertia and losses are not modelled: the engine's work is the
    work done on the wheels. The gearbox has 1 … ``MAX_GEARS`` gears.
    """

    gear_ratios: tuple[float, ...] = _key(
        0.2, 20.0, "", "a truck's first gear reaches ~15 (crawler gears ~17), its overdrive ~0.6",
        (3.49, 1.86, 1.41, 1.0, 0.75, 0.65), shortest=1, longest=MAX_GEARS,
    )  # fmt: skip
    final_drive: float = _key(1.0, 15.0, "", "a truck axle's 2.5-7, with hub reduction ~10", 4.33)
    upshift_speed: float = _key(  # rpm
        200.0, 1e4, "rpm", "an engine's working speeds, to above a petrol engine's red line (~7000 rpm)", 2200.0
    )
    downshift_speed: float = _key(  # rpm; below upshift_speed
        100.0, 5000.0, "rpm", "below any idle (500-900 rpm) to the top of a diesel's band (<= 3000 rpm)", 1100.0
    )
    light_load_share: float = _key(  # upshift early when the torque asked is below this share of the next gear's
        0.0, 1.0, "", "a share of the next gear's full-load torque", 0.7, above=True
    )
    shift_interval: float = _key(0.01, 60.0, "s", "an automated gearbox shifts in 0.2-1 s; a minute at most", 1.0)
    demand_time_constant: float = _key(  # low-pass of the torque asked that the shift logic sees
        0.01, 60.0, "s", "from next to no filtering to a minute's", 1.0
    )

    def __post_init__(self) -> None:
        _check_length("driveline.gear_ratios", self.gear_ratios, _bound(DrivelineParameters, "gear_ratios"))
        if any(b >= a for a, b in zip(self.gear_ratios, self.gear_ratios[1:])):
            raise InputError(f"driveline.gear_ratios must decrease from first gear, got {list(self.gear_ratios)!r}")
        if self.light_load_share > 1.0:
            raise InputError(f"driveline.light_load_share must be at most 1, got {self.light_load_share!r}")
        if self.downshift_speed >= self.upshift_speed:
            raise InputError(
                f"driveline.downshift_speed ({self.downshift_speed:g} rpm) must be below upshift_speed "
                f"({self.upshift_speed:g} rpm)"
            )


@dataclass(frozen=True)
class CruiseParameters:
    """The PD cruise controller of Figure 4.6: engine torque = kp·e + kd·ė, e = v_set − v, within [0, map].

    The thesis gives no gains (chosen): on a flat road at 20 m/s the steady error is about 0.04 m/s.
    """

    proportional_gain: float = _key(  # N m per m/s
        10.0, 1e6, "N m/(m/s)", "the default engine's full torque at an error of 130 m/s to one of 1.3 mm/s", 5000.0
    )
    derivative_gain: float = _key(0.0, 1e6, "N m/(m/s^2)", "0 (none) to 200 times the default's", 1000.0)


@dataclass(frozen=True)
class AeroParameters:
    """Aerodynamic drag, eq 4-5: F_D = ½·C_D·A·ρ·v², along the body's x axis at the CG (no wind)."""

    drag_coefficient: float = _key(  # Table 1.2
        0.1, 2.0, "", "a streamlined car's ~0.25 to a bluff open-bodied truck's (a flat plate ~1.2)", 0.8
    )
    frontal_area: float = _key(  # Table 1.2
        1.0, 15.0, "m^2", "a small car's ~2 m^2 to a full-height truck's 10-11 m^2 (2.55 m by 4.3 m)", 5.2
    )
    air_density: float = _key(  # dry air at 20 °C and 101.325 kPa (chosen)
        0.5, 1.6, "kg/m^3", "air above the highest roads (~0.69 at 5.8 km) to cold air at sea level (1.51 at -40 °C)",
        1.204,
    )  # fmt: skip


@dataclass(frozen=True)
class BushingParameters:
    """Suspension springs that stiffen into bushings beyond a travel limit (Figure 7.9).

    Past ``travel_*`` (m, either way from static equilibrium) the bushing adds ``stiffness_*`` (N/m) to the
    spring's own. Neither is given by the thesis (chosen): ±0.1 m of travel, bushings ten times the springs.
    """

    travel_front: float = _key(0.01, 0.5, "m", _TRAVEL, 0.1)
    travel_rear: float = _key(0.01, 0.5, "m", _TRAVEL, 0.1)
    stiffness_front: float = _key(1e5, 2e8, "N/m", _BUMP_STOP, 4.9e6)
    stiffness_rear: float = _key(1e5, 2e8, "N/m", _BUMP_STOP, 1.58e7)


@dataclass(frozen=True)
class ActuatorParameters:
    """The active suspension's energy supply: how much it draws for the work the actuators do, and how much of
    the work they absorb it gets back (``mjsusp.sim.ledger``; the MuJoCo truck's forces do not depend on it).

    Per physics step and actuator, with P the actuator's mechanical power (force × suspension velocity), the
    supply gives max(P, 0)/η_m and takes back η_g·max(−P, 0): η_m is ``motoring_efficiency``, from the supply
    to the actuator's work, and η_g ``regenerating_efficiency``, from the work the actuator absorbs back into
    the supply. 1 and 1 is an ideal supply: it draws the actuators' net work. η_g = 0 regenerates nothing.

    The defaults are chosen (the thesis gives none) for an electro-hydraulic or electromagnetic truck actuator,
    which at a suspension's stroke speeds works mostly below its peak efficiency:

    * η_m = 0.7. A linear electromagnetic actuator for active suspension measured at most 80 % output
      efficiency in its active mode, 87.5 % in its finite-element model (Shock and Vibration 2020, article
      2572534); an electro-hydraulic unit adds the losses of its pump and valves. 0.7 lies below that peak.
    * η_g = 0.4. Regenerative shock absorbers return 18-27 % (a hydraulic one at 0.08-0.13 m/s: Wang et al.,
      ICAC 2014, Cranfield), 26 % (the electromagnetic actuator above, in its generating mode) and over 60 %
      (one with a mechanical motion rectifier, at high frequency on the bench: Li, Zuo, Kuang and Luhrs, Smart
      Materials and Structures 22, 025008, 2013). 0.4 lies within that range.

    η_m lies in [0.05, 1]: a supply that draws more than 20 times the work done (a throttled hydraulic one runs at
    10-30 %) would make the energy drawn stand for no actuator (η_m = 1e-300 drew 1.4e304 J).
    """

    motoring_efficiency: float = _key(  # η_m
        0.05, 1.0, "", "work done over energy drawn: 1 is ideal; a throttled hydraulic supply's is 0.1-0.3", 0.7
    )
    regenerating_efficiency: float = _key(  # η_g
        0.0, 1.0, "", "energy given back over work absorbed: 0 is none, 1 ideal", 0.4
    )

    def __post_init__(self) -> None:
        _check_section(self, "actuator", "actuator")

    def drawn(self, positive_work: Any, negative_work: Any) -> Any:
        """Energy drawn from the supply (J; net: what it gives less what it gets back) for the actuators'
        ``positive_work`` (Σ max(P, 0)·dt) and ``negative_work`` (Σ max(−P, 0)·dt, ≥ 0); numbers or arrays."""
        return positive_work / self.motoring_efficiency - self.regenerated(negative_work)

    def regenerated(self, negative_work: Any) -> Any:
        """Energy the supply gets back (J) of ``negative_work`` (Σ max(−P, 0)·dt, ≥ 0) the actuators absorbed."""
        return self.regenerating_efficiency * negative_work


@dataclass(frozen=True)
class Vehicle:
    """A pitch-plane truck; the defaults are the thesis's International 4700 (Table 1.2).

    ``tire``, ``engine``, ``driveline``, ``cruise``, ``aero`` and ``bushings`` belong to the complex model of
    chapter 4 (``mode="nonlinear"``); the linear models use the others only. ``actuator`` is the active
    suspension's energy supply, which only the energy ledgers read (every mode).
    """

    body: BodyParameters = field(default_factory=BodyParameters)
    front: AxleParameters = FRONT_AXLE
    rear: AxleParameters = REAR_AXLE
    cargo: CargoParameters = field(default_factory=CargoParameters)
    tire: TireParameters = field(default_factory=TireParameters)
    engine: EngineParameters = field(default_factory=EngineParameters)
    driveline: DrivelineParameters = field(default_factory=DrivelineParameters)
    cruise: CruiseParameters = field(default_factory=CruiseParameters)
    aero: AeroParameters = field(default_factory=AeroParameters)
    bushings: BushingParameters = field(default_factory=BushingParameters)
    actuator: ActuatorParameters = field(default_factory=ActuatorParameters)

    @property
    def wheelbase(self) -> float:
        """Distance between the axles, m."""
        return self.body.cg_to_front + self.body.cg_to_rear

    def loaded(self, cargo_mass: float, coupling_band: float = EQ_2_1_COUPLING_BAND) -> LoadedTruck:
        """The truck carrying ``cargo_mass`` kg (Appendix A).

        Parameters
        ----------
        cargo_mass : float
            Cargo mass, kg, between 0 and ``cargo.max_mass``.
        coupling_band : float
            Half-width of the band around DI = 1 within which front and rear count as decoupled. The default
            is eq 2-1's ±20 %; Appendix A's status column uses ±1 % (``THESIS_COUPLING_BAND``).
        """
        check_cargo(self, cargo_mass)
        if not (0.0 < coupling_band < 1.0):
            raise InputError(f"coupling band must lie in (0, 1), got {coupling_band!r}")
        body, cargo = self.body, self.cargo
        m0, mc = body.sprung_mass, float(cargo_mass)
        total = m0 + mc
        x_cg = (m0 * body.cg_to_rear + mc * cargo.cg_from_rear_axle) / total  # from the rear axle
        inertia = (
            body.pitch_inertia
            + m0 * (body.cg_to_rear - x_cg) ** 2
            + mc * (x_cg - cargo.cg_from_rear_axle) ** 2
            + mc * (cargo.bed_length**2 + cargo.bed_height**2) / 12.0
        )
        return LoadedTruck(
            vehicle=self,
            cargo_mass=mc,
            sprung_mass=total,
            pitch_inertia=inertia,
            cg_to_front=self.wheelbase - x_cg,
            cg_to_rear=x_cg,
            coupling_band=coupling_band,
        )


@dataclass(frozen=True)
class LoadedTruck:
    """The truck with its cargo: the quantities of Appendix A.

    ``cg_to_front`` (a) and ``cg_to_rear`` (b) are measured from the loaded truck's CG; b is Appendix A's xG.
    """

    vehicle: Vehicle
    cargo_mass: float  # kg
    sprung_mass: float  # kg, Ms = M0 + Mc
    pitch_inertia: float  # kg m^2, J about the loaded CG
    cg_to_front: float  # m, a
    cg_to_rear: float  # m, b = xG
    coupling_band: float = EQ_2_1_COUPLING_BAND

    @property
    def front(self) -> AxleParameters:
        return self.vehicle.front

    @property
    def rear(self) -> AxleParameters:
        return self.vehicle.rear

    @property
    def wheelbase(self) -> float:
        """m."""
        return self.cg_to_front + self.cg_to_rear

    @property
    def sprung_mass_front(self) -> float:
        """Share of the sprung mass on the front axle, Msf = Ms·b/l, kg (eq 5-35)."""
        return self.sprung_mass * self.cg_to_rear / self.wheelbase

    @property
    def sprung_mass_rear(self) -> float:
        """Share of the sprung mass on the rear axle, Msr = Ms·a/l, kg (eq 5-34)."""
        return self.sprung_mass * self.cg_to_front / self.wheelbase

    @property
    def radius_of_gyration(self) -> float:
        """k = sqrt(J/Ms), m."""
        return math.sqrt(self.pitch_inertia / self.sprung_mass)

    @property
    def dynamic_index(self) -> float:
        """DI = k²/(a·b) (Gillespie); 1 means front and rear heave independently."""
        return self.radius_of_gyration**2 / (self.cg_to_front * self.cg_to_rear)

    @property
    def decoupled(self) -> bool:
        """Whether |DI − 1| lies within the coupling band."""
        return abs(self.dynamic_index - 1.0) <= self.coupling_band

    @property
    def status(self) -> str:
        """ "Decoupled" or "Coupled", as Appendix A's status column."""
        return "Decoupled" if self.decoupled else "Coupled"

    @property
    def static_axle_loads(self) -> tuple[float, float]:
        """Static normal force of the road on the front and rear tires, N (sprung share + unsprung mass)."""
        return (
            (self.sprung_mass_front + self.front.unsprung_mass) * GRAVITY,
            (self.sprung_mass_rear + self.rear.unsprung_mass) * GRAVITY,
        )

    def as_dict(self) -> dict[str, Any]:
        """The loaded truck's figures, SI units, for JSON."""
        return {
            "cargo": self.cargo_mass,
            "sprung_mass": self.sprung_mass,
            "sprung_weight": self.sprung_mass * GRAVITY,
            "pitch_inertia": self.pitch_inertia,
            "cg_to_front": self.cg_to_front,
            "cg_to_rear": self.cg_to_rear,
            "sprung_mass_front": self.sprung_mass_front,
            "sprung_mass_rear": self.sprung_mass_rear,
            "unsprung_mass_front": self.front.unsprung_mass,
            "unsprung_mass_rear": self.rear.unsprung_mass,
            "radius_of_gyration": self.radius_of_gyration,
            "dynamic_index": self.dynamic_index,
            "coupling_band": self.coupling_band,
            "status": self.status,
            "static_axle_load_front": self.static_axle_loads[0],
            "static_axle_load_rear": self.static_axle_loads[1],
        }


def check_cargo(vehicle: Vehicle, cargo_mass: float) -> None:
    """Raise ValueError unless 0 ≤ cargo_mass ≤ the vehicle's maximum cargo."""
    if not isinstance(cargo_mass, (int, float)) or not math.isfinite(cargo_mass):
        raise InputError(f"cargo mass must be a finite number of kg, got {cargo_mass!r}")
    if cargo_mass < 0 or cargo_mass > vehicle.cargo.max_mass:
        raise InputError(
            f"cargo mass {shown(cargo_mass)} kg is outside 0..{shown(vehicle.cargo.max_mass)} kg (cargo.max_mass)"
        )


_SECTIONS: dict[str, type] = {
    "body": BodyParameters,
    "front": AxleParameters,
    "rear": AxleParameters,
    "cargo": CargoParameters,
    "tire": TireParameters,
    "engine": EngineParameters,
    "driveline": DrivelineParameters,
    "cruise": CruiseParameters,
    "aero": AeroParameters,
    "bushings": BushingParameters,
    "actuator": ActuatorParameters,
}


def _bound(section: type, key: str) -> Bound:
    """The :class:`Bound` of ``section``'s field ``key``."""
    return section.__dataclass_fields__[key].metadata["bound"]


def vehicle_ranges() -> Iterator[tuple[str, Bound]]:
    """Every key of the vehicle file (``section.key``) with its :class:`Bound`, in the file's order."""
    for section, kind in _SECTIONS.items():
        for item in dataclasses.fields(kind):
            yield f"{section}.{item.name}", item.metadata["bound"]


def _check_length(name: str, values: Any, bound: Bound) -> None:
    """InputError naming ``name`` unless the list ``values`` holds ``bound.shortest`` … ``bound.longest`` items
    (its length alone: checked before any of its items)."""
    count = len(values)
    if bound.longest is not None and count > bound.longest:
        raise InputError(f"{name} has {count:,} items, more than the {bound.longest:,} it may have")
    if bound.shortest is not None and count < bound.shortest:
        raise InputError(f"{name} has {count} items, fewer than the {bound.shortest} it must have")


def _checked_number(name: str, number: Any, bound: Bound) -> float:
    """``number`` as a float; InputError naming ``name``, the value and the range unless it is a finite number
    within ``bound``."""
    if isinstance(number, bool) or not isinstance(number, (int, float)):
        raise InputError(f"{name} must be a number in {bound.text}, got {number!r}")
    if not bound.holds(number):  # nan holds no range
        raise InputError(f"{name} = {shown(number)} is out of range {bound.text}: {bound.why}")
    return float(number)


def _checked_value(name: str, value: Any, bound: Bound) -> Any:
    """A key's value checked against ``bound``: a number, or for a list key (``bound.longest``) a tuple of them,
    its length checked first."""
    if bound.longest is None:
        return _checked_number(name, value, bound)
    if isinstance(value, (str, bytes, dict)) or not hasattr(value, "__len__"):
        raise InputError(f"{name} must be a list of numbers in {bound.text}, got {value!r}")
    _check_length(name, value, bound)
    return tuple(_checked_number(name, item, bound) for item in value)


def _check_section(parameters: Any, section: str, prefix: str) -> None:
    """InputError naming the first key of ``parameters`` (one section) beyond its range (``prefix.key``)."""
    for item in dataclasses.fields(parameters):
        _checked_value(f"{prefix}.{item.name}", getattr(parameters, item.name), item.metadata["bound"])


def _check_fit(vehicle: Vehicle, source: str) -> None:
    """InputError unless the keys that must fit together do (those a section's own checks cannot see): the cargo's
    CG inside the wheelbase, and the downshift speed below the engine map's last speed (else the gearbox shifts
    down to where the engine gives no torque, into an engine speed no engine turns at)."""
    downshift, top = vehicle.driveline.downshift_speed, vehicle.engine.speeds[-1]
    if downshift >= top:
        raise InputError(
            f"{source}: driveline.downshift_speed = {shown(downshift)} rpm must lie below the engine map's last speed "
            f"(engine.speeds: {shown(top)} rpm, where its torque ends)"
        )
    cargo = vehicle.cargo.cg_from_rear_axle
    if cargo >= vehicle.wheelbase:
        raise InputError(
            f"{source}: cargo.cg_from_rear_axle = {shown(cargo)} m must lie inside the wheelbase "
            f"({shown(vehicle.wheelbase)} m: body.cg_to_front + body.cg_to_rear)"
        )


def check_vehicle(vehicle: Vehicle, source: str = "vehicle") -> None:
    """InputError naming the first value of ``vehicle`` that a vehicle file could not give: not a finite number,
    beyond its key's range (:func:`vehicle_ranges`), or keys that do not fit together (a Vehicle built in Python
    is checked as a file is)."""
    for section in _SECTIONS:
        _check_section(getattr(vehicle, section), section, f"{source}: {section}")
    _check_fit(vehicle, source)


def vehicle_from_dict(data: dict[str, Any], source: str = "vehicle") -> Vehicle:
    """Build a Vehicle from the vehicle file's tables; keys left out keep the defaults.

    Raises
    ------
    InputError
        Naming the key for an unknown section or key, a value that is not a number (a list of them for a list
        key), a number beyond its key's range or a list beyond its length (:func:`vehicle_ranges`; a list's
        length is checked before its items), or keys that do not fit together.
    """
    defaults = Vehicle()
    built: dict[str, Any] = {}
    for section, value in data.items():
        if section not in _SECTIONS:
            raise InputError(f"{source}: unknown section [{section}] (expected one of {', '.join(_SECTIONS)})")
        if not isinstance(value, dict):
            raise InputError(f"{source}: {section} must be a table [{section}]")
        base = getattr(defaults, section)
        fields = {f.name: f for f in dataclasses.fields(base)}
        changes: dict[str, Any] = {}
        for key, number in value.items():
            if key not in fields:
                raise InputError(f"{source}: unknown key {section}.{key}")
            bound = fields[key].metadata["bound"]
            if bound.longest is not None and not isinstance(number, list):
                raise InputError(f"{source}: {section}.{key} must be a list of numbers in {bound.text}, got {number!r}")
            changes[key] = _checked_value(f"{source}: {section}.{key}", number, bound)
        try:
            built[section] = dataclasses.replace(base, **changes)
        except ValueError as error:
            raise InputError(f"{source}: {error}") from None
    vehicle = dataclasses.replace(defaults, **built)
    _check_fit(vehicle, source)
    return vehicle


def load_vehicle(path: str | Path | None = None) -> Vehicle:
    """Read a vehicle TOML file (SI units, every key optional); ``None`` gives the thesis's truck."""
    if path is None:
        return Vehicle()
    path = Path(path)
    return vehicle_from_dict(read_input_toml(path, "vehicle file"), source=str(path))


def vehicle_to_toml(vehicle: Vehicle) -> str:
    """The vehicle file that reads back as ``vehicle``."""
    lines = []
    for section in _SECTIONS:
        lines.append(f"[{section}]")
        for key, value in dataclasses.asdict(getattr(vehicle, section)).items():
            lines.append(f"{key} = {list(value)!r}" if isinstance(value, tuple) else f"{key} = {value!r}")
        lines.append("")
    return "\n".join(lines)
