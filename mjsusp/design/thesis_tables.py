"""The thesis's printed gain tables, as printed (misprints included), for side-by-side comparison.

Each table maps a cargo mass (kg) to the front and rear rows of G, in the state order of eq 5-9 (quarter
car) or eq 6-23 (half car). Known misprints are listed in ``MISPRINTS`` and in :mod:`mjsusp.design.errata`.
"""

from __future__ import annotations

from dataclasses import dataclass

CARGOS: tuple[float, ...] = (0.0, 4500.0, 9000.0, 13500.0, 18000.0)


@dataclass(frozen=True)
class PrintedTable:
    """A gain table of the thesis: ``columns[i]`` lists, for gain i, its value at each of ``CARGOS``."""

    number: str
    approach: str
    weights: str
    front: tuple[tuple[float, ...], ...]
    rear: tuple[tuple[float, ...], ...]

    def gains(self, cargo: float) -> tuple[list[float], list[float]]:
        """Printed front and rear rows of G at ``cargo`` kg."""
        column = CARGOS.index(float(cargo))
        return [row[column] for row in self.front], [row[column] for row in self.rear]


TABLES: tuple[PrintedTable, ...] = (
    PrintedTable(
        "5.3",
        "quarter",
        "ride_quality",
        front=(
            (-488253, -488008, -487764, -487519, -487276),
            (-6703, -6242, -5782, -5319, -4862),
            (1312, 1442, 1563, 1677, 1784),
            (9637, 9541, 9438, 9329, 9215),
        ),
        rear=(
            (-1577157, -1574555, -1571953, -1569353, -1566749),
            (-16436, -11528, -6620, -1717, 3191),
            (2018, 3072, 3893, 4625, 5317),
            (21110, 19817, 18330, 16774, 15182),
        ),
    ),
    PrintedTable(
        "5.5",
        "quarter",
        "road_holding",
        front=(
            (-486505, -486017, -485529, -485037, -484552),
            (-4809, -4083, -3358, -2628, -1907),
            (-34, -266, -513, -772, -1036),
            (8122, 7738, 7347, 6948, 6550),
        ),
        rear=(
            (-1574315, -1569111, -1563907, -1558706, -1553499),
            (-13355, -5621, 2120, 9860, 17617),
            (-542, -3467, -6607, -9808, -13040),
            (18486, 14160, 9721, 5252, 763),
        ),
    ),
    PrintedTable(
        "6.2",
        "half",
        "ride_quality",
        front=(
            (-487370, -485121, -483304, -481725, -480275),
            (-22800, -12356, -7823, -3913, 15),
            (1948, 2026, 2504, 2651, 2544),
            (8668, 7700, 6833, 6001, 5184),
            (2765, 2703, 2284, 1833, 1431),
            (-4193, -1231, 316, 1314, 2147),
            (15814, 21386, 23172, 23669, 23693),
            (390, 682, 858, 997, 1123),
        ),
        rear=(
            (-4139, -5923, -6770, -7237, -7580),
            (-25089, -27503, -28087, -29596, -31719),
            (-10366, -19057, -26440, -31844, -35840),
            (540, 983, 1278, 1516, 1731),
            (-1578430, -1575341, -1572002, -1568746, -1565602),
            (-23930, -20884, -15619, -9904, -4250),
            (-9081, -10329, -9961, -9301, -8585),
            (23390, 18696, 16965, 15208, 13433),
        ),
    ),
    PrintedTable(
        "6.4",
        "half",
        "heavily_road_holding",
        front=(
            (-415002, -378497, -349210, -321907, -295477),
            (27367, 61743, 92156, 122287, 152831),
            (-511009, -766806, -963725, -1140761, -1306672),
            (-53280, -82874, -108267, -132102, -155167),
            (14201, -3591, -14123, -21845, -28388),
            (21879, 29769, 37014, 44655, 52556),
            (183734, 138528, 116687, 105704, 99835),
            (10522, 17203, 21631, 25392, 28914),
        ),
        rear=(
            (-48885, -53960, -56660, -59508, -62589),
            (-52268, -72740, -90291, -107150, -123887),
            (93535, 131121, 155708, 177626, 198502),
            (17515, 27999, 35066, 41114, 46797),
            (-1506194, -1439272, -1378232, -1319097, -1260642),
            (-10417, 16923, 43839, 70750, 98142),
            (-512201, -661663, -836286, -1014479, -1192412),
            (-50454, -103315, -153858, -203802, -253588),
        ),
    ),
)

#: (table, side, gain number 1-based, cargo kg) -> the value the thesis's own model gives.
MISPRINTS: dict[tuple[str, str, int, float], float] = {("6.2", "rear", 8, 0.0): 20390.0}


def printed_table(approach: str, weights: str) -> PrintedTable | None:
    """The thesis's table for ``approach`` and ``weights``, or None where the thesis prints none."""
    for table in TABLES:
        if (table.approach, table.weights) == (approach, weights):
            return table
    return None
