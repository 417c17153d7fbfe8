"""What a planning strategy is asked and what it answers, shared by every strategy."""

from __future__ import annotations

from dataclasses import dataclass, field
from decimal import Decimal
from enum import Enum

from kgoal.model.environment import Environment
from kgoal.model.knowledge import Knowledge
from kgoal.planning.avoid import Avoided
from kgoal.planning.steps import Step
from kgoal.rdf.goals import GoalDocument

METRICS = ("steps", "duration")
MAX_EXPANSIONS = 20000  # states the joint search may expand before it gives up undecided
MAX_GENERATED = 200000  # states it may hold (its memory budget, about 0.5 GB) before it gives up
TIMEOUT = 20.0  # seconds the joint search may take by default before it gives up undecided


class PlanStatus(Enum):
    SATISFIED = "satisfied"
    PLANNED = "planned"
    UNREACHABLE = "unreachable"


@dataclass(frozen=True)
class PlanRequest:
    """One planning problem: plan `env` into the goal of `doc`, cheapest by `metric`, with no
    step that matches one of `avoid` (steps seen to fail)."""

    env: Environment
    doc: GoalDocument
    knowledge: Knowledge
    metric: str = "steps"
    max_expansions: int = MAX_EXPANSIONS
    avoid: frozenset[Avoided] = frozenset()
    timeout: float | None = TIMEOUT  # seconds; None: no limit but the states


@dataclass(frozen=True)
class PlanResult:
    """What a strategy answers. `verified` says whether the plan's effects, applied, reach the
    goal (None when there is no plan); `proven` whether an `unreachable` is a proof (True) or
    a search that stopped at its budget of states or time (False: not known either way)."""

    status: PlanStatus
    steps: tuple[Step, ...] = ()
    cost: Decimal = Decimal(0)
    metric: str = "steps"
    explanation: str | None = None
    assignment: dict = field(default_factory=dict)
    expanded: int = 0
    strategy: str = "joint"
    verified: bool | None = None
    avoided: tuple[Avoided, ...] = ()  # the failed steps the plan was made without
    proven: bool | None = None  # for `unreachable` only
    planner: str | None = None  # the strategy that answered, when not the one asked (`fallback`)
    fallback: str | None = None  # why the one asked handed the problem on, in words

    @property
    def answered_by(self) -> str:
        return self.planner or self.strategy

    @property
    def gave_up(self) -> bool:
        """No plan found and none proven impossible (a search stopped at its budget, or an
        incomplete strategy such as the paper's found none)."""
        return self.status is PlanStatus.UNREACHABLE and self.proven is False

    def to_json(self) -> dict:
        out = {"status": self.status.value, "metric": self.metric, "strategy": self.strategy,
               "planner": self.answered_by,
               "cost": str(self.cost), "steps": [s.to_json() for s in self.steps],
               "assignment": self.assignment, "expanded": self.expanded}
        if self.verified is not None:
            out["verified"] = self.verified
        if self.status is PlanStatus.UNREACHABLE:
            out["proven"] = bool(self.proven)
        if self.avoided:
            out["avoided"] = [a.to_json() for a in self.avoided]
        if self.explanation is not None:
            out["explanation"] = self.explanation
        if self.fallback is not None:
            out["fallback"] = self.fallback
        return out
