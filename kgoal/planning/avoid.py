"""Steps the planner must not use again: what a run saw fail, as facts the next plan respects.

An `Avoided` names a skill and the entities bound to some of its parameters. A step matches it
when it calls that skill with every one of those bindings; its amounts and destination places
do not matter (a pour of 0.17 L from B into C1 matches an avoided pour from B into C1: a gripper
too narrow for B fails at any amount). Naming fewer bindings avoids more: a pour from B into
anything. A run that sees a step fail passes `Avoided.of(step, reason)` to the next `plan`.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass

from rdflib import URIRef

from kgoal.model.errors import KGoalError
from kgoal.model.knowledge import local, short
from kgoal.model.terms import KG
from kgoal.planning.steps import Step

# how a person names a call of a skill; the fields are parameter names
PHRASES = {
    KG.Pouring: "a pour from {source} into {target}",
    KG.Scooping: "a scoop with {utensil} from {source} into {target}",
    KG.OpeningContainer: "opening {container}",
    KG.PickAndPlace: "a move of {object}",
}


@dataclass(frozen=True)
class Avoided:
    """A (skill, entity bindings) the planner must not generate, with why it failed."""

    skill: URIRef
    bindings: tuple[tuple[str, URIRef], ...]
    reason: str

    def __post_init__(self):
        if not isinstance(self.skill, URIRef):
            raise KGoalError(f"an avoided step names its skill by IRI, not {self.skill!r}")
        for name, value in self.bindings:
            if not isinstance(value, URIRef):
                raise KGoalError(f"an avoided step binds entities only; {name} is {value!r}")
        object.__setattr__(self, "bindings", tuple(sorted(self.bindings)))

    @classmethod
    def of(cls, step: Step, reason: str) -> Avoided:
        """The step's skill and entity arguments (its amounts and places left out)."""
        return cls(step.skill.iri, tuple((k, v) for k, v in step.arguments if isinstance(v, URIRef)),
                   reason)

    def matches(self, step: Step) -> bool:
        return step.skill.iri == self.skill and all(b in step.arguments for b in self.bindings)

    def describe(self) -> str:
        """As a person would say it: "a pour from B into C1"."""
        names = {k: short(v) for k, v in self.bindings}
        try:
            return PHRASES[self.skill].format_map(names)
        except KeyError:
            shown = ", ".join(f"{k}={v}" for k, v in names.items())
            return f"{local(self.skill)}({shown})"

    def to_json(self) -> dict:
        return {"skill": str(self.skill), "parameters": {k: str(v) for k, v in self.bindings},
                "reason": self.reason}


def first_match(avoid: Iterable[Avoided], step: Step) -> Avoided | None:
    return next((a for a in avoid if a.matches(step)), None)


def avoided_entities(avoid: Iterable[Avoided]) -> frozenset[URIRef]:
    """Entities some avoided step binds: they are no longer interchangeable with their twins."""
    return frozenset(v for a in avoid for _, v in a.bindings)


def explain_avoided(hits: Iterable[Avoided]) -> str:
    """Why the plans that are left do not reach the goal: the failed steps they would need."""
    hits = sorted(hits, key=lambda a: (a.describe(), a.reason))
    if len(hits) == 1:
        return f"every plan left needs {hits[0].describe()}, which failed: {hits[0].reason}"
    return ("every plan left needs one of the steps that failed: "
            + "; ".join(f"{a.describe()} ({a.reason})" for a in hits))
