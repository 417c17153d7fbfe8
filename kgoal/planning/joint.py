"""The default strategy: the whole environment planned jointly, optimal for the chosen metric.

Compare first (nothing to do if the goal holds); a problem outside what the search models
(`fragment`) goes, after the quick proofs that the goal is unreachable, to Kairos (`fallback`),
which says so; else search (`search`), and verify the plan found by applying its effects and
checking the result against the goal before returning it.
"""

from __future__ import annotations

from kgoal.check.verdict import check
from kgoal.model.errors import PlannerBugError
from kgoal.planning.avoid import explain_avoided
from kgoal.planning.fallback import fall_back
from kgoal.planning.fragment import outside_joint, parts_outside_joint
from kgoal.planning.problem import JointProblem
from kgoal.planning.results import PlanRequest, PlanResult, PlanStatus
from kgoal.planning.search import JointSearch
from kgoal.planning.skills import load_skills
from kgoal.planning.steps import apply_plan
from kgoal.planning.targets import LevelSets
from kgoal.planning.unreachable import lasting_side_effects, prove_unreachable

SHOWN_BLOCKERS = 3  # reasons out of reach an explanation names at most


def joint_plan(request: PlanRequest) -> PlanResult:
    """An optimal, verified plan into the goal, or why there is none."""
    env, doc, knowledge, metric = request.env, request.doc, request.knowledge, request.metric
    initial = check(env, doc, knowledge)
    if initial.satisfied:
        return PlanResult(PlanStatus.SATISFIED, metric=metric, assignment=initial.assignment,
                          verified=True)
    skills = load_skills(knowledge)
    # the quick proofs rest on what the skills' effects allow, not on the search's moves: they
    # hold inside the fragment and outside it
    levels = LevelSets(knowledge)
    proof = prove_unreachable(env, doc, knowledge, tuple(skills.values()), levels)
    if proof is not None:
        return PlanResult(PlanStatus.UNREACHABLE, metric=metric, explanation=proof, proven=True)
    outside = outside_joint(env, doc.goal.evaluated, knowledge, skills.values()) + \
        parts_outside_joint(doc.goal.parts, skills.values(), env, knowledge)
    if outside:
        return fall_back(request, outside,
                         lambda r, ceiling: _searched(r, skills, complete=False, ceiling=ceiling))
    return _searched(request, skills, levels=levels)


def _searched(request: PlanRequest, skills, complete: bool = True,
              levels: LevelSets | None = None, ceiling=None) -> PlanResult:
    """The joint search's answer; an exhausted search is a proof only when its moves are
    `complete` (the problem is inside the fragment). With a `ceiling`, only plans cheaper than
    it are looked for."""
    env, doc, knowledge, metric = request.env, request.doc, request.knowledge, request.metric
    problem = JointProblem(env, doc.goal.instance_variations, knowledge, skills, metric, request.avoid,
                           levels, doc.goal.parts)
    search = JointSearch(problem, request.max_expansions, request.timeout, ceiling=ceiling)
    outcome = search.search(env)
    if outcome.steps is None:
        return PlanResult(PlanStatus.UNREACHABLE, metric=metric, explanation=_why_not(
            request, problem, search, outcome, complete), expanded=outcome.expanded,
            proven=complete and outcome.stopped is None and not search.moves.incomplete)
    final = check(apply_plan(env, outcome.steps), doc, knowledge)
    if not final.satisfied:
        raise PlannerBugError("the joint planner returned a plan whose effects do not reach the goal")
    return PlanResult(PlanStatus.PLANNED, outcome.steps, outcome.cost, metric,
                      assignment=final.assignment, expanded=outcome.expanded, verified=True)


BUDGETS = {  # what stopped a search, in words
    "states": "its budget of {max_expansions} expanded states",
    "time": "its time budget of {timeout:g} s",
    "memory": "its memory budget of {max_generated} states held",
}


def _why_not(request: PlanRequest, problem: JointProblem, search: JointSearch, outcome,
             complete: bool = True) -> str:
    """The search's verdict with what stood in its way: side effects no skill undoes, steps that
    failed before, places out of reach, what the gripper cannot hold. A search that stopped at a
    budget says that it proved nothing."""
    if outcome.stopped is not None:
        budget = BUDGETS[outcome.stopped].format(max_expansions=search.max_expansions,
                                                  timeout=search.timeout or 0,
                                                  max_generated=search.max_generated)
        states = f"{outcome.expanded} state{'' if outcome.expanded == 1 else 's'}"
        parts = [f"gave up after {states} at {budget}: not proven unreachable"]
    elif search.moves.incomplete or not complete:
        left_out = sorted(search.moves.incomplete)[:SHOWN_BLOCKERS]
        parts = [f"no plan found in the {outcome.expanded} states the moves lead to, not proven "
                 "unreachable" + (": " + "; ".join(left_out) if left_out else "")]
    else:
        parts = ["no sequence of skills reaches the goal"]  # every state its moves lead to was searched
    parts += lasting_side_effects(request.env, request.doc, request.knowledge, problem.skills)
    if search.moves.avoided:
        parts.append(explain_avoided(search.moves.avoided))
    if search.moves.blocked:
        parts.append("out of reach: " + "; ".join(sorted(search.moves.blocked)[:SHOWN_BLOCKERS]))
    parts += sorted(search.moves.taken)[:SHOWN_BLOCKERS]
    parts += sorted(search.moves.ungraspable)[:SHOWN_BLOCKERS]
    return "; ".join(parts)
