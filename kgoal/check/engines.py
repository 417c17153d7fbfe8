"""Validation engines: which entities fail which instance variation, and by which constraint.

Both engines answer the same question in one pass over all (variation, entity) pairs and
return the same `MembershipReport`:

* `PyShaclEngine` — the reference. One pyshacl run validates every instance variation against
  every entity (each variation shape gets `sh:targetObjectsOf kg:hasEntity`), with the ontology
  as `ont_graph` so `sh:class` sees the concept hierarchy; every report result becomes a
  `Violation`. The goal shape rides along, giving plain SHACL's own verdict (which does not
  demand distinct entities).
* `NativeEngine` — the fast path. It evaluates the variation algebra directly on the
  environment's nodes and names the SHACL constraint component each failure corresponds to,
  so its report can be compared result by result with pyshacl's (a test does).
"""

from __future__ import annotations

from collections import defaultdict
from dataclasses import dataclass, field
from typing import Any, NamedTuple, Protocol

from rdflib import RDF, Graph, Literal, URIRef
from rdflib.namespace import SH
from rdflib.term import Identifier

from kgoal.model.environment import Environment, Node
from kgoal.model.errors import KGoalError
from kgoal.model.knowledge import Knowledge
from kgoal.model.terms import KG
from kgoal.model.values import exact_number
from kgoal.rdf.goals import GoalDocument
from kgoal.rdf.shacl import ShapeReader
from kgoal.variations.base import Variation
from kgoal.variations.concepts import concept_component
from kgoal.variations.entities import linked, needs_environment
from kgoal.variations.instances import PropertyVariation

IDENTITY, CONCEPT, PROPERTY = "identity", "concept", "property"


class Violation(NamedTuple):
    """One failed constraint: variation `index` fails on `entity` (a SHACL report result).

    A NamedTuple rather than a dataclass: a large environment makes tens of thousands.
    """

    index: int
    entity: URIRef
    aspect: str  # identity | concept | property
    component: URIRef
    path: tuple[URIRef, ...] | None = None
    value: Any = None
    message: str = ""

    @property
    def key(self) -> tuple:
        """What two engines must agree on."""
        return (self.index, self.entity, self.aspect, self.path,
                self.component if self.aspect == PROPERTY else None)


@dataclass
class MembershipReport:
    """Failures per (variation index, entity); a pair with no entry is a member.

    `excluded` records pairs ruled out by identity or concept alone, as the failing aspect and
    component, without building a Violation for each of thousands of wrong-concept entities.
    """

    engine: str
    entities: tuple[URIRef, ...]
    variation_count: int
    violations: dict[tuple[int, URIRef], list[Violation]] = field(default_factory=dict)
    excluded: dict[tuple[int, URIRef], tuple[tuple[str, URIRef], ...]] = field(default_factory=dict)
    shacl_conforms: bool | None = None

    def members(self, index: int) -> list[URIRef]:
        return [e for e in self.entities
                if (index, e) not in self.violations and (index, e) not in self.excluded]

    def violations_of(self, index: int, entity: URIRef) -> list[Violation]:
        found = list(self.violations.get((index, entity), ()))
        excluded = [Violation(index, entity, aspect, component)
                    for aspect, component in self.excluded.get((index, entity), ())]
        return excluded + found

    def keys(self) -> set[tuple]:
        return {v.key for (i, e) in {*self.violations, *self.excluded}
                for v in self.violations_of(i, e)}


class ValidationEngine(Protocol):
    name: str

    def evaluate(self, env: Environment, doc: GoalDocument, knowledge: Knowledge) -> MembershipReport:
        ...


# --- native ----------------------------------------------------------------------------------


def _component(name: str) -> URIRef:
    return SH[f"{name}ConstraintComponent"]


MIN_COUNT, HAS_VALUE, CLASS, NODE, SPARQL = (_component(n) for n in
                                             ("MinCount", "HasValue", "Class", "Node", "SPARQL"))


def value_components(value: Any, variation: Variation, knowledge: Knowledge) -> list[URIRef]:
    """The SHACL components a non-member value violates, as the shape writer expresses them."""
    if variation.contains(value, knowledge):
        return []
    return list(variation.components(value, knowledge))


def property_violations(index: int, node: Node, prop: PropertyVariation, knowledge: Knowledge
                        ) -> list[Violation]:
    values = prop.values(node)
    out: list[Violation] = []
    if not values and prop.required:
        out.append(Violation(index, node.id, PROPERTY, MIN_COUNT, prop.path))
    if prop.variation.counts_values:
        if not prop.variation.counts(values, knowledge):
            out.append(Violation(index, node.id, PROPERTY,
                                 prop.variation.components(values, knowledge)[0], prop.path))
        return out
    if prop.variation.demands_a_value:
        if not any(prop.variation.contains(v, knowledge) for v in values):
            out.append(Violation(index, node.id, PROPERTY, HAS_VALUE, prop.path))
        return out
    for value in values:
        for component in value_components(value, prop.variation, knowledge):
            out.append(Violation(index, node.id, PROPERTY, component, prop.path, value))
    return out


class _PropertyOutcomes:
    """`property_violations` remembered per property variation and values reached.

    The values of a large environment are a few shared objects (the reader makes one object per
    distinct literal), so the same question is asked thousands of times. The key is the values'
    identities, and an answer keeps which value each violation is about, so a violation names
    the entity's own value exactly as computing it afresh would."""

    def __init__(self, knowledge: Knowledge):
        self.knowledge = knowledge
        self.answers: dict[tuple, tuple] = {}

    def violations(self, index: int, node: Node, position: int, prop: PropertyVariation
                   ) -> list[Violation]:
        values = node.values_at(prop.path)
        key = (position, *map(id, values))
        answer = self.answers.get(key)
        if answer is None:
            found = property_violations(index, node, prop, self.knowledge)
            answer = self.answers[key] = tuple(
                (v.component, next((i for i, x in enumerate(values) if x is v.value), None))
                for v in found)
            if any(i is None and v.value is not None for (_, i), v in zip(answer, found, strict=True)):
                del self.answers[key]  # a value not among those reached: never reuse it
                return found
        entity, path = node.id, prop.path
        return [Violation(index, entity, PROPERTY, component, path, None if i is None else values[i])
                for component, i in answer]


class NativeEngine:
    """kgoal's own evaluator of the variation algebra: same answers as pyshacl, much faster.

    Identity and concept are decided once per concept set; only entities they admit have their
    properties checked. `complete=True` also reports the property constraints of excluded
    entities, exactly as pyshacl does (the cross-check uses it).
    """

    name = "native"

    def __init__(self, complete: bool = False):
        self.complete = complete

    def evaluate(self, env: Environment, doc: GoalDocument, knowledge: Knowledge) -> MembershipReport:
        variations = doc.goal.evaluated
        report = MembershipReport(self.name, tuple(env.entities), len(variations))
        violations, excluded = report.violations, report.excluded
        nodes = list((linked(env.entities) if needs_environment(variations) else env.entities).values())
        for index, variation in enumerate(variations):
            concept, pinned = variation.concept, variation.entity
            component = concept_component(concept)
            properties, bounds = tuple(enumerate(variation.properties)), variation.bounds
            outcomes = _PropertyOutcomes(knowledge)
            admitted: dict[frozenset, bool] = {}
            whole = concept is not None and concept.node_level  # judged on the node, not cached
            wrong_concept = ((CONCEPT, component),)  # one tuple each, shared by every entry
            other_entity = ((IDENTITY, HAS_VALUE),)
            other_and_wrong = other_entity + wrong_concept
            for node in nodes:
                ok = True
                if whole:
                    ok = concept.contains(node, knowledge)
                elif concept is not None:
                    ok = admitted.get(node.types)
                    if ok is None:
                        ok = admitted[node.types] = concept.contains(node.types, knowledge)
                if pinned is not None and node.id != pinned:
                    reasons = other_entity if ok else other_and_wrong
                else:
                    reasons = None if ok else wrong_concept
                if reasons is not None:
                    excluded[(index, node.id)] = reasons
                    if not self.complete:
                        continue
                found = [v for position, p in properties
                         for v in outcomes.violations(index, node, position, p)]
                if bounds:
                    found += [Violation(index, node.id, PROPERTY, b.component, (b.path,))
                              for b in bounds if not b.contains(node)]
                if found:
                    violations[(index, node.id)] = found
        return report


# --- pyshacl ---------------------------------------------------------------------------------


class PyShaclEngine:
    """The reference: pyshacl over the environment graph, one run for all variations."""

    name = "pyshacl"

    def evaluate(self, env: Environment, doc: GoalDocument, knowledge: Knowledge) -> MembershipReport:
        import pyshacl  # heavy import: only when this engine runs

        shapes = Graph()
        shapes += doc.graph
        reader = ShapeReader(doc.graph, doc.source)
        # a shape node may serve several evaluated variations (a universal's scope reused)
        owner: dict[Identifier, list[tuple[int, str, tuple | None]]] = defaultdict(list)
        for index, node in enumerate(doc.evaluated_nodes):
            shapes.add((node, SH.targetObjectsOf, KG.hasEntity))
            owner[node].append((index, CONCEPT, None))
            for shape in doc.graph.objects(node, SH.property):
                path = reader.path(shape)
                owner[shape].append((index, CONCEPT, None) if path == (RDF.type,) else
                                    (index, PROPERTY, path))
        data = env.to_graph(knowledge)
        _, results_graph, _ = pyshacl.validate(
            data, shacl_graph=shapes, ont_graph=knowledge.hierarchy_graph, inference="none",
            abort_on_first=False, allow_warnings=True, advanced=False, meta_shacl=False,
        )
        report = MembershipReport(self.name, tuple(env.entities), len(doc.evaluated_nodes),
                                  shacl_conforms=True)
        grouped: dict[tuple[int, URIRef], list[Violation]] = defaultdict(list)
        # Only top-level results: nested ones (sh:detail, from sh:node) explain their parent.
        for result in results_graph.objects(None, SH.result):
            source = results_graph.value(result, SH.sourceShape)
            focus = results_graph.value(result, SH.focusNode)
            component = results_graph.value(result, SH.sourceConstraintComponent)
            message = results_graph.value(result, SH.resultMessage)
            if focus == env.iri:
                report.shacl_conforms = False
                continue
            if source not in owner:
                raise KGoalError(f"pyshacl reported a result for a shape kgoal did not write "
                                 f"({source}); the goal uses SHACL kgoal cannot explain")
            value = results_graph.value(result, SH.value)
            for index, aspect, path in owner[source]:
                if aspect == CONCEPT and component == HAS_VALUE:
                    aspect = IDENTITY
                elif aspect == CONCEPT and component == SPARQL:
                    aspect = PROPERTY  # a next-to constraint: the entity's own place, not its concept
                grouped[(index, focus)].append(Violation(
                    index, focus, aspect, component, path, _python(value),
                    str(message) if message is not None else ""))
        report.violations = dict(grouped)
        return report


def _python(term):
    if isinstance(term, Literal):
        number = exact_number(term)
        if number is not None:
            return number
        return term.toPython()
    return term


ENGINES = {"native": NativeEngine, "pyshacl": PyShaclEngine}


def engine_named(name: str) -> ValidationEngine:
    try:
        return ENGINES[name]()
    except KeyError:
        raise KGoalError(f"unknown engine {name!r}; choose one of {', '.join(ENGINES)}") from None

