"""kg:IntervalVariation and its subclasses: numbers between two bounds (paper II-B)."""

from __future__ import annotations

from dataclasses import dataclass
from decimal import Decimal
from functools import cached_property
from typing import Any

from rdflib import URIRef

from kgoal.model.errors import VariationError
from kgoal.model.terms import KG
from kgoal.variations.base import ShaclForm, ShapeSink, ShapeSource, Variation
from kgoal.variations.bounds import BOUND_PARAMETERS, Bound, admitted, bounds_of
from kgoal.variations.comparison import Why, boolean
from kgoal.variations.extremes import Fixed
from kgoal.variations.spans import IntervalSet, Span
from kgoal.variations.values import as_decimal, is_number, show


def _read_bounds(reader: ShapeSource, node) -> list[Variation]:
    min_in, min_ex, max_in, max_ex = (reader.number(node, k) for k in BOUND_PARAMETERS)
    if min_in is not None and min_ex is not None:
        reader.fail("a shape has both sh:minInclusive and sh:minExclusive; give one lower bound")
    if max_in is not None and max_ex is not None:
        reader.fail("a shape has both sh:maxInclusive and sh:maxExclusive; give one upper bound")
    if min_in is not None and min_in == max_in \
            and KG.ClosedIntervalVariation not in reader.types(node):
        return [Fixed(min_in)]
    lower = min_in if min_in is not None else min_ex
    upper = max_in if max_in is not None else max_ex
    return [Interval(lower, upper, min_in is not None, max_in is not None)]


@dataclass(frozen=True)
class Interval(Variation):
    """kg:IntervalVariation — numbers between two bounds; `None` is an unbounded side.

    The subclass term in `kind` says which of closed, open, half-open or unbounded it is. An
    interval whose lower bound exceeds its upper bound is legal and empty.
    """

    lower: Decimal | None
    upper: Decimal | None
    lower_closed: bool = True
    upper_closed: bool = True
    shacl_forms = (ShaclForm(BOUND_PARAMETERS, _read_bounds),)

    def __post_init__(self):
        if self.lower is None and self.upper is None:
            raise VariationError(
                "an interval unbounded on both sides is the whole domain; use WholeDomain"
            )
        if self.lower is not None:
            object.__setattr__(self, "lower", as_decimal(self.lower, "lower bound"))
        else:
            object.__setattr__(self, "lower_closed", False)
        if self.upper is not None:
            object.__setattr__(self, "upper", as_decimal(self.upper, "upper bound"))
        else:
            object.__setattr__(self, "upper_closed", False)

    @property
    def kind(self) -> URIRef:  # type: ignore[override]
        if self.lower is None or self.upper is None:
            return KG.UnboundedIntervalVariation
        if self.lower_closed and self.upper_closed:
            return KG.ClosedIntervalVariation
        if not self.lower_closed and not self.upper_closed:
            return KG.OpenIntervalVariation
        return KG.LeftOpenIntervalVariation if not self.lower_closed else KG.RightOpenIntervalVariation

    @cached_property
    def bounds(self) -> tuple[Bound, ...]:
        return bounds_of(self.lower, self.upper, self.lower_closed, self.upper_closed)

    def contains(self, value, knowledge=None) -> bool:
        return is_number(value) and admitted(value, self.bounds)

    def spans(self) -> IntervalSet:
        return IntervalSet.of([Span(self.lower, self.upper, self.lower_closed, self.upper_closed)])

    def describe(self) -> str:
        lower = "(-∞" if self.lower is None else ("[" if self.lower_closed else "(") + str(self.lower)
        upper = "∞)" if self.upper is None else str(self.upper) + ("]" if self.upper_closed else ")")
        return f"{lower}, {upper}"

    def why(self, value, holds, knowledge) -> Why:
        if not is_number(value):
            return Why(message=f"{show(value)} is not a number")
        return Why(tuple(boolean(b.comparison, b.admits(value), **b.operands(value))
                         for b in self.bounds))

    def components(self, value, knowledge) -> tuple[URIRef, ...]:
        return tuple(b.component for b in self.bounds if not is_number(value) or not b.admits(value))

    def write_shacl(self, sink: ShapeSink, node) -> None:
        for bound in self.bounds:
            sink.add(node, bound.parameter, sink.term(bound.value))


def closed(lower: Any, upper: Any) -> Interval:
    return Interval(lower, upper, True, True)


def open_interval(lower: Any, upper: Any) -> Interval:
    return Interval(lower, upper, False, False)


def at_least(lower: Any) -> Interval:
    return Interval(lower, None, True, False)


def at_most(upper: Any) -> Interval:
    return Interval(None, upper, False, True)
