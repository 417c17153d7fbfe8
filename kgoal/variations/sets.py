"""kg:FiniteSetVariation: one of finitely many values (SHACL `sh:in`)."""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass
from typing import Any

from rdflib import URIRef
from rdflib.namespace import SH

from kgoal.model.terms import KG
from kgoal.variations.base import ShaclForm, ShapeSink, ShapeSource, Variation
from kgoal.variations.comparison import Why, boolean
from kgoal.variations.extremes import IN, Empty
from kgoal.variations.spans import IntervalSet, point
from kgoal.variations.values import as_decimal, as_term, same_value, show, tagged


def _read_in(reader: ShapeSource, node) -> list[Variation]:
    members = reader.items(reader.single(node, SH["in"]), SH["in"])
    if not members and KG.FiniteSetVariation not in reader.types(node):
        return [Empty()]  # a hand-written `sh:in ()` admits nothing
    return [FiniteSet(reader.scalar(m) for m in members)]


def _sorted(values):
    return sorted(values, key=lambda v: (type(v).__name__, str(v)))


@dataclass(frozen=True, eq=False)
class FiniteSet(Variation):
    """kg:FiniteSetVariation — one of finitely many values."""

    values: frozenset
    kind = KG.FiniteSetVariation
    shacl_forms = (ShaclForm((SH["in"],), _read_in),)
    node_level = True  # on an entity's node: one of these entities (sh:in on a focus node)

    def __eq__(self, other) -> bool:
        return isinstance(other, FiniteSet) and self._members() == other._members()

    def __hash__(self) -> int:
        return hash(("FiniteSet", self._members()))

    def _members(self) -> frozenset:
        return frozenset(tagged(v) for v in self.values)

    def __init__(self, values: Iterable[Any]):
        normalised = frozenset(
            as_decimal(v) if isinstance(v, int | float) and not isinstance(v, bool) else v
            for v in values
        )
        object.__setattr__(self, "values", normalised)

    def contains(self, value, knowledge=None) -> bool:
        value = as_term(value)
        return any(same_value(member, value) for member in self.values)

    def spans(self) -> IntervalSet:
        return IntervalSet.of([point(v) for v in self.values])

    def describe(self) -> str:
        return show(self.values)

    def why(self, value, holds, knowledge) -> Why:
        return Why((boolean("In", holds, value=value, set=self.values),))

    def components(self, value, knowledge) -> tuple[URIRef, ...]:
        return (IN,)

    def write_shacl(self, sink: ShapeSink, node) -> None:
        sink.add(node, SH["in"], sink.list(sink.term(v) for v in _sorted(self.values)))
