"""Environment states: one kg:Environment node and the entities it links with kg:hasEntity.

An environment is held as immutable `Node`s (subject, asserted concepts, property values) rather
than as an rdflib Graph: reading 10 000 entities this way takes a fraction of a second, the
planner can change a copy cheaply, and the same nodes serve the fast comparison path. Nested
values such as a location and its pose are nodes too; references to other entities stay IRIs.
`to_graph` gives the RDF graph back for SHACL engines and for writing Turtle.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field, replace
from decimal import Decimal
from pathlib import Path
from typing import Any

from rdflib import RDF, BNode, Graph, Literal, URIRef
from rdflib.namespace import XSD
from rdflib.term import Identifier

from kgoal.model.errors import EnvironmentDataError, UnknownTermError
from kgoal.model.files import write_graph
from kgoal.model.knowledge import Knowledge, short
from kgoal.model.terms import KG
from kgoal.model.values import INTEGER_DATATYPES, show_literal, value_problem

Value = Any  # Decimal | bool | str | URIRef | Literal | Node

QUATERNION_TOLERANCE = Decimal("0.001")
_QX, _QY, _QZ, _QW = KG.qx, KG.qy, KG.qz, KG.qw
# Read once: a DefinedNamespace attribute costs a third of a microsecond each time it is looked up,
# which the checks of 10 000 entities would pay a hundred thousand times.
_LEVEL, _VOLUME, _LOCATION, _REFERENCE, _POSE, _RELATION = (
    KG.contentLevel, KG.contentVolume, KG.location, KG.reference, KG.pose, KG.relation)
_RDF_TYPE = RDF.type


@dataclass(frozen=True)
class Node:
    """A subject with its asserted concepts and its property values (in file order)."""

    id: Identifier
    types: frozenset[URIRef] = frozenset()
    values: Mapping[URIRef, tuple[Value, ...]] = field(default_factory=dict)

    def value(self, prop: URIRef, default: Value = None) -> Value:
        found = self.values.get(prop, ())
        return found[0] if found else default

    def values_at(self, path: Iterable[URIRef]) -> list[Value]:
        """All values reached along a property sequence (SHACL sequence-path semantics)."""
        if len(path) == 1:  # most paths: answered without walking a frontier
            prop = path[0]
            return sorted(self.types) if str.__eq__(prop, _RDF_TYPE) else list(self.values.get(prop, ()))
        frontier: list[Value] = [self]
        for prop in path:
            nxt: list[Value] = []
            if str.__eq__(prop, _RDF_TYPE):
                for item in frontier:
                    if isinstance(item, Node):
                        nxt.extend(sorted(item.types))
            else:
                for item in frontier:
                    if isinstance(item, Node):
                        nxt.extend(item.values.get(prop, ()))
            frontier = nxt
        return frontier

    def with_value(self, prop: URIRef, value: Value | None) -> Node:
        """A copy with `prop` set to one value (or removed when value is None)."""
        values = dict(self.values)
        if value is None:
            values.pop(prop, None)
        else:
            values[prop] = (value,)
        return replace(self, values=values)


@dataclass(frozen=True)
class Environment:
    """An environment state: its IRI and its entities by IRI (in file order)."""

    iri: URIRef
    entities: Mapping[URIRef, Node]
    source: str | None = field(default=None, compare=False)
    prefixes: Mapping[str, str] = field(default_factory=dict, compare=False)

    def entity(self, iri: URIRef | str) -> Node:
        try:
            return self.entities[URIRef(iri)]
        except KeyError:
            raise UnknownTermError(f"no entity {short(iri)} in environment {short(self.iri)}",
                                   file=self.source, term=str(iri)) from None

    def with_entity(self, node: Node) -> Environment:
        entities = dict(self.entities)
        entities[URIRef(node.id)] = node
        return replace(self, entities=entities)

    def with_value(self, entity: URIRef | str, prop: URIRef, value: Value | None) -> Environment:
        """A copy in which one entity's property holds `value` (None removes it)."""
        return self.with_entity(self.entity(entity).with_value(prop, value))

    def to_graph(self, knowledge: Knowledge | None = None) -> Graph:
        graph = Graph()
        graph.bind("kg", str(KG._NS))
        for prefix, ns in self.prefixes.items():
            graph.bind(prefix, ns, replace=True)
        graph.add((self.iri, RDF.type, KG.Environment))
        for iri, node in self.entities.items():
            graph.add((self.iri, KG.hasEntity, iri))
            add_node(graph, node, knowledge)
        return graph

    def turtle(self, knowledge: Knowledge | None = None) -> str:
        """The state as Turtle text, for writing it together with other files."""
        return self.to_graph(knowledge).serialize(format="turtle")

    def write(self, path: str | Path, knowledge: Knowledge | None = None) -> None:
        """Write as Turtle, atomically (a failed write leaves no half file)."""
        write_graph(self.to_graph(knowledge), path)


def add_node(graph: Graph, node: Node, knowledge: Knowledge | None = None) -> Identifier:
    """Write a node (and the nodes it holds) into an RDF graph; returns its identifier."""
    for concept in sorted(node.types):
        graph.add((node.id, RDF.type, concept))
    for prop, values in node.values.items():
        for value in values:
            graph.add((node.id, prop, _to_term(graph, prop, value, knowledge)))
    return node.id


def _to_term(graph: Graph, prop: URIRef, value: Value, knowledge: Knowledge | None) -> Identifier:
    if isinstance(value, Node):
        return add_node(graph, value, knowledge)
    if isinstance(value, Identifier):
        return value
    if isinstance(value, bool):
        return Literal(value)
    if isinstance(value, Decimal):
        info = knowledge.properties.get(prop) if knowledge else None
        if info is not None and info.range is not None and str(info.range) in INTEGER_DATATYPES:
            return Literal(int(value), datatype=info.range)
        return Literal(value, datatype=XSD.decimal)
    if isinstance(value, int | float):
        return Literal(Decimal(repr(value)) if isinstance(value, float) else Decimal(value),
                       datatype=XSD.decimal)
    return Literal(value)


# --- building ---------------------------------------------------------------------------------


def entity(iri: str | URIRef, concept: URIRef | Iterable[URIRef], **values: Any) -> Node:
    """An entity node: `entity(EX.B, KG.Bowl, contentLevel="0.1", contentVolume="0.5")`.

    Keyword names are kgoal properties; numbers may be given as str, int, float or Decimal and
    are stored exactly; `location=location(EX.Table, x=0.1, y=0.2)` nests a location.
    """
    concepts = frozenset((concept,) if isinstance(concept, URIRef) else concept)
    return Node(URIRef(iri), concepts, {getattr(KG, k): (_python_value(v),) for k, v in values.items()})


def location(reference: str | URIRef, x=0, y=0, z=0, qx=0, qy=0, qz=0, qw=1) -> Node:
    """A location node: a reference entity and a pose relative to it."""
    pose = Node(BNode(), frozenset({KG.Pose}), {
        axis: (_python_value(v),)
        for axis, v in zip((KG.x, KG.y, KG.z, KG.qx, KG.qy, KG.qz, KG.qw),
                           (x, y, z, qx, qy, qz, qw), strict=True)
    })
    return Node(BNode(), frozenset({KG.Location}),
                {KG.reference: (URIRef(reference),), KG.pose: (pose,)})


def build_environment(iri: str | URIRef, entities: Iterable[Node],
                      knowledge: Knowledge | None = None) -> Environment:
    """An environment from entity nodes, checked against the ontology when knowledge is given."""
    env = Environment(URIRef(iri), {URIRef(n.id): n for n in entities})
    if knowledge is not None:
        validate_environment(env, knowledge)
    return env


def _python_value(v: Any) -> Value:
    if isinstance(v, Node | URIRef | bool | Decimal):
        return v
    if isinstance(v, int):
        return Decimal(v)
    if isinstance(v, float):
        return Decimal(repr(v))
    if isinstance(v, str):
        try:
            return Decimal(v)
        except ArithmeticError:
            return v
    return v


# --- reading ----------------------------------------------------------------------------------


# --- checks against the ontology -------------------------------------------------------------


def validate_environment(env: Environment, knowledge: Knowledge) -> None:
    """Raise EnvironmentDataError / UnknownTermError for the first thing the ontology forbids."""
    _Validator(knowledge, env.source).environment(env)


_NUMERIC_DOMAINS = frozenset({KG.Number, KG.NonNegativeNumber, KG.Integer})
_LEAF_DOMAINS = _NUMERIC_DOMAINS | {KG.Boolean, KG.ConceptValue}
"""The value domains `_Validator.value` checks a value against; a node under any other is
checked property by property."""


_MEMO_TYPES = frozenset({Decimal, bool, str, URIRef})
"""Value types whose check against a property is decided by type and equality alone, so a
passed check is remembered (an rdflib Literal's equality is not plain, so it is checked every
time; a Node is checked value by value)."""


class _Validator:
    """Checks entities against the ontology; caches per term and per concept set, and remembers
    the checks that passed per (property, concepts, count of values), per (property, type,
    value) and per orientation quaternion, since a large kitchen repeats the same few concepts,
    properties and values thousands of times. Only passes are remembered: a failure always runs
    the whole check and says what is wrong."""

    def __init__(self, knowledge: Knowledge, source: str | None):
        self.knowledge = knowledge
        self.source = source
        self.known: set[URIRef] = set()
        self.applies: dict[tuple[URIRef, frozenset], bool] = {}
        self.passed: set[tuple] = set()
        self.placed: set[tuple] = set()
        self.known_types: set[frozenset] = set()
        self.unit_quaternions: set[tuple] = set()

    def fail(self, error, message: str, term) -> None:
        raise error(message, file=self.source, term=str(term))

    def is_known(self, term: URIRef) -> bool:
        if term in self.known:
            return True
        if self.knowledge.is_known_term(term):
            self.known.add(term)
            return True
        return False

    def environment(self, env: Environment) -> None:
        for iri, node in env.entities.items():
            if not node.types:
                self.fail(EnvironmentDataError, f"entity {short(iri)} has no concept (add rdf:type)", iri)
            if node.types not in self.known_types:
                for concept in node.types:
                    if not self.is_known(concept):
                        self.fail(UnknownTermError,
                                  f"entity {short(iri)} has unknown concept {short(concept)}", concept)
                self.known_types.add(node.types)
            self.values(node, owner=iri)
            level, volume = node.value(_LEVEL), node.value(_VOLUME)
            if isinstance(level, Decimal) and isinstance(volume, Decimal) and level > volume:
                self.fail(EnvironmentDataError, f"entity {short(iri)} has contentLevel {level} above "
                          f"its contentVolume {volume}", _LEVEL)
            for loc in node.values.get(_LOCATION, ()):
                self.location(iri, loc)
        self.references(env)

    def references(self, env: Environment) -> None:
        """Every location refers to an entity of the environment, and following references
        from any entity ends at one that has no location: what placing the entities in the
        world needs, refused here so that check and plan refuse it as run does."""
        settled: set[URIRef] = set()
        for start in env.entities:
            trail: list[URIRef] = []
            iri = start
            while iri not in settled:
                if iri in trail:
                    loop = " -> ".join(short(t) for t in trail[trail.index(iri):] + [iri])
                    self.fail(EnvironmentDataError, f"the locations of {short(iri)} refer to each "
                              f"other in a loop ({loop})", _REFERENCE)
                trail.append(iri)
                loc = env.entities[iri].value(_LOCATION)
                if not isinstance(loc, Node):
                    break
                reference = loc.value(_REFERENCE)
                if not isinstance(reference, URIRef) or reference not in env.entities:
                    shown = short(reference.id) if isinstance(reference, Node) else _show(reference)
                    self.fail(EnvironmentDataError, f"{short(iri)}'s location refers to {shown}, which "
                              "is not an entity of the environment (list it with kg:hasEntity)",
                              _REFERENCE)
                iri = reference
            settled.update(trail)

    def location(self, iri: URIRef, loc: Value) -> None:
        """A location is a reference other than the entity itself plus a pose whose orientation,
        if given, is a whole unit quaternion; a location with a kg:relation may leave the pose
        out (the world layer then says the entity cannot be placed)."""
        bad = EnvironmentDataError
        if not isinstance(loc, Node):
            self.fail(bad, f"{short(iri)} kg:location must be a location node with kg:reference and "
                      "kg:pose", _LOCATION)
        reference = loc.value(_REFERENCE)
        if reference is None:
            self.fail(bad, f"{short(iri)}'s location has no kg:reference", _REFERENCE)
        if reference == iri:
            self.fail(bad, f"{short(iri)}'s location is relative to itself", _REFERENCE)
        pose = loc.value(_POSE)
        if pose is None and loc.value(_RELATION) is not None:
            return  # how it stands to its reference, not where (BEHAVIOR-1K's states)
        if not isinstance(pose, Node):
            self.fail(bad, f"{short(iri)}'s location has no kg:pose (nor a kg:relation saying how "
                      "it stands to its reference)", _POSE)
        axes = pose.values
        quaternion = tuple([found[0] if found else None for found in (
            axes.get(_QX), axes.get(_QY), axes.get(_QZ), axes.get(_QW))])
        if quaternion in self.unit_quaternions:
            return
        if all(q is None for q in quaternion):
            return
        if any(q is None for q in quaternion):
            self.fail(bad, f"{short(iri)}'s pose gives only part of its orientation quaternion "
                      "(qx, qy, qz, qw)", _POSE)
        norm = sum((q * q for q in quaternion), Decimal(0)).sqrt()
        if abs(norm - 1) > QUATERNION_TOLERANCE:
            shown = ", ".join(str(q) for q in quaternion)
            self.fail(bad, f"{short(iri)}'s orientation quaternion ({shown}) has norm {norm:.4f}, "
                      "not 1", _POSE)
        self.unit_quaternions.add(quaternion)

    def values(self, node: Node, owner: URIRef) -> None:
        properties, passed, placed = self.knowledge.properties, self.passed, self.placed
        types = node.types
        for prop, values in node.values.items():
            placing = (prop, types, len(values))
            if placing not in placed:
                self.placing(node, owner, prop, len(values))
                placed.add(placing)
            for value in values:
                kind = value.__class__
                if kind in _MEMO_TYPES:
                    key = (prop, kind, value)
                    if key in passed:
                        continue
                    info = properties.get(prop)
                    if info is not None:
                        self.value(owner, prop, info, value)
                    passed.add(key)
                else:
                    info = properties.get(prop)
                    if info is None:
                        continue
                    if kind is Node and info.value_domain not in _LEAF_DOMAINS:
                        self.values(value, owner)  # what `value` does with it, without its tests
                    else:
                        self.value(owner, prop, info, value)

    def placing(self, node: Node, owner: URIRef, prop: URIRef, count: int) -> None:
        """The property is a term of the ontology, defined for the node's concepts, and given
        no more values than it takes; decided by the concepts, the property and the count."""
        knowledge = self.knowledge
        if not self.is_known(prop):
            self.fail(UnknownTermError, f"{short(owner)} uses unknown property {short(prop)}", prop)
        info = knowledge.properties.get(prop)
        if info is None:
            return
        if node.types:
            key = (prop, node.types)
            ok = self.applies.get(key)
            if ok is None:
                ok = self.applies[key] = knowledge.property_applies(info, node.types)
            if not ok:
                domain = " or ".join(sorted(short(d) for d in info.domains))
                concepts = ", ".join(sorted(short(t) for t in node.types))
                self.fail(EnvironmentDataError, f"{short(owner)} is a {concepts}, but "
                          f"{short(prop)} is defined for {domain}", prop)
        if info.functional and count > 1:
            self.fail(EnvironmentDataError, f"{short(owner)} has {count} values for "
                      f"{short(prop)}, which takes one", prop)

    def value(self, owner, prop, info, value) -> None:
        domain = info.value_domain
        if domain in _NUMERIC_DOMAINS:
            if not isinstance(value, Decimal):
                self.fail(EnvironmentDataError, f"{short(owner)} {short(prop)} is {_show(value)}, "
                          f"which {value_problem(value)}", prop)
            if value < 0 and (domain == KG.NonNegativeNumber
                              or info.range == XSD.nonNegativeInteger):
                self.fail(EnvironmentDataError, f"{short(owner)} {short(prop)} is {value}, but it "
                          "cannot be negative", prop)
            if domain == KG.Integer and value != value.to_integral_value():
                self.fail(EnvironmentDataError, f"{short(owner)} {short(prop)} is {value}, not an "
                          "integer", prop)
        elif domain == KG.Boolean:
            if not isinstance(value, bool):
                self.fail(EnvironmentDataError, f"{short(owner)} {short(prop)} is {_show(value)}, not "
                          "a Boolean (true or false)", prop)
        elif domain == KG.ConceptValue:
            if not isinstance(value, URIRef) or value not in self.knowledge.classes:
                self.fail(UnknownTermError, f"{short(owner)} {short(prop)} is {_show(value)}, which "
                          "is not a concept of the ontology", value)
        elif isinstance(value, Node):
            self.values(value, owner=owner)


def _show(value: Value) -> str:
    if isinstance(value, Node):
        return "a node"
    if isinstance(value, URIRef):
        return short(value)
    return show_literal(value)
