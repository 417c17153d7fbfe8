"""The joint search's moves: skill calls generated from what the goal still lacks.

For an entity that could meet a variation but misses a numeric property, the skills whose
effects raise or lower that property (found through the ontology, not by name), with amounts
that land exactly on the variation's boundaries (decimal arithmetic, open bounds by one
millilitre), pour everything or fill up; a transfer's other parameters (the spoon that scoops)
are bound to the entities that fit them, and all of the skill's effects apply (the spoon gets
dirty); for a missing fixed value, the skills that assign it; for a location outside a zone,
the skills that carry an object to a destination inside it. A move whose skill precondition
fails gets the sub-plan that fixes it prepended (a closed carton is opened first), recursively.
A move is dropped, with the reason kept for the explanation, when it matches a step that failed
(`avoid`), grasps what is wider than the gripper, or needs a place out of reach. Entities that
differ only where neither the goal nor the metric looks (two cups holding the same) are
interchangeable, so moves are generated for one of each kind.
"""

from __future__ import annotations

import itertools
from decimal import Decimal

from rdflib import URIRef

from kgoal.model.environment import Environment, Node, location
from kgoal.model.knowledge import local, short
from kgoal.model.terms import KG
from kgoal.planning.avoid import Avoided, first_match
from kgoal.planning.grasp import grasp_failures
from kgoal.planning.problem import JointProblem, entity_parameters, fits, ways
from kgoal.planning.steps import (
    POSITION_RESOLUTION,
    InfeasibleStep,
    ReachFailure,
    Step,
    apply_plan,
    free_room,
    reach_failures,
    world_position,
)
from kgoal.planning.targets import Footprints, aim_points, aside, spots
from kgoal.variations.algebra import (
    AXES,
    BallZone,
    BoxZone,
    FiniteSet,
    Fixed,
    InstanceVariation,
    closed,
    location_parts,
    same_value,
)
from kgoal.variations.intervals import IntervalSet, interval_set, is_numeric
from kgoal.variations.relations import MatchedReference
from kgoal.world.layout import ROOM, Kind, footprint_radius, solid

PRECONDITION_DEPTH = 3  # sub-plans for preconditions nest at most this deep
ASIDE_TRIES = 4  # free places tried for each thing in the way of a set-down
TOP_EDGE = 0.02  # metres a thing set on furniture keeps from the edge of its top
# metres inside a zone's edges a destination is aimed, where the zone has room (at most a
# quarter of a small one): well inside, then just inside, then anywhere in it
ZONE_INSETS = (Decimal("0.01"), Decimal("0.003"))
REACH_MARGIN = Decimal("0.05")  # metres: how far inside a reach limit or a support's edge to place


class MoveGenerator:
    """Macro moves (precondition fixes, then the step) from a state, for one problem."""

    def __init__(self, problem: JointProblem):
        self.problem = problem
        self.blocked: set[str] = set()  # why moves were dropped: what lay out of a robot's reach,
        self.ungraspable: set[str] = set()  # what was too wide for its gripper,
        self.avoided: set[Avoided] = set()  # which failed steps they matched,
        self.taken: set[str] = set()  # and which places were taken by what could not be set aside
        # what the moves leave out although a plan might need it: while this is empty, a search
        # that runs out of states has tried every plan worth trying (a proof); else it is not
        self.incomplete: set[str] = set()
        self._representatives: list[list[Node]] = []

    def signature(self, node: Node) -> tuple:
        """What distinguishes an entity for the goal and the metric."""
        problem = self.problem
        if node.id in problem.pinned:
            return (node.id,)
        values = []
        for prop, found in node.values.items():
            if prop not in problem.knowledge.properties or (
                    prop == KG.location and not problem.location_matters):
                continue
            values.append((prop, hashable_arguments(tuple((prop, v) for v in found))))
        admitted = tuple(node.id in a for a in problem.admitted_sets)
        return (node.types, admitted, frozenset(values))

    def kinds(self, env: Environment) -> dict[tuple, list[Node]]:
        groups: dict[tuple, list[Node]] = {}
        for node in env.entities.values():
            groups.setdefault(self.signature(node), []).append(node)
        return groups

    def moves(self, env: Environment):
        """Useful macro moves, one at a time: each a list of steps (precondition fixes, then the
        step). Lazily, so a search that finds an optimal plan early stops generating."""
        problem = self.problem
        seen: set[tuple] = set()
        groups = list(self.kinds(env).values())
        first = {id(group[0]) for group in groups}
        self._representatives = groups
        for i in range(len(problem.rows)):
            for iri in problem.admitted[i]:
                node = env.entities[iri]
                if id(node) not in first:
                    continue  # an interchangeable twin of an entity already considered
                if not problem.aimed(i, node):
                    continue  # a part's row aims only at the entities that need it now
                properties = problem.properties(i, node)
                self.incomplete |= problem.incomplete
                for prop in properties:
                    if isinstance(prop.variation, MatchedReference):
                        steps = self._onto_matched(env, node, prop.variation, problem.variations[i])
                    elif prop.contains(node, problem.knowledge):
                        continue
                    else:
                        steps = self._steps_for(env, node, prop)
                    for step in steps:
                        key = (step.skill.iri, hashable_arguments(step.arguments))
                        if key in seen:  # the same pour serves several variations' candidates
                            continue
                        seen.add(key)
                        macro = self._with_preconditions(env, step, PRECONDITION_DEPTH)
                        if macro is not None:
                            yield macro
                            # the search interleaves the moves of several states
                            self._representatives = groups

    def _steps_for(self, env: Environment, node: Node, prop):
        if prop.path[0] == KG.location:
            yield from self._relocations(env, node)
        elif len(prop.path) == 1 and is_numeric(prop.variation):
            yield from self._transfers(env, node, prop)
            yield from self._numeric_changes(node, prop)
        elif len(prop.path) == 1:
            yield from self.assignments(node, prop.path[0], _wanted_values(prop, self.problem))
        else:
            self.incomplete.add(f"no moves aim at {' / '.join(map(local, prop.path))}")

    def _numeric_changes(self, node: Node, prop):
        """Calls of skills that change the number on one entity alone (a tap fills a cup, a
        drain empties it, a skill sets it to a constant or to a value it is given): amounts
        and values that land on the variation's boundaries, or fill up or empty."""
        problem = self.problem
        name = prop.path[0]
        level = node.value(name)
        points = problem.aim_points(prop, node)
        moved = {id(e) for _, t in problem.transfers for e in (t.increase, t.decrease)}
        for skill in problem.skills:
            for effect in skill.changes(name):
                if id(effect) in moved or effect.parameter is None \
                        or not fits(node, skill.parameter(effect.parameter).type, problem.knowledge):
                    continue
                numeric = isinstance(level, Decimal)
                if effect.direction in (KG.Increase, KG.Decrease) and effect.by and numeric:
                    sign = 1 if effect.direction == KG.Increase else -1
                    amounts = {(p - level) * sign for p in points}
                    if name == KG.contentLevel:
                        amounts.add(free_room(node) if sign > 0 else level)
                    for amount in sorted(a for a in amounts if a > 0):
                        yield from self.calls(skill, {effect.parameter: node.id, effect.by: amount})
                elif effect.direction == KG.Assign and effect.to is not None:
                    for point in points:
                        yield from self.calls(skill, {effect.parameter: node.id, effect.to: point})
                elif effect.direction == KG.Assign and isinstance(effect.value, Decimal) \
                        and effect.value != level:
                    yield from self.calls(skill, {effect.parameter: node.id})

    def assignments(self, node: Node, prop: URIRef, values):
        """Calls of the skills whose effect assigns one of `values` to the entity's `prop`: a
        constant (opening sets isOpen true) or the value given to another parameter; the
        skill's other parameters bound to entities that fit them (the cloth that wipes)."""
        knowledge = self.problem.knowledge
        for skill in self.problem.skills:
            for effect in skill.changes(prop):
                if effect.direction != KG.Assign or effect.parameter is None \
                        or not fits(node, skill.parameter(effect.parameter).type, knowledge):
                    continue
                if effect.to is not None:
                    for value in values:
                        yield from self.calls(skill, {effect.parameter: node.id, effect.to: value})
                elif any(same_value(effect.value, v) for v in values):
                    yield from self.calls(skill, {effect.parameter: node.id})

    def calls(self, skill, bound: dict):
        """Steps of the skill with `bound` arguments, the others bound to one entity of each
        kind that fits (distinct from the bound ones); none if a number is left unbound."""
        knowledge = self.problem.knowledge
        entities = {p.name for p in entity_parameters(skill, knowledge)}
        others = [p for p in skill.parameters if p.name not in bound]
        if any(p.name not in entities for p in others):
            self.incomplete.add(f"{skill.name} has a parameter no move gives a value")
            return
        used = {v for v in bound.values() if isinstance(v, URIRef)}
        choices = [[(p.name, group[0].id) for group in self._representatives
                    if group[0].id not in used and fits(group[0], p.type, knowledge)] for p in others]
        for combination in itertools.product(*choices):
            if len({v for _, v in combination}) == len(combination):
                yield Step(skill, tuple(sorted((*bound.items(), *combination))))

    def _relocations(self, env: Environment, node: Node):
        """Skills that assign an entity's location from a destination parameter (pick and
        place), aimed at the middle of what every location variation of the entity allows,
        or the nearest free spot inside it when something else stands there."""
        destination = self._destination(env, node)
        if destination is not None:
            yield from self._carrying(node.id, destination)

    def _onto_matched(self, env: Environment, node: Node, variation: MatchedReference,
                      shape: InstanceVariation):
        """Pick-and-place onto each entity that could be matched to the part the entity's
        reference must be (the pairing is chosen by the search with the moves), except the one
        it stands on already; an entity never goes onto itself. `shape` holds the relation: a
        one-entity part, or a universal's requirement naming the part it is anchored to."""
        problem = self.problem
        target = next(j for j, v in enumerate(problem.variations[:problem.elements])
                      if v.iri == variation.part)
        here, _ = location_parts(node.value(KG.location))
        # how it is to stand there, when the shape says (`( kg:location kg:relation )`)
        how = [p.variation.value for p in shape.properties
               if p.path == (KG.location, KG.relation) and isinstance(p.variation, Fixed)]
        location_now = node.value(KG.location)
        stands = isinstance(location_now, Node) and \
            (not how or same_value(location_now.value(KG.relation), how[0]))
        for reference in problem.admitted[target]:
            if reference == node.id or (reference == here and stands):
                continue
            destination = self._destination(env, node, onto=reference)
            if destination is not None and how:
                destination = Node(destination.id, destination.types,
                                   {**destination.values, KG.relation: tuple(how[:1])})
            if destination is not None:
                yield from self._carrying(node.id, destination)

    def _carrying(self, entity: URIRef, destination: Node):
        """Calls of the skills whose effect sets an entity's location to a destination."""
        node = self._node(entity)
        for skill in self.problem.skills:
            for effect in skill.changes(KG.location):
                if effect.direction == KG.Assign and effect.to and effect.parameter and (
                        node is None or fits(node, skill.parameter(effect.parameter).type,
                                             self.problem.knowledge)):
                    yield from self.calls(skill, {effect.parameter: entity, effect.to: destination})

    def _node(self, iri: URIRef) -> Node | None:
        return next((n for group in self._representatives for n in group if n.id == iri), None)

    def _destination(self, env: Environment, node: Node, onto: URIRef | None = None) -> Node | None:
        """Where the entity goes to meet its location variations: on `onto` when given (at the
        middle of its top unless a zone says where), else on the reference they name or its own."""
        reference, position = location_parts(node.value(KG.location))
        coords = dict(position) if onto is None else {a: Decimal(0) for a in position}
        ranges: dict[URIRef, tuple[Decimal, Decimal]] = {}
        wanted: dict[URIRef, list[IntervalSet]] = {}
        for i, variation in enumerate(self.problem.variations):
            if node.id not in self.problem.admitted_sets[i] or self.problem.rows[i].leave:
                continue
            for prop in variation.properties:
                target = location_target(prop)
                if target is None:
                    continue
                wanted_reference, axes = target
                reference = onto or wanted_reference or reference
                for axis, members in axes.items():
                    wanted.setdefault(axis, []).append(members)
                    points = aim_points(members)
                    if members.contains(coords.get(axis, Decimal(0))):
                        continue
                    if not points:
                        return None  # the zone is empty along this axis: no place is in it
                    ranges[axis] = (min(points), max(points))
        reference = onto or reference
        if reference is None:
            self.incomplete.add(f"no reference to place {short(node.id)} on")
            return None
        if onto is not None and not {KG.x, KG.y} & set(ranges):
            for axis, span in self._top_of(env, onto, node).items():
                ranges[axis] = span
                wanted.setdefault(axis, [])
        # aimed a little inside the zone's edges first (a set-down lands a few millimetres off),
        # with room for the fingers beside the neighbours where there is some, else touching
        # them; sampled nearest the middle first, then searched exactly
        inset, near = ({a: (lo + min((hi - lo) / 4, d), hi - min((hi - lo) / 4, d))
                        for a, (lo, hi) in ranges.items()} for d in ZONE_INSETS)
        around = Footprints.around(env, self.problem.knowledge, node, reference)
        middle = {**coords, **{a: (lo + hi) / 2 for a, (lo, hi) in ranges.items()}}
        inside = []
        free = None
        for box, room in ((inset, ROOM), (inset, 0.0), (near, ROOM), (near, 0.0), (ranges, ROOM),
                          (ranges, 0.0)):
            sampled = [{**coords, **spot} for spot in spots(box)
                       if all(m.contains(spot[a]) for a in spot for m in wanted[a])]
            inside = inside or sampled
            free = next((c for c in sampled if not around.crowded(c, room)), None) \
                or around.uncovered(coords, box, room)
            if free is not None:
                break
        if free is not None and not all(m.contains(free[a]) for a in ranges for m in wanted[a]):
            free = None  # found between the spans of a zone of several
        if free is None and (not set(ranges) <= {KG.x, KG.y} or any(len(m.spans) > 1 for a in ranges
                                                                     for m in wanted[a])):
            self.incomplete.add(f"free places for {short(node.id)} are sampled, not searched, in a zone "
                                "that is not one flat box")
        free = free or (inside[0] if inside else middle)
        return location(reference, *(free.get(a, Decimal(0)) for a in AXES))

    def _top_of(self, env: Environment, reference: URIRef, node: Node
                ) -> dict[URIRef, tuple[Decimal, Decimal]]:
        """Where on a piece of furniture's top the entity may stand (its footprint inside the
        edges), so that several things set on one table do not all aim at its middle; nothing
        for other references (a saucer holds one thing, at its middle)."""
        knowledge = self.problem.knowledge
        support = env.entities.get(reference)
        body = solid(reference, support, knowledge) if support is not None else None
        own = solid(node.id, node, knowledge)
        if body is None or own is None or body.kind is not Kind.FURNITURE:
            return {}
        margin = footprint_radius(own.shape, own.size) + TOP_EDGE
        half = [Decimal(f"{extent / 2 - margin:.4f}") for extent in body.size[:2]]
        if min(half) <= 0:
            return {}
        return {KG.x: (-half[0], half[0]), KG.y: (-half[1], half[1])}

    def _transfers(self, env: Environment, node: Node, prop):
        level = node.value(prop.path[0])
        if not isinstance(level, Decimal):
            return
        members = self.problem.level_set(prop, node)
        if members.is_empty:
            return
        # both ways when there are members above and below (or the level sits on an open bound)
        up, down = ways(members, level)
        directions = [d for d, distance in ((True, up), (False, down)) if distance is not None]
        for skill, transfer in self.problem.transfers:
            if transfer.increase.prop != prop.path[0]:
                continue
            for group, raise_needed in itertools.product(self._representatives, directions):
                other = group[0] if group[0] is not node else (group[1] if len(group) > 1 else None)
                if other is None:
                    continue
                source, target = (other, node) if raise_needed else (node, other)
                if not _has_number(source, KG.contentLevel) or not _has_number(target, KG.contentVolume):
                    continue
                amounts = self._amounts(source, target, node, prop)
                if not amounts:
                    continue
                # a transfer's other parameters (the spoon that scoops) are bound by `calls`;
                # all of the skill's effects apply with the step (the spoon gets dirty)
                for amount in amounts:
                    yield from self.calls(skill, {transfer.increase.parameter: target.id,
                                                  transfer.decrease.parameter: source.id,
                                                  transfer.amount: amount})

    def _amounts(self, source: Node, target: Node, focus: Node, prop):
        available = source.value(KG.contentLevel)
        room = free_room(target)
        limit = min(available, room)
        if limit <= 0:
            return []
        candidates = {available, room}
        for point in self.problem.aim_points(prop, focus):
            delta = point - focus.value(KG.contentLevel)
            candidates.add(delta if focus is target else -delta)
        for other, sign in ((source, -1), (target, 1)):
            if other is focus:
                continue
            for p in self.problem.aims.get(other.id, ()):
                for point in self.problem.aim_points(p, other):
                    candidates.add((point - other.value(KG.contentLevel)) * sign)
        return sorted(a for a in candidates if 0 < a <= limit)

    def _with_preconditions(self, env: Environment, step: Step, depth: int) -> list[Step] | None:
        """The step with the sub-plans its failed preconditions and reach need, or None (also
        for a step that matches a failed one or grasps what the gripper cannot hold)."""
        robot = self.problem.robot
        avoided = first_match(self.problem.avoid, step) if self.problem.avoid else None
        if avoided is not None:
            self.avoided.add(avoided)
            return None
        too_wide = grasp_failures(env, step, self.problem.knowledge, self.problem.gripper,
                                  self.problem.across)
        too_far = reach_failures(env, step, robot)
        if too_wide:
            self.ungraspable.update(f.describe() for f in too_wide)
            # a place out of reach is as final as a grasp too wide: say both
            self.blocked.update(f.describe() for f in too_far if isinstance(f.value, Node))
            return None
        failures = self.problem.failed_preconditions(env, step)
        placed = _placement(step)
        in_the_way = self._in_the_way(env, placed) if placed else []
        if not failures and not too_far and not in_the_way:
            return [step]
        if depth == 0:
            self.incomplete.add(f"preconditions nest deeper than {PRECONDITION_DEPTH} sub-plans")
            return None
        cleared = self._cleared(env, placed, in_the_way, depth)
        if cleared is None:
            return None
        state, prefix = cleared
        within = self._brought_within_reach(state, too_far, depth)
        if within is None:
            return None
        state, more = within
        prefix += more
        fixed = self._preconditions_fixed(state, step, failures, depth)
        if fixed is None:
            return None
        state, more = fixed
        prefix += more
        if self.problem.failed_preconditions(state, step) or reach_failures(state, step, robot) \
                or (placed and self._in_the_way(state, placed)):
            return None
        return prefix + [step]

    def _in_the_way(self, env: Environment, placed: tuple[URIRef, Node]) -> list[URIRef]:
        """What stands where the step sets its object down."""
        entity, destination = placed
        reference, position = location_parts(destination)
        if reference is None or entity not in env.entities:
            return []
        around = Footprints.around(env, self.problem.knowledge, env.entities[entity], reference)
        return around.occupants(position)

    def _cleared(self, env: Environment, placed: tuple[URIRef, Node] | None, in_the_way: list[URIRef],
                 depth: int) -> tuple[Environment, list[Step]] | None:
        """Set aside first what stands where the step puts its object (the mug on the spot the
        cup must go to), each to the nearest free place it can be carried to."""
        prefix: list[Step] = []
        state = env
        for occupant in in_the_way:
            entity, destination = placed
            _, there = location_parts(destination)
            sub, held = None, False  # held: it cannot be set aside at all (no skill, no grasp)
            for tried, coords in enumerate(aside(state, self.problem.knowledge, state.entities[occupant],
                                                 (state.entities[entity], there))):
                if tried == ASIDE_TRIES:
                    break
                reference, _ = location_parts(state.entities[occupant].value(KG.location))
                fix = next(self._carrying(occupant, location(reference, *(coords.get(a, Decimal(0))
                                                                          for a in AXES))), None)
                if fix is None:
                    held = True  # no skill carries it: it stays where it is
                    break
                held = bool(grasp_failures(state, fix, self.problem.knowledge, self.problem.gripper,
                                           self.problem.across))
                sub = self._with_preconditions(state, fix, depth - 1)
                if sub is not None or held:
                    break
            if sub is None:
                self.taken.add(f"the place for {short(entity)} is taken: {short(occupant)} stands there "
                               "and cannot be set aside")
                if not held:
                    self.incomplete.add(f"only {ASIDE_TRIES} free places are tried to set {short(occupant)} "
                                        "aside")
                return None
            state = _applied(state, sub)
            if state is None:
                return None
            prefix.extend(sub)
        return state, prefix

    def _brought_within_reach(self, env: Environment, too_far: list[ReachFailure], depth: int
                              ) -> tuple[Environment, list[Step]] | None:
        """Carry each entity out of reach closer first (the carton towards the robot)."""
        prefix: list[Step] = []
        state = env
        for failure in too_far:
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
        return state, prefix

    def _preconditions_fixed(self, env: Environment, step: Step, failures, depth: int
                             ) -> tuple[Environment, list[Step]] | None:
        """Sub-plans that give each failing parameter's entity the fixed values its shape asks."""
        knowledge = self.problem.knowledge
        prefix: list[Step] = []
        state = env
        for parameter, iri in failures:
            shape = dict(step.skill.preconditions)[parameter]
            node = state.entities.get(iri)
            if node is None:
                return None
            for prop in shape.properties:
                if prop.contains(node, knowledge):
                    continue
                if not (len(prop.path) == 1 and isinstance(prop.variation, Fixed)):
                    # only fixed values (open it, clean it) are fixed by sub-plans
                    if not self.problem.assumptions.fixed(prop.path[-1]):
                        self.incomplete.add(f"no sub-plan gives {step.skill.name}'s {parameter} "
                                            f"the {' / '.join(map(local, prop.path))} it needs")
                    return None
                # the first call that gives the value and can itself be made (one skill gives
                # it, `fragment`: the calls differ only in which of interchangeable kinds helps)
                fixed = None
                for fix in self.assignments(node, prop.path[0], [prop.variation.value]):
                    sub = self._with_preconditions(state, fix, depth - 1)
                    after = _applied(state, sub) if sub is not None else None
                    if after is not None:
                        fixed = after, sub
                        break
                if fixed is None:
                    return None
                state, sub = fixed
                prefix.extend(sub)
                node = state.entities[iri]
            if shape.concept is not None and not shape.concept.contains(node.types, knowledge):
                return None
        return state, prefix

    def _closer(self, env: Environment, failure: ReachFailure) -> Step | None:
        """A pick-and-place that brings the failing entity within reach: along the line to the
        robot's base, on the support it stands on, 5 cm inside the limit; None if that place
        is off its support or the entity is not something carried."""
        if not isinstance(failure.value, URIRef):
            return None  # a destination out of reach cannot be moved
        node = env.entities[failure.value]
        reference, position = location_parts(node.value(KG.location))
        where = world_position(env, node.value(KG.location))
        if reference is None or where is None or self.problem.robot is None:
            return None
        _, base, _ = self.problem.robot
        horizontal = ((where[0] - base[0]) ** 2 + (where[1] - base[1]) ** 2).sqrt()
        wanted = failure.limit - REACH_MARGIN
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
            if isinstance(size, Decimal) and abs(local[axis]) > size / 2 - REACH_MARGIN:
                return None
        destination = location(reference, *(local[a].quantize(POSITION_RESOLUTION) for a in AXES))
        return next(self._carrying(node.id, destination), None)


def _placement(step: Step) -> tuple[URIRef, Node] | None:
    """(entity, destination) of a step whose skill sets an entity's location to a place."""
    args = dict(step.arguments)
    for effect in step.skill.changes(KG.location):
        if effect.direction == KG.Assign and effect.parameter and effect.to \
                and isinstance(args.get(effect.parameter), URIRef) and isinstance(args.get(effect.to), Node):
            return args[effect.parameter], args[effect.to]
    return None


def _applied(env: Environment, steps) -> Environment | None:
    """The environment after the steps, or None if one of them is infeasible there."""
    try:
        return apply_plan(env, steps)
    except InfeasibleStep:
        return None


def hashable_arguments(arguments) -> tuple:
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


def location_target(prop) -> tuple[URIRef | None, dict[URIRef, IntervalSet]] | None:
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


def _wanted_values(prop, problem: JointProblem) -> list:
    """The values a non-numeric property variation admits that a plan can aim at: the fixed
    value, the members of a finite set, either truth value, or what skills assign."""
    variation = prop.variation
    if isinstance(variation, Fixed):
        return [variation.value]
    if isinstance(variation, FiniteSet):
        return sorted(variation.values, key=str)
    candidates = [True, False] + [e.value for s in problem.skills for e in s.changes(prop.path[0])
                                  if e.direction == KG.Assign and e.value is not None]
    return [v for i, v in enumerate(candidates) if variation.contains(v, problem.knowledge)
            and not any(same_value(v, w) for w in candidates[:i])]


def _has_number(node: Node, prop: URIRef) -> bool:
    return isinstance(node.value(prop), Decimal)
