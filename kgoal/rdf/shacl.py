"""Variations <-> SHACL shapes, in both directions, exactly.

The goal-file form is plain SHACL any engine can run (DESIGN.md, "Goal file"). Writing adds
`rdf:type kg:<Kind>Variation` to each variation node: SHACL engines ignore it, and it lets the
reader tell apart forms that SHACL cannot (a fixed number and a degenerate closed interval are
both min = max inclusive), so `read_variation(write_variation(v)) == v`. Hand-written shapes
without those types are read by their structure.
"""

from __future__ import annotations

from collections.abc import Iterable
from decimal import Decimal

from rdflib import RDF, RDFS, BNode, Graph, Literal, URIRef
from rdflib.collection import Collection
from rdflib.namespace import SH, XSD
from rdflib.term import Identifier

from kgoal.model.errors import GoalFormatError
from kgoal.model.knowledge import local, short
from kgoal.model.terms import KG
from kgoal.model.values import exact_number
from kgoal.variations.algebra import (
    AXES,
    BallZone,
    BoxZone,
    ConceptVariation,
    Empty,
    FiniteSet,
    Fixed,
    InstanceVariation,
    Intersection,
    Interval,
    Negation,
    PropertyVariation,
    Union,
    Variation,
    WholeDomain,
)

BOUND_KEYS = (SH.minInclusive, SH.minExclusive, SH.maxInclusive, SH.maxExclusive)
# SHACL keys that describe a shape without constraining it; kgoal keeps and ignores them.
META_KEYS = frozenset({SH.name, SH.description, SH.message, SH.order, SH.group, SH.severity})
VARIATION_KEYS = frozenset({*BOUND_KEYS, SH["in"], SH.hasValue, SH["or"], SH["and"], SH["not"],
                            SH["class"], SH.node, SH.property, SH.sparql})
INSTANCE_KEYS = frozenset({SH["class"], SH.node, SH["or"], SH["and"], SH["not"], SH.hasValue,
                           SH.property})
VARIATION_TYPES = frozenset({
    KG.EmptyVariation, KG.WholeDomainVariation, KG.FixedVariation, KG.ClosedIntervalVariation,
    KG.OpenIntervalVariation, KG.LeftOpenIntervalVariation, KG.RightOpenIntervalVariation,
    KG.UnboundedIntervalVariation, KG.IntervalVariation, KG.FiniteSetVariation,
    KG.UnionVariation, KG.IntersectionVariation, KG.NegationVariation,
    KG.ExactConceptVariation, KG.SubconceptVariation, KG.ConceptSetVariation,
    KG.BoxZoneVariation, KG.BallZoneVariation, KG.LocationZoneVariation,
})


# --- writing ---------------------------------------------------------------------------------


def to_term(value) -> Identifier:
    """The RDF term of a scalar value (numbers as exact xsd:decimal)."""
    if isinstance(value, bool):
        return Literal(value)
    if isinstance(value, Decimal):
        return Literal(value, datatype=XSD.decimal)
    if isinstance(value, Identifier):
        return value
    if isinstance(value, str):
        return Literal(value)
    raise GoalFormatError(f"{value!r} cannot be written as an RDF term")


def _rdf_list(graph: Graph, items: Iterable[Identifier]) -> Identifier:
    items = list(items)
    if not items:
        return RDF.nil
    head = BNode()
    Collection(graph, head, items)
    return head


def sh_name(term: URIRef) -> str:
    """`sh:in` rather than the bare local name in messages."""
    text = str(term)
    return "sh:" + text[len(str(SH)):] if text.startswith(str(SH)) else short(term)


def write_variation(graph: Graph, variation: Variation, node: Identifier | None = None
                    ) -> Identifier:
    """Add the SHACL constraints of `variation` to `node` (a new blank node by default)."""
    node = BNode() if node is None else node
    graph.add((node, RDF.type, variation.kind))
    if isinstance(variation, Empty):
        graph.add((node, SH["in"], RDF.nil))
    elif isinstance(variation, WholeDomain):
        pass
    elif isinstance(variation, Fixed):
        if isinstance(variation.value, Decimal):
            graph.add((node, SH.minInclusive, to_term(variation.value)))
            graph.add((node, SH.maxInclusive, to_term(variation.value)))
        else:
            graph.add((node, SH.hasValue, to_term(variation.value)))
    elif isinstance(variation, Interval):
        if variation.lower is not None:
            key = SH.minInclusive if variation.lower_closed else SH.minExclusive
            graph.add((node, key, to_term(variation.lower)))
        if variation.upper is not None:
            key = SH.maxInclusive if variation.upper_closed else SH.maxExclusive
            graph.add((node, key, to_term(variation.upper)))
    elif isinstance(variation, FiniteSet):
        graph.add((node, SH["in"], _rdf_list(graph, (to_term(v) for v in _sorted(variation.values)))))
    elif isinstance(variation, Union | Intersection):
        key = SH["or"] if isinstance(variation, Union) else SH["and"]
        graph.add((node, key, _rdf_list(graph, (write_variation(graph, p) for p in variation.parts))))
    elif isinstance(variation, Negation):
        graph.add((node, SH["not"], write_variation(graph, variation.part)))
    elif isinstance(variation, ConceptVariation):
        _write_concept(graph, variation, node)
    elif isinstance(variation, BoxZone | BallZone):
        _write_zone(graph, variation, node)
    else:
        raise GoalFormatError(f"{type(variation).__name__} has no SHACL form")
    return node


def _sorted(values):
    return sorted(values, key=lambda v: (type(v).__name__, str(v)))


def _write_concept(graph: Graph, variation: ConceptVariation, node: Identifier) -> None:
    concepts = sorted(variation.concepts)
    if not variation.include_subconcepts:
        shape = BNode()
        graph.add((node, SH.property, shape))
        graph.add((shape, SH.path, RDF.type))
        graph.add((shape, SH.minCount, Literal(1)))
        graph.add((shape, SH["in"], _rdf_list(graph, concepts)))
    elif len(concepts) == 1:
        graph.add((node, SH["class"], concepts[0]))
    else:
        graph.add((node, SH["or"], _rdf_list(
            graph, (write_variation(graph, ConceptVariation(c)) for c in concepts))))


def _property_shape(graph: Graph, owner: Identifier, path: tuple[URIRef, ...], variation: Variation,
                    required: bool, comment: str | None = None) -> Identifier:
    shape = BNode()
    graph.add((owner, SH.property, shape))
    if comment:
        graph.add((shape, RDFS.comment, Literal(comment)))
    graph.add((shape, SH.path, path[0] if len(path) == 1 else _rdf_list(graph, path)))
    if required:
        graph.add((shape, SH.minCount, Literal(1)))
    write_variation(graph, variation, shape)
    return shape


def _write_zone(graph: Graph, zone: BoxZone | BallZone, node: Identifier) -> None:
    inner = BNode()
    graph.add((node, SH.node, inner))
    if zone.reference is not None:
        ref = BNode()
        graph.add((inner, SH.property, ref))
        graph.add((ref, SH.path, KG.reference))
        graph.add((ref, SH.hasValue, zone.reference))
    if isinstance(zone, BoxZone):
        for axis, variation in zone.axes():
            _property_shape(graph, inner, (KG.pose, axis), variation, required=True)
        return
    center = BNode()
    graph.add((node, KG.center, center))
    for axis, c in zip(AXES, zone.center, strict=True):
        graph.add((center, axis, to_term(c)))
    graph.add((node, KG.radius, to_term(zone.radius)))
    constraint = BNode()
    graph.add((inner, SH.sparql, constraint))
    graph.add((constraint, RDF.type, SH.SPARQLConstraint))
    graph.add((constraint, SH.message, Literal(
        f"position is farther than {zone.radius} m from ({', '.join(map(str, zone.center))})")))
    graph.add((constraint, SH.select, Literal(_ball_query(zone))))


def _ball_query(zone: BallZone) -> str:
    coords = "".join(f" ?p <{axis}> ?{local(axis)} ." for axis in AXES)
    squares = " + ".join(f"(?{local(a)} - {c}) * (?{local(a)} - {c})"
                         for a, c in zip(AXES, zone.center, strict=True))
    return (f"SELECT $this ?value WHERE {{ OPTIONAL {{ $this <{KG.pose}> ?p .{coords} "
            f"BIND ({squares} AS ?value) }} FILTER (!bound(?value) || ?value > {zone.radius ** 2}) }}")


def write_instance_variation(graph: Graph, variation: InstanceVariation) -> Identifier:
    """An instance variation as a node shape (the contract's `ex:Bowlish`)."""
    node = variation.iri if variation.iri is not None else BNode()
    graph.add((node, RDF.type, SH.NodeShape))
    graph.add((node, RDF.type, KG.InstanceVariation))
    if variation.comment:
        graph.add((node, RDFS.comment, Literal(variation.comment)))
    if variation.entity is not None:
        graph.add((node, SH.hasValue, variation.entity))
    concept = variation.concept
    if isinstance(concept, ConceptVariation) and concept.include_subconcepts \
            and len(concept.concepts) == 1:
        graph.add((node, SH["class"], next(iter(concept.concepts))))
    elif concept is not None:
        graph.add((node, SH.node, write_variation(graph, concept)))
    for prop in variation.properties:
        _property_shape(graph, node, prop.path, prop.variation, prop.required, prop.comment)
    return node


def write_goal(graph: Graph, goal) -> Identifier:
    """A goal (EnvironmentVariation) as the contract's `kg:Goal` node shape."""
    node = goal.iri if goal.iri is not None else BNode()
    graph.bind("sh", str(SH))
    graph.bind("kg", str(KG._NS))
    graph.add((node, RDF.type, SH.NodeShape))
    graph.add((node, RDF.type, KG.Goal))
    graph.add((node, SH.targetClass, KG.Environment))
    if goal.comment:
        graph.add((node, RDFS.comment, Literal(goal.comment)))
    for element in goal.instance_variations:
        shape = BNode()
        graph.add((node, SH.property, shape))
        graph.add((shape, SH.path, KG.hasEntity))
        graph.add((shape, SH.qualifiedValueShape, write_instance_variation(graph, element)))
        graph.add((shape, SH.qualifiedMinCount, Literal(1)))
    return node


# --- reading ---------------------------------------------------------------------------------


class ShapeReader:
    """Reads variations from a shapes graph, naming the file and term in every error."""

    def __init__(self, graph: Graph, source: str | None = None):
        self.graph = graph
        self.source = source

    def fail(self, message: str, term=None):
        raise GoalFormatError(message, file=self.source, term=str(term) if term else None)

    def items(self, head: Identifier, key: URIRef) -> list[Identifier]:
        try:
            items = list(Collection(self.graph, head))
        except Exception:  # rdflib raises bare errors on broken lists
            self.fail(f"the value of {sh_name(key)} is not a well-formed RDF list")
        if head != RDF.nil and not items and (head, RDF.first, None) not in self.graph:
            self.fail(f"the value of {sh_name(key)} must be an RDF list ( ... )")
        return items

    def single(self, node: Identifier, key: URIRef) -> Identifier | None:
        values = list(self.graph.objects(node, key))
        if len(values) > 1:
            self.fail(f"a shape has {len(values)} values for {sh_name(key)}; give one", key)
        return values[0] if values else None

    def number(self, node: Identifier, key: URIRef) -> Decimal | None:
        term = self.single(node, key)
        if term is None:
            return None
        number = exact_number(term) if isinstance(term, Literal) else None
        if number is None or not number.is_finite():
            self.fail(f"{sh_name(key)} {term} is not a finite number", key)
        return number

    def path(self, shape: Identifier) -> tuple[URIRef, ...]:
        path = self.single(shape, SH.path)
        if path is None:
            self.fail("a property shape has no sh:path")
        if isinstance(path, URIRef):
            return (path,)
        steps = self.items(path, SH.path)
        if not steps or not all(isinstance(s, URIRef) for s in steps):
            self.fail("sh:path must be a property or a sequence ( p1 p2 ... ) of properties")
        return tuple(steps)

    def variation_types(self, node: Identifier) -> set[URIRef]:
        return {t for t in self.graph.objects(node, RDF.type) if t in VARIATION_TYPES}

    def variation(self, node: Identifier) -> Variation:
        """The variation a shape node expresses (value-level constraints only)."""
        g = self.graph
        types = self.variation_types(node)
        keys = {p for p in g.predicates(node, None) if str(p).startswith(str(SH))}
        unknown = keys - VARIATION_KEYS - META_KEYS - {SH.path, SH.minCount}
        if unknown:
            names = ", ".join(sorted(sh_name(k) for k in unknown))
            self.fail(f"uses {names}, which kgoal variations do not express", sorted(unknown)[0])
        if KG.radius in set(g.predicates(node, None)) or KG.BallZoneVariation in types \
                or KG.BoxZoneVariation in types:
            return self.zone(node, types)
        parts: list[Variation] = []
        bounds = [self.number(node, k) for k in BOUND_KEYS]
        if any(b is not None for b in bounds):
            parts.append(self.bounds(node, bounds, types))
        if SH["in"] in keys:
            members = self.items(self.single(node, SH["in"]), SH["in"])
            if not members and KG.FiniteSetVariation not in types:
                parts.append(Empty())
            else:
                parts.append(FiniteSet(self.scalar(m) for m in members))
        if SH.hasValue in keys:
            parts.append(Fixed(self.scalar(self.single(node, SH.hasValue))))
        for key, build in ((SH["or"], Union), (SH["and"], Intersection)):
            for head in g.objects(node, key):
                members = [self.variation(m) for m in self.items(head, key)]
                if KG.ConceptSetVariation in types and all(
                        isinstance(m, ConceptVariation) and m.include_subconcepts for m in members):
                    parts.append(ConceptVariation(
                        frozenset().union(*(m.concepts for m in members)), True))
                else:
                    parts.append(build(members))
        for inner in g.objects(node, SH["not"]):
            parts.append(Negation(self.variation(inner)))
        for concept in sorted(g.objects(node, SH["class"])):
            parts.append(ConceptVariation(concept, True))
        for shape in g.objects(node, SH.property):
            if self.path(shape) != (RDF.type,):
                self.fail("a nested shape may constrain only rdf:type (exact concepts); "
                          "put property variations on the instance variation")
            concepts = self.items(self.single(shape, SH["in"]), SH["in"])
            parts.append(ConceptVariation(concepts, include_subconcepts=False))
        for inner in g.objects(node, SH.node):
            parts.append(self.variation(inner))
        if not parts:
            return WholeDomain()
        return parts[0] if len(parts) == 1 else Intersection(parts)

    def bounds(self, node, bounds, types) -> Variation:
        min_in, min_ex, max_in, max_ex = bounds
        if min_in is not None and min_ex is not None:
            self.fail("a shape has both sh:minInclusive and sh:minExclusive; give one lower bound")
        if max_in is not None and max_ex is not None:
            self.fail("a shape has both sh:maxInclusive and sh:maxExclusive; give one upper bound")
        lower = min_in if min_in is not None else min_ex
        upper = max_in if max_in is not None else max_ex
        if min_in is not None and min_in == max_in and KG.ClosedIntervalVariation not in types:
            return Fixed(min_in)
        return Interval(lower, upper, min_in is not None, max_in is not None)

    def scalar(self, term: Identifier):
        if isinstance(term, Literal):
            number = exact_number(term)
            if number is not None:
                if not number.is_finite():
                    self.fail(f"{term} is not a finite number")
                return number
            if term.datatype == XSD.boolean:
                return bool(term.toPython())
            return str(term) if term.language is None else term
        if isinstance(term, BNode):
            self.fail("a blank node cannot be a fixed value")
        return term

    def zone(self, node: Identifier, types: set[URIRef]) -> Variation:
        inner = self.single(node, SH.node)
        reference = None
        axes: dict[URIRef, Variation] = {}
        has_sparql = False
        if inner is not None:
            has_sparql = (inner, SH.sparql, None) in self.graph
            for shape in self.graph.objects(inner, SH.property):
                path = self.path(shape)
                if path == (KG.reference,):
                    value = self.single(shape, SH.hasValue)
                    if not isinstance(value, URIRef):
                        self.fail("a zone's reference must be sh:hasValue of an entity IRI")
                    reference = value
                elif len(path) == 2 and path[0] == KG.pose and path[1] in AXES:
                    axes[path[1]] = self.variation(shape)
                else:
                    self.fail(f"a zone may constrain kg:reference and (kg:pose kg:x|y|z), "
                              f"not {' / '.join(short(p) for p in path)}")
        radius = self.number(node, KG.radius)
        if radius is not None or KG.BallZoneVariation in types:
            center = self.single(node, KG.center)
            if radius is None or center is None or not has_sparql:
                self.fail("a ball zone needs kg:center, kg:radius and its sh:sparql constraint")
            coords = [self.number(center, axis) for axis in AXES]
            if any(c is None for c in coords):
                self.fail("a ball zone's kg:center needs kg:x, kg:y and kg:z")
            return BallZone(reference, tuple(coords), radius)
        return BoxZone(reference, axes.get(KG.x), axes.get(KG.y), axes.get(KG.z))

    def property_variation(self, shape: Identifier) -> PropertyVariation:
        path = self.path(shape)
        min_count = self.single(shape, SH.minCount)
        required = min_count is not None and int(min_count) >= 1
        if min_count is not None and int(min_count) > 1:
            self.fail(f"sh:minCount {min_count} on {short(path[-1])}: properties here take one "
                      "value, so only sh:minCount 1 is meaningful", path[-1])
        comment = self.graph.value(shape, RDFS.comment)
        return PropertyVariation(path, self.variation(shape), required,
                                 str(comment) if comment is not None else None)

    def instance_variation(self, node: Identifier) -> InstanceVariation:
        g = self.graph
        keys = {p for p in g.predicates(node, None) if str(p).startswith(str(SH))}
        unknown = keys - INSTANCE_KEYS - META_KEYS
        if unknown:
            names = ", ".join(sorted(sh_name(k) for k in unknown))
            self.fail(f"instance variation {short(node)} uses {names}, which kgoal does not "
                      "express", sorted(unknown)[0])
        entity = self.single(node, SH.hasValue)
        if entity is not None and not isinstance(entity, URIRef):
            self.fail(f"instance variation {short(node)}: sh:hasValue must name an entity IRI")
        concept_parts: list[Variation] = [
            ConceptVariation(c, True) for c in sorted(g.objects(node, SH["class"]))
        ]
        concept_parts += [self.variation(n) for n in g.objects(node, SH.node)]
        for key, build in ((SH["or"], Union), (SH["and"], Intersection)):
            for head in g.objects(node, key):
                concept_parts.append(build(self.variation(m) for m in self.items(head, key)))
        concept_parts += [Negation(self.variation(n)) for n in g.objects(node, SH["not"])]
        concept = None
        if concept_parts:
            concept = concept_parts[0] if len(concept_parts) == 1 else Intersection(concept_parts)
        properties = []
        for shape in g.objects(node, SH.property):
            prop = self.property_variation(shape)
            if any(p.path == prop.path for p in properties):
                self.fail(f"instance variation {short(node)} constrains "
                          f"{' / '.join(short(p) for p in prop.path)} twice; combine the two with sh:and")
            if prop.path == (RDF.type,):
                concepts = self.items(self.single(shape, SH["in"]), SH["in"])
                concept = ConceptVariation(concepts, include_subconcepts=False)
                continue
            properties.append(prop)
        comment = g.value(node, RDFS.comment)
        return InstanceVariation(
            iri=node if isinstance(node, URIRef) else None,
            concept=concept,
            properties=tuple(properties),
            entity=entity,
            comment=str(comment) if comment is not None else None,
        )


def read_variation(graph: Graph, node: Identifier) -> Variation:
    return ShapeReader(graph).variation(node)

