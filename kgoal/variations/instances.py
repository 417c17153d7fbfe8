"""Instance, collection and environment variations (paper II-B): what a goal is made of.

An instance variation is a concept variation plus variations of the concept's properties; a
type-A collection variation needs each element met by a *different* element (a matching); an
environment variation (a `kg:Goal`) is a type-A variation of the environment's entities.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass, field, replace
from decimal import Decimal
from typing import TYPE_CHECKING

from rdflib import RDF, RDFS, BNode, Literal, URIRef
from rdflib.namespace import SH

from kgoal.model.errors import VariationError
from kgoal.model.knowledge import short
from kgoal.model.terms import KG
from kgoal.variations.anchors import decide_anchored, reference_in, universal_anchors
from kgoal.variations.base import META_PARAMETERS, ShapeSink, ShapeSource, Variation, not_numeric, sh_name
from kgoal.variations.comparison import Comparison, Why
from kgoal.variations.concepts import exact_concepts, single_class
from kgoal.variations.entities import linked, needs_environment
from kgoal.variations.logic import Intersection
from kgoal.variations.parts import GoalPart, decide, part_candidates
from kgoal.variations.relations import REFERENCE_PATH, NextTo, part_relations, read_next_to
from kgoal.variations.shares import RelativeBound
from kgoal.variations.spans import IntervalSet, Span
from kgoal.variations.values import path_text, show

if TYPE_CHECKING:
    from kgoal.model.environment import Node
    from kgoal.model.knowledge import Knowledge

NON_NEGATIVE = IntervalSet.of([Span(Decimal(0), None, True, False)])
CONCEPT_PARAMETERS = frozenset({SH["class"], SH.node, SH["or"], SH["and"], SH["not"]})
INSTANCE_PARAMETERS = CONCEPT_PARAMETERS | {SH.hasValue, SH.property}


def domain_set(prop: URIRef, knowledge: Knowledge | None) -> IntervalSet | None:
    """The numbers a property can hold, from its ValueDomain (None: all reals)."""
    info = knowledge.properties.get(prop) if knowledge is not None else None
    if info is not None and info.value_domain == KG.NonNegativeNumber:
        return NON_NEGATIVE
    return None


def _comment(reader: ShapeSource, node) -> str | None:
    comment = reader.graph.value(node, RDFS.comment)
    return str(comment) if comment is not None else None


class _NotAValue(Variation):
    """The structural kinds: not numeric, and checked by the engines aspect by aspect."""

    def spans(self) -> IntervalSet:
        raise not_numeric(self)

    def components(self, value, knowledge) -> tuple[URIRef, ...]:
        raise VariationError(f"a {type(self).__name__} is not a property value; the engines "
                             "check it per entity and property")


@dataclass(frozen=True)
class PropertyVariation:
    """A variation of the values reached from an instance by `path` (a property sequence).

    Every value on the path must be a member, as in SHACL; `required` also demands at least one
    value (`sh:minCount 1`), so an entity without the property is not silently accepted. A
    variation written `sh:hasValue` (`demands_a_value`) is SHACL's "one of the values is it": on
    a property with several values (a kg:Collection value domain, such as kg:coveredWith) the
    others may be anything, and several such variations of one path ask for several values.
    Several property variations of one path all hold, each judged on its own, as SHACL's
    property shapes are.
    """

    path: tuple[URIRef, ...]
    variation: Variation
    required: bool = True
    comment: str | None = field(default=None, compare=False)

    def __post_init__(self):
        if isinstance(self.path, URIRef):
            object.__setattr__(self, "path", (self.path,))
        if not self.path:
            raise VariationError("a property variation needs a property path")

    def values(self, node: Node) -> list:
        """The values at the path; the entity IRIs among them resolved to the entities' nodes
        when the variation judges entities and the node is linked to its environment
        (kgoal.variations.entities)."""
        values = node.values_at(self.path)
        resolve = getattr(node, "resolve", None)
        if resolve is not None and self.variation.entity_valued:
            return [resolve(v) for v in values]
        return values

    def contains(self, node: Node, knowledge: Knowledge | None = None) -> bool:
        values = self.values(node)
        if self.variation.counts_values:
            return bool(values or not self.required) and self.variation.counts(values, knowledge)
        if not values:
            return not (self.required or self.variation.demands_a_value)
        if self.variation.demands_a_value:
            return any(self.variation.contains(v, knowledge) for v in values)
        return all(self.variation.contains(v, knowledge) for v in values)

    def explain(self, node: Node, knowledge: Knowledge | None,
                variation_id: str | None = None) -> Comparison:
        """An instance-property comparison: carries the entity and the property path."""
        values = self.values(node)
        name = path_text(self.path)
        if self.variation.counts_values and (values or not self.required):
            counted = self.variation.explain_values(values, knowledge)
            return replace(counted, kind="Property", entity=node.id, path=self.path,
                           variation=variation_id, message=f"{short(node.id)} {name}: {counted.message}")
        if not values:
            holds = self.contains(node, knowledge)
            return Comparison("Property", holds, target=self.variation, entity=node.id,
                              path=self.path, variation=variation_id,
                              message=f"{short(node.id)} has no {name}" if not holds else
                              f"{short(node.id)} has no {name}, which is allowed")
        domain = domain_set(self.path[-1], knowledge)
        reasons = tuple(self.variation.explain(v, knowledge, domain) for v in values)
        shown = ", ".join(show(v) for v in values)
        if self.variation.demands_a_value and len(values) > 1:
            holds = any(r.holds for r in reasons)
            message = (f"{short(node.id)} {name} {{{shown}}} {'includes' if holds else 'does not include'}"
                       f" {self.variation.describe()}")
            return Comparison("Property", holds, value=tuple(values), target=self.variation,
                              reasons=reasons, entity=node.id, path=self.path,
                              variation=variation_id, message=message)
        holds = all(r.holds for r in reasons)
        message = (f"{short(node.id)} {name} {shown} {'is' if holds else 'is not'} in "
                   f"{self.variation.describe()}")
        if not holds and reasons:
            because = "; ".join(r.message for r in reasons[0].failing()) or reasons[0].message
            message += f" because {because}"
        return Comparison("Property", holds, value=values[0] if len(values) == 1 else tuple(values),
                          target=self.variation, reasons=reasons,
                          distance=reasons[0].distance if len(reasons) == 1 else None,
                          entity=node.id, path=self.path, variation=variation_id, message=message)

    def write_shacl(self, sink: ShapeSink, owner) -> None:
        sink.property_shape(owner, self.path, self.variation, self.required, self.comment)

    @staticmethod
    def read_shacl(reader: ShapeSource, shape) -> PropertyVariation:
        path = reader.path(shape)
        min_count = reader.count(shape, SH.minCount)
        if min_count is not None and min_count > 1:
            reader.fail(f"sh:minCount {min_count} on {short(path[-1])}: properties here take one "
                        "value, so only sh:minCount 1 is meaningful", path[-1])
        return PropertyVariation(path, reader.variation(shape),
                                 min_count is not None and min_count >= 1,
                                 _comment(reader, shape))


@dataclass(frozen=True)
class InstanceVariation(_NotAValue):
    """kg:InstanceVariation — a concept variation plus variations of the concept's properties.

    `entity` pins one specific entity (`sh:hasValue` in the goal file); `iri` names the
    variation so that comparisons and assignments can refer to it. `relations` tie it to other
    parts of its goal (next to; see `relations.py`); membership leaves them to the assignment.
    """

    iri: URIRef | None = None
    concept: Variation | None = None
    properties: tuple[PropertyVariation, ...] = ()
    entity: URIRef | None = None
    comment: str | None = field(default=None, compare=False)
    relations: tuple[NextTo, ...] = ()
    bounds: tuple[RelativeBound, ...] = ()  # properties bounded by a share of another one
    kind = KG.InstanceVariation

    def __post_init__(self):
        # Shapes have no order in RDF: keep properties sorted so equal goals compare equal.
        ordered = sorted(self.properties, key=lambda p: (tuple(map(str, p.path)), repr(p.variation)))
        object.__setattr__(self, "properties", tuple(ordered))
        if any(not isinstance(b, RelativeBound) for b in self.bounds):
            raise VariationError("an instance variation's bounds are RelativeBound")
        object.__setattr__(self, "bounds", tuple(sorted(set(self.bounds), key=repr)))

    def contains(self, value: Node, knowledge=None) -> bool:
        if self.entity is not None and value.id != self.entity:
            return False
        if self.concept is not None and not self.concept.contains(
                value if self.concept.node_level else value.types, knowledge):
            return False
        return all(p.contains(value, knowledge) for p in self.properties) and \
            all(b.contains(value) for b in self.bounds)

    def describe(self) -> str:
        parts = [self.concept.describe()] if self.concept else []
        if self.entity is not None:
            parts.append(f"the entity {short(self.entity)}")
        parts += [f"{path_text(p.path)} {p.variation.relation} {p.variation.describe()}"
                  for p in self.properties]
        parts += [r.describe() for r in self.relations]
        parts += [b.describe() for b in self.bounds]
        return "; ".join(parts) or "any entity"

    def why(self, value: Node, holds, knowledge, variation_id: str | None = None) -> Why:
        reasons: list[Comparison] = []
        if self.entity is not None:
            same = value.id == self.entity
            reasons.append(Comparison("Identity", same, value=value.id, target=self.entity,
                                      entity=value.id, variation=variation_id,
                                      message=f"{short(value.id)} {'is' if same else 'is not'} "
                                              f"{short(self.entity)}"))
        if self.concept is not None:
            concept = self.concept.explain(value if self.concept.node_level else value.types,
                                           knowledge)
            reasons.append(replace(
                concept, kind="Concept", entity=value.id, variation=variation_id,
                message=f"{short(value.id)} is a {show(value.types)[1:-1]}, "
                        f"{'' if concept.holds else 'not '}{self.concept.describe()}"))
        reasons += [b.explain(value, knowledge, variation_id) for b in self.bounds]
        reasons += [p.explain(value, knowledge, variation_id) for p in self.properties]
        return Why(tuple(reasons))

    def explain(self, value: Node, knowledge=None, domain=None,
                variation_id: str | None = None) -> Comparison:
        """Why an entity is (not) a member: identity, concept, properties."""
        reasons = self.why(value, None, knowledge, variation_id).reasons
        holds = all(r.holds for r in reasons)
        name = variation_id or "the variation"
        message = (f"{short(value.id)} satisfies {name}" if holds else
                   f"{short(value.id)} fails {name}: "
                   + "; ".join(r.message for r in reasons if not r.holds))
        return Comparison("Instance", holds, value=value.id, target=self, reasons=reasons,
                          entity=value.id, variation=variation_id, message=message)

    def write_shacl(self, sink: ShapeSink, node) -> None:
        """As a node shape (the contract's `ex:Bowlish`)."""
        sink.add(node, RDF.type, SH.NodeShape)
        if self.comment:
            sink.add(node, RDFS.comment, Literal(self.comment))
        if self.entity is not None:
            sink.add(node, SH.hasValue, self.entity)
        concept = single_class(self.concept)
        if concept is not None:
            sink.add(node, SH["class"], concept)
        elif self.concept is not None:
            sink.add(node, SH.node, sink.variation(self.concept))
        for prop in self.properties:
            prop.write_shacl(sink, node)
        for relation in self.relations:
            relation.write_shacl(sink, node)
        for bound in self.bounds:
            bound.write_shacl(sink, node)

    @staticmethod
    def read_shacl(reader: ShapeSource, node) -> InstanceVariation:
        keys = {p for p in reader.graph.predicates(node, None) if str(p).startswith(str(SH))}
        unknown = keys - INSTANCE_PARAMETERS - META_PARAMETERS - {SH.sparql}
        if unknown:
            names = ", ".join(sorted(sh_name(k) for k in unknown))
            reader.fail(f"instance variation {short(node)} uses {names}, which kgoal does not "
                        "express", sorted(unknown)[0])
        entity = reader.single(node, SH.hasValue)
        if entity is not None and not isinstance(entity, URIRef):
            reader.fail(f"instance variation {short(node)}: sh:hasValue must name an entity IRI")
        concept_parts = reader.parts(node, CONCEPT_PARAMETERS)
        concept = None
        if concept_parts:
            concept = concept_parts[0] if len(concept_parts) == 1 else Intersection(concept_parts)
        properties: list[PropertyVariation] = []
        bounds: list[RelativeBound] = []
        for shape in reader.graph.objects(node, SH.property):
            if RelativeBound.is_bound_shape(reader, shape):
                bounds.append(RelativeBound.read_shacl(reader, shape))
                continue
            prop = PropertyVariation.read_shacl(reader, shape)
            if prop.path == (RDF.type,):  # exactly these concepts, beside any other concept
                exact = exact_concepts(reader, shape)
                concept = exact if concept is None else Intersection((concept, exact))
                continue
            properties.append(prop)
        relations = tuple(read_next_to(reader, node, c) for c in reader.graph.objects(node, SH.sparql))
        return InstanceVariation(iri=node if isinstance(node, URIRef) else None, concept=concept,
                                 properties=tuple(properties), entity=entity,
                                 comment=_comment(reader, node),
                                 relations=tuple(sorted(relations, key=lambda r: str(r.part))),
                                 bounds=tuple(bounds))


def related_assignment(relations, nodes: list[Node], candidates: dict, capacity: dict | None = None
                       ) -> dict | None:
    """Distinct entities for every part ({index: entities}) meeting its matched references
    (form 6), with `capacity` for the parts that need several, or None when none exist. A
    next-to relation needs the entities' frames in the world, which `kgoal.check.verdict.check`
    has and this layer does not."""
    if any(isinstance(r.variation, NextTo) for r in relations):
        raise VariationError("a next-to relation is measured between world frames; check the "
                             "goal with kgoal.check.verdict.check")
    from kgoal.variations.assignment import AssignmentProblem, Link, solve

    by_id = {n.id: n for n in nodes}
    links = tuple(Link(r.source, r.target, lambda a, b: by_id[a].values_at(REFERENCE_PATH) == [b])
                  for r in relations)
    return solve(AssignmentProblem(candidates, links, capacity))


def _element_key(element: InstanceVariation) -> tuple[bool, str]:
    return (element.iri is None, str(element.iri) if element.iri is not None else repr(element))


@dataclass(frozen=True)
class CollectionTypeA(_NotAValue):
    """kg:CollectionVariationTypeA — every element variation met by a *different* element."""

    elements: tuple[InstanceVariation, ...]
    kind = KG.CollectionVariationTypeA

    def __init__(self, elements: Iterable[InstanceVariation]):
        # A type-A variation is a set: a canonical order makes equal goals equal.
        object.__setattr__(self, "elements", tuple(sorted(elements, key=_element_key)))

    def matching(self, value: Iterable[Node], knowledge=None) -> dict[int, URIRef]:
        """Distinct entities for the elements; with matched references between them (form 6)
        the assignment that meets them too. A next-to relation needs the entities' frames in
        the world, which `kgoal.check.verdict.check` has and this layer does not."""
        from kgoal.variations.matching import maximum_matching

        nodes = list(value)
        candidates = {i: [n.id for n in nodes if element.contains(n, knowledge)]
                      for i, element in enumerate(self.elements)}
        relations = part_relations(self.elements)
        if not relations:
            return maximum_matching(candidates)
        found = related_assignment(relations, nodes, candidates)
        return {} if found is None else {i: entities[0] for i, entities in found.items()}

    def contains(self, value: Iterable[Node], knowledge=None) -> bool:
        return len(self.matching(value, knowledge)) == len(self.elements)

    def describe(self) -> str:
        return "; ".join(f"[{e.describe()}]" for e in self.elements) + ", each by a different entity"

    def why(self, value, holds, knowledge) -> Why:
        matched = self.matching(value, knowledge)
        return Why(tuple(
            Comparison("Assignment", i in matched, value=matched.get(i), target=element,
                       message=f"met by {short(matched[i])}" if i in matched else
                       f"no entity of its own satisfies {element.describe()}")
            for i, element in enumerate(self.elements)))

    def write_shacl(self, sink: ShapeSink, node) -> None:
        """Each element as a `kg:hasEntity` shape with `sh:qualifiedMinCount 1`."""
        for element in self.elements:
            shape = BNode()
            sink.add(node, SH.property, shape)
            sink.add(shape, SH.path, KG.hasEntity)
            element_node = element.iri if element.iri is not None else BNode()
            sink.add(shape, SH.qualifiedValueShape, sink.variation(element, element_node))
            sink.add(shape, SH.qualifiedMinCount, Literal(1))


@dataclass(frozen=True)
class EnvironmentVariation(_NotAValue):
    """kg:EnvironmentVariation / kg:Goal — a type-A variation of the environment's entities."""

    iri: URIRef | None
    entities: CollectionTypeA
    comment: str | None = field(default=None, compare=False)
    parts: tuple = ()  # counted and universal parts (kgoal.variations.quantifiers)
    shared: bool = False  # kg:partsMayShare: parts need not be met by distinct entities
    kind = KG.Goal

    def __post_init__(self):
        if any(not isinstance(p, GoalPart) for p in self.parts):
            raise VariationError("a goal's parts are goal parts (kgoal.variations.quantifiers: "
                                 "CountedPart, Universal)")
        object.__setattr__(self, "parts", tuple(sorted(self.parts, key=lambda p: p.key())))

    @property
    def instance_variations(self) -> tuple[InstanceVariation, ...]:
        """The parts met by one entity each (what the planners plan for)."""
        return self.entities.elements

    @property
    def evaluated(self) -> tuple[InstanceVariation, ...]:
        """Every instance variation the engines evaluate: the one-entity parts first (their
        indices are those of `instance_variations`), then the shapes of each counted or
        universal part in order."""
        return self.entities.elements + tuple(s for p in self.parts for s in p.shapes)

    def nodes(self, value) -> list:
        """The environment's entity nodes, linked to each other when a variation of the goal
        resolves entity IRIs (kgoal.variations.entities)."""
        entities = value.entities
        return list((linked(entities) if needs_environment(self.evaluated) else entities).values())

    def contains(self, value, knowledge=None) -> bool:
        if not self.parts and not self.shared:
            return self.entities.contains(self.nodes(value), knowledge)
        nodes = self.nodes(value)
        members = [[n.id for n in nodes if v.contains(n, knowledge)] for v in self.evaluated]
        return self.decide(nodes, members).holds

    def decide(self, nodes, members):
        """The decision on the members of the evaluated shapes: the b-matching, or with matched
        references between one-entity parts the assignment meeting them and the counted parts'
        capacities (`related_assignment`; none: the goal is not met), with the universals
        anchored to a part met (`anchors.py`)."""
        elements = len(self.entities.elements)
        relations = part_relations(self.entities.elements)

        def assign(members):
            if not relations:
                return decide(elements, self.parts, members, self.shared), None
            candidates, capacity = part_candidates(elements, self.parts, members)
            found = related_assignment(relations, nodes, candidates, capacity)
            return decide(elements, self.parts, members, self.shared,
                          {} if found is None else {i: list(e) for i, e in found.items()}), None
        anchors = universal_anchors(self.entities.elements, self.parts)
        return decide_anchored(elements, self.parts, members, self.shared, anchors,
                               reference_in({n.id: n for n in nodes}), assign)[0]

    def describe(self) -> str:
        text = "; ".join([self.entities.describe()] * bool(self.entities.elements)
                         + [p.describe() for p in self.parts])
        return text.replace(", each by a different entity", "") + \
            (" (parts may share entities)" if self.shared else "")

    def why(self, value, holds, knowledge) -> Why:
        """The matching of the elements, and with counted or universal parts a verdict per
        part (the check layer's reasons go down to each entity's comparisons)."""
        if not self.parts and not self.shared:
            return Why((self.entities.explain(self.nodes(value), knowledge),))
        nodes = self.nodes(value)
        members = [[n.id for n in nodes if v.contains(n, knowledge)] for v in self.evaluated]
        decision = self.decide(nodes, members)
        reasons = [Comparison("Assignment", bool(decision.matching.get(i)), target=element,
                              value=(decision.matching.get(i) or [None])[0],
                              message=f"[{element.describe()}] is "
                                      f"{'met' if decision.matching.get(i) else 'not met'}")
                   for i, element in enumerate(self.entities.elements)]
        reasons += [Comparison("Part", verdict.holds, target=part,
                               message=f"{part.describe()}: "
                                       f"{'holds' if verdict.holds else 'does not hold'}")
                    for part, verdict in zip(self.parts, decision.verdicts, strict=True)]
        return Why(tuple(reasons))

    def write_shacl(self, sink: ShapeSink, node) -> None:
        """The contract's `kg:Goal` node shape."""
        sink.add(node, RDF.type, SH.NodeShape)
        sink.add(node, SH.targetClass, KG.Environment)
        if self.comment:
            sink.add(node, RDFS.comment, Literal(self.comment))
        if self.shared:
            sink.add(node, KG.partsMayShare, Literal(True))
        self.entities.write_shacl(sink, node)
        for part in self.parts:
            part.write_shacl(sink, node)


Goal = EnvironmentVariation
