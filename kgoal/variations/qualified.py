"""Qualified counts on a property (`sh:qualifiedValueShape S ; sh:qualifiedMinCount n` on a
property shape): at least n (at most m) of the values the path reaches satisfy S.

BDDL's nested `forn` and "some object stands inside it" (an inverse path to the locations that
name the entity) are written this way. Unlike the other kinds it judges the path's values
together, not one by one, so a property variation asks it `counts(values)` (`counts_values`);
it is only meaningful as the whole variation of a property shape, which the reader enforces.
"""

from __future__ import annotations

from dataclasses import dataclass

from rdflib import Literal, URIRef
from rdflib.namespace import SH

from kgoal.model.errors import VariationError
from kgoal.variations.base import META_PARAMETERS, ShaclForm, ShapeSink, ShapeSource, Variation, not_numeric
from kgoal.variations.comparison import Comparison, Why

__all__ = ["QualifiedCount"]

QUALIFIED_MIN = SH.QualifiedMinCountConstraintComponent
QUALIFIED_MAX = SH.QualifiedMaxCountConstraintComponent


@dataclass(frozen=True)
class QualifiedCount(Variation):
    """Between `least` and `most` (None: no upper bound) of a path's values are in `shape`."""

    shape: Variation
    least: int = 0
    most: int | None = None
    counts_values = True
    compound = True

    def __post_init__(self):
        if self.least < 0 or (self.most is not None and self.most < self.least):
            raise VariationError(f"a qualified count needs 0 <= least <= most (got {self.least}, "
                                 f"{self.most})")

    @property
    def entity_valued(self) -> bool:  # type: ignore[override]
        return self.shape.entity_valued

    @property
    def demands_a_value(self) -> bool:
        return self.least > 0

    def members(self, values, knowledge=None) -> list:
        return [v for v in values if self.shape.contains(v, knowledge)]

    def counts(self, values, knowledge=None) -> bool:
        found = len(self.members(values, knowledge))
        return found >= self.least and (self.most is None or found <= self.most)

    def contains(self, value, knowledge=None) -> bool:
        raise VariationError("a qualified count judges a property's values together; ask "
                             "PropertyVariation.contains")

    def spans(self):
        raise not_numeric(self)

    def bounds_text(self) -> str:
        if self.most is None:
            return f"at least {self.least}"
        if self.most == self.least:
            return f"exactly {self.least}"
        return f"at most {self.most}" if not self.least else f"{self.least} to {self.most}"

    def describe(self) -> str:
        return f"{self.bounds_text()} of them {self.shape.grouped()}"

    def why(self, value, holds, knowledge) -> Why:
        return Why(tuple(self.shape.explain(v, knowledge) for v in value))

    def explain_values(self, values, knowledge=None) -> Comparison:
        """Why the values do (not) count: each value's comparison with the shape."""
        members = self.members(values, knowledge)
        holds = self.counts(values, knowledge)
        return Comparison("QualifiedCount", holds, value=len(members), target=self,
                          reasons=self.why(values, holds, knowledge).reasons,
                          message=f"{len(members)} of {len(values)} are {self.shape.describe()}, "
                                  f"{self.bounds_text()} needed")

    def components(self, value, knowledge) -> tuple[URIRef, ...]:
        found = len(self.members(value, knowledge))
        return (QUALIFIED_MIN,) if found < self.least else (QUALIFIED_MAX,)

    def write_shacl(self, sink: ShapeSink, node) -> None:
        sink.add(node, SH.qualifiedValueShape, sink.variation(self.shape))
        if self.least:
            sink.add(node, SH.qualifiedMinCount, Literal(self.least))
        if self.most is not None:
            sink.add(node, SH.qualifiedMaxCount, Literal(self.most))


_OWN = frozenset({SH.path, SH.minCount, SH.qualifiedValueShape, SH.qualifiedMinCount,
                  SH.qualifiedMaxCount})


def _read(reader: ShapeSource, node) -> list[Variation]:
    if (node, SH.path, None) not in reader.graph:
        reader.fail("sh:qualifiedValueShape belongs on a property shape (one with sh:path)",
                    SH.qualifiedValueShape)
    others = {p for p in reader.graph.predicates(node, None) if str(p).startswith(str(SH))} \
        - _OWN - META_PARAMETERS
    if others:
        reader.fail("a property shape with sh:qualifiedValueShape may say nothing else of its "
                    "values; give the other constraints a property shape of their own",
                    SH.qualifiedValueShape)
    least = reader.count(node, SH.qualifiedMinCount)
    most = reader.count(node, SH.qualifiedMaxCount)
    if least is None and most is None:
        reader.fail("sh:qualifiedValueShape needs sh:qualifiedMinCount or sh:qualifiedMaxCount",
                    SH.qualifiedValueShape)
    if least is not None and most is not None and most < least:
        reader.fail(f"asks for at least {least} and at most {most} values, which no entity has",
                    SH.qualifiedMaxCount)
    return [QualifiedCount(reader.variation(reader.single(node, SH.qualifiedValueShape)),
                           least or 0, most)]


QualifiedCount.shacl_forms = (ShaclForm((SH.qualifiedValueShape,), _read,
                                        claims=(SH.qualifiedMinCount, SH.qualifiedMaxCount)),)
