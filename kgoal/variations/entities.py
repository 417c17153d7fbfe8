"""Entity shapes: "the entity satisfies this instance variation", nested inside another shape.

SHACL nests node shapes freely: an instance variation may be `sh:or` of two shapes that each
constrain properties ("the sponge is soaked or the sponge is on the sink"), and a property
whose values are entities may require each value to satisfy a shape of its own (`sh:node` on
`( kg:location kg:reference )`: "whatever it stands on is a table"). Such a variation's members
are entities, not property values, so checking it needs the environment: a reference is an IRI
in the entity's data, and only the environment says what that IRI is. `linked` gives the nodes
of an environment a view of their environment, through which property variations resolve the
entity IRIs they reach (SHACL does the same by following the IRI in the data graph; an IRI the
environment does not describe is a node with no data, as in SHACL).

The shape is existential in the matching's sense: the nested entity is any entity satisfying it,
not one matched to a part of the goal (that is form 6, `kgoal.variations.relations`).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field

from rdflib import RDF, URIRef
from rdflib.namespace import SH

from kgoal.model.environment import Node
from kgoal.model.errors import VariationError
from kgoal.model.knowledge import short
from kgoal.model.terms import KG
from kgoal.variations.base import ShaclForm, ShapeSink, ShapeSource, Variation, not_numeric
from kgoal.variations.comparison import Comparison, Why
from kgoal.variations.concepts import NODE, exact_concepts

__all__ = ["EntityShape", "InversePath", "LinkedNode", "World", "linked", "needs_environment",
           "step_property"]


class InversePath(URIRef):
    """A path step taken backwards (`[ sh:inversePath p ]`): from a value to the nodes that
    have it as their `p`. Not equal to the property itself (rdflib compares term types)."""

    @property
    def prop(self) -> URIRef:
        return URIRef(str(self))


def step_property(step: URIRef) -> URIRef:
    """The property a path step names, forwards or backwards."""
    return step.prop if isinstance(step, InversePath) else step


class World:
    """An environment's entities as linked nodes, and who refers to whom (for inverse paths):
    every node, entities and the nodes nested in them (locations), by each value it has."""

    def __init__(self, entities: Mapping[URIRef, Node]):
        self.entities: dict[URIRef, LinkedNode] = {
            iri: LinkedNode(n.id, n.types, n.values, world=self) for iri, n in entities.items()}
        self._inverse: dict[tuple[URIRef, object], list[Node]] | None = None

    def resolve(self, value):
        """The entity node an IRI names (a node without data for an IRI the environment does
        not describe, as in SHACL's data graph); a nested node linked; any other value as it is."""
        if isinstance(value, URIRef):
            found = self.entities.get(value)
            return found if found is not None else LinkedNode(value, world=self)
        if isinstance(value, Node) and not isinstance(value, LinkedNode):
            return LinkedNode(value.id, value.types, value.values, world=self)
        return value

    def referrers(self, prop: URIRef, value) -> list[Node]:
        """The nodes whose `prop` has `value` (an entity IRI or a nested node)."""
        if self._inverse is None:
            self._inverse = {}
            pending: list[Node] = list(self.entities.values())
            while pending:
                node = pending.pop()
                for p, values in node.values.items():
                    for v in values:
                        self._inverse.setdefault((p, _key(v)), []).append(node)
                        if isinstance(v, Node):
                            pending.append(v)
        return [self.resolve(n) for n in self._inverse.get((prop, _key(value)), ())]


def _key(value):
    return value.id if isinstance(value, Node) else value


@dataclass(frozen=True)
class LinkedNode(Node):
    """A node that can look up the other entities of its environment: its entity IRIs resolve
    to their nodes, and its paths may go backwards."""

    world: World | None = field(default=None, compare=False, repr=False)

    def resolve(self, value):
        return self.world.resolve(value)

    def values_at(self, path) -> list:
        if not any(isinstance(step, InversePath) for step in path):
            return super().values_at(path)
        frontier: list = [self]
        for step in path:
            nxt: list = []
            for item in frontier:
                if isinstance(step, InversePath):
                    nxt.extend(self.world.referrers(step.prop, item))
                else:
                    item = self.world.resolve(item)
                    if isinstance(item, Node):
                        nxt.extend(item.values_at((step,)))
            frontier = nxt
        return frontier


def linked(entities: Mapping[URIRef, Node]) -> dict[URIRef, LinkedNode]:
    """The environment's nodes, each able to resolve the entity IRIs among its values."""
    return World(entities).entities


def needs_environment(variations) -> bool:
    """Whether checking these instance variations resolves entity IRIs (nested entity shapes,
    concepts of referenced entities, inverse paths): only then are the environment's nodes
    linked."""
    return any(v.concept is not None and v.concept.node_level
               or any(p.variation.entity_valued or any(isinstance(s, InversePath) for s in p.path)
                      for p in v.properties) for v in variations)


@dataclass(frozen=True)
class EntityShape(Variation):
    """The entities that satisfy an instance variation (a nested node shape)."""

    inner: Variation  # an InstanceVariation
    kind = KG.InstanceVariation
    entity_valued = True
    node_level = True
    compound = True

    def contains(self, value, knowledge=None) -> bool:
        return self.inner.contains(self._node(value), knowledge)

    def _node(self, value) -> Node:
        if isinstance(value, Node):
            return value
        raise VariationError(f"{short(value) if isinstance(value, URIRef) else value!r} must "
                             "satisfy a nested shape, which needs the environment's entities: "
                             "check the goal with kgoal.check")

    def spans(self):
        raise not_numeric(self)

    def describe(self) -> str:
        return f"an entity with {self.inner.describe()}"

    def why(self, value, holds, knowledge) -> Why:
        inner = self.inner.explain(self._node(value), knowledge)
        return Why(tuple(inner.reasons), inner.message)

    def explain(self, value, knowledge=None, domain=None) -> Comparison:
        inner = self.inner.explain(self._node(value), knowledge)
        return Comparison("EntityShape", inner.holds, value=self._node(value).id, target=self,
                          reasons=inner.reasons, entity=self._node(value).id,
                          message=inner.message)

    def components(self, value, knowledge) -> tuple[URIRef, ...]:
        return (NODE,)

    def write_shacl(self, sink: ShapeSink, node) -> None:
        sink.add(node, SH.node, sink.variation(self.inner))


def _read_shape(reader: ShapeSource, node) -> list[Variation]:
    """A nested node shape with property shapes: exact concepts when it constrains only
    rdf:type (the form kgoal writes for "exactly C"), else the entities satisfying it."""
    shapes = list(reader.graph.objects(node, SH.property))
    others = {p for p in reader.graph.predicates(node, None) if p in _CLAIMED} - {SH.property}
    if not others and all(reader.path(s) == (RDF.type,) for s in shapes):
        return [exact_concepts(reader, s) for s in shapes]
    return [EntityShape(reader.instance_variation(node))]


_CLAIMED = (SH.property, SH.hasValue, SH["class"], SH.node, SH["or"], SH["and"], SH["not"])
EntityShape.shacl_forms = (ShaclForm((SH.property,), _read_shape, claims=_CLAIMED[1:]),)
