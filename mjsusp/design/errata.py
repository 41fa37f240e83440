"""Errata of the thesis: what it prints, what is right, and which the package applies where.

The ``physical`` variant of every model is derived from the equations of motion and applies no erratum of
the thesis. The ``thesis`` variant reproduces the printed gain tables; each step it takes away from the
physics is one of the named functions below, applied by :mod:`mjsusp.design.linear` and :mod:`mjsusp.design.lqr`.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

from mjsusp.model.vehicle import LoadedTruck


@dataclass(frozen=True)
class Erratum:
    """One error of the thesis."""

    key: str
    where: str
    printed: str
    correct: str
    handling: str


ERRATA: tuple[Erratum, ...] = (
    Erratum(
        "quarter_car_a",
        "eq 5-11",
        "A row 1 = [0 1 0 0], row 3 = [0 0 0 0]",
        "row 1 = [0 1 0 -1] (d/dt of Zs - Zus), row 3 = [0 0 0 1] (d/dt of Zus - Zr)",
        "corrected in both variants: as printed, (A, B) is not stabilizable and the CARE has no solution",
    ),
    Erratum(
        "lever_arms_rounded",
        "Appendix A",
        "a and b used to 3 decimals",
        "a = l - xG, b = xG exactly",
        "thesis variant rounds a and b to 3 decimals (Tables 5.3, 5.5, 6.2, 6.4 reproduce to ±1 with it)",
    ),
    Erratum(
        "front_unsprung_heave_damping",
        "eq 6-25 and Appendix L, A(4,6)",
        "a·bsf/Muf",
        "bsf/Muf (the damper force on the front axle from the CG's heave velocity)",
        "thesis variant uses the printed a·bsf/Muf; Tables 6.2/6.4 need it",
    ),
    Erratum(
        "heave_cost_pitch_rate",
        "Appendix L (Q, N of the half-car cost)",
        "Z''cg has the theta' coefficient -(a·bsf + b·bsr)/Ms",
        "-(a·bsf - b·bsr)/Ms, as eq 6-30 and A(6,2) have it",
        "thesis variant builds its cost with the printed coefficient; Tables 6.2/6.4 need it",
    ),
    Erratum(
        "table_6_2_rear_g8",
        "Table 6.2, rear G8 at zero cargo",
        "23,390",
        "20,390 (the thesis's own model gives 20 390; neighbouring cargos fall smoothly from it)",
        "asserted as a misprint in the tests; the printed value is kept as printed in mjsusp.design.thesis_tables",
    ),
    Erratum(
        "pitch_rear_spring",
        "eq 6-25, A(2,5)",
        "a·ksr/J",
        "b·ksr/J (Appendix L has it right)",
        "not applied: Appendix L's model reproduces the tables",
    ),
    Erratum(
        "rear_unsprung_row",
        "eq 6-25 row 8; Appendix L A(8,2)",
        "row 8 lacks bsr/Mur; Appendix L divides A(8,2) by Ms",
        "A(8,2) = -b·bsr/Mur, A(8,6) = bsr/Mur",
        "not applied: the tables reproduce only with the correct row 8",
    ),
    Erratum(
        "front_tire_damping_input",
        "eq 6-27, L(4,1)",
        "-btf/Muf",
        "+btf/Muf (the tire damper pushes the wheel up when the road rises)",
        "not applied (L does not enter the gains)",
    ),
    Erratum(
        "care_misprint",
        "eqs 5-33, 6-44",
        "(A - B R^-1 N)^T P + ... with N where N^T belongs",
        "eqs 1-3/1-4",
        "python-control's lqr(A, B, Q, R, N) solves eq 1-3",
    ),
    Erratum(
        "heavily_road_holding_weights",
        "§5.6.3.1, §6.5.3.1",
        "the first and third weights are multiplied by 100",
        "Tables 5.6/6.1 multiply the unsprung-velocity weights too",
        "the weight tables are used as printed",
    ),
    Erratum(
        "coupling_band",
        "eq 2-1 against Appendix A's status column",
        "0.8·Ms·a·b < J < 1.2·Ms·a·b (±20 %)",
        "the status column uses about ±1 %",
        "default band ±20 % (the cited criterion); THESIS_COUPLING_BAND reproduces the column",
    ),
    Erratum(
        "engine_power",
        "Table 7.1 against §4.2.4",
        "460 hp",
        "310 hp in §4.2.4",
        "the actuator power limits 40 hp / 75 hp of Table 7.1 are used as printed",
    ),
    Erratum(
        "tire_liftoff_sense",
        "§4.2.3's tire code against Appendix N and the text",
        "if state <= 0 then p.e = 0 // no restoring force in compression",
        "no force in tension: a tire pushes on the road and lets go when the wheel lifts off",
        "the complex model (mjsusp.model.driving) and the limited mode clip the tire's force at 0, "
        "never its compression",
    ),
    Erratum(
        "tire_code_compliance",
        "§4.2.3's tire code against Table 1.2",
        "c = 0.0001 (kt = 10 MN/m)",
        "kt = 1.68 MN/m front, 3.36 MN/m rear (Table 1.2)",
        "Table 1.2's stiffnesses are used",
    ),
)


def erratum(key: str) -> Erratum:
    """The erratum named ``key``."""
    for item in ERRATA:
        if item.key == key:
            return item
    raise KeyError(key)


def round_lever_arms(truck: LoadedTruck) -> LoadedTruck:
    """Erratum ``lever_arms_rounded``: a and b to 3 decimals, as Appendix A prints and the thesis uses them.

    Msf = Ms·b/l and Msr = Ms·a/l follow from the rounded arms.
    """
    return dataclasses.replace(truck, cg_to_front=round(truck.cg_to_front, 3), cg_to_rear=round(truck.cg_to_rear, 3))


def front_unsprung_heave_damping(a_matrix: np.ndarray, truck: LoadedTruck) -> np.ndarray:
    """Erratum ``front_unsprung_heave_damping``: A(4,6) = a·bsf/Muf instead of bsf/Muf (half-car)."""
    a_matrix = a_matrix.copy()
    a_matrix[3, 5] = truck.cg_to_front * truck.front.suspension_damping / truck.front.unsprung_mass
    return a_matrix


def heave_cost_pitch_rate(heave_row: np.ndarray, truck: LoadedTruck) -> np.ndarray:
    """Erratum ``heave_cost_pitch_rate``: the θ̇ coefficient of Z̈cg in the cost, −(a·bsf + b·bsr)/Ms."""
    heave_row = heave_row.copy()
    a, b = truck.cg_to_front, truck.cg_to_rear
    heave_row[1] = -(a * truck.front.suspension_damping + b * truck.rear.suspension_damping) / truck.sprung_mass
    return heave_row
