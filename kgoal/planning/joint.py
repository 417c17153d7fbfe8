"""The default strategy: the whole environment planned jointly, optimal for the chosen metric.

Compare first (nothing to do if the goal holds), then try the quick proofs that the goal is
unreachable, then search (`search`), and verify the plan found by applying its effects and
checking the result against the goal before returning it.
"""

from __future__ import annotations

from kgoal.check.verdict import check
from kgoal.model.errors import PlannerBugError
from kgoal.planning.avoid import explain_avoided
from kgoal.planning.problem import JointProblem
from kgoal.planning.results import PlanRequest, PlanResult, PlanStatus
from kgoal.planning.search import JointSearch
from kgoal.planning.skills import load_skills
from kgoal.planning.steps import apply_plan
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
    proof = prove_unreachable(env, doc, knowledge, tuple(skills.values()))
    if proof is not None:
        return PlanResult(PlanStatus.UNREACHABLE, metric=metric, explanation=proof, proven=True)
    problem = JointProblem(env, doc.goal.instance_variations, knowledge, skills, metric, request.avoid)
    search = JointSearch(problem, request.max_expansions, request.timeout)
    outcome = search.search(env)
    if outcome.steps is None:
        return PlanResult(PlanStatus.UNREACHABLE, metric=metric, explanation=_why_not(
            request, problem, search, outcome), expanded=outcome.expanded,
            proven=outcome.stopped is None and not search.moves.incomplete)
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


def _why_not(request: PlanRequest, problem: JointProblem, search: JointSearch, outcome) -> str:
    """The search's verdict with what stood in its way: side effects no skill undoes, steps that
    failed before, places out of reach, what the gripper cannot hold. A search that stopped at a
    budget says that it proved nothing."""
    if outcome.stopped is not None:
        budget = BUDGETS[outcome.stopped].format(max_expansions=search.max_expansions,
                                                  timeout=search.timeout or 0,
                                                  max_generated=search.max_generated)
        states = f"{outcome.expanded} state{'' if outcome.expanded == 1 else 's'}"
        parts = [f"gave up after {states} at {budget}: not proven unreachable"]
    elif search.moves.incomplete:
        parts = [f"no plan found in the {outcome.expanded} states the moves lead to, not proven "
                 "unreachable: " + "; ".join(sorted(search.moves.incomplete)[:SHOWN_BLOCKERS])]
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
