"""Variations <-> SHACL shapes, in both directions, exactly.

The goal-file form is plain SHACL any engine can run (DESIGN.md, "Goal file"). Writing adds
`rdf:type kg:<Kind>Variation` to each variation node: SHACL engines ignore it, and it lets the
reader tell apart forms that SHACL cannot (a fixed number and a degenerate closed interval are
both min = max inclusive), so `read_variation(write_variation(v)) == v`. Hand-written shapes
without those types are read by their structure. Each kind writes and reads its own parameters
(`kgoal.variations`); this module walks the graph and asks the kinds' registry who reads what.
"""

from __future__ import annotations

from collections.abc import Iterable
from decimal import Decimal

from rdflib import RDF, RDFS, BNode, Graph, Literal, URIRef
from rdflib.collection import Collection
from rdflib.namespace import SH, XSD
from rdflib.term import Identifier

from kgoal.model.errors import GoalFormatError
from kgoal.model.knowledge import short
from kgoal.model.limits import MAX_NESTING
from kgoal.model.terms import KG
from kgoal.model.values import exact_number, show_literal, value_problem
from kgoal.variations.algebra import KINDS, KindRegistry
from kgoal.variations.base import META_PARAMETERS, Variation, sh_name
from kgoal.variations.entities import InversePath
from kgoal.variations.extremes import WholeDomain
from kgoal.variations.instances import InstanceVariation
from kgoal.variations.logic import Intersection
from kgoal.variations.relations import read_matched_reference

__all__ = ["META_KEYS", "ShapeReader", "ShapeWriter", "read_variation", "sh_name",
           "to_term", "write_goal", "write_variation"]

META_KEYS = META_PARAMETERS
# Keys of a property shape itself. sh:sparql is not one: the native engine cannot run it, so a
# goal using it would get different answers from the two engines (zones write theirs elsewhere).
SHAPE_KEYS = frozenset({SH.path, SH.minCount})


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


class ShapeWriter:
    """Adds variations to a shapes graph; each kind writes its own parameters through it."""

    def __init__(self, graph: Graph, kinds: KindRegistry = KINDS):
        self.graph = graph
        self.kinds = kinds

    def add(self, subject: Identifier, predicate: URIRef, obj: Identifier) -> None:
        self.graph.add((subject, predicate, obj))

    def term(self, value) -> Identifier:
        return to_term(value)

    def list(self, items: Iterable[Identifier]) -> Identifier:
        items = list(items)
        if not items:
            return RDF.nil
        head = BNode()
        Collection(self.graph, head, items)
        return head

    def _step(self, step: URIRef) -> Identifier:
        """A path step as SHACL writes it: the property, or `[ sh:inversePath p ]`."""
        if not isinstance(step, InversePath):
            return step
        node = BNode()
        self.add(node, SH.inversePath, step.prop)
        return node

    def variation(self, variation: Variation, node: Identifier | None = None) -> Identifier:
        """Add the SHACL constraints of `variation` to `node` (a new blank node by default)."""
        if not self.kinds.knows(type(variation)):
            raise GoalFormatError(f"{type(variation).__name__} is not a registered variation kind, "
                                  "so its SHACL form could not be read back")
        node = BNode() if node is None else node
        self.add(node, RDF.type, variation.kind)
        variation.write_shacl(self, node)
        return node

    def property_shape(self, owner: Identifier, path: tuple[URIRef, ...], variation: Variation,
                       required: bool, comment: str | None = None) -> Identifier:
        shape = BNode()
        self.add(owner, SH.property, shape)
        if comment:
            self.add(shape, RDFS.comment, Literal(comment))
        steps = [self._step(p) for p in path]
        self.add(shape, SH.path, steps[0] if len(steps) == 1 else self.list(steps))
        if required:
            self.add(shape, SH.minCount, Literal(1))
        self.variation(variation, shape)
        return shape


def write_variation(graph: Graph, variation: Variation, node: Identifier | None = None
                    ) -> Identifier:
    """Add the SHACL constraints of `variation` to `node` (a new blank node by default)."""
    return ShapeWriter(graph).variation(variation, node)


def write_goal(graph: Graph, goal) -> Identifier:
    """A goal (EnvironmentVariation) as the contract's `kg:Goal` node shape."""
    graph.bind("sh", str(SH))
    graph.bind("kg", str(KG._NS))
    return ShapeWriter(graph).variation(goal, goal.iri if goal.iri is not None else BNode())


# --- reading ---------------------------------------------------------------------------------


class ShapeReader:
    """Reads variations from a shapes graph, naming the file and term in every error."""

    def __init__(self, graph: Graph, source: str | None = None, kinds: KindRegistry = KINDS):
        self.graph = graph
        self.source = source
        self.kinds = kinds
        self._open: list[Identifier] = []  # the shapes being read, outermost first
        self.goal_parts: frozenset[Identifier] = frozenset()  # a goal's part shapes (relations)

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
            self.fail(f"{sh_name(key)} {_shown(term)} {_number_problem(term)}", key)
        return number

    def count(self, node: Identifier, key: URIRef) -> int | None:
        """A cardinality (sh:minCount, sh:qualifiedMinCount): a whole number, 0 or more, written
        as an integer literal (SHACL engines refuse `2e0` or `2.0` there)."""
        number = self.number(node, key)
        if number is None:
            return None
        if number < 0 or number != number.to_integral_value():
            self.fail(f"{sh_name(key)} {number} must be a whole number, 0 or more", key)
        term = self.single(node, key)
        if not isinstance(term.toPython(), int):
            self.fail(f"{sh_name(key)} {_shown(term)} must be written as an integer "
                      f"({number.normalize():f}, an xsd:integer), as SHACL requires", key)
        return int(number)

    def path(self, shape: Identifier) -> tuple[URIRef, ...]:
        path = self.single(shape, SH.path)
        if path is None:
            self.fail("a property shape has no sh:path")
        if isinstance(path, URIRef):
            return (path,)
        inverse = self.inverse_step(path)
        if inverse is not None:
            return (inverse,)
        steps = [self.inverse_step(s) or s for s in self.items(path, SH.path)]
        if not steps or not all(isinstance(s, URIRef) for s in steps):
            self.fail("sh:path must be a property, [ sh:inversePath p ] or a sequence ( p1 p2 ... ) "
                      "of those")
        return tuple(steps)

    def inverse_step(self, node: Identifier) -> InversePath | None:
        """`[ sh:inversePath p ]` as a step, or None when the node is not one."""
        if not isinstance(node, BNode):
            return None
        props = list(self.graph.objects(node, SH.inversePath))
        if not props:
            return None
        if len(props) != 1 or not isinstance(props[0], URIRef) or \
                set(self.graph.predicates(node, None)) != {SH.inversePath}:
            self.fail("sh:inversePath takes one property, alone on its node")
        return InversePath(props[0])

    def types(self, node: Identifier) -> set[URIRef]:
        return set(self.graph.objects(node, RDF.type))

    def scalar(self, term: Identifier):
        if isinstance(term, Literal):
            number = exact_number(term)
            if number is not None:
                if not number.is_finite():
                    self.fail(f"{_shown(term)} {_number_problem(term)}")
                return number
            if term.datatype == XSD.boolean:
                return bool(term.toPython())
            return str(term) if term.language is None else term
        if isinstance(term, BNode):
            self.fail("a blank node cannot be a fixed value")
        return term

    def parts(self, node: Identifier, only: frozenset[URIRef] | None = None) -> list[Variation]:
        """The variations the node's parameters express, one or more per kind that reads them."""
        present = {p for p in self.graph.predicates(node, None) if p in self.kinds.parameters}
        if only is not None:
            present &= only
        found: list[Variation] = []
        for form in self.kinds.forms_for(present, self.types(node)):
            found += form.read(self, node)
        return found

    def variation(self, node: Identifier) -> Variation:
        """The variation a shape node expresses (value-level constraints only).

        Shapes nest (sh:not, sh:and, sh:or, sh:node); a shape that contains itself or nests
        deeper than MAX_NESTING is refused here, before reading it could recurse without end.
        A goal's part named here is a relation to the entity matched to it (form 6)."""
        if node in self.goal_parts:
            # only a property shape of a part itself, not one inside sh:or, sh:not or a
            # nested shape, where "the entity matched" would silently read as any entity
            return read_matched_reference(self, self._open[0] if len(self._open) == 1 else None, node)
        if node in self._open:
            self.fail(f"shape {_shown(node)} contains itself (through sh:not, sh:and, sh:or or "
                      "sh:node), so it describes no set of values", node)
        if len(self._open) >= MAX_NESTING:
            self.fail(f"shapes nest more than {MAX_NESTING} deep", node)
        self.check_shape(node)
        self._open.append(node)
        try:
            return self._variation(node)
        finally:
            self._open.pop()

    def check_shape(self, node: Identifier, role: str = "a shape") -> None:
        """`node` can be a shape: an IRI or blank node the file describes (a literal, or an
        IRI with no triples, would otherwise read as the whole domain: "anything")."""
        if isinstance(node, Literal):
            self.fail(f"{_shown(node)} is a literal where {role} is expected", node)
        if node != RDF.nil and (node, None, None) not in self.graph:
            self.fail(f"{_shown(node)} is used as {role}, but the file does not describe it", node)

    def _variation(self, node: Identifier) -> Variation:
        keys = {p for p in self.graph.predicates(node, None) if str(p).startswith(str(SH))}
        unknown = keys - self.kinds.parameters - META_KEYS - SHAPE_KEYS
        if unknown:
            names = ", ".join(sorted(sh_name(k) for k in unknown))
            self.fail(f"uses {names}, which kgoal variations do not express", sorted(unknown)[0])
        parts = self.parts(node)
        if not parts:
            return WholeDomain()
        return parts[0] if len(parts) == 1 else Intersection(parts)

    def instance_variation(self, node: Identifier) -> InstanceVariation:
        return InstanceVariation.read_shacl(self, node)


def _shown(term: Identifier) -> str:
    return show_literal(term) if isinstance(term, Literal) else short(term)


def _number_problem(term: Identifier) -> str:
    if isinstance(term, Literal) and exact_number(term) is not None:
        return value_problem(term) or "is not a finite number"
    return "is not a finite number"


def read_variation(graph: Graph, node: Identifier) -> Variation:
    return ShapeReader(graph).variation(node)
