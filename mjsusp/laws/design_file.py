"""A controller design as the package holds it (:class:`ControllerDesign`), and the reading of the design-file keys
that the state-feedback families (passive and LQR: :mod:`mjsusp.laws.passive`, :mod:`mjsusp.laws.lqr`) share
(:func:`feedback_design`); :mod:`mjsusp.laws.designs` reads a file and hands it to its family."""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache
from typing import Any

import numpy as np

from mjsusp.core.errors import InputError, is_finite_number, shown
from mjsusp.design.gain_cache import cached_design_gains, cached_schedule
from mjsusp.design.linear import DEFAULT_PLANT, PLANTS, VARIANTS, quarter_pair_on_half_car_state
from mjsusp.design.lqr import SCHEDULE_CARGOS, Gains, GainSchedule, default_integral_weights, design_gains
from mjsusp.design.preview import PreviewRegister, PreviewSettings, preview_register
from mjsusp.design.weights import WeightSet, weight_set
from mjsusp.model.vehicle import HORSEPOWER, LoadedTruck, Vehicle

#: The approaches with LQR state feedback (gains, weights, a design cargo); passive and skyhook have none. An MPC
#: design (``mpc``) has the half car's weights and gains too: its fallback and its terminal cost are that LQR's.
FEEDBACK_APPROACHES = ("quarter", "half", "mpc")
#: The keys of a design file that only a state-feedback design (or the actuators' limits) has: a skyhook file has none.
FEEDBACK_KEYS = (
    "weights", "design_cargo", "variant", "plant", "integral", "schedule", "schedule_cargos", "preview"
)  # fmt: skip
#: Every key a passive or state-feedback design's file may hold beside ``approach`` and ``description``.
FEEDBACK_FILE_KEYS = (*FEEDBACK_KEYS, "force_limit", "power_limit")
#: N·s/m: the largest damping a semi-active design's file may give, far beyond any damper's (the passive rear's is
#: 21 800); a range the step cannot follow is refused by the timestep check.
MAX_DAMPING = 1e8
DEFAULT_DESIGN_CARGO = 18000.0  # kg, the thesis's optimum gain set (§5.6.1, §6.5.1)
DEFAULT_FORCE_LIMIT = 70000.0  # N
DEFAULT_POWER_LIMITS = (40 * HORSEPOWER, 75 * HORSEPOWER)  # W, Table 7.1
#: The largest LQR weight a design file may give. The thesis's run from 0.16 to 180; past ~1e9 a weight only
#: costs the Riccati solution digits (the gains stop changing), and near 1e300 its squares overflow.
MAX_WEIGHT = 1e9


@dataclass(frozen=True)
class ControllerDesign:
    """A controller design: approach, weights, design cargo and actuator limits.

    Attributes
    ----------
    name : str
        The design's name (the file's stem).
    approach : str
        ``"passive"`` (no actuator force), ``"quarter"``, ``"half"`` or ``"skyhook"`` (semi-active dampers, no
        actuator force).
    weights : WeightSet or None
        The LQR weights (None for passive and skyhook).
    design_cargo : float
        Cargo mass the gains are designed for, kg.
    variant : str
        Linear-model variant the gains are designed on.
    force_limit : float or None
        |F| ≤ force_limit, N; None when the limit is off.
    power_limits : tuple of float or None
        |F·v| ≤ P at the front and rear, W; None when the limit is off.
    plant : str
        The plant the gains are designed on (:data:`mjsusp.design.linear.PLANTS`).
    integral : tuple of float or None
        Weights of the integrated front and rear deflections (integral action), or None for none.
    schedule : tuple of float or None
        The cargo masses (kg) the gains are scheduled on, or None for gains fixed at ``design_cargo``.
    skyhook : SkyhookParameters or None
        A semi-active design's rule (:class:`mjsusp.laws.skyhook.SkyhookParameters`); None for the others.
    parameters : object or None
        The design's own parameters where its law family has any beyond these (the family reads its file's keys
        into them, :mod:`mjsusp.laws.family`); None for the shipped families.
    preview : PreviewSettings or None
        A state-feedback design's road preview (``[preview]``: :class:`mjsusp.design.preview.PreviewSettings`):
        feedforward on the road ahead; None for none.
    """

    name: str
    approach: str
    weights: WeightSet | None = None
    design_cargo: float = DEFAULT_DESIGN_CARGO
    variant: str = "physical"
    force_limit: float | None = DEFAULT_FORCE_LIMIT
    power_limits: tuple[float, float] | None = DEFAULT_POWER_LIMITS
    plant: str = DEFAULT_PLANT
    integral: tuple[float, float] | None = None
    schedule: tuple[float, ...] | None = None
    skyhook: Any = None
    parameters: Any = None
    preview: PreviewSettings | None = None

    @property
    def feedback(self) -> bool:
        """Whether the design has LQR state feedback (quarter or half): gains, weights and a design cargo."""
        return self.approach in FEEDBACK_APPROACHES

    @property
    def gain_approach(self) -> str:
        """The approach its LQR gains are designed by: ``half`` for an MPC design, else its own."""
        return "half" if self.approach == "mpc" else self.approach

    @property
    def scheduled(self) -> bool:
        """Whether the gains are scheduled on the cargo the truck senses."""
        return self.schedule is not None

    def check_mode(self, mode: str) -> None:
        """InputError unless this design can run in ``mode``: integral action only in ``nonlinear`` mode (the
        module's docstring says why)."""
        if self.integral is not None and mode != "nonlinear":
            raise InputError(
                f"{self.name} has integral action (levelling), which only the complex model runs: use --mode "
                f"nonlinear, not {mode}"
            )

    def gain_schedule(self, vehicle: Vehicle | None = None) -> GainSchedule | None:
        """The design's gains on its cargo grid (None unless scheduled)."""
        if self.schedule is None or not self.feedback:
            return None
        return _cached_schedule(
            self.gain_approach,
            self.weights,
            self.variant,
            vehicle or Vehicle(),
            self.plant,
            self.integral,
            self.schedule,
        )

    def law_gains(self, truck: LoadedTruck, known_cargo: float | None = None) -> tuple[np.ndarray, np.ndarray]:
        """G (2 × 8, on the half-car state of ``truck``) and G_i (2 × 2) of u = −G·x − G_i·ξ as the law applies them.

        A scheduled design takes its schedule at ``known_cargo``, the cargo the truck knows it carries (kg; by
        default the cargo it does carry); quarter-car gains read the mounts of ``truck`` as it is. Otherwise
        :meth:`feedback_gain` and :meth:`integral_gain`, whatever ``known_cargo``.
        """
        schedule = self.gain_schedule(truck.vehicle)
        if schedule is None:
            return self.feedback_gain(truck), self.integral_gain(truck.vehicle)
        front, rear, integral = schedule.rows(truck.cargo_mass if known_cargo is None else float(known_cargo))
        if self.gain_approach == "half":
            return np.vstack([front, rear]), integral
        return quarter_pair_on_half_car_state(front, rear, truck), integral

    def gains(self, vehicle: Vehicle | None = None) -> Gains | None:
        """The design's LQR gains at its design cargo (None for passive and skyhook, which have none)."""
        if not self.feedback:
            return None
        return _cached_gains(
            self.gain_approach,
            self.weights,
            self.design_cargo,
            self.variant,
            vehicle or Vehicle(),
            self.plant,
            self.integral,
        )

    def feedback_gain(self, truck: LoadedTruck) -> np.ndarray:
        """The 2×8 gain on the half-car state of ``truck``, the truck it is applied to (zeros for passive and skyhook).

        With integral action this is G of u = −G·x − G_i·ξ; :meth:`integral_gain` is G_i. A scheduled design gives
        its schedule at the cargo ``truck`` carries (:meth:`law_gains` at another cargo).
        """
        if self.scheduled:
            return self.law_gains(truck)[0]
        gains = self.gains(truck.vehicle)
        if gains is None:
            return np.zeros((2, 8))
        return gains.on_half_car_state(truck)

    def integral_gain(self, vehicle: Vehicle | None = None) -> np.ndarray:
        """G_i (2 × 2) on the integrated front and rear deflections, u = −G·x − G_i·ξ (zeros without integral
        action, and for passive; a scheduled design's at its ``design_cargo``: :meth:`law_gains` at others)."""
        schedule = self.gain_schedule(vehicle)
        if schedule is not None:
            return schedule.rows(self.design_cargo)[2]
        gains = self.gains(vehicle)
        return np.zeros((2, 2)) if gains is None else gains.integral_gain()

    def preview_register(self, truck: LoadedTruck, known_cargo: float | None = None) -> PreviewRegister | None:
        """The design's preview on ``truck``: its points and the feedforward on their heights
        (:func:`mjsusp.design.preview.preview_register`), from the LQR solution the gains come from (a scheduled
        design's at ``known_cargo``, by default the cargo ``truck`` carries; else at ``design_cargo``); None
        without ``[preview]``."""
        if self.preview is None or not self.feedback:
            return None
        if self.scheduled:
            cargo = truck.cargo_mass if known_cargo is None else float(known_cargo)
        else:
            cargo = self.design_cargo
        return _cached_register(
            self.gain_approach,
            self.weights,
            cargo,
            self.variant,
            truck.vehicle,
            self.plant,
            self.integral,
            self.preview,
        )


@lru_cache(maxsize=256)
def _cached_gains(
    approach: str,
    weights: WeightSet,
    cargo: float,
    variant: str,
    vehicle: Vehicle,
    plant: str = DEFAULT_PLANT,
    integral: tuple[float, float] | None = None,
) -> Gains:
    """The gains from the disk cache (:mod:`mjsusp.design.gain_cache`: python-control is loaded only for gains not
    designed before), kept in memory too."""
    return cached_design_gains(approach, weights, cargo, variant, vehicle, plant=plant, integral=integral)


@lru_cache(maxsize=64)
def _cached_register(
    approach: str,
    weights: WeightSet,
    cargo: float,
    variant: str,
    vehicle: Vehicle,
    plant: str,
    integral: tuple[float, float] | None,
    preview: PreviewSettings,
) -> PreviewRegister:
    designs = solved_designs(approach, weights, cargo, variant, vehicle, plant, integral)
    return preview_register(designs, approach, preview, vehicle.wheelbase)


@lru_cache(maxsize=64)
def solved_designs(
    approach: str,
    weights: WeightSet,
    cargo: float,
    variant: str,
    vehicle: Vehicle | None,
    plant: str,
    integral: tuple[float, float] | None,
) -> tuple:
    """The LQR solutions (:class:`mjsusp.design.lqr.LqrDesign`: P, Q, N, R, the model) that a design's gains come
    from, designed by python-control: what a preview register and an MPC plan are made from (the disk cache keeps
    the gains alone), kept in memory so that a design with both designs them once."""
    return design_gains(approach, weights, cargo, variant, vehicle, plant=plant, integral=integral).designs


@lru_cache(maxsize=64)
def _cached_schedule(
    approach: str,
    weights: WeightSet,
    variant: str,
    vehicle: Vehicle,
    plant: str,
    integral: tuple[float, float] | None,
    cargos: tuple[float, ...],
) -> GainSchedule:
    """The schedule, each cargo's gains from the disk cache as :func:`_cached_gains` takes them."""
    return cached_schedule(approach, weights, variant, vehicle, plant=plant, integral=integral, cargos=cargos)


def number(data: dict, key: str, source: str, default: float) -> float:
    """``data[key]`` (or ``default``) as a positive finite number; an InputError naming ``source`` and the key."""
    value = data.get(key, default)
    if not is_finite_number(value) or value <= 0:
        raise InputError(f"{source}: {key} must be a positive number, got {value!r}")
    return float(value)


def _limit_table(data: dict, section: str, source: str) -> dict:
    table = data.get(section, {})
    if not isinstance(table, dict):
        raise InputError(f"{source}: {section} must be a table [{section}]")
    allowed = {"force_limit": {"enabled", "max"}, "power_limit": {"enabled", "front", "rear"}}[section]
    for key in table:
        if key not in allowed:
            raise InputError(f"{source}: unknown key {section}.{key}")
    if not isinstance(table.get("enabled", True), bool):
        raise InputError(f"{source}: {section}.enabled must be true or false")
    return table


def _check_weights(raw: dict, source: str) -> None:
    """InputError naming the key and value of a weight that is not a number in 0..MAX_WEIGHT."""
    for key in ("accelerations", "states"):
        values = raw.get(key, [])
        if not isinstance(values, list):
            raise InputError(f"{source}: weights.{key} must be a list of numbers, got {values!r}")
        for index, value in enumerate(values):
            check_entry(value, f"{source}: weights.{key}[{index}]", MAX_WEIGHT)


def check_entry(value: Any, where: str, bound: float, unit: str = "") -> None:
    """InputError naming ``where`` unless ``value`` is a finite number in 0..``bound`` (``unit``: for the message)."""
    if not is_finite_number(value):
        raise InputError(f"{where} must be a finite number{' of ' + unit if unit else ''}, got {value!r}")
    if not 0 <= value <= bound:
        raise InputError(f"{where} = {shown(value)} is outside 0..{bound:g}{' ' + unit if unit else ''}")


def _schedule(data: dict[str, Any], approach: str, source: str) -> tuple[float, ...] | None:
    """``schedule`` and ``schedule_cargos``: the cargo grid of a scheduled design, or None."""
    flag = data.get("schedule", False)
    if not isinstance(flag, bool):
        raise InputError(f"{source}: schedule must be true or false, got {flag!r}")
    cargos = data.get("schedule_cargos")
    if cargos is not None and not flag:
        raise InputError(f"{source}: schedule_cargos needs schedule = true")
    if not flag:
        return None
    if approach == "passive":
        raise InputError(f"{source}: schedule needs an active design (approach quarter or half)")
    if cargos is None:
        return SCHEDULE_CARGOS
    if not isinstance(cargos, list) or len(cargos) < 2:
        raise InputError(f"{source}: schedule_cargos must be a list of at least two cargo masses (kg), got {cargos!r}")
    for value in cargos:
        if not is_finite_number(value) or value < 0:
            raise InputError(f"{source}: schedule_cargos must be cargo masses ≥ 0 kg, got {value!r}")
    if any(b <= a for a, b in zip(cargos, cargos[1:])):
        raise InputError(f"{source}: schedule_cargos must increase, got {cargos!r}")
    return tuple(float(c) for c in cargos)


def _integral_weight(value: Any, name: str) -> float:
    if not is_finite_number(value):
        raise InputError(f"{name} must be a finite number, got {value!r}")
    if not 0 < value <= MAX_WEIGHT:
        raise InputError(f"{name} = {shown(value)} is outside (0, {MAX_WEIGHT:g}] (an integrator needs a weight > 0)")
    return float(value)


def _table_integral(raw: dict, source: str) -> tuple[float, float] | None:
    """``[weights] integral_f, integral_r`` (both or neither), or None."""
    given = [key for key in ("integral_f", "integral_r") if key in raw]
    if not given:
        return None
    if len(given) == 1:
        raise InputError(f"{source}: weights.{given[0]} needs its pair (give integral_f and integral_r)")
    return (
        _integral_weight(raw["integral_f"], f"{source}: weights.integral_f"),
        _integral_weight(raw["integral_r"], f"{source}: weights.integral_r"),
    )


def _integral(
    value: Any, table: tuple[float, float] | None, weights: WeightSet | None, approach: str, source: str
) -> tuple[float, float] | None:
    """The integral weights a design file asks for: the top-level ``integral`` key and ``[weights]``'s pair."""
    if value is None:
        return table
    if approach == "passive":
        raise InputError(f"{source}: integral needs an active design (approach quarter or half)")
    if isinstance(value, bool):
        if not value:
            if table is not None:
                raise InputError(f"{source}: integral = false, yet weights.integral_f and integral_r are given")
            return None
        if table is not None:
            return table
        defaults = default_integral_weights(weights)
        if min(defaults) <= 0:
            raise InputError(
                f"{source}: integral = true takes the deflections' state weights, and one is 0; give "
                "weights.integral_f and integral_r"
            )
        return defaults
    if isinstance(value, list) and len(value) == 2:
        if table is not None:
            raise InputError(f"{source}: integral weights given twice (integral and weights.integral_f/_r)")
        return (
            _integral_weight(value[0], f"{source}: integral[0]"),
            _integral_weight(value[1], f"{source}: integral[1]"),
        )
    raise InputError(f"{source}: integral must be true, false or [front, rear] weights, got {value!r}")


def feedback_design(data: dict[str, Any], name: str, source: str) -> ControllerDesign:
    """A passive or state-feedback design (``approach`` passive, quarter or half) from its file's contents, checked
    (an InputError naming any bad key or value)."""
    approach = data["approach"]
    for key, value in data.items():  # another family's keys: its own table, named after its approach
        if key not in (*FEEDBACK_FILE_KEYS, "approach", "description"):
            if isinstance(value, dict):
                raise InputError(f'{source}: a [{key}] table needs approach = "{key}", got {approach!r}')
            raise InputError(f"{source}: {key} does not apply to a {approach} design")
    variant = data.get("variant", "physical")
    if variant not in VARIANTS:
        raise InputError(f"{source}: variant must be one of {', '.join(VARIANTS)}, got {variant!r}")
    plant = data.get("plant", DEFAULT_PLANT)
    if plant not in PLANTS:
        raise InputError(f"{source}: plant must be one of {', '.join(PLANTS)}, got {plant!r}")
    if plant == "driving" and variant != "physical":
        raise InputError(f"{source}: plant driving needs variant physical, got {variant!r}")
    weights = None
    table_integral = None
    if approach != "passive":
        raw = data.get("weights")
        if isinstance(raw, str):
            weights = weight_set(approach, raw)
        elif isinstance(raw, dict):
            extra = set(raw) - {"accelerations", "states", "integral_f", "integral_r"}
            if extra:
                raise InputError(f"{source}: unknown key weights.{sorted(extra)[0]}")
            _check_weights(raw, source)
            try:
                weights = WeightSet(name, approach, tuple(raw.get("accelerations", ())), tuple(raw.get("states", ())))
            except ValueError as error:
                raise InputError(f"{source}: {error}") from None
            table_integral = _table_integral(raw, source)
        else:
            raise InputError(f"{source}: weights must be a weight-set name or a [weights] table")
    integral = _integral(data.get("integral"), table_integral, weights, approach, source)
    schedule = _schedule(data, approach, source)
    force = _limit_table(data, "force_limit", source)
    power = _limit_table(data, "power_limit", source)
    force_limit = number(force, "max", f"{source}: force_limit", DEFAULT_FORCE_LIMIT)
    power_limits = (
        number(power, "front", f"{source}: power_limit", DEFAULT_POWER_LIMITS[0]),
        number(power, "rear", f"{source}: power_limit", DEFAULT_POWER_LIMITS[1]),
    )
    cargo = data.get("design_cargo", DEFAULT_DESIGN_CARGO)
    if not is_finite_number(cargo) or cargo < 0:
        raise InputError(f"{source}: design_cargo must be a cargo mass ≥ 0 kg, got {cargo!r}")
    preview = _preview(data.get("preview"), approach, source)
    return ControllerDesign(
        name=name,
        approach=approach,
        weights=weights,
        design_cargo=float(cargo),
        variant=variant,
        force_limit=force_limit if force.get("enabled", True) else None,
        power_limits=power_limits if power.get("enabled", True) else None,
        plant=plant,
        integral=integral,
        schedule=schedule,
        preview=preview,
    )


def _preview(table: Any, approach: str, source: str) -> PreviewSettings | None:
    """``[preview]``: distance, sample, noise, speed (:class:`mjsusp.design.preview.PreviewSettings`), or None."""
    if table is None:
        return None
    if not isinstance(table, dict):
        raise InputError(f"{source}: preview must be a table [preview]")
    if approach not in FEEDBACK_APPROACHES:
        raise InputError(f"{source}: [preview] needs a state-feedback design (approach quarter or half)")
    extra = sorted(set(table) - {"distance", "sample", "noise", "speed"})
    if extra:
        raise InputError(f"{source}: unknown key preview.{extra[0]}")
    try:
        return PreviewSettings(**table)
    except InputError as error:
        raise InputError(f"{source}: {error}") from None
