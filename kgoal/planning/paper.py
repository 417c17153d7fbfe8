"""The paper's procedure as written (III-D), kept to reproduce its results and its failures.

Per instance variation and candidate entity, each difference is solved on its own: for a content
level, the other containers are sorted by content (ascending when the level must rise,
descending when it must fall; equal ones in the environment's order) and poured from or into,
one after the other, while that reduces the difference; a skill whose precondition fails is
skipped (the paper had no recursive precondition solving). A min-cost matching then picks one
entity per variation, and the per-variation plans are concatenated. Nothing checks that one
variation's plan leaves another's intact — which is why the paper's lower table fails — so the
plan is verified here and reported as not verified when it does not reach the goal.
"""

from __future__ import annotations

from decimal import Decimal

from kgoal.check.verdict import check
from kgoal.model.environment import Environment, Node
from kgoal.model.knowledge import Knowledge
from kgoal.model.terms import KG
from kgoal.planning.avoid import Avoided, explain_avoided, first_match
from kgoal.planning.results import PlanRequest, PlanResult, PlanStatus
from kgoal.planning.skills import load_skills, transfer_effects
from kgoal.planning.steps import (
    InfeasibleStep,
    Step,
    apply_plan,
    apply_step,
    assignment_steps,
    failed_preconditions,
    free_room,
)
from kgoal.planning.targets import admitted, aim_points, level_set
from kgoal.variations.algebra import Fixed, InstanceVariation
from kgoal.variations.intervals import is_numeric
from kgoal.variations.matching import min_cost_assignment


class _Avoiding:
    """The failed steps the procedure skips, and those it met (for the explanation)."""

    def __init__(self, avoid: frozenset[Avoided]):
        self.avoid = avoid
        self.hits: set[Avoided] = set()

    def hit(self, step: Step) -> bool:
        found = first_match(self.avoid, step)
        if found is not None:
            self.hits.add(found)
        return found is not None


def _pair_plan(env: Environment, node: Node, variation: InstanceVariation, knowledge: Knowledge,
               skills, avoid: _Avoiding) -> list[Step] | None:
    """The paper's plan for one entity and one variation, or None (P = ∅)."""
    steps: list[Step] = []
    state = env
    for prop in variation.properties:
        current = state.entities[node.id]
        if prop.contains(current, knowledge):
            continue
        if prop.path == (KG.contentLevel,) and is_numeric(prop.variation):
            found = _content_plan(state, current, prop, knowledge, skills, avoid)
        elif len(prop.path) == 1 and isinstance(prop.variation, Fixed):
            found = _assign_plan(state, current, prop, knowledge, skills, avoid)
        else:
            found = None
        if found is None:
            return None
        for step in found:
            state = apply_step(state, step)
        steps += found
    if variation.contains(state.entities[node.id], knowledge):
        return steps
    return None


def _content_plan(env: Environment, node: Node, prop, knowledge, skills,
                  avoid: _Avoiding) -> list[Step] | None:
    members = level_set(prop, node, knowledge)
    level = node.value(KG.contentLevel)
    points = aim_points(members)
    if not points:
        return None
    target = min(points, key=lambda p: (abs(p - level), p))
    rising = level <= target
    pour = next((s for s in skills.values() if s.iri == KG.Pouring), None) or next(
        (s for s in skills.values() if transfer_effects(s) and not transfer_effects(s).extra), None)
    if pour is None:
        return None
    transfer = transfer_effects(pour)
    # a stable sort: containers that hold the same stay in the environment's order (the paper's
    # three-pour plan: 0.1 from M, 0.1 from C1, 0.02 from C2)
    others = sorted((n for n in env.entities.values()
                     if n.id != node.id and isinstance(n.value(KG.contentLevel), Decimal)),
                    key=lambda n: n.value(KG.contentLevel), reverse=not rising)
    steps: list[Step] = []
    state = env
    for other in others:
        me = state.entities[node.id]
        gap = target - me.value(KG.contentLevel)
        if gap == 0:
            break
        other = state.entities[other.id]
        source, sink = (other, me) if rising else (me, other)
        amount = min(abs(gap), source.value(KG.contentLevel), free_room(sink))
        if amount <= 0:
            continue
        step = Step(pour, tuple(sorted(((transfer.increase.parameter, sink.id),
                                        (transfer.decrease.parameter, source.id),
                                        (transfer.amount, amount)))))
        if failed_preconditions(state, step, knowledge) or avoid.hit(step):
            continue  # "if a skill can be executed with the two objects"
        state = apply_step(state, step)
        steps.append(step)
    final = state.entities[node.id].value(KG.contentLevel)
    return steps if members.contains(final) else None


def _assign_plan(env, node: Node, prop, knowledge, skills, avoid: _Avoiding) -> list[Step] | None:
    """The first skill that assigns the value and can run now (no precondition solving)."""
    for step in assignment_steps(skills.values(), node.id, prop.path[0], prop.variation.value):
        if not failed_preconditions(env, step, knowledge) and not avoid.hit(step):
            return [step]
    return None


def paper_plan(request: PlanRequest) -> PlanResult:
    """The paper's plan: per variation and entity on their own, then a min-cost matching."""
    env, doc, knowledge, metric = request.env, request.doc, request.knowledge, request.metric
    initial = check(env, doc, knowledge)
    if initial.satisfied:
        return PlanResult(PlanStatus.SATISFIED, metric=metric, strategy="paper",
                          assignment=initial.assignment, verified=True)
    avoid = _Avoiding(request.avoid)
    options = _options(env, doc.goal.instance_variations, knowledge, metric, avoid)
    choice = min_cost_assignment([{e: cost for e, (cost, _) in row.items()} for row in options])
    if choice is None:
        why = "the paper's procedure finds no plan for every variation"
        if avoid.hits:
            why += "; " + explain_avoided(avoid.hits)
        # the procedure is incomplete (no precondition solving, one order of sources): its
        # failure proves nothing
        return PlanResult(PlanStatus.UNREACHABLE, metric=metric, strategy="paper", explanation=why,
                          proven=False)
    steps = tuple(s for i, entity in enumerate(choice) for s in options[i][entity][1])
    cost = sum((options[i][entity][0] for i, entity in enumerate(choice)), Decimal(0))
    assignment = {doc.variation_id(i): str(e) for i, e in enumerate(choice)}
    try:
        final = check(apply_plan(env, steps), doc, knowledge)
        verified = final.satisfied
        why = None if verified else (
            "the plans of the variations, made independently, do not reach the goal together: "
            + "; ".join(r.message for r in final.reasons.reasons if not r.holds))
    except InfeasibleStep as exc:
        verified, why = False, f"the plans of the variations, made independently, collide: {exc}"
    return PlanResult(PlanStatus.PLANNED, steps, cost, metric, explanation=why,
                      assignment=assignment, strategy="paper", verified=verified)


def _options(env: Environment, variations, knowledge: Knowledge, metric: str,
             avoid: _Avoiding) -> list[dict]:
    """Per variation, {entity: (cost, plan)} for every entity the paper's procedure plans for."""
    skills = load_skills(knowledge)
    options: list[dict] = []
    for variation in variations:
        row = {}
        for node in admitted(variation, env, knowledge):
            try:
                steps = _pair_plan(env, node, variation, knowledge, skills, avoid)
            except InfeasibleStep:
                steps = None
            if steps is not None:
                cost = Decimal(len(steps)) if metric == "steps" else sum(
                    (s.duration(env) for s in steps), Decimal(0))
                row[node.id] = (cost, steps)
        options.append(row)
    return options
