"""Variations of an entity's ConceptValue: exactly C, C or a subconcept, one of several."""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass

from rdflib import RDF, BNode, Literal, URIRef
from rdflib.namespace import SH

from kgoal.model.errors import VariationError
from kgoal.model.knowledge import short
from kgoal.model.terms import KG
from kgoal.variations.base import ShaclForm, ShapeSink, ShapeSource, Variation, not_numeric
from kgoal.variations.comparison import Why, boolean
from kgoal.variations.logic import Union
from kgoal.variations.spans import IntervalSet

CLASS, NODE = SH.ClassConstraintComponent, SH.NodeConstraintComponent


@dataclass(frozen=True)
class ConceptVariation(Variation):
    """A variation of an entity's ConceptValue.

    One concept without subconcepts is kg:ExactConceptVariation (the entity is typed with the
    concept itself), one concept with subconcepts is kg:SubconceptVariation (SHACL `sh:class`),
    several concepts are kg:ConceptSetVariation. The value is the set of the entity's asserted
    concepts; "exactly" means every asserted concept is one of those listed, as `sh:in` does.
    """

    concepts: frozenset[URIRef]
    include_subconcepts: bool = True
    entity_valued = True  # on a reference: the concepts of the entity it names

    def __init__(self, concepts: Iterable[URIRef] | URIRef, include_subconcepts: bool = True):
        if isinstance(concepts, URIRef):
            concepts = (concepts,)
        object.__setattr__(self, "concepts", frozenset(concepts))
        object.__setattr__(self, "include_subconcepts", include_subconcepts)
        if not self.concepts:
            raise VariationError("a concept variation needs at least one concept; use Empty")

    @property
    def kind(self) -> URIRef:  # type: ignore[override]
        if len(self.concepts) > 1:
            return KG.ConceptSetVariation
        return KG.SubconceptVariation if self.include_subconcepts else KG.ExactConceptVariation

    def contains(self, value, knowledge=None) -> bool:
        types = _types(value)
        if not self.include_subconcepts:
            return bool(types) and types <= self.concepts
        if knowledge is None:
            raise VariationError("subconcept membership needs the concept hierarchy")
        return bool(knowledge.ancestors_of_all(types) & self.concepts)

    def spans(self) -> IntervalSet:
        raise not_numeric(self)

    def describe(self) -> str:
        names = sorted(short(c) for c in self.concepts)
        if self.include_subconcepts:
            if len(names) == 1:
                return f"{names[0]} or a subconcept"
            return "one of " + ", ".join(names) + " (or subconcepts)"
        return f"exactly {names[0]}" if len(names) == 1 else "exactly one of " + ", ".join(names)

    def why(self, value, holds, knowledge) -> Why:
        types = _types(value)
        if not self.include_subconcepts:
            return Why(tuple(boolean("In", t in self.concepts, value=t, set=self.concepts)
                             for t in sorted(types)))
        return Why(tuple(
            boolean("SubConceptOf", any(knowledge.is_subconcept(t, c) for t in types),
                    value=types if len(types) != 1 else next(iter(types)), concept=c)
            for c in sorted(self.concepts)))

    def components(self, value, knowledge) -> tuple[URIRef, ...]:
        return (concept_component(self),)

    def write_shacl(self, sink: ShapeSink, node) -> None:
        concepts = sorted(self.concepts)
        if not self.include_subconcepts:
            shape = BNode()
            sink.add(node, SH.property, shape)
            sink.add(shape, SH.path, RDF.type)
            sink.add(shape, SH.minCount, Literal(1))
            sink.add(shape, SH["in"], sink.list(concepts))
        elif len(concepts) == 1:
            sink.add(node, SH["class"], concepts[0])
        else:
            sink.add(node, SH["or"], sink.list(sink.variation(ConceptVariation(c)) for c in concepts))


def _types(value) -> frozenset:
    """The concepts a value has: an entity's node its own, a class IRI itself (a punned value
    such as kg:Milk), a set of concepts as it is."""
    if isinstance(value, URIRef):
        return frozenset((value,))
    types = getattr(value, "types", None)
    return types if types is not None else frozenset(value)


def single_class(variation: Variation | None) -> URIRef | None:
    """The concept when the variation is exactly `sh:class C` (C with its subconcepts)."""
    if isinstance(variation, ConceptVariation) and variation.include_subconcepts \
            and len(variation.concepts) == 1:
        return next(iter(variation.concepts))
    return None


def concept_component(concept: Variation | None) -> URIRef:
    """`sh:class` for one concept with subconcepts, else the `sh:node` the writer uses."""
    return CLASS if single_class(concept) is not None else NODE


def _read_classes(reader: ShapeSource, node) -> list[Variation]:
    return [ConceptVariation(c, True) for c in sorted(reader.graph.objects(node, SH["class"]))]


def exact_concepts(reader: ShapeSource, shape) -> ConceptVariation:
    """The `sh:in` list of an `rdf:type` property shape: exactly one of these concepts."""
    return ConceptVariation(reader.items(reader.single(shape, SH["in"]), SH["in"]),
                            include_subconcepts=False)


def _read_concept_set(reader: ShapeSource, node) -> list[Variation]:
    parts: list[Variation] = []
    for head in reader.graph.objects(node, SH["or"]):
        members = [reader.variation(m) for m in reader.items(head, SH["or"])]
        if all(isinstance(m, ConceptVariation) and m.include_subconcepts for m in members):
            parts.append(ConceptVariation(frozenset().union(*(m.concepts for m in members)), True))
        else:
            parts.append(Union(members))
    return parts


ConceptVariation.shacl_forms = (
    ShaclForm((SH["class"],), _read_classes),
    ShaclForm((), _read_concept_set, marker=KG.ConceptSetVariation, claims=(SH["or"],)),
)
