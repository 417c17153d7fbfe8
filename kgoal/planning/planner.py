"""`plan`: compare, prove unreachable or search, then verify the plan before returning it."""

from __future__ import annotations

from dataclasses import dataclass, field
from decimal import Decimal
from enum import Enum

from kgoal.check.verdict import check
from kgoal.model.environment import Environment
from kgoal.model.errors import KGoalError
from kgoal.model.knowledge import Knowledge
from kgoal.planning.joint import JointPlanner
from kgoal.planning.skills import load_skills
from kgoal.planning.steps import Step, apply_plan
from kgoal.planning.unreachable import prove_unreachable
from kgoal.rdf.goals import GoalDocument

METRICS = ("steps", "duration")
STRATEGIES = ("joint", "paper")


class PlanStatus(Enum):
    SATISFIED = "satisfied"
    PLANNED = "planned"
    UNREACHABLE = "unreachable"


@dataclass(frozen=True)
class PlanResult:
    status: PlanStatus
    steps: tuple[Step, ...] = ()
    cost: Decimal = Decimal(0)
    metric: str = "steps"
    explanation: str | None = None
    assignment: dict = field(default_factory=dict)
    expanded: int = 0
    strategy: str = "joint"
    verified: bool = True

    def to_json(self) -> dict:
        out = {"status": self.status.value, "metric": self.metric, "strategy": self.strategy,
               "cost": str(self.cost), "steps": [s.to_json() for s in self.steps],
               "assignment": self.assignment, "verified": self.verified, "expanded": self.expanded}
        if self.explanation is not None:
            out["explanation"] = self.explanation
        return out


class PlanVerificationError(KGoalError):
    """A plan that does not reach the goal when its effects are applied: a planner bug."""


def plan(env: Environment, doc: GoalDocument, knowledge: Knowledge, metric: str = "steps",
         strategy: str = "joint", max_expansions: int = 20000) -> PlanResult:
    """Plan into the goal. `joint` (default) is optimal for the metric and verified; `paper`
    reproduces the paper's per-difference procedure, whose plan is verified and reported as
    failing when its independent per-variation plans interfere."""
    if metric not in METRICS:
        raise KGoalError(f"unknown metric {metric!r}; choose one of {', '.join(METRICS)}")
    if strategy not in STRATEGIES:
        raise KGoalError(f"unknown strategy {strategy!r}; choose one of {', '.join(STRATEGIES)}")
    if strategy == "paper":
        from kgoal.planning.paper import paper_plan

        return paper_plan(env, doc, knowledge, metric)
    initial = check(env, doc, knowledge)
    if initial.satisfied:
        return PlanResult(PlanStatus.SATISFIED, metric=metric, assignment=initial.assignment)
    skills = load_skills(knowledge)
    changeable = {e.prop for s in skills.values() for e in s.effects}
    proof = prove_unreachable(env, doc, knowledge, changeable)
    if proof is not None:
        return PlanResult(PlanStatus.UNREACHABLE, metric=metric, explanation=proof)
    planner = JointPlanner(env, doc.goal.instance_variations, knowledge, skills, metric,
                           max_expansions=max_expansions)
    outcome = planner.search(env)
    if outcome.steps is None:
        why = ("no sequence of skills reaches the goal" if outcome.exhausted else
               f"no plan found within {max_expansions} expanded states")
        if planner.blocked:
            why += "; out of reach: " + "; ".join(sorted(planner.blocked)[:3])
        return PlanResult(PlanStatus.UNREACHABLE, metric=metric, explanation=why,
                          expanded=outcome.expanded)
    final = check(apply_plan(env, outcome.steps), doc, knowledge)
    if not final.satisfied:
        raise PlanVerificationError("the planner returned a plan whose effects do not reach the goal")
    return PlanResult(PlanStatus.PLANNED, outcome.steps, outcome.cost, metric,
                      assignment=final.assignment, expanded=outcome.expanded)
