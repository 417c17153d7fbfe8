"""Canonical form of numeric variations: a sorted tuple of disjoint, non-touching spans.

Every numeric variation (fixed, intervals, finite sets, unions, intersections, negations) is a
finite union of intervals of the real line, so set operations on that form are exact and
cheap. Each kind computes its own spans (`Variation.spans`); `interval_set` caches them, since
variations are immutable and the planner asks for the same few thousands of times.
"""

from __future__ import annotations

from dataclasses import dataclass
from decimal import Decimal
from functools import cached_property, lru_cache
from typing import Any

from kgoal.model.errors import VariationError
from kgoal.variations.bounds import Bound, admitted, bounds_of


@dataclass(frozen=True, order=True)
class Span:
    """One non-empty interval; `None` bounds are infinite (and then never closed)."""

    lower: Decimal | None
    upper: Decimal | None
    lower_closed: bool
    upper_closed: bool

    @cached_property
    def bounds(self) -> tuple[Bound, ...]:
        return bounds_of(self.lower, self.upper, self.lower_closed, self.upper_closed)

    def contains(self, x: Decimal) -> bool:
        return admitted(x, self.bounds)


def _nonempty(lo, hi, lo_c, hi_c) -> bool:
    if lo is None or hi is None:
        return True
    return lo < hi or (lo == hi and lo_c and hi_c)


def _lower_key(s: Span):
    # Sort by lower bound; -inf first, and a closed bound before an open one at the same value.
    return (0, Decimal(0), 0) if s.lower is None else (1, s.lower, 0 if s.lower_closed else 1)


@dataclass(frozen=True)
class IntervalSet:
    """A finite union of disjoint spans, sorted, with touching spans merged."""

    spans: tuple[Span, ...] = ()

    @staticmethod
    def of(spans) -> IntervalSet:
        spans = sorted((s for s in spans if _nonempty(*_fields(s))), key=_lower_key)
        merged: list[Span] = []
        for s in spans:
            if merged and _touches(merged[-1], s):
                merged[-1] = _merge(merged[-1], s)
            else:
                merged.append(s)
        return IntervalSet(tuple(merged))

    @property
    def is_empty(self) -> bool:
        return not self.spans

    @property
    def is_everything(self) -> bool:
        return len(self.spans) == 1 and self.spans[0].lower is None and self.spans[0].upper is None

    def contains(self, x: Decimal) -> bool:
        return any(s.contains(x) for s in self.spans)

    def union(self, other: IntervalSet) -> IntervalSet:
        return IntervalSet.of(self.spans + other.spans)

    def complement(self) -> IntervalSet:
        gaps: list[Span] = []
        start, start_closed = None, False  # the gap being built starts here (None: -infinity)
        for s in self.spans:
            if s.lower is not None:
                gaps.append(Span(start, s.lower, start_closed, not s.lower_closed))
            if s.upper is None:
                return IntervalSet.of(gaps)
            start, start_closed = s.upper, not s.upper_closed
        gaps.append(Span(start, None, start_closed, False))
        return IntervalSet.of(gaps)

    def intersection(self, other: IntervalSet) -> IntervalSet:
        return self.complement().union(other.complement()).complement()

    def nearest(self, x: Decimal) -> Decimal | None:
        """Signed distance from x to the closest member (to the closure for open bounds)."""
        if self.contains(x):
            return Decimal(0)
        best: Decimal | None = None
        for s in self.spans:
            for bound in (s.lower, s.upper):
                if bound is not None:
                    d = bound - x
                    if best is None or abs(d) < abs(best):
                        best = d
        return best


EVERYTHING = IntervalSet((Span(None, None, False, False),))
NOTHING = IntervalSet(())


def _fields(s: Span):
    return s.lower, s.upper, s.lower_closed, s.upper_closed


def _touches(a: Span, b: Span) -> bool:
    """b starts no later than a ends, with no gap (a sorted before b)."""
    if a.upper is None or b.lower is None:
        return True
    if b.lower < a.upper:
        return True
    return b.lower == a.upper and (a.upper_closed or b.lower_closed)


def _merge(a: Span, b: Span) -> Span:
    if a.upper is None:
        return a
    if b.upper is None:
        return Span(a.lower, None, a.lower_closed, False)
    if b.upper > a.upper:
        return Span(a.lower, b.upper, a.lower_closed, b.upper_closed)
    if b.upper == a.upper:
        return Span(a.lower, a.upper, a.lower_closed, a.upper_closed or b.upper_closed)
    return a


@lru_cache(maxsize=8192)
def interval_set(variation: Any) -> IntervalSet:
    """The canonical form of a numeric variation (a `Variation`, which imports this module);
    VariationError for non-numeric ones."""
    return variation.spans()


@lru_cache(maxsize=8192)
def is_numeric(variation: Any) -> bool:
    try:
        interval_set(variation)
    except VariationError:
        return False
    return True


def point(value) -> Span:
    """The span of one number; VariationError for anything else."""
    if not isinstance(value, Decimal) or isinstance(value, bool):
        raise VariationError(f"{value!r} is not a number")
    return Span(value, value, True, True)
