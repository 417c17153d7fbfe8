"""Canonical form of numeric variations: a sorted tuple of disjoint, non-touching spans.

Every numeric variation (fixed, intervals, finite sets, unions, intersections, negations) is a
finite union of intervals of the real line, so set operations on that form are exact and
cheap. This is what `normalize`, the signed distance to the nearest member and the planner's
"how much to pour" use; membership of the written form and of the canonical form agree (a
Hypothesis test checks it).
"""

from __future__ import annotations

from dataclasses import dataclass
from decimal import Decimal
from functools import lru_cache

from kgoal.model.errors import VariationError
from kgoal.variations.algebra import (
    Empty,
    FiniteSet,
    Fixed,
    Intersection,
    Interval,
    Negation,
    Union,
    Variation,
    WholeDomain,
)


@dataclass(frozen=True, order=True)
class Span:
    """One non-empty interval; `None` bounds are infinite (and then never closed)."""

    lower: Decimal | None
    upper: Decimal | None
    lower_closed: bool
    upper_closed: bool

    def contains(self, x: Decimal) -> bool:
        if self.lower is not None and (x < self.lower or (x == self.lower and not self.lower_closed)):
            return False
        if self.upper is not None and (x > self.upper or (x == self.upper and not self.upper_closed)):
            return False
        return True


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
def interval_set(variation: Variation) -> IntervalSet:
    """The canonical form of a numeric variation; VariationError for non-numeric ones.

    Cached: variations are immutable, and the planner asks for the same few thousands of times."""
    if isinstance(variation, Empty):
        return NOTHING
    if isinstance(variation, WholeDomain):
        return EVERYTHING
    if isinstance(variation, Fixed):
        return IntervalSet.of([_point(variation.value)])
    if isinstance(variation, Interval):
        return IntervalSet.of(
            [Span(variation.lower, variation.upper, variation.lower_closed, variation.upper_closed)]
        )
    if isinstance(variation, FiniteSet):
        return IntervalSet.of([_point(v) for v in variation.values])
    if isinstance(variation, Union):
        result = NOTHING
        for part in variation.parts:
            result = result.union(interval_set(part))
        return result
    if isinstance(variation, Intersection):
        result = EVERYTHING
        for part in variation.parts:
            result = result.intersection(interval_set(part))
        return result
    if isinstance(variation, Negation):
        return interval_set(variation.part).complement()
    raise VariationError(f"{type(variation).__name__} is not a numeric variation")


def _point(value) -> Span:
    if not isinstance(value, Decimal) or isinstance(value, bool):
        raise VariationError(f"{value!r} is not a number")
    return Span(value, value, True, True)


@lru_cache(maxsize=8192)
def is_numeric(variation: Variation) -> bool:
    try:
        interval_set(variation)
    except VariationError:
        return False
    return True


def from_interval_set(canonical: IntervalSet) -> Variation:
    """The simplest variation with exactly these members."""
    if canonical.is_empty:
        return Empty()
    if canonical.is_everything:
        return WholeDomain()
    parts = [_span_variation(s) for s in canonical.spans]
    return parts[0] if len(parts) == 1 else Union(parts)


def _span_variation(s: Span) -> Variation:
    if s.lower is not None and s.lower == s.upper:
        return Fixed(s.lower)
    return Interval(s.lower, s.upper, s.lower_closed, s.upper_closed)


def normalize(variation: Variation) -> Variation:
    """Canonical form: overlapping parts of a union merge, disjoint intersections are empty,
    a negated interval becomes a union of the two sides."""
    return from_interval_set(interval_set(variation))


def signed_distance(value: Decimal, variation: Variation) -> Decimal | None:
    """How far `value` must move (+ up, - down) to reach the variation; None if unreachable."""
    return interval_set(variation).nearest(value)
