"""The default planner: the whole environment planned jointly, optimal for the chosen metric.

A* over environment states. Moves are skill calls generated from what the goal still lacks:
for an entity that could meet a variation but misses a numeric property, the skills whose
effects raise or lower that property (found through the ontology, not by name), with amounts
that land exactly on the variation's boundaries (decimal arithmetic, open bounds by one
millilitre), pour everything or fill up; for a missing fixed value, the skills that assign it;
for a location outside a zone, the skills that carry an object to a destination inside it.
A move whose skill precondition fails gets the sub-plan that fixes it prepended (a closed
carton is opened first), recursively. The goal test is the type-A check, so solving one
variation can never silently break another (the paper's stated limitation).

The heuristic is admissible, so the first plan found is optimal (see `heuristic`); it is
evaluated lazily, only for states that reach the front of the queue. Entities that differ
only where neither the goal nor the metric looks (two cups holding the same) are
interchangeable, so moves are generated for one of each kind.
"""

from __future__ import annotations

import heapq
import itertools
from dataclasses import dataclass
from decimal import Decimal

from rdflib import URIRef

from kgoal.model.environment import Environment, Node, location
from kgoal.model.knowledge import Knowledge
from kgoal.model.terms import KG
from kgoal.planning.skills import SkillDefinition
from kgoal.planning.steps import (
    InfeasibleStep,
    ReachFailure,
    Step,
    apply_plan,
    apply_step,
    assignment_steps,
    failed_preconditions,
    free_room,
    reach_failures,
    robot_base,
    world_position,
)
from kgoal.planning.unreachable import admitted, level_set
from kgoal.variations.algebra import AXES, BallZone, BoxZone, Fixed, InstanceVariation, closed, location_parts
from kgoal.variations.intervals import IntervalSet, interval_set, is_numeric
from kgoal.variations.matching import maximum_matching

INFINITE = 10**6
RESOLUTION = Decimal("0.001")  # one millilitre: how far inside an open bound a plan aims
PRECONDITION_DEPTH = 3


@dataclass(frozen=True)
class SearchOutcome:
    steps: tuple[Step, ...] | None
    cost: Decimal
    expanded: int
    exhausted: bool


class JointPlanner:
    def __init__(self, env: Environment, variations: tuple[InstanceVariation, ...],
                 knowledge: Knowledge, skills: dict[URIRef, SkillDefinition], metric: str = "steps",
                 max_expansions: int = 20000):
        self.knowledge = knowledge
        self.variations = variations
        self.skills = list(skills.values())
        self.metric = metric
        self.max_expansions = max_expansions
        self.admitted = [tuple(n.id for n in admitted(v, env, knowledge)) for v in variations]
        self.admitted_sets = [frozenset(a) for a in self.admitted]
        # Entities that differ only where neither the goal nor the metric looks are
        # interchangeable: moves are generated for one of each kind (symmetry pruning).
        self.robot = robot_base(env)  # no skill moves a robot, so its base stays where it is
        self.location_matters = metric == "duration" or self.robot is not None or any(
            p.path[0] == KG.location for v in variations for p in v.properties)
        self.blocked: set[str] = set()  # why moves were dropped: what lay out of a robot's reach
        self.pinned = {v.entity for v in variations if v.entity is not None}
        # for each entity, the level sets of the variations it could meet (amounts aim at them)
        self.aims: dict[URIRef, list] = {}
        for i, variation in enumerate(variations):
            for iri in self.admitted[i]:
                for p in variation.properties:
                    if p.path == (KG.contentLevel,) and is_numeric(p.variation):
                        self.aims.setdefault(iri, []).append(p)
        # skills that move a quantity from one parameter's entity to another's, with their effects
        self.transfers = [(s, transfer_effects(s)) for s in self.skills if transfer_effects(s) is not None]
        self.width = max((len({e.parameter for e in s.effects if e.parameter}) for s in self.skills),
                         default=1) or 1
        self.min_cost = min((self._unit_cost(s) for s in self.skills), default=Decimal(1))
        self._level_sets: dict[tuple[int, URIRef], IntervalSet] = {}
        self._key_parts: dict[int, tuple[Node, tuple]] = {}
        self._representatives: list[list[Node]] = []

    def level_set(self, prop, node: Node) -> IntervalSet:
        """`level_set` cached: it depends only on the variation and the entity's volume."""
        key = (id(prop), node.id)
        found = self._level_sets.get(key)
        if found is None:
            found = self._level_sets[key] = level_set(prop, node, self.knowledge)
        return found

    # --- costs and bounds ----------------------------------------------------------------------
    def _unit_cost(self, skill: SkillDefinition) -> Decimal:
        return Decimal(1) if self.metric == "steps" else skill.duration_base

    def step_cost(self, env: Environment, step: Step) -> Decimal:
        return Decimal(1) if self.metric == "steps" else step.duration(env)

    def members(self, env: Environment) -> list[list[URIRef]]:
        return [[e for e in self.admitted[i] if v.contains(env.entities[e], self.knowledge)]
                for i, v in enumerate(self.variations)]

    def satisfied(self, env: Environment) -> bool:
        return self._matched(self.members(env))

    def _matched(self, members: list[list[URIRef]]) -> bool:
        return len(maximum_matching(dict(enumerate(members)))) == len(self.variations)

    def _members_after(self, members: list[list[URIRef]], env: Environment, macro) -> list[list[URIRef]]:
        """The members after a macro, from those before it: only the entities it names change."""
        touched = {v for step in macro for _, v in step.arguments if isinstance(v, URIRef)}
        return [[e for e in before if e not in touched]
                + [e for e in touched if e in self.admitted_sets[i]
                   and variation.contains(env.entities[e], self.knowledge)]
                for i, (variation, before) in enumerate(zip(self.variations, members, strict=True))]

    def heuristic(self, env: Environment) -> Decimal:
        """Admissible: per (variation, candidate) the fewest incoming pours (gain), outgoing pours
        (loss) and other steps it needs if all other containers served it alone. A pour raises
        one entity and lowers one, so the least total gain over assignments of variations to
        distinct entities is a bound, as is the least total loss, as is the largest single need."""
        levels = sorted((n.value(KG.contentLevel) for n in env.entities.values()
                         if isinstance(n.value(KG.contentLevel), Decimal)), reverse=True)
        rooms = sorted((free_room(n) for n in env.entities.values()
                        if isinstance(n.value(KG.contentLevel), Decimal)), reverse=True)
        needs = [{iri: self._steps_needed(env.entities[iri], v, levels, rooms)
                  for iri in self.admitted[i]} for i, v in enumerate(self.variations)]
        single = max((min((sum(n) for n in row.values()), default=INFINITE) for row in needs),
                     default=0)
        bound = single
        if len(needs) > 1 and single < INFINITE:
            for part in (0, 1):
                bound = max(bound, _least_assignment(needs, lambda n, p=part: n[p]))
            total = _least_assignment(needs, sum)
            bound = max(bound, -(-total // self.width))
        return Decimal(min(bound, INFINITE)) * self.min_cost

    def _steps_needed(self, node: Node, variation: InstanceVariation, levels, rooms
                      ) -> tuple[int, int, int]:
        """(incoming pours, outgoing pours, other steps) this entity needs at least."""
        gain = loss = other = 0
        for prop in variation.properties:
            if prop.contains(node, self.knowledge):
                continue
            if prop.path == (KG.contentLevel,) and is_numeric(prop.variation):
                level = node.value(KG.contentLevel)
                members = self.level_set(prop, node)
                if not isinstance(level, Decimal) or members.is_empty:
                    return (INFINITE, 0, 0)
                gap = _gap(members, level)
                if gap > 0:
                    gain += _count_to_cover(levels, gap, level)
                else:
                    loss += _count_to_cover(rooms, -gap, free_room(node))
            else:
                other += 1
        return (min(gain, INFINITE), min(loss, INFINITE), other)

    # --- moves ---------------------------------------------------------------------------------
    def signature(self, node: Node) -> tuple:
        """What distinguishes an entity for the goal and the metric."""
        if node.id in self.pinned:
            return (node.id,)
        values = []
        for prop, found in node.values.items():
            if prop not in self.knowledge.properties or (prop == KG.location and not self.location_matters):
                continue
            values.append((prop, _hashable(tuple((prop, v) for v in found))))
        admitted = tuple(node.id in a for a in self.admitted_sets)
        return (node.types, admitted, frozenset(values))

    def kinds(self, env: Environment) -> dict[tuple, list[Node]]:
        groups: dict[tuple, list[Node]] = {}
        for node in env.entities.values():
            groups.setdefault(self.signature(node), []).append(node)
        return groups

    def moves(self, env: Environment):
        """Useful macro moves, one at a time: each a list of steps (precondition fixes, then the
        step). Lazily, so a search that finds an optimal plan early stops generating."""
        seen: set[tuple] = set()
        groups = list(self.kinds(env).values())
        first = {id(group[0]) for group in groups}
        self._representatives = groups
        for i, variation in enumerate(self.variations):
            for iri in self.admitted[i]:
                node = env.entities[iri]
                if id(node) not in first:
                    continue  # an interchangeable twin of an entity already considered
                for prop in variation.properties:
                    if prop.contains(node, self.knowledge):
                        continue
                    for step in self._steps_for(env, node, prop):
                        key = (step.skill.iri, _hashable(step.arguments))
                        if key in seen:  # the same pour serves several variations' candidates
                            continue
                        seen.add(key)
                        macro = self._with_preconditions(env, step, PRECONDITION_DEPTH)
                        if macro is not None:
                            yield macro

    def _steps_for(self, env: Environment, node: Node, prop):
        if len(prop.path) == 1 and is_numeric(prop.variation):
            yield from self._transfers(env, node, prop)
        elif len(prop.path) == 1 and isinstance(prop.variation, Fixed):
            yield from assignment_steps(self.skills, node.id, prop.path[0], prop.variation.value)
        elif prop.path[0] == KG.location:
            yield from self._relocations(node)

    def _relocations(self, node: Node):
        """Skills that assign an entity's location from a destination parameter (pick and
        place), aimed at the middle of what every location variation of the entity allows."""
        destination = self._destination(node)
        if destination is not None:
            yield from self._carrying(node.id, destination)

    def _carrying(self, entity: URIRef, destination: Node):
        """Calls of the skills whose effect sets an entity's location to a destination."""
        for skill in self.skills:
            for effect in skill.changes(KG.location):
                if effect.direction == KG.Assign and effect.to and effect.parameter \
                        and len(skill.parameters) == 2:
                    yield Step(skill, tuple(sorted(((effect.parameter, entity), (effect.to, destination)))))

    def _destination(self, node: Node) -> Node | None:
        reference, position = location_parts(node.value(KG.location))
        coords = dict(position)
        for i, variation in enumerate(self.variations):
            if node.id not in self.admitted_sets[i]:
                continue
            for prop in variation.properties:
                target = _location_target(prop)
                if target is None:
                    continue
                wanted_reference, axes = target
                reference = wanted_reference or reference
                for axis, members in axes.items():
                    points = aim_points(members)
                    if members.contains(coords.get(axis, Decimal(0))):
                        continue
                    if not points:
                        return None
                    coords[axis] = (min(points) + max(points)) / 2
        if reference is None:
            return None
        return location(reference, *(coords.get(a, Decimal(0)) for a in AXES))

    def _transfers(self, env: Environment, node: Node, prop):
        level = node.value(prop.path[0])
        if not isinstance(level, Decimal):
            return
        members = self.level_set(prop, node)
        if members.is_empty:
            return
        raise_needed = _gap(members, level) > 0
        for skill, (up, down, amount_name, extra) in self.transfers:
            if up.prop != prop.path[0] or extra:
                continue
            for group in self._representatives:
                other = group[0] if group[0] is not node else (group[1] if len(group) > 1 else None)
                if other is None:
                    continue
                source, target = (other, node) if raise_needed else (node, other)
                if not _has_number(source, KG.contentLevel) or not _has_number(target, KG.contentVolume):
                    continue
                for amount in self._amounts(source, target, node, members):
                    yield Step(skill, tuple(sorted(((up.parameter, target.id),
                                                    (down.parameter, source.id),
                                                    (amount_name, amount)))))

    def _amounts(self, source: Node, target: Node, focus: Node, members: IntervalSet):
        available = source.value(KG.contentLevel)
        room = free_room(target)
        limit = min(available, room)
        if limit <= 0:
            return []
        candidates = {available, room}
        for point in aim_points(members):
            delta = point - focus.value(KG.contentLevel)
            candidates.add(delta if focus is target else -delta)
        for other, sign in ((source, -1), (target, 1)):
            if other is focus:
                continue
            for p in self.aims.get(other.id, ()):
                for point in aim_points(self.level_set(p, other)):
                    candidates.add((point - other.value(KG.contentLevel)) * sign)
        return sorted(a for a in candidates if 0 < a <= limit)

    def _with_preconditions(self, env: Environment, step: Step, depth: int) -> list[Step] | None:
        failures = failed_preconditions(env, step, self.knowledge)
        too_far = reach_failures(env, step, self.robot)
        if not failures and not too_far:
            return [step]
        if depth == 0:
            return None
        prefix: list[Step] = []
        state = env
        for failure in too_far:  # bring the entity within reach first (carry the carton closer)
            fix = self._closer(state, failure)
            if fix is None:
                self.blocked.add(failure.describe())
                return None
            sub = self._with_preconditions(state, fix, depth - 1)
            if sub is None:
                self.blocked.add(failure.describe())
                return None
            state = _applied(state, sub)
            if state is None:
                return None
            prefix.extend(sub)
        for parameter, iri in failures:
            shape = dict(step.skill.preconditions)[parameter]
            node = state.entities.get(iri)
            if node is None:
                return None
            for prop in shape.properties:
                if prop.contains(node, self.knowledge):
                    continue
                if not (len(prop.path) == 1 and isinstance(prop.variation, Fixed)):
                    return None  # only fixed values (open it, clean it) are fixed by sub-plans
                fixes = list(assignment_steps(self.skills, node.id, prop.path[0], prop.variation.value))
                if not fixes:
                    return None
                sub = self._with_preconditions(state, fixes[0], depth - 1)
                state = _applied(state, sub) if sub is not None else None
                if state is None:
                    return None
                prefix.extend(sub)
                node = state.entities[iri]
            if shape.concept is not None and not shape.concept.contains(node.types, self.knowledge):
                return None
        if failed_preconditions(state, step, self.knowledge) or reach_failures(state, step, self.robot):
            return None
        return prefix + [step]

    def _closer(self, env: Environment, failure: ReachFailure) -> Step | None:
        """A pick-and-place that brings the failing entity within reach: along the line to the
        robot's base, on the support it stands on, 5 cm inside the limit; None if that place
        is off its support or the entity is not something carried."""
        if not isinstance(failure.value, URIRef):
            return None  # a destination out of reach cannot be moved
        node = env.entities[failure.value]
        reference, position = location_parts(node.value(KG.location))
        where = world_position(env, node.value(KG.location))
        if reference is None or where is None or self.robot is None:
            return None
        _, base, _ = self.robot
        horizontal = ((where[0] - base[0]) ** 2 + (where[1] - base[1]) ** 2).sqrt()
        wanted = failure.limit - Decimal("0.05")
        if horizontal <= 0 or wanted <= 0:
            return None
        share = min(Decimal(1), wanted / horizontal)
        shift = [(base[i] - where[i]) * (1 - share) for i in (0, 1)]
        local = {axis: position.get(axis, Decimal(0)) for axis in AXES}
        local[KG.x] += shift[0]
        local[KG.y] += shift[1]
        support = env.entities.get(reference)
        for axis, extent in ((KG.x, KG.width), (KG.y, KG.depth)):
            size = support.value(extent) if support is not None else None
            if isinstance(size, Decimal) and abs(local[axis]) > size / 2 - Decimal("0.05"):
                return None
        destination = location(reference, *(local[a].quantize(RESOLUTION) for a in AXES))
        return next(self._carrying(node.id, destination), None)

    def _part(self, iri: URIRef, node: Node) -> tuple:
        """What tells an entity's states apart: the properties skills change. Entity nodes are
        immutable and shared between states until a step replaces them, so each node's part is
        computed once (the cache holds the node, which keeps its id unique)."""
        cached = self._key_parts.get(id(node))
        if cached is None or cached[0] is not node:
            at = node.value(KG.location)
            cached = self._key_parts[id(node)] = (node, (
                node.value(KG.contentLevel), node.value(KG.isOpen), node.value(KG.isDirty),
                _hashable((("at", at),)) if at is not None else None))
        return cached[1]

    def _delta(self, parent: dict, env: Environment, macro) -> dict:
        """A state as its difference from the start: only the entities a step names can change,
        so a child's difference is its parent's, updated for those (not a scan of every entity)."""
        delta = dict(parent)
        for step in macro:
            for _, value in step.arguments:
                if isinstance(value, URIRef) and value in env.entities:
                    part = self._part(value, env.entities[value])
                    if part == self._start_parts[value]:
                        delta.pop(value, None)
                    else:
                        delta[value] = part
        return delta

    # --- search --------------------------------------------------------------------------------
    def search(self, env: Environment) -> SearchOutcome:
        """A* with lazy heuristic evaluation: a child is queued under a bound inherited from its
        parent and gets its own (costlier) heuristic only when it reaches the front; if that is
        larger it goes back in line. Most children are never evaluated."""
        counter = itertools.count()
        self._start_parts = {iri: self._part(iri, node) for iri, node in env.entities.items()}
        frontier = [(Decimal(0), Decimal(0), next(counter), env, (), False, {})]
        best_cost: dict[frozenset, Decimal] = {frozenset(): Decimal(0)}
        # no plan costs less than the start's admissible estimate: a child that reaches the goal
        # at that cost is optimal, and the search can stop as soon as it is generated
        floor = self.heuristic(env)
        expanded = 0
        while frontier:
            bound, negative_g, _, state, steps, evaluated, delta = heapq.heappop(frontier)
            cost = -negative_g
            if best_cost.get(frozenset(delta.items()), cost) < cost:
                continue
            if not evaluated:
                estimate = cost + self.heuristic(state)
                if estimate > bound:
                    heapq.heappush(frontier, (estimate, negative_g, next(counter), state, steps, True, delta))
                    continue
                bound = estimate
            if self.satisfied(state):
                return SearchOutcome(tuple(steps), cost, expanded, False)
            expanded += 1
            if expanded > self.max_expansions:
                return SearchOutcome(None, Decimal(0), expanded, False)
            remaining = bound - cost
            members = None  # the state's, computed once some child could be a cheapest plan
            for macro in self.moves(state):
                try:
                    nxt = state
                    added = Decimal(0)
                    for step in macro:
                        added += self.step_cost(nxt, step)
                        nxt = apply_step(nxt, step)
                except InfeasibleStep:
                    continue
                g = cost + added
                if g <= floor:
                    members = self.members(state) if members is None else members
                    if self._matched(self._members_after(members, nxt, macro)):
                        return SearchOutcome((*steps, *macro), g, expanded, False)
                child = self._delta(delta, nxt, macro)
                key = frozenset(child.items())
                if key in best_cost and best_cost[key] <= g:
                    continue
                best_cost[key] = g
                inherited = g + max(remaining - added, Decimal(0))
                heapq.heappush(frontier, (inherited, -g, next(counter), nxt, (*steps, *macro), False, child))
        return SearchOutcome(None, Decimal(0), expanded, True)


def _applied(env: Environment, steps) -> Environment | None:
    """The environment after the steps, or None if one of them is infeasible there."""
    try:
        return apply_plan(env, steps)
    except InfeasibleStep:
        return None


def _hashable(arguments) -> tuple:
    """Step arguments as a dictionary key (a destination node by its reference and position)."""
    if not any(isinstance(v, Node) for _, v in arguments):
        return arguments
    out = []
    for k, v in arguments:
        if isinstance(v, Node):
            reference, position = location_parts(v)
            v = (reference, tuple(sorted(position.items())))
        out.append((k, v))
    return tuple(out)


def _location_target(prop) -> tuple[URIRef | None, dict[URIRef, IntervalSet]] | None:
    """(reference, {axis: allowed coordinates}) that a location property variation asks for."""
    variation, path = prop.variation, prop.path
    if path == (KG.location,) and isinstance(variation, BoxZone):
        return variation.reference, {a: interval_set(v) for a, v in variation.axes()}
    if path == (KG.location,) and isinstance(variation, BallZone):
        r = variation.radius / 2
        return variation.reference, {a: interval_set(closed(c - r, c + r))
                                     for a, c in zip(AXES, variation.center, strict=True)}
    if path == (KG.location, KG.reference) and isinstance(variation, Fixed):
        return variation.value, {}
    if len(path) == 3 and path[:2] == (KG.location, KG.pose) and is_numeric(variation):
        return None, {path[2]: interval_set(variation)}
    return None


def transfer_effects(skill: SkillDefinition):
    """(increase effect, decrease effect, amount parameter, other effects) of a transfer skill."""
    ups = [e for e in skill.effects if e.direction == KG.Increase and e.by and e.parameter]
    downs = [e for e in skill.effects if e.direction == KG.Decrease and e.by and e.parameter]
    if len(ups) != 1 or len(downs) != 1 or ups[0].by != downs[0].by or ups[0].prop != downs[0].prop:
        return None
    extra = [e for e in skill.effects if e not in (ups[0], downs[0])]
    return ups[0], downs[0], ups[0].by, extra


def _has_number(node: Node, prop: URIRef) -> bool:
    return isinstance(node.value(prop), Decimal)


def _gap(members: IntervalSet, level: Decimal) -> Decimal:
    distance = members.nearest(level)
    return distance if distance is not None else Decimal(0)


def aim_points(members: IntervalSet) -> list[Decimal]:
    """Levels a plan aims at: each span's bounds, one millilitre inside an open bound."""
    points = []
    for span in members.spans:
        for bound, is_closed, inward in ((span.lower, span.lower_closed, 1),
                                         (span.upper, span.upper_closed, -1)):
            if bound is None:
                continue
            point = bound if is_closed else bound + inward * RESOLUTION
            if span.contains(point):
                points.append(point)
            elif span.lower is not None and span.upper is not None:
                points.append((span.lower + span.upper) / 2)
    return points


def _least_assignment(needs: list[dict], cost) -> int:
    """The least total cost of giving each variation a distinct candidate (Hungarian method)."""
    import numpy as np
    from scipy.optimize import linear_sum_assignment

    entities = sorted({e for row in needs for e in row}, key=str)
    if len(entities) < len(needs):
        return INFINITE
    matrix = np.full((len(needs), len(entities)), float(INFINITE))
    for i, row in enumerate(needs):
        for j, e in enumerate(entities):
            if e in row:
                matrix[i, j] = min(float(cost(row[e])), float(INFINITE))
    rows, cols = linear_sum_assignment(matrix)
    return int(min(matrix[rows, cols].sum(), INFINITE))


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
