"""What each cell of the paper's experiment (kgoal.planning.experiment) is expected to give.

Per cell: the joint planner's (status, plan length) and the paper procedure's (status, plan
length, verified). The paper's procedure fails verification only where two variations' plans,
made independently, interfere.
"""

from __future__ import annotations

from dataclasses import dataclass

from kgoal.planning.experiment import Cell, lower_table, upper_table

PLANNED_1 = (("planned", 1), ("planned", 1, True))
PLANNED_2 = (("planned", 2), ("planned", 2, True))
PLANNED_3 = (("planned", 3), ("planned", 3, True))
UNREACHABLE = (("unreachable", 0), ("unreachable", 0, False))

EXPECTED = {
    "C1.1 C2.1 C3.1": PLANNED_1, "C1.1 C2.1 C3.2": UNREACHABLE,
    "C1.1 C2.2 C3.1": PLANNED_2, "C1.1 C2.2 C3.2": UNREACHABLE,
    "C1.1 C2.3 C3.1": PLANNED_3, "C1.1 C2.3 C3.2": UNREACHABLE,
    "C1.1 C2.4 C3.2": UNREACHABLE,
    "C1.2 C2.1 C3.1": PLANNED_1, "C1.2 C2.1 C3.2": UNREACHABLE,
    "C1.2 C2.2 C3.1": PLANNED_1, "C1.2 C2.2 C3.2": UNREACHABLE,
    "C1.2 C2.3 C3.1": PLANNED_3, "C1.2 C2.3 C3.2": UNREACHABLE,
    "C1.2 C2.4 C3.2": UNREACHABLE,
    "C1.3 C2.1 C3.1": PLANNED_1, "C1.3 C2.1 C3.2": UNREACHABLE,
    "C1.3 C2.2 C3.1": PLANNED_1, "C1.3 C2.2 C3.2": UNREACHABLE,
    "C1.3 C2.3 C3.1": PLANNED_3, "C1.3 C2.3 C3.2": UNREACHABLE,
    "C1.3 C2.4 C3.2": UNREACHABLE,
    "open interval": PLANNED_1,
    "half-open at the volume": PLANNED_3,
    "two variations, shared source": (("planned", 2), ("planned", 2, False)),
    "two variations, one pour serves both": (("planned", 1), ("planned", 2, True)),
}


@dataclass(frozen=True)
class ExpectedCell(Cell):
    """A cell of the experiment with the outcome each strategy is expected to give."""

    joint: tuple[str, int]
    paper: tuple[str, int, bool]


def expected_cells() -> list[ExpectedCell]:
    """Every cell of both tables, in their order, each with its expectation."""
    cells = upper_table() + lower_table()
    names = {c.name for c in cells}
    if names != set(EXPECTED):
        raise ValueError(f"cells without an expectation: {sorted(names - set(EXPECTED))}; "
                         f"expectations without a cell: {sorted(set(EXPECTED) - names)}")
    return [ExpectedCell(c.name, c.environment, c.variations, *EXPECTED[c.name]) for c in cells]
