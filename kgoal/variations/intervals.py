"""Canonical form of numeric variations: a sorted tuple of disjoint, non-touching spans.

Every numeric variation is a finite union of intervals of the real line (each kind computes its
own, `Variation.spans`), so set operations on that form are exact and cheap. This is what
`normalize`, the signed distance to the nearest member and the planner's "how much to pour"
use; membership of the written form and of the canonical form agree (a Hypothesis test checks it).
"""

from __future__ import annotations

from decimal import Decimal

from kgoal.variations.base import Variation
from kgoal.variations.extremes import Empty, Fixed, WholeDomain
from kgoal.variations.logic import Union
from kgoal.variations.ranges import Interval
from kgoal.variations.spans import EVERYTHING, NOTHING, IntervalSet, Span, interval_set, is_numeric

__all__ = ["EVERYTHING", "NOTHING", "IntervalSet", "Span", "from_interval_set", "interval_set",
           "is_numeric", "normalize", "signed_distance"]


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
