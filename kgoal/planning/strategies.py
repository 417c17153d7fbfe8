"""Planner strategies by name, each imported only when it is asked for.

A strategy is a function `PlanRequest -> PlanResult` in its own module; adding one is writing
that module and naming it here (as unified-planning's engine factory names its engines), so the
planner never imports a strategy it does not run and no module imports another for its side
effects.
"""

from __future__ import annotations

from collections.abc import Callable
from importlib import import_module

from kgoal.model.errors import KGoalError
from kgoal.planning.results import PlanRequest, PlanResult

Strategy = Callable[[PlanRequest], PlanResult]

# name -> "module:function"; the first is the default
STRATEGIES: dict[str, str] = {
    "joint": "kgoal.planning.joint:joint_plan",  # all variations planned together, optimal
    "paper": "kgoal.planning.paper:paper_plan",  # the paper's per-difference procedure (III-D)
    "kairos": "kgoal.planning.kairos:kairos_plan",  # compiled for Kairos (optional extra)
}


# the strategies that plan counted and universal parts and share bounds (the others plan such a
# goal only when it already holds)
PLANS_PARTS = frozenset({"joint", "kairos"})


def strategy_names() -> tuple[str, ...]:
    return tuple(STRATEGIES)


def strategy(name: str) -> Strategy:
    """The strategy registered under `name`; a user error naming the choices if there is none."""
    if name not in STRATEGIES:
        raise KGoalError(f"unknown strategy {name!r}; choose one of {', '.join(STRATEGIES)}")
    module, _, function = STRATEGIES[name].partition(":")
    return getattr(import_module(module), function)
