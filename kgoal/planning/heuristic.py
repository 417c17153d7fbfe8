"""The joint search's admissible estimate of the cost still to pay (so its first plan is optimal).

Per (variation, candidate) it counts the fewest incoming pours (gain), outgoing pours (loss) and
other steps the candidate needs if all other containers served it alone. A pour raises one
entity and lowers one, so the least total gain over assignments of variations to distinct
entities is a bound, as is the least total loss, as is the largest single need.
"""

from __future__ import annotations

from decimal import Decimal

from kgoal.model.environment import Environment, Node
from kgoal.model.terms import KG
from kgoal.planning.problem import JointProblem
from kgoal.planning.steps import free_room
from kgoal.planning.targets import level_gap
from kgoal.variations.algebra import InstanceVariation
from kgoal.variations.intervals import is_numeric
from kgoal.variations.matching import min_cost_assignment

INFINITE = 10**6  # steps: more than any plan takes, so "cannot be done" stays an integer bound


def heuristic(problem: JointProblem, env: Environment) -> Decimal:
    """A lower bound on the cost from `env` to the goal, in the problem's metric."""
    levels = sorted((n.value(KG.contentLevel) for n in env.entities.values()
                     if isinstance(n.value(KG.contentLevel), Decimal)), reverse=True)
    rooms = sorted((free_room(n) for n in env.entities.values()
                    if isinstance(n.value(KG.contentLevel), Decimal)), reverse=True)
    needs = [{iri: _steps_needed(problem, env.entities[iri], v, levels, rooms)
              for iri in problem.admitted[i]} for i, v in enumerate(problem.variations)]
    single = max((min((sum(n) for n in row.values()), default=INFINITE) for row in needs),
                 default=0)
    bound = single
    if len(needs) > 1 and single < INFINITE:
        for part in (0, 1):
            bound = max(bound, _least_assignment(needs, lambda n, p=part: n[p]))
        total = _least_assignment(needs, sum)
        bound = max(bound, -(-total // problem.width))
    return Decimal(min(bound, INFINITE)) * problem.min_cost


def _steps_needed(problem: JointProblem, node: Node, variation: InstanceVariation, levels, rooms
                  ) -> tuple[int, int, int]:
    """(incoming pours, outgoing pours, other steps) this entity needs at least."""
    gain = loss = other = 0
    for prop in variation.properties:
        if prop.contains(node, problem.knowledge):
            continue
        if prop.path == (KG.contentLevel,) and is_numeric(prop.variation):
            level = node.value(KG.contentLevel)
            members = problem.level_set(prop, node)
            if not isinstance(level, Decimal) or members.is_empty:
                return (INFINITE, 0, 0)
            gap = level_gap(members, level)
            if gap > 0:
                gain += _count_to_cover(levels, gap, level)
            else:
                loss += _count_to_cover(rooms, -gap, free_room(node))
        else:
            other += 1
    return (min(gain, INFINITE), min(loss, INFINITE), other)


def _least_assignment(needs: list[dict], cost) -> int:
    """The least total cost of giving each variation a distinct candidate, at most INFINITE."""
    capped = [{e: min(cost(need), INFINITE) for e, need in row.items()} for row in needs]
    choice = min_cost_assignment(capped)
    if choice is None:
        return INFINITE
    return min(sum(row[e] for row, e in zip(capped, choice, strict=True)), INFINITE)


def _count_to_cover(pool: list[Decimal], need: Decimal, own: Decimal) -> int:
    """How many of the largest amounts in `pool` (one of which may be the entity's own, which it
    cannot use) it takes to reach `need`."""
    if need <= 0:
        return 0
    total, count, skipped = Decimal(0), 0, False
    for amount in pool:
        if not skipped and amount == own:
            skipped = True
            continue
        total += amount
        count += 1
        if total >= need:
            return count
    return INFINITE
