"""The IRIs an imported activity uses and what kind of thing each of its objects is.

Synsets are classes in one shared namespace (`syn:cup.n.01`); an activity's objects are
entities in its own (`env:cup.n.01_1`), except substances (water, dust, a stain), which BDDL
declares as objects but kgoal treats as concepts: the values of kg:contentType and
kg:coveredWith, used as individuals (OWL 2 punning) as kg:Milk is.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

from rdflib import Namespace, URIRef

from kgoal.rdf.bddl.predicates import CONTAINER_ROLES
from kgoal.rdf.bddl.problem import Formula, Junction, Not, Pairs, Problem, Quantified
from kgoal.rdf.bddl.sexpr import BddlError
from kgoal.rdf.bddl.synsets import Synsets

SYN = Namespace("https://w3id.org/kgoal/bddl/synset#")
BASE = "https://w3id.org/kgoal/bddl/"


@dataclass(frozen=True)
class ActivityTerms:
    problem: Problem
    synsets: Synsets

    @cached_property
    def env(self) -> Namespace:
        return Namespace(f"{BASE}{self.problem.name}/env#")

    @cached_property
    def goal_ns(self) -> Namespace:
        return Namespace(f"{BASE}{self.problem.name}/goal#")

    @cached_property
    def environment(self) -> URIRef:
        return self.env["state"]

    @cached_property
    def module(self) -> URIRef:
        return URIRef(f"{BASE}{self.problem.name}/synsets")

    def synset(self, name: str) -> URIRef:
        return SYN[name]

    def entity(self, obj: str) -> URIRef:
        return self.env[obj]

    @cached_property
    def substances(self) -> frozenset[str]:
        """The objects that are substances (every one of them a different synset)."""
        found = {o for o, s in self.problem.objects.items() if self.synsets.is_substance(s)}
        seen: dict[str, str] = {}
        for obj in sorted(found):
            synset = self.problem.objects[obj]
            if synset in seen:
                raise BddlError(f"declares two objects of substance {synset} ({seen[synset]}, {obj}); "
                                "kgoal names a substance by its concept, so they would be one",
                                file=self.problem.file)
            seen[synset] = obj
        return frozenset(found)

    def is_substance(self, obj: str) -> bool:
        return obj in self.substances

    @cached_property
    def used_synsets(self) -> list[str]:
        """The synsets of the objects and of every quantified variable, in first-use order."""
        used = dict.fromkeys(self.problem.objects.values())
        for synset in _quantified(self.problem.goal):
            used.setdefault(synset)
        return list(used)

    @cached_property
    def container_synsets(self) -> frozenset[str]:
        """Synsets whose members hold a substance in the init or the goal (kg:Container, the
        domain of kg:contentType)."""
        found = set()
        types = dict(self.problem.objects)
        for init in self.problem.init:
            if init.fact.predicate.role in CONTAINER_ROLES:
                found.add(types[init.fact.args[0]])
        for fact, scope in _facts(self.problem.goal, {}):
            if fact.predicate.role in CONTAINER_ROLES:
                subject = fact.args[0]
                found.add(scope.get(subject) or types[subject])
        return frozenset(found)


def _quantified(formula: Formula):
    if isinstance(formula, Quantified):
        yield formula.synset
        yield from _quantified(formula.body)
    elif isinstance(formula, Pairs):
        yield formula.synset1
        yield formula.synset2
        yield from _quantified(formula.body)
    elif isinstance(formula, Junction):
        for item in formula.items:
            yield from _quantified(item)
    elif isinstance(formula, Not):
        yield from _quantified(formula.body)


def _facts(formula: Formula, scope: dict[str, str]):
    """Every fact of the formula with the synsets of the variables bound around it."""
    if isinstance(formula, Quantified):
        yield from _facts(formula.body, {**scope, formula.var: formula.synset})
    elif isinstance(formula, Pairs):
        yield from _facts(formula.body, {**scope, formula.var1: formula.synset1,
                                         formula.var2: formula.synset2})
    elif isinstance(formula, Junction):
        for item in formula.items:
            yield from _facts(item, scope)
    elif isinstance(formula, Not):
        yield from _facts(formula.body, scope)
    else:
        yield formula, scope
