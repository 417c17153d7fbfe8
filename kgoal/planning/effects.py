"""What the loaded skills can do to a property, read from their declared effects.

The quick proofs of unreachability and the search's estimate rest on assumptions about the
skills (liquid is only moved, never made or lost; capacities never change; each step raises
at most one entity's level). Which of them hold depends on the skills a user loads, so they are
derived here from the effects, once per plan, and every argument that needs one asks for it.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

from rdflib import RDF, URIRef

from kgoal.model.terms import KG
from kgoal.planning.skills import Effect, SkillDefinition, transfer_effects


@dataclass(frozen=True)
class Assumptions:
    """Facts about one set of skills that arguments about reachability may rest on."""

    changed: frozenset[URIRef]  # every property some effect changes
    conserved: frozenset[URIRef]  # numbers only moved between entities (every effect a transfer's)
    one_raised: frozenset[URIRef]  # no skill raises (or assigns) the number of two entities at once
    one_lowered: frozenset[URIRef]  # no skill lowers (or assigns) it on two entities at once
    per_entity: int  # the most properties one call changes on one entity

    def fixed(self, prop: URIRef) -> bool:
        return prop not in self.changed

    @cached_property  # asked for every entity of every state the search estimates
    def liquid_conserved(self) -> bool:
        """Liquid is only moved between containers, and their capacities stay as they are."""
        return KG.contentLevel in self.conserved and self.fixed(KG.contentVolume)

    @property
    def concepts_fixed(self) -> bool:
        return self.fixed(RDF.type)


LIQUID_CONSERVED = ("the loaded skills only move liquid between containers, none makes or "
                    "removes any, and no skill changes a capacity")


def assumptions(skills) -> Assumptions:
    skills = tuple(skills)
    changed = frozenset(e.prop for s in skills for e in s.effects)
    moved: set[Effect] = set()
    for skill in skills:
        transfer = transfer_effects(skill)
        if transfer is not None:
            moved |= {transfer.increase, transfer.decrease}
    conserved = frozenset(p for p in changed
                          if all(e in moved for s in skills for e in s.changes(p)))
    return Assumptions(
        changed, conserved,
        frozenset(p for p in changed if all(_count(s, p, KG.Increase) <= 1 for s in skills)),
        frozenset(p for p in changed if all(_count(s, p, KG.Decrease) <= 1 for s in skills)),
        max((_per_entity(s) for s in skills), default=1))


def _count(skill: SkillDefinition, prop: URIRef, direction: URIRef) -> int:
    """Entities whose `prop` one call of the skill can move in `direction` (an assignment can
    move it either way)."""
    return len({e.parameter for e in skill.changes(prop) if e.direction in (direction, KG.Assign)})


def _per_entity(skill: SkillDefinition) -> int:
    by_parameter: dict[str | None, set] = {}
    for effect in skill.effects:
        by_parameter.setdefault(effect.parameter, set()).add(effect.prop)
    return max((len(props) for props in by_parameter.values()), default=1)
