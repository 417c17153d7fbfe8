"""A BDDL state as kgoal models it, and its environment graph.

A Scene holds the objects present and the atoms true among them (closed world: an atom not
held is false), with kgoal's rules kept on every change: an entity has one location (setting
`ontop a b` drops `inside a c`), one substance it is filled with (filling with water drops
being filled with juice; `filled` implies `contains`, and a container may contain several
substances), `nextto` holds both ways, and an object that stops being `real` leaves the scene
with every atom that names it. The importer builds the `:init` scene; the coverage benchmark
builds the scene in which every goal literal has been made true.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from rdflib import RDF, BNode, Graph, Literal

from kgoal.model.terms import KG
from kgoal.rdf.bddl.predicates import PREDICATES, SUBSTANCE_ROLES, Role
from kgoal.rdf.bddl.problem import Fact
from kgoal.rdf.bddl.sexpr import NotExpressible
from kgoal.rdf.bddl.terms import SYN, ActivityTerms

AtomKey = tuple[str, ...]  # (predicate, *objects)


@dataclass
class Scene:
    present: dict[str, str]  # object -> synset, for the entities in the world
    true: set[AtomKey] = field(default_factory=set)

    def copy(self) -> Scene:
        return Scene(dict(self.present), set(self.true))

    def holds(self, key: AtomKey, substances: frozenset[str]) -> bool:
        if key[0] == "real":
            return key[1] in self.present
        return key in self.true and all(a in self.present or a in substances for a in key[1:])

    def make(self, key: AtomKey, value: bool, synset_of: dict[str, str]) -> None:
        """Make one atom true or false, keeping the rules above."""
        name, args = key[0], key[1:]
        role = PREDICATES[name].role
        if role is Role.EXISTENCE:
            if value:
                self.present[args[0]] = synset_of[args[0]]
            else:
                self.present.pop(args[0], None)
                self.true = {k for k in self.true if args[0] not in k[1:]}
            return
        if not value:
            self.true.discard(key)
            if role is Role.NEIGHBOUR:
                self.true.discard((name, args[1], args[0]))
            elif role is Role.CONTENT:
                self.true.discard(("filled", *args))
            return
        if role is Role.LOCATION:
            self.true = {k for k in self.true
                         if not (PREDICATES[k[0]].role is Role.LOCATION and k[1] == args[0])}
        elif role is Role.NEIGHBOUR:
            self.true.add((name, args[1], args[0]))
        elif role is Role.FILLED:
            self.true = {k for k in self.true if not (k[0] == "filled" and k[1] == args[0])}
            self.true.add(("contains", *args))
        self.true.add(key)


    def self_related(self) -> bool:
        """Whether an object stands relative to itself (`ontop a a`), which BDDL's states may
        hold and no kgoal environment does."""
        return any(len(k) == 3 and k[1] == k[2] and PREDICATES[k[0]].role in (Role.LOCATION, Role.NEIGHBOUR)
                   for k in self.true)


def init_scene(terms: ActivityTerms) -> tuple[Scene, list[str]]:
    """The `:init` scene, and a note per kind of fact it leaves out (rooms, sources)."""
    problem = terms.problem
    future = {f.fact.args[0] for f in problem.init if f.fact.predicate.name == "future" and f.positive}
    scene = Scene({o: s for o, s in problem.objects.items()
                   if o not in future and not terms.is_substance(o)})
    left: dict[str, int] = {}
    located: dict[str, Fact] = {}
    for init in problem.init:
        fact = init.fact
        role = fact.predicate.role
        if role is Role.SCENE:
            if fact.predicate.name != "future":
                left[fact.predicate.name] = left.get(fact.predicate.name, 0) + 1
            continue
        check_roles(terms, fact, "init")
        if role is Role.LOCATION and init.positive:
            if fact.args[0] in located:
                first = located[fact.args[0]]
                raise NotExpressible(fact.predicate.name, fact.line, f"it gives {fact.args[0]} a second "
                                     f"location beside {first} (line {first.line}), and a kgoal entity "
                                     "has one", problem.file, section="init")
            located[fact.args[0]] = fact
        if init.positive:
            scene.make((fact.predicate.name, *fact.args), True, problem.objects)
    _refuse_location_loops(located, problem.file)
    notes = [f"left out {name} ({LEFT_OUT[name]}): {count} fact(s)" for name, count in sorted(left.items())]
    return scene, notes


def _refuse_location_loops(located: dict[str, Fact], file) -> None:
    """An init whose locations loop (`ontop a a`, or a on b on a) is no kgoal environment: an
    entity's place is found by following references to the world."""
    for start, fact in located.items():
        seen, obj = [start], fact.args[1]
        while obj in located and obj not in seen:
            seen.append(obj)
            obj = located[obj].args[1]
        if obj == start:
            loop = " -> ".join([*seen, start]) if len(seen) > 1 else f"{start} relative to itself"
            raise NotExpressible(fact.predicate.name, fact.line, f"its locations loop ({loop}), and a "
                                 "kgoal entity's place is found by following its references",
                                 file, section="init")


LEFT_OUT = {"inroom": "rooms are not objects", "insource": "kgoal has no source-of-substance property"}


def check_roles(terms: ActivityTerms, fact: Fact, where: str) -> None:
    """Substances only where a predicate takes one, entities everywhere else."""
    role = fact.predicate.role
    for index, arg in enumerate(fact.args):
        wants = role in SUBSTANCE_ROLES and index == 1
        if arg in terms.problem.objects and terms.is_substance(arg) != wants:
            kind = "a substance" if wants else "an object (not a substance)"
            raise NotExpressible(fact.predicate.name, fact.line, f"its argument {arg} should be {kind}",
                                 terms.problem.file, section=where)



def scene_graph(terms: ActivityTerms, scene: Scene, flags_false: set[AtomKey] = frozenset()) -> Graph:
    """The scene as one kg:Environment; `flags_false` are Boolean atoms written as false."""
    graph = Graph()
    graph.bind("kg", str(KG._NS))
    graph.bind("syn", str(SYN))
    graph.bind("env", str(terms.env))
    env = terms.environment
    graph.add((env, RDF.type, KG.Environment))
    for obj, synset in scene.present.items():
        graph.add((env, KG.hasEntity, terms.entity(obj)))
        graph.add((terms.entity(obj), RDF.type, SYN[synset]))
    for key in sorted(scene.true):
        if scene.holds(key, terms.substances):
            _add_atom(graph, terms, key)
    for key in sorted(flags_false):
        if key[1] in scene.present and key not in scene.true:
            graph.add((terms.entity(key[1]), PREDICATES[key[0]].term, Literal(False)))
    return graph


def _add_atom(graph: Graph, terms: ActivityTerms, key: AtomKey) -> None:
    predicate = PREDICATES[key[0]]
    subject = terms.entity(key[1])
    role = predicate.role
    if role is Role.FLAG:
        graph.add((subject, predicate.term, Literal(True)))
    elif role is Role.LOCATION:
        location = BNode()
        graph.add((subject, KG.location, location))
        graph.add((location, RDF.type, KG.Location))
        graph.add((location, KG.reference, terms.entity(key[2])))
        graph.add((location, KG.relation, predicate.term))
    elif role is Role.NEIGHBOUR:
        graph.add((subject, predicate.term, terms.entity(key[2])))
    elif role in (Role.SUBSTANCE, Role.CONTENT):
        graph.add((subject, predicate.term, SYN[terms.problem.objects[key[2]]]))
    elif role is Role.FILLED:
        graph.add((subject, KG.contentType, SYN[terms.problem.objects[key[2]]]))
        graph.add((subject, KG.isFilled, Literal(True)))
