"""The kinds valid for every ValueDomain: nothing, everything, and exactly one value."""

from __future__ import annotations

from dataclasses import dataclass
from decimal import Decimal
from typing import Any

from rdflib import RDF, URIRef
from rdflib.namespace import SH

from kgoal.model.terms import KG
from kgoal.variations.base import ShaclForm, ShapeSink, ShapeSource, Variation
from kgoal.variations.bounds import bounds_of
from kgoal.variations.comparison import Why, boolean
from kgoal.variations.spans import EVERYTHING, NOTHING, IntervalSet, point
from kgoal.variations.values import as_decimal, as_term, is_number, same_value, show, tagged

IN = SH.InConstraintComponent
HAS_VALUE = SH.HasValueConstraintComponent


def _read_empty(reader: ShapeSource, node) -> list[Variation]:
    return [Empty()]


@dataclass(frozen=True)
class Empty(Variation):
    """kg:EmptyVariation — nothing is a member (a legal goal nothing satisfies); `sh:in ()`."""

    kind = KG.EmptyVariation
    shacl_forms = (ShaclForm((), _read_empty, marker=KG.EmptyVariation, claims=(SH["in"],)),)

    def contains(self, value, knowledge=None) -> bool:
        return False

    def spans(self) -> IntervalSet:
        return NOTHING

    def describe(self) -> str:
        return "∅ (nothing)"

    def why(self, value, holds, knowledge) -> Why:
        return Why(message="nothing is a member of the empty variation")

    def components(self, value, knowledge) -> tuple[URIRef, ...]:
        return (IN,)

    def write_shacl(self, sink: ShapeSink, node) -> None:
        sink.add(node, SH["in"], RDF.nil)


@dataclass(frozen=True)
class WholeDomain(Variation):
    """kg:WholeDomainVariation — every value is a member (the property is unconstrained).

    Its SHACL form constrains nothing, which is what a shape without parameters reads back as.
    """

    kind = KG.WholeDomainVariation

    def contains(self, value, knowledge=None) -> bool:
        return True

    def spans(self) -> IntervalSet:
        return EVERYTHING

    def describe(self) -> str:
        return "anything"

    def why(self, value, holds, knowledge) -> Why:
        return Why()

    def components(self, value, knowledge) -> tuple[URIRef, ...]:
        return ()  # nothing is outside it

    def write_shacl(self, sink: ShapeSink, node) -> None:
        return None


def _read_has_value(reader: ShapeSource, node) -> list[Variation]:
    return [Fixed(reader.scalar(reader.single(node, SH.hasValue)))]


@dataclass(frozen=True, eq=False)
class Fixed(Variation):
    """kg:FixedVariation — exactly one value: a number, a Boolean, an IRI or a text.

    IRIs, Booleans and texts are `sh:hasValue`; a number is min = max inclusive, which the
    interval form reads back as Fixed unless the node is typed kg:ClosedIntervalVariation.
    """

    value: Any
    kind = KG.FixedVariation
    shacl_forms = (ShaclForm((SH.hasValue,), _read_has_value),)
    relation = "="
    node_level = True  # on an entity's node: the entity itself (sh:hasValue on a focus node)

    def __eq__(self, other) -> bool:
        return isinstance(other, Fixed) and tagged(self.value) == tagged(other.value)

    def __hash__(self) -> int:
        return hash(("Fixed", tagged(self.value)))

    def __post_init__(self):
        if isinstance(self.value, int | float) and not isinstance(self.value, bool):
            object.__setattr__(self, "value", as_decimal(self.value, "fixed value"))
        elif isinstance(self.value, Decimal):
            as_decimal(self.value, "fixed value")

    @property
    def demands_a_value(self) -> bool:
        return not isinstance(self.value, Decimal)

    def contains(self, value, knowledge=None) -> bool:
        return same_value(self.value, as_term(value))

    def spans(self) -> IntervalSet:
        return IntervalSet.of([point(self.value)])

    def describe(self) -> str:
        return show(self.value)

    def why(self, value, holds, knowledge) -> Why:
        return Why((boolean("Equal", holds, target=self.value, value=value),))

    def components(self, value, knowledge) -> tuple[URIRef, ...]:
        if self.demands_a_value:
            return (HAS_VALUE,)
        bounds = bounds_of(self.value, self.value, True, True)
        return tuple(b.component for b in bounds if not is_number(value) or not b.admits(value))

    def write_shacl(self, sink: ShapeSink, node) -> None:
        if self.demands_a_value:
            sink.add(node, SH.hasValue, sink.term(self.value))
            return
        for bound in bounds_of(self.value, self.value, True, True):
            sink.add(node, bound.parameter, sink.term(bound.value))
