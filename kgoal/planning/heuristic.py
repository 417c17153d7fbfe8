"""The joint search's admissible estimate of the cost still to pay (so its first plan is optimal).

Per (variation, candidate) it counts the fewest incoming pours (gain), outgoing pours (loss) and
steps in all the candidate needs if all other containers served it alone. A pour raises one
entity and lowers one, so the least total gain over assignments of variations to distinct
entities is a bound, as is the least total loss, as is the largest single need.

Each count rests on what the loaded skills can do (`effects.assumptions`): liquid counted in
pours only while it is conserved (a tap fills in one step whatever the others hold), the gain
and loss sums only while no step raises or lowers two entities, one step per unmet property only
while no call changes two properties of one entity; where an assumption fails, the weaker count
that still holds is used, so the estimate stays admissible for any declared effect. A level
sitting between members above and below it (or on an open bound) may go either way: the
cheaper way counts.

Counted and universal parts (issue 18) add bounds of their own, and the estimate is the largest
of them, never a sum across parts (two parts may be served by one entity's steps):
* a counted part's minimum n is n more rows in the assignment above (its entities are distinct
  from each other's and from the one-entity parts', as in the check's b-matching);
* a maximum m with k > m members: k - m entities must leave the shape, each by a step that
  changes it, and a step changes at most `width` entities: ceil((k - m) / width);
* a universal: each entity in scope failing the requirement must change (meet the requirement,
  at least its own steps-needed, or leave the scope, at least one step), so the largest such
  least fix and ceil(sum of them / width) are bounds (each step changes at most `width` of them);
  where leaving is impossible its incoming (outgoing) pours are needed, and their sum over the
  failing entities bounds the pours as for the one-entity parts (each raises, lowers, one).
Each is a count of steps that must still happen, so times the cheapest step it is admissible.
"""

from __future__ import annotations

from decimal import Decimal

from kgoal.model.environment import Environment, Node
from kgoal.model.terms import KG
from kgoal.planning.problem import JointProblem, ways
from kgoal.planning.quantified import changeable
from kgoal.planning.steps import free_room
from kgoal.variations.intervals import is_numeric
from kgoal.variations.matching import min_cost_assignment
from kgoal.variations.quantifiers import CountedPart, Universal

INFINITE = 10**6  # steps: more than any plan takes, so "cannot be done" stays an integer bound


def heuristic(problem: JointProblem, env: Environment) -> Decimal:
    """A lower bound on the cost from `env` to the goal, in the problem's metric."""
    levels = sorted((n.value(KG.contentLevel) for n in env.entities.values()
                     if isinstance(n.value(KG.contentLevel), Decimal)), reverse=True)
    rooms = sorted((free_room(n) for n in env.entities.values()
                    if isinstance(n.value(KG.contentLevel), Decimal)), reverse=True)
    needs = [{iri: _steps_needed(problem, env.entities[iri], i, levels, rooms)
              for iri in problem.admitted[i]}
             for i, row in enumerate(problem.rows) for _ in range(row.copies)]
    single = max((min((n[2] for n in row.values()), default=INFINITE) for row in needs),
                 default=0)
    bound = single
    if len(needs) > 1 and single < INFINITE:
        given = problem.assumptions
        # each pour raises one entity and lowers one: sums of gains and of losses bound the steps
        for part, one in ((0, given.one_raised), (1, given.one_lowered)):
            if given.fixed(KG.contentLevel) or KG.contentLevel in one:
                bound = max(bound, _least_assignment(needs, lambda n, p=part: n[p]))
        total = _least_assignment(needs, lambda n: n[2])
        bound = max(bound, -(-total // problem.width))
    if problem.parts and bound < INFINITE:
        bound = max(bound, _parts_bound(problem, env, levels, rooms))
    return Decimal(min(bound, INFINITE)) * problem.min_cost


def _parts_bound(problem: JointProblem, env: Environment, levels, rooms) -> int:
    """The largest of the maxima's and universals' own bounds (see the module's docstring)."""
    members = problem.members(env)
    bound = 0
    start = problem.elements
    rows = {row.part: i for i, row in enumerate(problem.rows) if row.part is not None and not row.leave}
    for j, part in enumerate(problem.parts):
        if isinstance(part, CountedPart) and part.most is not None:
            over = len(members[start]) - part.most
            bound = max(bound, -(-over // problem.width))
        elif isinstance(part, Universal):
            meets = set(members[start + 1])
            fixes = [_least_fix(problem, env.entities[e], rows[j], part, levels, rooms)
                     for e in members[start] if e not in meets]
            if fixes:
                totals = [f[2] for f in fixes]
                bound = max(bound, max(totals), -(-sum(totals) // problem.width))
                given = problem.assumptions
                # each pour raises one entity and lowers one, as for the one-entity parts
                for side, one in ((0, given.one_raised), (1, given.one_lowered)):
                    if given.fixed(KG.contentLevel) or KG.contentLevel in one:
                        bound = max(bound, sum(f[side] for f in fixes))
        start += len(part.shapes)
    return min(bound, INFINITE)


def _least_fix(problem: JointProblem, node: Node, row: int, part: Universal, levels, rooms
               ) -> tuple[int, int, int]:
    """(incoming pours, outgoing pours, steps in all) at least, each the fewer of two ways to
    fix an entity in a universal's scope that fails its requirement: meeting it (never, for an
    entity the requirement's concept does not admit) or leaving the scope (one step, no pour
    needed, if the scope has properties a step could change)."""
    meet = (INFINITE, INFINITE, INFINITE)
    if node.id in problem.admitted_sets[row]:
        gain, loss, total = _steps_needed(problem, node, row, levels, rooms)
        meet = (gain, loss, max(1, total))
    leave = (0, 0, 1) if changeable(part.scope) else (INFINITE, INFINITE, INFINITE)
    return tuple(min(a, b) for a, b in zip(meet, leave, strict=True))


def _steps_needed(problem: JointProblem, node: Node, row: int, levels, rooms
                  ) -> tuple[int, int, int]:
    """(incoming pours, outgoing pours, steps in all) this entity needs at least to meet row
    `row`'s property variations (its relative bounds as intervals among them)."""
    given = problem.assumptions
    gaps = problem.per_node(("gaps", row), node, lambda n: _gaps(problem, n, problem.properties(row, n)))
    if gaps is None:
        return (INFINITE, 0, INFINITE)
    unmet, moves = gaps
    gain = loss = level_steps = 0
    for up, down, level, room in moves:
        ups = _count_to_cover(levels, up, level) if up is not None else INFINITE
        downs = _count_to_cover(rooms, down, room) if down is not None else INFINITE
        gain += ups if downs >= INFINITE else 0
        loss += downs if ups >= INFINITE else 0
        level_steps = max(level_steps, min(ups, downs) - 1)  # the unmet count holds one
    # a call changes one property of an entity (else up to per_entity of them at once)
    total = max(-(-unmet // given.per_entity), level_steps + 1) if given.per_entity > 1 \
        else unmet + level_steps
    return (min(gain, INFINITE), min(loss, INFINITE), min(total, INFINITE))


def _gaps(problem: JointProblem, node: Node, properties: tuple):
    """What of `_steps_needed` depends on the entity alone (so it is computed once per entity
    node): the properties it misses, and for each missed level while liquid is conserved how
    far it must rise and fall (`ways`), its level and its room; None if a missed level can
    never be met."""
    unmet, moves = 0, []
    for prop in properties:
        if prop.contains(node, problem.knowledge):
            continue
        unmet += 1
        if prop.path == (KG.contentLevel,) and is_numeric(prop.variation):
            if not problem.assumptions.liquid_conserved:
                continue  # a tap fills, a drain empties, in one step: the unmet count says it
            level = node.value(KG.contentLevel)
            members = problem.level_set(prop, node)
            if not isinstance(level, Decimal) or members.is_empty:
                return None
            moves.append((*ways(members, level), level, free_room(node)))
    return unmet, tuple(moves)


def _least_assignment(needs: list[dict], cost) -> int:
    """The least total cost of giving each variation a distinct candidate, at most INFINITE."""
    capped = [{e: min(cost(need), INFINITE) for e, need in row.items()} for row in needs]
    choice = min_cost_assignment(capped)
    if choice is None:
        return INFINITE
    return min(sum(row[e] for row, e in zip(capped, choice, strict=True)), INFINITE)


def _count_to_cover(pool: list[Decimal], need: Decimal, own: Decimal) -> int:
    """How many of the largest amounts in `pool` (one of which may be the entity's own, which it
    cannot use) it takes to reach `need`, and more than nothing (a level on an open bound must
    still move)."""
    total, count, skipped = Decimal(0), 0, False
    for amount in pool:
        if not skipped and amount == own:
            skipped = True
            continue
        total += amount
        count += 1
        if total >= need and total > 0:
            return count
    return INFINITE
