"""The joint search's fragment: which problems its moves, sub-plans and estimate model.

The joint search is optimal and its exhausted search a proof only for the problems its moves
can express. Which those are is decided here, once, so that the default planner knows when to
hand a problem to the general backend (`fallback`) instead of answering it with a search that
would miss plans or prove too much. `outside_joint` is that boundary; everything it does not
name is inside, and a change to the moves that models more narrows it here.
"""

from __future__ import annotations

from rdflib import RDF

from kgoal.model.environment import Environment
from kgoal.model.knowledge import Knowledge, local
from kgoal.model.terms import KG
from kgoal.planning.effects import Assumptions, assumptions
from kgoal.planning.moves import location_target
from kgoal.planning.problem import bindable
from kgoal.planning.skills import SkillDefinition, transfer_effects
from kgoal.variations.algebra import FiniteSet, Fixed, InstanceVariation, PropertyVariation, same_value
from kgoal.variations.intervals import interval_set, is_numeric
from kgoal.variations.quantifiers import CountedPart, Universal
from kgoal.variations.relations import MatchedReference

ORIENTATION = (KG.qx, KG.qy, KG.qz, KG.qw)


def outside_joint(env: Environment, variations: tuple[InstanceVariation, ...], knowledge: Knowledge,
                  skills) -> tuple[str, ...]:
    """Why the joint search does not model this problem, one reason each; empty when it does.

    Outside are (for the skills some entity can be bound to):
    * an effect on what an entity is (rdf:type) or on a capacity (contentVolume): candidates
      and level sets are read once, from the start;
    * a transfer of a property other than contentLevel: transfer moves reckon in litres and room;
    * a precondition on a property some skill changes that no sub-plan establishes: only fixed
      values that skills assign, one skill each (so the sub-plan is the cheapest), are fixed;
      a level above zero where the skill itself takes from that entity, and an upright pose
      where everything stands upright now or every skill that carries things needs them
      upright (a tilt is then for good) hold of every step the moves make;
    * a goal property some skill changes that no move aims at: a path of several properties
      other than a place; a place kind other than a zone, a reference or pose coordinates; a
      value other than a fixed one or a finite set of a property a skill assigns from one of
      its parameters (the values a move could give are then not known).
    """
    skills = [s for s in skills if bindable(s, env, knowledge)]
    given = assumptions(skills)
    reasons: list[str] = []
    for skill in skills:
        reasons += _effects_outside(skill)
        for parameter, shape in skill.preconditions:
            for prop in shape.properties:
                if not _established(skill, parameter, prop, skills, given) and not (
                        _orientation(prop) and _upright_now(env, knowledge, prop)):
                    reasons.append(f"{skill.name}'s precondition on {_path(prop)} of its {parameter} "
                                   "is one no sub-plan of the joint search establishes")
    for variation in variations:
        placed = any(isinstance(p.variation, MatchedReference) for p in variation.properties)
        for prop in variation.properties:
            if placed and prop.path == (KG.location, KG.relation) and isinstance(prop.variation, Fixed):
                continue  # the carry onto the matched entity sets how the entity stands there
            if not _aimed_at(prop, skills, given):
                reasons.append(f"no move of the joint search aims at the goal's {_path(prop)} "
                               f"({type(prop.variation).__name__})")
        for bound in variation.bounds:
            if not given.fixed(bound.other):
                reasons.append(f"a skill changes {local(bound.other)}, which the goal's bound "
                               f"{bound.describe()} is a share of (its interval is read once)")
    return tuple(dict.fromkeys(reasons))


def parts_outside_joint(parts, skills, env: Environment, knowledge: Knowledge) -> tuple[str, ...]:
    """What the joint search does not model of a goal's counted and universal parts (beside
    `outside_joint` on their shapes): taking an entity out of a shape it must leave (an "at
    most", or a universal's scope) by a place, which no move aims at."""
    given = assumptions([s for s in skills if bindable(s, env, knowledge)])
    reasons = []
    for part in parts:
        left = part.variation if isinstance(part, CountedPart) and part.most is not None else \
            part.scope if isinstance(part, Universal) else None
        if left is None:
            continue
        for prop in left.properties:
            if prop.path[0] == KG.location and not (given.fixed(prop.path[0]) and given.fixed(prop.path[-1])):
                reasons.append(f"no move of the joint search takes an entity out of a place a goal "
                               f"part counts ({_path(prop)})")
    return tuple(dict.fromkeys(reasons))


def _effects_outside(skill: SkillDefinition) -> list[str]:
    reasons = []
    for effect in skill.effects:
        if effect.parameter is None:
            continue  # an action's effect, on no entity: applying the skill ignores it
        if effect.prop == RDF.type:
            reasons.append(f"{skill.name} changes what an entity is (rdf:type)")
        elif effect.prop == KG.contentVolume:
            reasons.append(f"{skill.name} changes a capacity (contentVolume)")
    transfer = transfer_effects(skill)
    if transfer is not None and transfer.increase.prop != KG.contentLevel:
        reasons.append(f"{skill.name} moves {local(transfer.increase.prop)} from one entity to "
                       "another (transfers are modelled for contentLevel only)")
    return reasons


def _established(skill: SkillDefinition, parameter: str, prop: PropertyVariation,
                 skills: list[SkillDefinition], given: Assumptions) -> bool:
    """Whether every step the moves make either meets this precondition part or gets the
    sub-plan that meets it (or is rightly never made)."""
    first, last = prop.path[0], prop.path[-1]
    if given.fixed(first) and given.fixed(last):
        return True  # as it stands for good: checked, never to be fixed
    if len(prop.path) == 1 and isinstance(prop.variation, Fixed):
        wanted = prop.variation.value
        givers = [s for s in skills if any(e.direction == KG.Assign and (
            e.to is not None or same_value(e.value, wanted)) for e in s.changes(first))]
        others = [e for s in skills for e in s.changes(first) if e.direction != KG.Assign]
        return not others and len(givers) <= 1
    if prop.path == (KG.contentLevel,):
        return _implied_by_taking(skill, parameter, prop)
    if _orientation(prop):
        return all(_needs_upright(s) for s in skills if s.changes(KG.location))
    return False


def _orientation(prop: PropertyVariation) -> bool:
    return prop.path[:2] == (KG.location, KG.pose) and prop.path[-1] in ORIENTATION


def _upright_now(env: Environment, knowledge: Knowledge, prop: PropertyVariation) -> bool:
    """Every entity meets this orientation part now: the places moves set things down at
    carry no rotation, so no step of theirs ever breaks it."""
    return all(prop.contains(node, knowledge) for node in env.entities.values())


def _implied_by_taking(skill: SkillDefinition, parameter: str, prop: PropertyVariation) -> bool:
    """A level of at least (or above) zero asked of an entity the skill takes from: every
    such step moves a positive amount it holds."""
    spans = interval_set(prop.variation).spans
    takes = any(e.parameter == parameter and e.direction == KG.Decrease and e.by
                for e in skill.changes(KG.contentLevel))
    return takes and len(spans) == 1 and spans[0].upper is None and spans[0].lower is not None \
        and spans[0].lower <= 0


def _needs_upright(skill: SkillDefinition) -> bool:
    """The skill carries only entities whose orientation its own precondition checks."""
    carried = {e.parameter for e in skill.changes(KG.location)}
    checked = {parameter for parameter, shape in skill.preconditions
               if any(_orientation(p) for p in shape.properties)}
    return carried <= checked


def _aimed_at(prop: PropertyVariation, skills: list[SkillDefinition], given: Assumptions) -> bool:
    first = prop.path[0]
    if given.fixed(first) and given.fixed(prop.path[-1]):
        return True  # met as it stands or proven out of reach
    if isinstance(prop.variation, MatchedReference):
        return True  # carried onto each entity that could play the other part
    if first == KG.location:
        return location_target(prop) is not None
    if len(prop.path) > 1:
        return False
    if is_numeric(prop.variation) or isinstance(prop.variation, Fixed | FiniteSet):
        return True
    return not any(e.direction == KG.Assign and e.to is not None
                   for s in skills for e in s.changes(first))


def _path(prop: PropertyVariation) -> str:
    return " / ".join(local(p) for p in prop.path)

