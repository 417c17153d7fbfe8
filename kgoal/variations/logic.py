"""Union, intersection and negation of variations (SHACL `sh:or`, `sh:and`/`sh:node`, `sh:not`)."""

from __future__ import annotations

from abc import abstractmethod
from collections.abc import Iterable
from dataclasses import dataclass
from typing import ClassVar

from rdflib import URIRef
from rdflib.namespace import SH

from kgoal.model.terms import KG
from kgoal.variations.base import ShaclForm, ShapeSink, ShapeSource, Variation
from kgoal.variations.comparison import Comparison, Why
from kgoal.variations.spans import EVERYTHING, NOTHING, IntervalSet, interval_set, is_numeric
from kgoal.variations.values import show


def _read_list(key: URIRef, build):
    def read(reader: ShapeSource, node) -> list[Variation]:
        return [build([reader.variation(m) for m in reader.items(head, key)])
                for head in reader.graph.objects(node, key)]
    return read


def _read_nested(reader: ShapeSource, node) -> list[Variation]:
    return [reader.variation(inner) for inner in reader.graph.objects(node, SH.node)]


class _Combination(Variation):
    """What union and intersection share: their parts, written as one SHACL list."""

    parts: tuple[Variation, ...]
    compound = True
    symbol: ClassVar[str]
    nothing_to_combine: ClassVar[str]  # the description of no parts at all
    no_parts: ClassVar[IntervalSet]  # the members of no parts at all
    parameter: ClassVar[URIRef]
    component: ClassVar[URIRef]

    def __init__(self, parts: Iterable[Variation]):
        object.__setattr__(self, "parts", tuple(parts))

    @abstractmethod
    def combine(self, a: IntervalSet, b: IntervalSet) -> IntervalSet:
        """The canonical form of two parts together."""

    def spans(self) -> IntervalSet:
        result = self.no_parts
        for part in self.parts:
            result = self.combine(result, interval_set(part))
        return result

    def describe(self) -> str:
        return f" {self.symbol} ".join(p.grouped() for p in self.parts) if self.parts \
            else self.nothing_to_combine

    @property
    def entity_valued(self) -> bool:  # type: ignore[override]
        return any(p.entity_valued for p in self.parts)

    @property
    def node_level(self) -> bool:  # type: ignore[override]
        return any(p.node_level for p in self.parts)

    def components(self, value, knowledge) -> tuple[URIRef, ...]:
        return (self.component,)

    def write_shacl(self, sink: ShapeSink, node) -> None:
        sink.add(node, self.parameter, sink.list(sink.variation(p) for p in self.parts))


@dataclass(frozen=True, init=False)
class Union(_Combination):
    """kg:UnionVariation — a member of any part (SHACL `sh:or`)."""

    parts: tuple[Variation, ...]
    kind = KG.UnionVariation
    symbol, nothing_to_combine, no_parts = "∪", "∅ (empty union)", NOTHING
    parameter, component = SH["or"], SH.OrConstraintComponent

    def contains(self, value, knowledge=None) -> bool:
        return any(part.contains(value, knowledge) for part in self.parts)

    def combine(self, a: IntervalSet, b: IntervalSet) -> IntervalSet:
        return a.union(b)

    def why(self, value, holds, knowledge) -> Why:
        reasons = tuple(p.explain(value, knowledge) for p in self.parts)
        return Why(reasons, "" if holds else "in none of the alternatives")


@dataclass(frozen=True, init=False)
class Intersection(_Combination):
    """kg:IntersectionVariation — a member of every part (SHACL `sh:and`; a nested `sh:node`
    shape is read as one more part)."""

    parts: tuple[Variation, ...]
    kind = KG.IntersectionVariation
    symbol, nothing_to_combine, no_parts = "∩", "anything", EVERYTHING
    parameter, component = SH["and"], SH.AndConstraintComponent

    def contains(self, value, knowledge=None) -> bool:
        return all(part.contains(value, knowledge) for part in self.parts)

    def combine(self, a: IntervalSet, b: IntervalSet) -> IntervalSet:
        return a.intersection(b)

    def why(self, value, holds, knowledge) -> Why:
        return Why(tuple(p.explain(value, knowledge) for p in self.parts))


@dataclass(frozen=True)
class Negation(Variation):
    """kg:NegationVariation — everything but the part (SHACL `sh:not`); beyond the paper."""

    part: Variation
    kind = KG.NegationVariation
    compound = True

    def contains(self, value, knowledge=None) -> bool:
        return not self.part.contains(value, knowledge)

    @property
    def entity_valued(self) -> bool:  # type: ignore[override]
        return self.part.entity_valued

    @property
    def node_level(self) -> bool:  # type: ignore[override]
        return self.part.node_level

    def spans(self) -> IntervalSet:
        return interval_set(self.part).complement()

    def describe(self) -> str:
        if is_numeric(self.part):
            return f"ℝ ∖ {self.part.grouped()}"
        return f"anything but {self.part.grouped()}"

    def why(self, value, holds, knowledge) -> Why:
        inner = self.part.explain(value, knowledge)
        if holds:
            return Why((inner,))
        return Why((inner,), f"{show(value)} is in the excluded {_excluding_part(inner).describe()}")

    def components(self, value, knowledge) -> tuple[URIRef, ...]:
        return (SH.NotConstraintComponent,)

    def write_shacl(self, sink: ShapeSink, node) -> None:
        sink.add(node, SH["not"], sink.variation(self.part))


def _excluding_part(inner: Comparison) -> Variation:
    """The innermost alternative of a negated union that the value is in."""
    if inner.kind == "Union":
        for reason in inner.reasons:
            if reason.holds:
                return _excluding_part(reason)
    return inner.target


def _read_negation(reader: ShapeSource, node) -> list[Variation]:
    return [Negation(reader.variation(inner)) for inner in reader.graph.objects(node, SH["not"])]


Union.shacl_forms = (ShaclForm((SH["or"],), _read_list(SH["or"], Union)),)
Intersection.shacl_forms = (ShaclForm((SH.node,), _read_nested),
                            ShaclForm((SH["and"],), _read_list(SH["and"], Intersection)))
Negation.shacl_forms = (ShaclForm((SH["not"],), _read_negation),)
