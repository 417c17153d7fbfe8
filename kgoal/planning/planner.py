"""`plan`: the one entry point: check the options, then run the strategy asked for.

The strategies live in their own modules (`strategies` names them); the result types are in
`results` and are re-exported here for callers that plan.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import replace

from kgoal.check.verdict import check, short_id
from kgoal.model.environment import Environment, Node
from kgoal.model.errors import KGoalError, UnplannableGoalError
from kgoal.model.knowledge import Knowledge
from kgoal.model.terms import KG
from kgoal.planning.avoid import Avoided
from kgoal.planning.results import MAX_EXPANSIONS, METRICS, TIMEOUT, PlanRequest, PlanResult, PlanStatus
from kgoal.planning.strategies import PLANS_PARTS, strategy_names
from kgoal.planning.strategies import strategy as find_strategy
from kgoal.rdf.goals import GoalDocument
from kgoal.variations.relations import MatchedReference, part_relations
from kgoal.variations.zones import BallZone, BoxZone
from kgoal.world.layout import no_pose

__all__ = ["METRICS", "STRATEGIES", "Avoided", "PlanResult", "PlanStatus", "plan"]

STRATEGIES = strategy_names()


def plan(env: Environment, doc: GoalDocument, knowledge: Knowledge, metric: str = "steps",
         strategy: str = "joint", max_expansions: int = MAX_EXPANSIONS,
         avoid: Iterable[Avoided] = (), timeout: float | None = TIMEOUT) -> PlanResult:
    """Plan into the goal. `joint` (default) is optimal for the metric and verified; `paper`
    reproduces the paper's per-difference procedure, whose plan is verified and reported as
    failing when its independent per-variation plans interfere. No strategy uses a step that
    matches one of `avoid` (steps a run saw fail, `Avoided.of(step, reason)`). A search that
    reaches `max_expansions` states or `timeout` seconds stops and says so (`proven` False)."""
    if metric not in METRICS:
        raise KGoalError(f"unknown metric {metric!r}; choose one of {', '.join(METRICS)}")
    avoid = frozenset(avoid)
    if not all(isinstance(a, Avoided) for a in avoid):
        raise KGoalError("avoid takes Avoided steps (kgoal.planning.avoid.Avoided)")
    if timeout is not None and not timeout > 0:
        raise KGoalError(f"the planning timeout must be a positive number of seconds, not {timeout}")
    goal = doc.goal
    if strategy not in PLANS_PARTS and (goal.parts or any(v.bounds for v in goal.instance_variations)):
        refused = _unplanned_parts(env, doc, knowledge, metric, strategy)
        if refused is not None:
            return refused
    run = find_strategy(strategy)
    _refuse_relations(env, doc, knowledge, strategy)
    _refuse_places_without_poses(env, doc, knowledge)
    result = run(PlanRequest(env, doc, knowledge, metric, max_expansions, avoid, timeout))
    if not avoid:
        return result
    return replace(result, avoided=tuple(sorted(avoid, key=lambda a: (str(a.skill), a.bindings, a.reason))))


def _refuse_relations(env: Environment, doc: GoalDocument, knowledge: Knowledge, strategy: str) -> None:
    """The joint strategy plans a reference that is the entity matched to another part (it
    chooses the pairing with the moves); no strategy plans next-to yet, nor does any other
    strategy plan relations: one that already holds is satisfied, any other is refused naming
    the part, never planned as if the relation were not there."""
    relations = part_relations(doc.goal.instance_variations, doc.source)
    if strategy == "joint":
        relations = tuple(r for r in relations if not isinstance(r.variation, MatchedReference))
    if not relations:
        return
    checked = check(env, doc, knowledge)
    if checked.satisfied:
        return
    names = [short_id(doc.variation_id(i)) for i in range(len(doc.goal.instance_variations))]
    unmet = {o.index for o in checked.outcomes if any(not r.holds for r in o.relations)}
    first = next((r for r in relations if r.source in unmet), relations[0])
    state = "the environment does not meet" if first.source in unmet else \
        "holds now, but planning the other parts could break"
    raise UnplannableGoalError(
        f"the {strategy} strategy does not plan {'next-to ' if strategy == 'joint' else ''}relations "
        f"between parts: part {names[first.source]} needs "
        f"one ({first.describe(names)}), which {state}", file=doc.source,
        term=str(doc.goal.instance_variations[first.source].iri))


def _refuse_places_without_poses(env: Environment, doc: GoalDocument, knowledge: Knowledge) -> None:
    """A goal that asks where things stand cannot be planned in a state whose locations say only
    how things stand to their references (no kg:pose): the free places are not known, and
    planning as if every such entity stood at its reference's origin would invent reasons."""
    wants_a_place = any(KG.pose in p.path or isinstance(p.variation, BoxZone | BallZone)
                        for v in doc.goal.instance_variations for p in v.properties)
    if not wants_a_place:
        return
    for iri, node in env.entities.items():
        loc = node.value(KG.location)
        if isinstance(loc, Node) and not isinstance(loc.value(KG.pose), Node):
            raise UnplannableGoalError(
                f"kgoal plan cannot plan where things go in this state: {no_pose(iri, loc, knowledge)}",
                file=env.source, term=str(iri))


def _unplanned_parts(env: Environment, doc: GoalDocument, knowledge: Knowledge, metric: str,
                     strategy: str) -> PlanResult | None:
    """Only the joint and kairos strategies plan counted and universal parts and relative
    bounds (`strategies.PLANS_PARTS`): under another strategy such a goal is planned only when it already
    holds (nothing to do); otherwise the part it cannot plan for is named, rather than a plan
    for the rest passed off as a plan for the goal."""
    result = check(env, doc, knowledge)
    if result.satisfied:
        return PlanResult(PlanStatus.SATISFIED, metric=metric, assignment=result.assignment,
                          verified=True)
    if not result.parts:
        variation = next(o for o in result.outcomes if o.variation.bounds)
        raise UnplannableGoalError(
            f"the {strategy} strategy does not plan for bounds relative to another property, such "
            f"as {variation.id}'s {variation.variation.bounds[0].describe()} (the joint and kairos "
            "strategies do)", file=doc.source,
            term=variation.id)
    failing = next((p for p in result.parts if not p.holds), result.parts[0])
    raise UnplannableGoalError(
        f"the {strategy} strategy does not plan for \"{failing.part.quantifier.value}\" parts "
        f"such as {failing.id} ({failing.part.describe()}); it plans goals whose parts each ask "
        "for one entity (the joint and kairos strategies plan them)", file=doc.source, term=failing.id)
