"""The variation algebra (paper II-B): subsets of a ValueDomain as small immutable objects.

A variation is a set of values. Numbers are `Decimal` and compared exactly, so 0.1 + 0.2 is 0.3
and a bound written 0.28 means 0.28. Structure is kept as written (a union of two intervals
stays a union of two intervals) so that a goal file round-trips exactly; `intervals.normalize`
gives the canonical form (disjoint, merged intervals) that membership proofs, distances and
planning use.

Each family of kinds is one module (extremes, ranges, sets, logic, concepts, zones, instances);
this module lists the built-in kinds in `KINDS`, the registry the SHACL reader dispatches
through, and gathers their names in one place to import them from. A new kind is one module
and one entry below, or `KINDS.register(Kind)` from outside the package.
"""

from __future__ import annotations

from decimal import Decimal

from rdflib import URIRef

from kgoal.variations.base import KindRegistry, ShaclForm, Variation
from kgoal.variations.concepts import ConceptVariation
from kgoal.variations.entities import EntityShape
from kgoal.variations.extremes import Empty, Fixed, WholeDomain
from kgoal.variations.instances import (
    CollectionTypeA,
    EnvironmentVariation,
    Goal,
    InstanceVariation,
    PropertyVariation,
)
from kgoal.variations.logic import Intersection, Negation, Union
from kgoal.variations.qualified import QualifiedCount
from kgoal.variations.ranges import Interval, at_least, at_most, closed, open_interval
from kgoal.variations.relations import MatchedReference, NextTo
from kgoal.variations.sets import FiniteSet
from kgoal.variations.values import AXES, as_decimal, location_parts, same_value
from kgoal.variations.zones import BallZone, BoxZone

Scalar = Decimal | bool | URIRef | str

# In reading order: a shape node's parts are intersected in this order.
KINDS = KindRegistry((
    Empty, WholeDomain, Fixed, Interval, FiniteSet, ConceptVariation, EntityShape, Intersection, Union,
    Negation, BoxZone, BallZone, MatchedReference, NextTo, QualifiedCount, InstanceVariation,
    CollectionTypeA,
    EnvironmentVariation,
))


__all__ = [
    "AXES", "KINDS", "BallZone", "BoxZone", "CollectionTypeA", "ConceptVariation", "Empty",
    "EntityShape",
    "EnvironmentVariation", "FiniteSet", "Fixed", "Goal", "InstanceVariation", "Intersection",
    "Interval", "KindRegistry", "MatchedReference", "Negation", "NextTo", "PropertyVariation",
    "QualifiedCount",
    "Scalar", "ShaclForm", "Union",
    "Variation", "WholeDomain", "as_decimal", "at_least", "at_most", "closed",
    "location_parts", "open_interval", "same_value",
]
