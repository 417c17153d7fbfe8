"""Goal files: a `kg:Goal` node shape whose entity variations must be met by distinct entities.

Reading checks the goal against the ontology before anything runs, so a misspelt property is a
clear error instead of a constraint that silently matches nothing.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from rdflib import RDF, RDFS, Graph, Literal, URIRef
from rdflib.namespace import SH, XSD
from rdflib.term import Identifier

from kgoal.model.errors import GoalFormatError, UnknownTermError
from kgoal.model.files import write_graph
from kgoal.model.knowledge import Knowledge, short
from kgoal.model.terms import KG, KGOAL_NS
from kgoal.rdf.shacl import META_KEYS, ShapeReader, sh_name, write_goal
from kgoal.rdf.turtle import read_graph
from kgoal.variations.anchors import relates, universal_anchors
from kgoal.variations.entities import step_property
from kgoal.variations.instances import CollectionTypeA, EnvironmentVariation, InstanceVariation
from kgoal.variations.quantifiers import CountedPart, QuantifiedPart, Universal
from kgoal.variations.relations import part_relations


@dataclass(frozen=True)
class GoalDocument:
    """A goal as read from its file, with the shape nodes each part came from.

    The shape nodes let a SHACL report result (whose `sh:sourceShape` is a node of this graph)
    be traced back to the instance variation it checks.
    """

    goal: EnvironmentVariation
    graph: Graph
    node: Identifier
    source: str | None = None
    instance_nodes: tuple[Identifier, ...] = ()
    part_nodes: tuple[tuple[Identifier, ...], ...] = ()  # per counted/universal part: its
    # value shape, then the nodes of its evaluated shapes (a universal: the sh:and, S, R)

    @property
    def evaluated_nodes(self) -> tuple[Identifier, ...]:
        """The shape node of each of `goal.evaluated`, in its order."""
        return self.instance_nodes + tuple(n for nodes in self.part_nodes
                                           for n in (nodes[1:] or nodes))

    def variation_id(self, index: int) -> str:
        """The IRI (or `_:label` of a blank node) that names evaluated variation `index`."""
        return node_id(self.evaluated_nodes[index])

    def part_id(self, index: int) -> str:
        """The IRI or `_:label` that names counted or universal part `index` (its value shape)."""
        return node_id(self.part_nodes[index][0])


def node_id(node: Identifier) -> str:
    return str(node) if isinstance(node, URIRef) else f"_:{node}"


def read_goal(path: str | Path, knowledge: Knowledge, goal: str | None = None) -> GoalDocument:
    graph = read_graph(path)
    return goal_from_graph(graph, knowledge, source=str(path), goal=goal)


def goal_from_graph(graph: Graph, knowledge: Knowledge, source: str | None = None,
                    goal: str | None = None) -> GoalDocument:
    reader = ShapeReader(graph, source)
    goals = sorted(graph.subjects(RDF.type, KG.Goal), key=str)
    if goal is not None:
        node: Identifier = URIRef(goal)
        if node not in goals:
            raise GoalFormatError(f"no kg:Goal named {goal}", file=source)
    elif not goals:
        raise GoalFormatError("holds no kg:Goal (a goal file needs a node shape typed kg:Goal)",
                              file=source)
    elif len(goals) > 1:
        names = ", ".join(short(g) for g in goals)
        raise GoalFormatError(f"holds several kg:Goal shapes ({names}); choose one with --goal",
                              file=source)
    else:
        node = goals[0]
    check_goal_terms(graph, knowledge, source)
    _only_goals_have_targets(reader, goals)
    _only_keys(reader, node, GOAL_KEYS, f"goal {short(node)}")
    found: list[tuple[Identifier, InstanceVariation]] = []
    shared = parts_may_share(reader, node)
    # parts that may share have no one matched entity: sh:node naming a part is then read as
    # SHACL reads it, "satisfies that shape" (a nested instance variation)
    reader.goal_parts = frozenset() if shared else frozenset(
        t for s in graph.objects(node, SH.property) for t in graph.objects(s, SH.qualifiedValueShape))
    parts: list[tuple[tuple[Identifier, ...], QuantifiedPart]] = []
    for shape in graph.objects(node, SH.property):
        reader.check_shape(shape, "a property shape")
        _only_keys(reader, shape, ENTITY_SHAPE_KEYS, f"goal {short(node)}'s kg:hasEntity shape")
        path = reader.path(shape)
        if path != (KG.hasEntity,):
            raise GoalFormatError(
                f"goal {short(node)} constrains {short(path[0])}; a goal constrains the "
                "environment's entities through kg:hasEntity", file=source, term=str(path[0]))
        target = reader.single(shape, SH.qualifiedValueShape)
        if target is None:
            raise GoalFormatError(f"goal {short(node)}: a kg:hasEntity shape needs "
                                  "sh:qualifiedValueShape naming an instance variation", file=source)
        reader.check_shape(target, "an instance variation")
        part = read_part(reader, node, target, shape)
        if part is None:
            found.append((target, reader.instance_variation(target)))
        else:
            parts.append(part)
    if not found and not parts:
        raise GoalFormatError(f"goal {short(node)} has no instance variation "
                              "(sh:property [ sh:path kg:hasEntity ; sh:qualifiedValueShape ... ])",
                              file=source)
    collection = CollectionTypeA(v for _, v in found)
    elements = collection.elements
    relations = part_relations(elements, source, counted={n for nodes, _ in parts for n in nodes})
    if shared and (relations or any(relates(v) for _, p in parts for v in p.shapes)):
        raise GoalFormatError(
            f"goal {short(node)} says kg:partsMayShare and puts a part next to the entity matched "
            "to another part; the matched entity is one only when parts take distinct entities",
            file=source, term=str(KG.partsMayShare))
    universal_anchors(elements, [p for _, p in parts], source)
    instance_nodes = [next(n for n, v in found if v is e) for e in elements]
    comment = graph.value(node, RDFS.comment)
    goal_variation = EnvironmentVariation(
        node if isinstance(node, URIRef) else None, collection,
        comment=str(comment) if comment is not None else None, parts=tuple(p for _, p in parts),
        shared=shared)
    part_nodes = [next(n for n, p in parts if p is q) for q in goal_variation.parts]
    return GoalDocument(goal_variation, graph, node, source, tuple(instance_nodes),
                        tuple(part_nodes))


def parts_may_share(reader: ShapeReader, goal: Identifier) -> bool:
    """`kg:partsMayShare true` on the goal: its parts need not be met by distinct entities
    (SHACL's own reading of the parts side by side). One Boolean or nothing."""
    value = reader.single(goal, KG.partsMayShare)
    if value is None:
        return False
    if not isinstance(value, Literal) or value.datatype != XSD.boolean or \
            not isinstance(value.toPython(), bool):
        reader.fail(f"goal {short(goal)}: kg:partsMayShare takes true or false, not "
                    f"{value.n3() if isinstance(value, Literal) else short(value)}", KG.partsMayShare)
    return value.toPython()


def read_part(reader: ShapeReader, goal: Identifier, target: Identifier, shape: Identifier
              ) -> tuple[tuple[Identifier, ...], QuantifiedPart] | None:
    """A counted or universal part with the nodes of its shapes (part node first), or None for
    a plain one-entity part (`sh:qualifiedMinCount 1` alone)."""
    least = reader.count(shape, SH.qualifiedMinCount)
    most = reader.count(shape, SH.qualifiedMaxCount)
    shown = short(target) if isinstance(target, URIRef) else "a [ ... ] shape"
    what = f"goal {short(goal)}: the kg:hasEntity part on {shown}"
    if least is None and most is None:
        reader.fail(f"{what} needs sh:qualifiedMinCount (at least n entities) or "
                    "sh:qualifiedMaxCount (at most m)", SH.qualifiedMinCount)
    if least == 0:
        reader.fail(f"{what} has sh:qualifiedMinCount 0, which asks for nothing; leave it out "
                    "(with sh:qualifiedMaxCount) or give 1 or more", SH.qualifiedMinCount)
    if least is not None and most is not None and most < least:
        reader.fail(f"{what} asks for at least {least} and at most {most} entities, which no "
                    "environment can meet", SH.qualifiedMaxCount)
    pattern = universal_pattern(reader, target, what) if most is not None else None
    if pattern is not None:
        if least is not None or most != 0:
            reader.fail(f"{what} is a universal ([ sh:and ( S [ sh:not R ] ) ]), which is written "
                        "with sh:qualifiedMaxCount 0 and no sh:qualifiedMinCount", SH.qualifiedMaxCount)
        scope_node, requirement_node = pattern
        scope = reader.instance_variation(scope_node)
        requirement = reader.instance_variation(requirement_node)
        return ((target, scope_node, requirement_node),
                Universal(scope, requirement, target if isinstance(target, URIRef) else None))
    if least == 1 and most is None:
        return None
    return ((target,), CountedPart(reader.instance_variation(target), least or 0, most))


def universal_pattern(reader: ShapeReader, target: Identifier, what: str
                      ) -> tuple[Identifier, Identifier] | None:
    """The scope and requirement nodes of `[ sh:and ( S [ sh:not R ] ) ]`, or None when the
    shape is not an sh:and with an sh:not member; a near miss is refused, since it would read
    as some other set of entities than the universal it was meant to be."""
    lists = list(reader.graph.objects(target, SH["and"]))
    if len(lists) != 1:
        return None
    members = reader.items(lists[0], SH["and"])
    negations = [m for m in members if _only_sh(reader, m) == {SH["not"]}]
    if not negations:
        return None
    form = "a universal is written [ sh:and ( S [ sh:not R ] ) ] (scope S, requirement R)"
    if _only_sh(reader, target) != {SH["and"]}:
        reader.fail(f"{what}: {form}, with nothing else on the sh:and node", SH["and"])
    if len(members) != 2 or members[1] is not negations[0] or len(negations) != 1:
        reader.fail(f"{what}: {form}; its sh:and list must hold exactly the scope, then the "
                    f"sh:not of the requirement (found {len(members)} members)", SH["and"])
    inner = list(reader.graph.objects(negations[0], SH["not"]))
    if len(inner) != 1:
        reader.fail(f"{what}: {form}, with one sh:not", SH["not"])
    reader.check_shape(members[0], "a universal's scope")
    reader.check_shape(inner[0], "a universal's requirement")
    return members[0], inner[0]


def _only_sh(reader: ShapeReader, node: Identifier) -> set[URIRef]:
    """The SHACL parameters a node uses, besides the descriptive ones."""
    return {p for p in reader.graph.predicates(node, None)
            if str(p).startswith(str(SH))} - META_KEYS


# What the goal node and its kg:hasEntity shapes may say; anything else (sh:sparql, sh:not,
# sh:maxCount ...) would be ignored by one engine and obeyed by the other, so it is refused.
GOAL_KEYS = frozenset({SH.targetClass, SH.property}) | META_KEYS
ENTITY_SHAPE_KEYS = frozenset({SH.path, SH.qualifiedValueShape, SH.qualifiedMinCount,
                               SH.qualifiedMaxCount}) | META_KEYS


RELATIVE_KEYS = (KG.atLeastShareOf, KG.moreThanShareOf, KG.atMostShareOf, KG.lessThanShareOf)

TARGETS = (SH.targetClass, SH.targetNode, SH.targetSubjectsOf, SH.targetObjectsOf, SH.target)


def _only_goals_have_targets(reader: ShapeReader, goals: list[Identifier]) -> None:
    """A shape with a target is checked by a SHACL engine on its own; kgoal checks only goals,
    so such a shape elsewhere in the file would count for one engine and not the other."""
    for key in TARGETS:
        for shape in sorted(set(reader.graph.subjects(key, None)) - set(goals), key=str):
            reader.fail(f"shape {short(shape)} has {sh_name(key)} but is not a kg:Goal; only goals "
                        "may have targets (the rest are reached from a goal)", key)


def _only_keys(reader: ShapeReader, node: Identifier, allowed: frozenset, what: str) -> None:
    unknown = {p for p in reader.graph.predicates(node, None) if str(p).startswith(str(SH))} - allowed
    if unknown:
        names = ", ".join(sorted(sh_name(k) for k in unknown))
        reader.fail(f"{what} uses {names}, which kgoal goals do not express", sorted(unknown)[0])


def check_goal_terms(graph: Graph, knowledge: Knowledge, source: str | None) -> None:
    """Every kgoal term must exist, every path must be a property, every sh:class a concept."""
    for triple in graph:
        for term in triple:
            if isinstance(term, URIRef) and str(term).startswith(KGOAL_NS) \
                    and not knowledge.is_declared(term):
                raise UnknownTermError(f"uses {short(term)}, which the ontology does not declare",
                                       file=source, term=str(term))
    reader = ShapeReader(graph, source)
    for shape in set(graph.subjects(SH.path, None)):
        for prop in map(step_property, reader.path(shape)):
            if prop != RDF.type and prop not in knowledge.properties:
                raise UnknownTermError(f"constrains unknown property {short(prop)}",
                                       file=source, term=str(prop))
    for key in (*RELATIVE_KEYS, SH.lessThan, SH.lessThanOrEquals):
        for prop in graph.objects(None, key):
            if prop not in knowledge.properties:
                raise UnknownTermError(f"compares with {short(prop)} ({sh_name(key)}), which is "
                                       "not a property of the ontology", file=source, term=str(prop))
    for concept in graph.objects(None, SH["class"]):
        if concept not in knowledge.classes:
            raise UnknownTermError(f"asks for unknown concept {short(concept)}", file=source,
                                   term=str(concept))


def goal_to_graph(goal: EnvironmentVariation) -> Graph:
    graph = Graph()
    write_goal(graph, goal)
    return graph


def write_goal_file(goal: EnvironmentVariation, path: str | Path) -> None:
    """Write the goal in the contract's SHACL form, atomically."""
    write_graph(goal_to_graph(goal), path)

