"""`plan`: the one entry point: check the options, then run the strategy asked for.

The strategies live in their own modules (`strategies` names them); the result types are in
`results` and are re-exported here for callers that plan.
"""

from __future__ import annotations

from kgoal.model.environment import Environment
from kgoal.model.errors import KGoalError
from kgoal.model.knowledge import Knowledge
from kgoal.planning.results import MAX_EXPANSIONS, METRICS, PlanRequest, PlanResult, PlanStatus
from kgoal.planning.strategies import strategy as find_strategy
from kgoal.planning.strategies import strategy_names
from kgoal.rdf.goals import GoalDocument

__all__ = ["METRICS", "STRATEGIES", "PlanResult", "PlanStatus", "plan"]

STRATEGIES = strategy_names()


def plan(env: Environment, doc: GoalDocument, knowledge: Knowledge, metric: str = "steps",
         strategy: str = "joint", max_expansions: int = MAX_EXPANSIONS) -> PlanResult:
    """Plan into the goal. `joint` (default) is optimal for the metric and verified; `paper`
    reproduces the paper's per-difference procedure, whose plan is verified and reported as
    failing when its independent per-variation plans interfere."""
    if metric not in METRICS:
        raise KGoalError(f"unknown metric {metric!r}; choose one of {', '.join(METRICS)}")
    run = find_strategy(strategy)
    return run(PlanRequest(env, doc, knowledge, metric, max_expansions))
