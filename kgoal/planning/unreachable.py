"""Fast proofs that a goal cannot be reached, in words a person understands.

Each proof is a necessary condition that fails; all run in milliseconds, before any search:
no entity of the concept, a capacity below the bound, no skill that changes the property (or
none that gives it the wanted value), not enough liquid in the whole environment for the
variations together. Each proof holds for every set of moves, so a planner that leaves some
out (steps that failed, grasps too wide) may use them all; what only its search can tell (a
skill's side effect that no skill undoes) is said by `lasting_side_effects`.

A proof that rests on an assumption about the skills (no skill changes what an entity is or
how much it holds; liquid is only moved, never made or lost) is tried only when the loaded
skills' effects satisfy it (`effects.assumptions`), and says the assumption in its sentence;
otherwise the search decides (a user's FillingFromTap makes "not enough liquid" no proof).
"""

from __future__ import annotations

from decimal import Decimal

from rdflib import URIRef

from kgoal.check.comparison import describe, path_text
from kgoal.model.environment import Environment
from kgoal.model.knowledge import Knowledge, local, short
from kgoal.model.terms import KG
from kgoal.planning.effects import LIQUID_CONSERVED, Assumptions, assumptions
from kgoal.planning.quantified import changeable
from kgoal.planning.skills import SkillDefinition
from kgoal.planning.steps import free_room, litres_held
from kgoal.planning.targets import LevelSets, admitted
from kgoal.rdf.goals import GoalDocument
from kgoal.variations.algebra import Fixed, InstanceVariation, PropertyVariation, same_value
from kgoal.variations.intervals import interval_set, is_numeric
from kgoal.variations.matching import b_matching, min_cost_assignment
from kgoal.variations.quantifiers import CountedPart, Universal


def prove_unreachable(env: Environment, doc: GoalDocument, knowledge: Knowledge,
                      skills: tuple[SkillDefinition, ...], levels: LevelSets | None = None) -> str | None:
    """A sentence saying why the goal cannot be reached with these skills (all of them: what
    their effects change, and to which values), or None if no quick proof applies. `levels`
    are the goal's level sets, shared with a search that follows."""
    given = assumptions(skills)
    levels = levels or LevelSets(knowledge)
    variations = doc.goal.instance_variations
    needs: list[list[tuple]] = []
    totals = _totals(env)
    for index, variation in enumerate(variations):
        name = _name(doc, index)
        if variation.entity is not None and variation.entity not in env.entities:
            # no skill makes an entity: an effect changes a property of one that is there
            return f"{name} asks for {short(variation.entity)}, which is not in the environment"
        if not given.concepts_fixed:
            return None  # a skill changes what an entity is: only the search can tell
        candidates = admitted(variation, env, knowledge)
        if not candidates:
            return (f"no entity is {describe(variation.concept)}, as {name} needs (no skill changes "
                    "what an entity is)")
        reasons = []
        fitting = []
        for node in candidates:
            why = _cannot_fix(node, variation, levels, given) or \
                _never_assigned(node, variation, knowledge, skills) or \
                (_transfer_limit(node, variation, totals, levels) if given.liquid_conserved else None)
            if why is None:
                fitting.append(node)
            else:
                reasons.append(why)
        if not fitting:
            return f"{name} cannot be met: " + "; ".join(reasons)
        needs.append([(node, _minimum_level(node, variation, levels)) for node in fitting])
    if not given.concepts_fixed:
        return None
    parts = _part_needs(env, doc, levels, skills, given)
    if isinstance(parts, str):
        return parts
    minimums, held = parts
    return _not_enough_liquid(env, doc, needs + minimums, given, held)


def _part_needs(env: Environment, doc: GoalDocument, levels: LevelSets,
                skills: tuple[SkillDefinition, ...], given: Assumptions):
    """What the counted and universal parts ask of entities (no skill makes an entity or changes
    what it is): a sentence saying why they cannot be met, or what they add to the liquid
    proof: a row per entity a counted minimum takes (distinct from the one-entity parts', as in
    the check's b-matching) and the least level each entity a universal must hold for ends with.

    A minimum takes entities of its concept that no skill is missing for (the element proofs'
    `_cannot_fix` and `_never_assigned`); a universal whose scope is a concept alone (no step
    takes an entity out of it) must hold for every entity of that concept."""
    goal, knowledge = doc.goal, levels.knowledge

    def why_not(node, variation: InstanceVariation) -> str | None:
        return _cannot_fix(node, variation, levels, given) or \
            _never_assigned(node, variation, knowledge, skills)

    candidates = {i: [n.id for n in admitted(v, env, knowledge) if not why_not(n, v)]
                  for i, v in enumerate(goal.instance_variations)}
    capacities, minimums, held = {}, [], {}
    for j, part in enumerate(goal.parts):
        if isinstance(part, CountedPart) and part.least:
            fitting = [n for n in admitted(part.variation, env, knowledge) if not why_not(n, part.variation)]
            if len(fitting) < part.least:
                return (f"{_shown_id(doc.part_id(j))} asks for at least {part.least} entities in "
                        f"[{part.variation.describe()}], but only {len(fitting)} of the "
                        "environment's could come to be, whatever the skills do")
            candidates[("part", j)] = [n.id for n in fitting]
            capacities[("part", j)] = part.least
            row = [(n, _minimum_level(n, part.variation, levels, given)) for n in fitting]
            minimums += [row] * part.least
        elif isinstance(part, Universal) and not changeable(part.scope):
            meets = {n.id for n in admitted(part.requirement, env, knowledge)}
            for node in admitted(part.scope, env, knowledge):
                why = why_not(node, part.requirement) if node.id in meets else \
                    f"{short(node.id)} is not an entity it admits (no skill changes what one is)"
                if why is not None:
                    return (f"{_shown_id(doc.part_id(j))} asks that every entity in "
                            f"[{part.scope.describe()}] satisfy [{part.requirement.describe()}], "
                            f"which no skill can make hold: {why}")
                held[node.id] = max(held.get(node.id, Decimal(0)),
                                    _minimum_level(node, part.requirement, levels, given))
    needed = len(goal.instance_variations) + sum(capacities.values())
    if capacities:
        found = sum(len(m) for m in b_matching(candidates, capacities).values())
        if found < needed:
            return (f"the goal needs {needed} different entities, but at most {found} can take the "
                    "parts they would play (no skill changes what an entity is)")
    return minimums, sum(held.values(), Decimal(0))


def _totals(env: Environment) -> tuple[Decimal, Decimal]:
    """(litres held, litres of room) in all the environment's containers together."""
    return litres_held(env), sum((free_room(n) for n in env.entities.values()), Decimal(0))


def _transfer_limit(node, variation: InstanceVariation, totals: tuple[Decimal, Decimal],
                    levels: LevelSets) -> str | None:
    """A level that must rise by more than all other containers hold, or fall by more than all
    other containers have room for (the totals less the node's own)."""
    for prop in variation.properties:
        if prop.path != (KG.contentLevel,) or not is_numeric(prop.variation) \
                or prop.contains(node, levels.knowledge):
            continue
        level = node.value(KG.contentLevel)
        gap = levels.of(prop, node).nearest(level) if isinstance(level, Decimal) else None
        if gap is None:
            continue
        if gap > 0:
            held = totals[0] - level
            if held < gap:
                return (f"{short(node.id)} needs {gap} L more, the other containers hold {held} L "
                        f"({LIQUID_CONSERVED})")
        elif gap < 0:
            room = totals[1] - free_room(node)
            if room < -gap:
                return (f"{short(node.id)} must lose {-gap} L, the other containers have room "
                        f"for {room} L ({LIQUID_CONSERVED})")
    return None


def _cannot_fix(node, variation: InstanceVariation, levels: LevelSets,
                given: Assumptions) -> str | None:
    knowledge = levels.knowledge
    for prop in variation.properties:
        if prop.contains(node, knowledge):
            continue
        name = path_text(prop.path)
        if given.fixed(prop.path[-1]) and given.fixed(prop.path[0]):
            return f"no skill changes {name} ({short(node.id)} has {_value(node, prop)})"
        if is_numeric(prop.variation):
            members = levels.of(prop, node)
            if members.is_empty:
                volume = node.value(KG.contentVolume)
                if prop.path == (KG.contentLevel,) and isinstance(volume, Decimal):
                    if not given.fixed(KG.contentVolume):
                        continue  # a skill changes capacities: the volume bounds nothing
                    lower = interval_set(prop.variation).spans
                    bound = lower[0].lower if lower else None
                    return (f"{short(node.id)}'s capacity {volume} L is below the lower bound "
                            f"{bound} L (no skill changes a capacity)" if bound is not None else
                            f"{short(node.id)} cannot hold {describe(prop.variation)} (no skill "
                            "changes a capacity)")
                return f"{name} ∈ {describe(prop.variation)} is empty"
    return None


def _assigned_values(prop: URIRef, skills) -> list | None:
    """The constants the skills' effects give `prop`, or None if some effect gives it anything
    else (a number moved up or down, another parameter's value)."""
    values = []
    for skill in skills:
        for effect in skill.changes(prop):
            if effect.direction != KG.Assign or effect.to is not None:
                return None
            values.append(effect.value)
    return values


def _never_assigned(node, variation: InstanceVariation, knowledge: Knowledge, skills) -> str | None:
    """A fixed value the entity lacks that the skills only ever assign other values to."""
    for prop in variation.properties:
        if len(prop.path) != 1 or not isinstance(prop.variation, Fixed) or prop.contains(node, knowledge):
            continue
        values = _assigned_values(prop.path[0], skills)
        wanted = prop.variation.value
        if values and not any(same_value(v, wanted) for v in values):
            has = ", ".join(_shown(v) for v in node.values_at(prop.path)) or "no value"
            return (f"no skill makes {short(node.id)}'s {local(prop.path[0])} {_shown(wanted)} "
                    f"({short(node.id)} has {has})")
    return None


def lasting_side_effects(env: Environment, doc: GoalDocument, knowledge: Knowledge,
                         skills) -> list[str]:
    """Fixed values the goal wants that a skill's effect takes away and no skill gives back
    (scooping dirties the spoon, nothing cleans it). Not a proof: a plan may do without that
    skill; but when the search finds none, this is the reason a person needs to hear."""
    found = []
    for index, variation in enumerate(doc.goal.instance_variations):
        candidates = admitted(variation, env, knowledge)
        for prop in variation.properties:
            if len(prop.path) != 1 or not isinstance(prop.variation, Fixed):
                continue
            wanted = prop.variation.value
            values = _assigned_values(prop.path[0], skills)
            if values is None or any(same_value(v, wanted) for v in values):
                continue
            for skill in skills:
                for effect in skill.changes(prop.path[0]):
                    kind = skill.parameter(effect.parameter).type if effect.parameter else None
                    hit = [short(n.id) for n in candidates
                           if kind is None or kind in knowledge.ancestors_of_all(n.types)]
                    if hit:
                        found.append(
                            f"{local(skill.iri)} leaves {', '.join(hit)} with {local(prop.path[0])} "
                            f"{_shown(effect.value)} and no skill sets it back to {_shown(wanted)}, "
                            f"as {_name(doc, index)} needs")
    return list(dict.fromkeys(found))


def _shown(value) -> str:
    return str(value).lower() if isinstance(value, bool) else str(value)


def _value(node, prop: PropertyVariation) -> str:
    values = node.values_at(prop.path)
    return ", ".join(str(v) for v in values) if values else "no value"


def _minimum_level(node, variation: InstanceVariation, levels: LevelSets,
                   given: Assumptions | None = None) -> Decimal:
    """The least contentLevel the entity can end with and satisfy the variation (with `given`,
    also its minimum shares of a property no skill changes, as its capacity)."""
    least = Decimal(0)
    for prop in variation.properties:
        if prop.path == (KG.contentLevel,) and is_numeric(prop.variation):
            spans = levels.of(prop, node).spans
            if spans and spans[0].lower is not None:
                least = spans[0].lower
                break
    for bound in variation.bounds if given is not None else ():
        other = node.value(bound.other)
        if bound.path == KG.contentLevel and bound.comparator.minimum and given.fixed(bound.other) \
                and isinstance(other, Decimal):
            least = max(least, bound.share * other)
    return least


def _not_enough_liquid(env: Environment, doc: GoalDocument, needs, given: Assumptions,
                       held: Decimal = Decimal(0)) -> str | None:
    """Distinct entities must end with at least their minimum levels: a min-cost matching of
    variations to entities gives the least total the goal needs (which the environment must
    hold when liquid is conserved); so must the entities a universal holds for (`held`, their
    least levels together), which may be the same entities, so the larger of the two counts."""
    total = sum((n.value(KG.contentLevel) for n in env.entities.values()
                 if isinstance(n.value(KG.contentLevel), Decimal)), Decimal(0))
    if not needs:
        least = Decimal(0)
    elif len(needs) == 1:
        least = min(level for _, level in needs[0])
    else:
        entities = sorted({node.id for row in needs for node, _ in row}, key=str)
        if len(entities) < len(needs):
            names = ", ".join(short(e) for e in entities)
            return (f"the goal needs {len(needs)} different entities but only {names} can satisfy "
                    "any of its variations")
        levels = [{node.id: level for node, level in row} for row in needs]
        choice = min_cost_assignment(levels)
        if choice is None:
            return "no assignment gives every variation its own entity"
        least = sum((row[e] for row, e in zip(levels, choice, strict=True)), Decimal(0))
    least = max(least, held)
    if least > total and given.liquid_conserved:
        return (f"{total} L in the whole environment, {least} L needed "
                f"({'the lower bound' if len(needs) == 1 else 'the lower bounds together'}; "
                f"{LIQUID_CONSERVED})")
    return None


def _name(doc: GoalDocument, index: int) -> str:
    return _shown_id(doc.variation_id(index))


def _shown_id(variation_id: str) -> str:
    return variation_id if variation_id.startswith("_:") else short(variation_id)
