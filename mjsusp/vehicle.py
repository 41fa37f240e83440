"""The truck: its parameters (thesis Table 1.2), the vehicle TOML file, and the truck loaded with cargo.

The loaded truck follows the thesis's Appendix A. The cargo is a uniform block of the bed's length ``d`` and
height ``h`` whose centre of gravity lies ``X1`` ahead of the rear axle. Its own pitch inertia
``Mc·(d² + h²)/12`` is never written in the thesis, but Appendix A's inertia column needs it (without it
J(18 000 kg) would be 26 269 kg m², not the printed 55 699 kg m²).
"""

from __future__ import annotations

import dataclasses
import math
import tomllib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

GRAVITY = 9.81  # m/s^2, as in Appendix A
HORSEPOWER = 745.69987158227022  # W, mechanical horsepower

#: Half-width of the band of the dynamic index within which Appendix A's status column calls the truck
#: "Decoupled" (DI 0.9926…1.0078 decoupled, 0.9845 and 1.0150 coupled).
THESIS_COUPLING_BAND = 0.01
#: Half-width of eq 2-1's band (Krtolica and Hrovat: 0.8·Ms·a·b < J < 1.2·Ms·a·b), the literature's criterion.
EQ_2_1_COUPLING_BAND = 0.20


@dataclass(frozen=True)
class BodyParameters:
    """The sprung body without cargo."""

    sprung_mass: float = 7257.4  # kg
    pitch_inertia: float = 20010.63  # kg m^2, about the empty truck's CG
    cg_to_front: float = 2.31  # m, a0
    cg_to_rear: float = 1.42  # m, b0


@dataclass(frozen=True)
class AxleParameters:
    """One axle's suspension unit, unsprung mass and tire (the half-car lumps left and right)."""

    unsprung_mass: float  # kg
    suspension_stiffness: float  # N/m
    suspension_damping: float  # N s/m
    tire_stiffness: float  # N/m
    tire_damping: float  # N s/m
    wheel_inertia: float  # kg m^2
    wheel_radius: float  # m


FRONT_AXLE = AxleParameters(276.29, 490000.0, 10000.0, 1680000.0, 1500.0, 10.0, 0.413)
REAR_AXLE = AxleParameters(449.45, 1580000.0, 21800.0, 3360000.0, 2000.0, 18.76, 0.413)


@dataclass(frozen=True)
class CargoParameters:
    """The cargo bed and the cargo block it carries."""

    bed_length: float = 3.9  # m, d
    bed_height: float = 2.1  # m, h
    cg_from_rear_axle: float = 0.32  # m, X1
    max_mass: float = 18000.0  # kg


@dataclass(frozen=True)
class Vehicle:
    """A pitch-plane truck; the defaults are the thesis's International 4700 (Table 1.2)."""

    body: BodyParameters = field(default_factory=BodyParameters)
    front: AxleParameters = FRONT_AXLE
    rear: AxleParameters = REAR_AXLE
    cargo: CargoParameters = field(default_factory=CargoParameters)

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
            raise ValueError(f"coupling band must lie in (0, 1), got {coupling_band!r}")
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
        """"Decoupled" or "Coupled", as Appendix A's status column."""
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
        raise ValueError(f"cargo mass must be a finite number of kg, got {cargo_mass!r}")
    if cargo_mass < 0 or cargo_mass > vehicle.cargo.max_mass:
        raise ValueError(
            f"cargo mass {cargo_mass:g} kg is outside 0..{vehicle.cargo.max_mass:g} kg (cargo.max_mass)"
        )


_SECTIONS: dict[str, type] = {
    "body": BodyParameters,
    "front": AxleParameters,
    "rear": AxleParameters,
    "cargo": CargoParameters,
}


def vehicle_from_dict(data: dict[str, Any], source: str = "vehicle") -> Vehicle:
    """Build a Vehicle from the vehicle file's tables; keys left out keep the thesis's values.

    Raises
    ------
    ValueError
        Naming the key for an unknown section or key, a non-numeric value, or a value that is not
        positive and finite.
    """
    defaults = Vehicle()
    built: dict[str, Any] = {}
    for section, value in data.items():
        if section not in _SECTIONS:
            raise ValueError(f"{source}: unknown section [{section}] (expected one of {', '.join(_SECTIONS)})")
        if not isinstance(value, dict):
            raise ValueError(f"{source}: {section} must be a table [{section}]")
        base = getattr(defaults, section)
        names = {f.name for f in dataclasses.fields(base)}
        changes = {}
        for key, number in value.items():
            if key not in names:
                raise ValueError(f"{source}: unknown key {section}.{key}")
            if isinstance(number, bool) or not isinstance(number, (int, float)):
                raise ValueError(f"{source}: {section}.{key} must be a number, got {number!r}")
            if not math.isfinite(number) or number <= 0:
                raise ValueError(f"{source}: {section}.{key} must be positive and finite, got {number!r}")
            changes[key] = float(number)
        built[section] = dataclasses.replace(base, **changes)
    vehicle = dataclasses.replace(defaults, **built)
    if vehicle.cargo.cg_from_rear_axle >= vehicle.wheelbase:
        raise ValueError(f"{source}: cargo.cg_from_rear_axle must lie inside the wheelbase")
    return vehicle


def load_vehicle(path: str | Path | None = None) -> Vehicle:
    """Read a vehicle TOML file (SI units, every key optional); ``None`` gives the thesis's truck."""
    if path is None:
        return Vehicle()
    path = Path(path)
    try:
        text = path.read_text()
    except FileNotFoundError:
        raise ValueError(f"vehicle file not found: {path}") from None
    except OSError as error:
        raise ValueError(f"cannot read vehicle file {path}: {error.strerror}") from None
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as error:
        raise ValueError(f"vehicle file {path} is not valid TOML: {error}") from None
    return vehicle_from_dict(data, source=str(path))


def vehicle_to_toml(vehicle: Vehicle) -> str:
    """The vehicle file that reads back as ``vehicle``."""
    lines = []
    for section in _SECTIONS:
        lines.append(f"[{section}]")
        for key, value in dataclasses.asdict(getattr(vehicle, section)).items():
            lines.append(f"{key} = {value!r}")
        lines.append("")
    return "\n".join(lines)
