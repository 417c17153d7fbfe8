"""One bound of an interval, and the one place a number is checked against it.

Membership of intervals and canonical spans, the SHACL parameter and constraint component each
bound is written as, and the Boolean comparison an explanation shows all come from `Bound`.
"""

from __future__ import annotations

from dataclasses import dataclass
from decimal import Decimal
from enum import Enum
from typing import Any

from rdflib import URIRef
from rdflib.namespace import SH


class Side(Enum):
    LOWER = "min"
    UPPER = "max"


@dataclass(frozen=True, slots=True)
class Bound:
    """A lower or upper bound: its number and whether the number itself is admitted."""

    side: Side
    value: Decimal
    closed: bool

    def admits(self, x: Decimal) -> bool:
        """Whether x is on the admitted side of this bound."""
        return admitted(x, (self,))

    @property
    def parameter(self) -> URIRef:
        """The SHACL parameter that writes it: sh:minInclusive, sh:maxExclusive, ..."""
        return SH[f"{self.side.value}{'Inclusive' if self.closed else 'Exclusive'}"]

    @property
    def component(self) -> URIRef:
        """The SHACL constraint component a value outside it violates."""
        name = str(self.parameter)[len(str(SH)):]
        return SH[f"{name[0].upper()}{name[1:]}ConstraintComponent"]

    @property
    def comparison(self) -> str:
        """The Boolean comparison it is: `LessEqual` when closed, `Less` when open."""
        return "LessEqual" if self.closed else "Less"

    def operands(self, x: Any) -> dict[str, Any]:
        """The comparison's operands in reading order: lower <= value, value <= upper."""
        if self.side is Side.LOWER:
            return {"lower": self.value, "value": x}
        return {"value": x, "upper": self.value}


def bounds_of(lower: Decimal | None, upper: Decimal | None, lower_closed: bool,
              upper_closed: bool) -> tuple[Bound, ...]:
    """The finite bounds of an interval; an infinite side has none."""
    found = []
    if lower is not None:
        found.append(Bound(Side.LOWER, lower, lower_closed))
    if upper is not None:
        found.append(Bound(Side.UPPER, upper, upper_closed))
    return tuple(found)


def admitted(x: Decimal, bounds: tuple[Bound, ...]) -> bool:
    """Whether x is on the admitted side of every bound: the one place a number meets a bound.

    Written as one loop without calls, since the planner asks it millions of times."""
    for bound in bounds:
        value = bound.value
        if x == value:
            if not bound.closed:
                return False
        elif (x < value) is (bound.side is Side.LOWER):
            return False
    return True


BOUND_PARAMETERS = (SH.minInclusive, SH.minExclusive, SH.maxInclusive, SH.maxExclusive)
