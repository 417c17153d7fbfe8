"""The `kairos` strategy: the problem compiled into unified-planning and solved by Kairos.

A reference for the joint planner, written independently of its search: the environment, the
goal and the skills become a numeric planning problem in integer millilitres, which the Kairos
planner (C++, through unified-planning and up-kairos: the optional extra `kgoal[kairos]`)
solves; its plan is turned back into steps, verified like every plan, and costed in the
request's metric. Kairos is a satisficing planner: its plans are valid, not always cheapest.

The encoding is grounded here, one action per skill call. Amounts are state-dependent numeric
expressions: pour everything, fill up, or land the source or the target on a level the goal
aims at (`targets.aim_points`, on the millilitre grid). What changes is encoded as fluents:
content levels, and the truth values skills assign (open, dirty). What no encoded skill changes
is checked once, before the encoding: concepts, a step's reach and grasp, precondition parts
on unchanging properties. The fragment: goals on content levels and on truth values, with
counted and universal parts and levels bounded by a share of a property no encoded skill changes
(written out over the admitted entities: a universal as "each in scope meets the requirement or
leaves the scope", a maximum m as "no m + 1 of them all in the shape", the minimums with the
one-entity parts as a disjunction over their assignments to distinct entities); skills whose
effects move, raise, lower or assign a level, or assign a constant. A skill outside it
(pick-and-place) is left out and said so, and an unsolvable answer then proves nothing.
Relations between parts are outside it.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass, replace
from decimal import Decimal
from fractions import Fraction

from rdflib import URIRef

from kgoal.check.verdict import check
from kgoal.model.environment import Environment, Node
from kgoal.model.errors import KGoalError
from kgoal.model.knowledge import local, short
from kgoal.model.terms import KG
from kgoal.planning.grasp import grasp_failures, robot_gripper, width_across
from kgoal.planning.problem import entity_parameters, fits
from kgoal.planning.quantified import bound_interval
from kgoal.planning.results import PlanRequest, PlanResult, PlanStatus
from kgoal.planning.skills import Effect, SkillDefinition, load_skills, transfer_effects
from kgoal.planning.steps import InfeasibleStep, Step, apply_step, free_room, reach_failures
from kgoal.planning.targets import admitted, aim_points, level_set
from kgoal.variations.algebra import EnvironmentVariation, Fixed, InstanceVariation, PropertyVariation
from kgoal.variations.intervals import interval_set, is_numeric
from kgoal.variations.logic import Negation
from kgoal.variations.quantifiers import CountedPart, Universal
from kgoal.variations.relations import part_relations

MILLILITRE = Decimal("0.001")
MAX_ASSIGNMENTS = 5000  # disjuncts of the type-A goal the encoding writes out at most
EXTRA = "the kairos strategy needs the optional extra: pip install 'kgoal[kairos]'"


class OutsideFragment(KGoalError):
    """The goal or a skill precondition asks for what the encoding does not express."""


class KairosMissing(KGoalError):
    """unified-planning or up-kairos is not installed (the optional extra `kgoal[kairos]`)."""


@dataclass(frozen=True)
class Call:
    """One grounded action: a skill, its entity bindings, and how its amount is found."""

    skill: SkillDefinition
    bindings: tuple[tuple[str, URIRef], ...]
    rule: str  # "all", "fill", "target", "source", "none"
    point: Decimal | None = None  # litres: the level a target/source rule lands on

    def step(self, env: Environment) -> Step:
        """The call as a step from `env`, its amount computed from the levels there."""
        args = dict(self.bindings)
        transfer = transfer_effects(self.skill)
        single = _single_change(self.skill)
        extra = []
        if transfer is not None:
            source = env.entities[args[transfer.decrease.parameter]]
            target = env.entities[args[transfer.increase.parameter]]
            amount = {"all": lambda: source.value(KG.contentLevel),
                      "fill": lambda: free_room(target),
                      "target": lambda: self.point - target.value(KG.contentLevel),
                      "source": lambda: source.value(KG.contentLevel) - self.point}[self.rule]()
            extra.append((transfer.amount, amount))
        elif single is not None and single.by is not None:
            level = env.entities[args[single.parameter]].value(KG.contentLevel)
            amount = {"fill": lambda: free_room(env.entities[args[single.parameter]]),
                      "all": lambda: level, "target": lambda: abs(self.point - level)}[self.rule]()
            extra.append((single.by, amount))
        elif single is not None and single.to is not None:
            extra.append((single.to, self.point))
        return Step(self.skill, tuple(sorted((*self.bindings, *extra))))


def kairos_plan(request: PlanRequest) -> PlanResult:
    """A verified plan found by Kairos, or its verdict (unsolvable, or stopped at the budget)."""
    env, doc, knowledge, metric = request.env, request.doc, request.knowledge, request.metric
    initial = check(env, doc, knowledge)
    if initial.satisfied:
        return PlanResult(PlanStatus.SATISFIED, metric=metric, assignment=initial.assignment,
                          strategy="kairos", verified=True)
    try:
        import up_kairos  # noqa: F401  (the engine, asked for by name below)
        from unified_planning.engines import PlanGenerationResultStatus as Status
        from unified_planning.shortcuts import OneshotPlanner, get_environment
    except ImportError:
        raise KairosMissing(EXTRA) from None
    encoding = Encoding(env, doc.goal, knowledge, load_skills(knowledge), request)
    up_env = get_environment()
    up_env.credits_stream = None
    if "kairos" not in up_env.factory.engines:
        up_env.factory.add_engine("kairos", "up_kairos", "KairosEngine")
    left_out = encoding.left_out_text()
    if up_env.simplifier.simplify(encoding.goal).is_false():
        # no assignment of the variations to distinct entities can ever meet them all
        proven = not encoding.left_out
        why = "no entity could ever meet the goal's variations with the encoded skill calls"
        return PlanResult(PlanStatus.UNREACHABLE, metric=metric, strategy="kairos", proven=proven,
                          explanation=why + ("" if proven else f", not proven unreachable: {left_out}"))
    with OneshotPlanner(name="kairos") as planner:
        answer = planner.solve(encoding.problem, timeout=request.timeout)
    if answer.status in (Status.SOLVED_SATISFICING, Status.SOLVED_OPTIMALLY):
        return _decoded(request, encoding, answer.plan.actions)
    if answer.status == Status.UNSOLVABLE_PROVEN:
        proven = not encoding.left_out
        why = "Kairos proved that no sequence of the encoded skill calls reaches the goal"
        return PlanResult(PlanStatus.UNREACHABLE, metric=metric, strategy="kairos", proven=proven,
                          explanation=why + ("" if proven else f", not proven unreachable: {left_out}"))
    why = f"Kairos gave up ({answer.status.name.lower()}): not proven unreachable"
    return PlanResult(PlanStatus.UNREACHABLE, metric=metric, strategy="kairos", proven=False,
                      explanation=why + (f"; {left_out}" if left_out else ""))


def _decoded(request: PlanRequest, encoding: Encoding, actions) -> PlanResult:
    env = request.env
    steps, cost = [], Decimal(0)
    try:
        for action in actions:
            step = encoding.calls[action.action.name].step(env)
            cost += Decimal(1) if request.metric == "steps" else step.duration(env)
            env = apply_step(env, step)
            steps.append(step)
    except InfeasibleStep as exc:
        return PlanResult(PlanStatus.PLANNED, tuple(steps), cost, request.metric, strategy="kairos",
                          verified=False, explanation=f"Kairos's plan cannot be carried out: {exc}")
    final = check(env, request.doc, request.knowledge)
    return PlanResult(PlanStatus.PLANNED, tuple(steps), cost, request.metric, strategy="kairos",
                      assignment=final.assignment, verified=final.satisfied,
                      explanation=None if final.satisfied else "Kairos's plan does not reach the goal")


def _single_change(skill: SkillDefinition) -> Effect | None:
    """The skill's one effect on a content level, when it changes one entity's level alone."""
    levels = [e for e in skill.effects if e.prop == KG.contentLevel]
    return levels[0] if len(levels) == 1 and levels[0].parameter else None


def _millilitres(litres: Decimal, what: str) -> int:
    units = litres / MILLILITRE
    if units != units.to_integral_value():
        raise OutsideFragment(f"{what} is {litres} L, finer than the kairos strategy's 1 mL")
    return int(units)


class Encoding:
    """The unified-planning problem of one request, and the calls its actions stand for."""

    def __init__(self, env: Environment, goal: EnvironmentVariation, knowledge,
                 skills: dict[URIRef, SkillDefinition], request: PlanRequest):
        from unified_planning import shortcuts as up

        self.up, self.env, self.knowledge = up, env, knowledge
        self.variations = goal.instance_variations
        self.parts = goal.parts
        self._met: dict[tuple[int, URIRef], object] = {}
        if part_relations(self.variations):
            raise OutsideFragment("relations between parts are outside the kairos strategy's encoding")
        self.calls: dict[str, Call] = {}
        self.left_out: list[str] = []
        self.containers = [n for n in env.entities.values()
                           if isinstance(n.value(KG.contentLevel), Decimal)
                           and isinstance(n.value(KG.contentVolume), Decimal)]
        self.kept = [s for s in skills.values() if self._encodable(s)]
        self.changed = {e.prop for s in self.kept for e in s.effects}
        self.truths = sorted(self.changed - {KG.contentLevel}, key=str)
        problem = self.problem = up.Problem("kgoal")
        thing = up.UserType("Entity")
        self.objects = {n.id: up.Object(f"e{i}", thing) for i, n in enumerate(env.entities.values())}
        problem.add_objects(self.objects.values())
        self.level = up.Fluent("level", up.IntType(), e=thing)
        problem.add_fluent(self.level, default_initial_value=0)
        self.truth = {}
        for i, prop in enumerate(self.truths):
            fluent = self.truth[prop] = up.Fluent(f"p{i}", up.BoolType(), e=thing)
            problem.add_fluent(fluent, default_initial_value=False)
        for node in env.entities.values():
            if node in self.containers:
                held = _millilitres(node.value(KG.contentLevel), f"{short(node.id)}'s level")
                problem.set_initial_value(self.level(self.objects[node.id]), held)
            for prop, fluent in self.truth.items():
                problem.set_initial_value(fluent(self.objects[node.id]), node.value(prop) is True)
        self.points = sorted(self._aim_points(goal))
        gripper = robot_gripper(env)
        widths: dict[URIRef, Decimal | None] = {}

        def across(node: Node) -> Decimal | None:
            if node.id not in widths:
                widths[node.id] = width_across(node, knowledge)
            return widths[node.id]

        for skill in self.kept:
            for bindings in self._bindings(skill):
                probe = Step(skill, tuple(sorted((*bindings, *self._zero_amounts(skill)))))
                if reach_failures(env, probe) or grasp_failures(env, probe, knowledge, gripper, across) \
                        or not self._static_preconditions(skill, dict(bindings)):
                    continue
                self._ground(skill, bindings)
        self.goal = self._goal()
        problem.add_goal(self.goal)

    def _aim_points(self, goal: EnvironmentVariation) -> set[Decimal]:
        """The levels amounts aim at: the bounds of each numeric contentLevel variation of the
        goal (a share bound: its interval for each container), and of their complements in the
        shapes a part's entity may have to leave (an at-most's, a universal's scope)."""
        left = {id(p.variation) for p in self.parts if isinstance(p, CountedPart) and p.most is not None}
        left |= {id(p.scope) for p in self.parts if isinstance(p, Universal)}
        points = set()
        for shape in goal.evaluated:
            for node in self.containers:
                for prop in self._levels(shape, node):
                    ways = [prop] + ([replace(prop, variation=Negation(prop.variation))]
                                     if id(shape) in left else [])
                    points |= {_millilitres(p, "a level the goal aims at") * MILLILITRE
                               for way in ways for p in aim_points(level_set(way, node, self.knowledge))}
        return points

    def _levels(self, shape: InstanceVariation, node: Node) -> list[PropertyVariation]:
        """The shape's numeric contentLevel variations for this entity, its share bounds on the
        level among them as intervals (the other property is not encoded: no skill changes it)."""
        levels = [p for p in shape.properties if p.path == (KG.contentLevel,) and is_numeric(p.variation)]
        for bound in shape.bounds:
            derived = bound_interval(bound, node) if bound.path == KG.contentLevel else None
            if derived is not None:
                levels.append(derived)
        return levels

    def left_out_text(self) -> str:
        return "; ".join(self.left_out)

    def _encodable(self, skill: SkillDefinition) -> bool:
        for effect in skill.effects:
            if effect.parameter is None:
                continue
            if effect.prop == KG.contentLevel and (effect.by or effect.to
                                                   or isinstance(effect.value, Decimal)):
                continue
            if effect.direction == KG.Assign and isinstance(effect.value, bool):
                continue
            self.left_out.append(f"{skill.name} is left out ({local(effect.prop)} is outside the "
                                 "encoding)")
            return False
        numbers = [p for p in skill.parameters if p not in entity_parameters(skill, self.knowledge)]
        used = {e.by for e in skill.effects} | {e.to for e in skill.effects}
        if any(p.name not in used for p in numbers):
            self.left_out.append(f"{skill.name} is left out (a number no encoded rule gives)")
            return False
        return True

    def _zero_amounts(self, skill: SkillDefinition):
        entities = {p.name for p in entity_parameters(skill, self.knowledge)}
        return [(p.name, Decimal(0)) for p in skill.parameters if p.name not in entities]

    def _bindings(self, skill: SkillDefinition):
        parameters = entity_parameters(skill, self.knowledge)
        choices = [[n.id for n in self.env.entities.values() if fits(n, p.type, self.knowledge)]
                   for p in parameters]
        for combination in itertools.product(*choices):
            if len(set(combination)) == len(combination):
                yield tuple(zip((p.name for p in parameters), combination, strict=True))

    def _static_preconditions(self, skill: SkillDefinition, args: dict) -> bool:
        """The precondition parts on what no encoded skill changes hold now; the rest must be
        truth values (encoded as fluent conditions)."""
        for parameter, shape in skill.preconditions:
            node = self.env.entities[args[parameter]]
            if shape.concept is not None and not shape.concept.contains(node.types, self.knowledge):
                return False
            for prop in shape.properties:
                if prop.path[0] not in self.changed:
                    if not prop.contains(node, self.knowledge):
                        return False
                elif prop.path == (KG.contentLevel,) and is_numeric(prop.variation):
                    continue  # encoded as a numeric condition
                elif not (len(prop.path) == 1 and isinstance(prop.variation, Fixed)
                          and isinstance(prop.variation.value, bool)):
                    raise OutsideFragment(f"precondition {local(prop.path[0])} of {skill.name} is "
                                          "outside the kairos strategy's encoding")
        return True

    def _ground(self, skill: SkillDefinition, bindings) -> None:
        transfer = transfer_effects(skill)
        single = _single_change(skill)
        args = dict(bindings)
        if transfer is not None:
            rules = [("all", None), ("fill", None)]
            rules += [(r, p) for p in self.points for r in ("target", "source")]
        elif single is not None and single.by is not None:
            grow = single.direction == KG.Increase
            rules = [("fill" if grow else "all", None)] + [("target", p) for p in self.points]
        elif single is not None and single.to is not None:
            rules = [("target", p) for p in self.points]
        else:
            rules = [("none", None)]
        for rule, point in rules:
            name = f"a{len(self.calls)}"
            action = self.up.InstantaneousAction(name)
            if self._encode(action, skill, args, transfer, single, rule, point):
                self.calls[name] = Call(skill, bindings, rule, point)
                self.problem.add_action(action)

    def _encode(self, action, skill, args, transfer, single, rule, point) -> bool:
        """Preconditions and effects of one grounded call; False if it could never apply."""
        up = self.up
        obj = {name: self.objects[iri] for name, iri in args.items()}
        for parameter, shape in skill.preconditions:
            for prop in shape.properties:
                if prop.path[0] not in self.changed:
                    continue
                if prop.path == (KG.contentLevel,):
                    action.add_precondition(self._members(prop.variation, self.level(obj[parameter])))
                else:
                    wanted = self.truth[prop.path[0]](obj[parameter])
                    action.add_precondition(wanted if prop.variation.value else up.Not(wanted))
        level = self.level
        if transfer is not None:
            s, t = obj[transfer.decrease.parameter], obj[transfer.increase.parameter]
            target = self.env.entities[args[transfer.increase.parameter]]
            cap = _millilitres(target.value(KG.contentVolume), "a capacity")
            mark = _millilitres(point, "a level") if point is not None else 0
            amount = {"all": level(s), "fill": up.Minus(cap, level(t)),
                      "target": up.Minus(mark, level(t)), "source": up.Minus(level(s), mark)}[rule]
            action.add_precondition(up.GT(amount, 0))
            action.add_precondition(up.LE(amount, level(s)))
            action.add_precondition(up.LE(up.Plus(level(t), amount), cap))
            action.add_decrease_effect(level(s), amount)
            action.add_increase_effect(level(t), amount)
        elif single is not None:
            e = obj[single.parameter]
            node = self.env.entities[args[single.parameter]]
            if node not in self.containers:
                return False
            cap = _millilitres(node.value(KG.contentVolume), "a capacity")
            if single.by is not None or single.to is not None:
                goal = {"fill": cap, "all": 0}.get(rule)
                goal = _millilitres(point, "a level") if goal is None else goal
                if single.by is not None:
                    grow = single.direction == KG.Increase
                    action.add_precondition(up.LT(level(e), goal) if grow else up.GT(level(e), goal))
                action.add_precondition(up.LE(goal, cap))
                action.add_effect(level(e), goal)
            else:
                value = _millilitres(single.value, "an assigned level")
                action.add_precondition(up.Not(up.Equals(level(e), value)))
                action.add_effect(level(e), value)
        for effect in skill.effects:
            if effect.prop != KG.contentLevel and effect.parameter is not None:
                action.add_effect(self.truth[effect.prop](obj[effect.parameter]), effect.value is True)
        return True

    def _members(self, variation, fluent):
        """A numeric variation as a condition on a level in millilitres (a union: a disjunction)."""
        up = self.up
        parts = []
        for span in interval_set(variation).spans:
            conditions = []
            if span.lower is not None:
                bound = Fraction(span.lower / MILLILITRE)
                conditions.append(up.GE(fluent, bound) if span.lower_closed else up.GT(fluent, bound))
            if span.upper is not None:
                bound = Fraction(span.upper / MILLILITRE)
                conditions.append(up.LE(fluent, bound) if span.upper_closed else up.LT(fluent, bound))
            parts.append(up.And(*conditions) if conditions else up.TRUE())
        return up.Or(*parts) if parts else up.FALSE()

    def _meets(self, variation: InstanceVariation, node: Node):
        """The condition that the entity is in the variation (written once per pair)."""
        key = (id(variation), node.id)
        if key not in self._met:
            self._met[key] = self._condition(variation, node)
        return self._met[key]

    def _condition(self, variation: InstanceVariation, node: Node):
        up = self.up
        conditions = []
        for prop in variation.properties:
            if prop.path == (KG.contentLevel,) and is_numeric(prop.variation):
                if node not in self.containers:
                    return up.FALSE()
                conditions.append(self._members(prop.variation, self.level(self.objects[node.id])))
            elif len(prop.path) == 1 and isinstance(prop.variation, Fixed) \
                    and isinstance(prop.variation.value, bool) and prop.path[0] in self.truth:
                fluent = self.truth[prop.path[0]](self.objects[node.id])
                conditions.append(fluent if prop.variation.value else up.Not(fluent))
            elif prop.path[0] not in self.changed:
                conditions.append(up.TRUE() if prop.contains(node, self.knowledge) else up.FALSE())
            else:
                raise OutsideFragment(f"the goal's {local(prop.path[0])} is outside the kairos "
                                      "strategy's encoding")
        for bound in variation.bounds:
            if bound.other in self.changed or (bound.path in self.changed and bound.path != KG.contentLevel):
                raise OutsideFragment(f"the goal's bound {bound.describe()} is outside the kairos "
                                      "strategy's encoding")
            derived = bound_interval(bound, node) if node in self.containers else None
            if bound.path not in self.changed or derived is None:
                conditions.append(up.TRUE() if bound.contains(node) else up.FALSE())
            else:
                conditions.append(self._members(derived.variation, self.level(self.objects[node.id])))
        return up.And(*conditions) if conditions else up.TRUE()

    def _goal(self):
        """Type-A: some assignment of the variations, and of each counted part's minimum, to
        distinct admitted entities meets all; and every universal and maximum holds."""
        up = self.up
        options = [admitted(v, self.env, self.knowledge) for v in self.variations]
        counted = [(p.variation, p.least, admitted(p.variation, self.env, self.knowledge))
                   for p in self.parts if isinstance(p, CountedPart) and p.least]
        self._too_many(math.prod(len(row) for row in options)
                       * math.prod(math.comb(len(row), least) for _, least, row in counted))
        meets = [{n.id: self._meets(v, n) for n in row}
                 for v, row in zip(self.variations, options, strict=True)]
        disjuncts = []
        minimums = [list(itertools.combinations(row, least)) for _, least, row in counted]
        for choice in itertools.product(*options):
            for picks in itertools.product(*minimums):
                taken = [n.id for n in choice] + [n.id for pick in picks for n in pick]
                if len(set(taken)) == len(taken):
                    disjuncts.append(_all(up, [meets[i][n.id] for i, n in enumerate(choice)]
                                          + [self._meets(v, n) for (v, _, _), pick in zip(counted, picks,
                                                                                         strict=True)
                                             for n in pick]))
        matched = up.Or(*disjuncts) if disjuncts else up.FALSE()
        if not self.parts:
            return matched
        return _all(up, [matched, *(c for part in self.parts for c in self._part_conditions(part))])

    def _part_conditions(self, part):
        """A universal: each admitted entity is out of its scope or meets its requirement; a
        maximum m: no m + 1 admitted entities are all in its variation."""
        up = self.up
        if isinstance(part, Universal):
            meets = {n.id for n in admitted(part.requirement, self.env, self.knowledge)}
            return [up.Or(up.Not(self._meets(part.scope, n)),
                          self._meets(part.requirement, n) if n.id in meets else up.FALSE())
                    for n in admitted(part.scope, self.env, self.knowledge)]
        if part.most is None:
            return []
        row = admitted(part.variation, self.env, self.knowledge)
        self._too_many(math.comb(len(row), part.most + 1))
        return [up.Not(_all(up, [self._meets(part.variation, n) for n in group]))
                for group in itertools.combinations(row, part.most + 1)]

    @staticmethod
    def _too_many(ways: int) -> None:
        if ways > MAX_ASSIGNMENTS:
            raise OutsideFragment(f"the goal has more than {MAX_ASSIGNMENTS} ways to give its "
                                  "variations entities, more than the kairos strategy writes out")


def _all(up, conditions: list):
    return up.And(*conditions) if conditions else up.TRUE()
