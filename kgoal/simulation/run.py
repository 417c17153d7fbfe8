"""`kgoal run`: plan, execute in PyBullet, read back and compare after every step, recover.

After each skill the environment is rebuilt from the simulation (poses from PyBullet, contents
from the liquid that flowed, open or closed from where the caps are) and compared with the goal.
The run ends when that state is in the goal. When a skill fails, or the plan is used up
without reaching the goal (the world did something the plan did not expect), kgoal plans again
from the state read back, up to `max_replans` times. The verdict is always the comparison of
the final read-back state with the goal, never the plan's promise.

Plans the arm can carry out: before a plan is executed, each of its steps is checked in a
private copy of the scene (`feasibility.check_plan`); a step found infeasible becomes a fact the
planner respects (`avoid`) and it plans again. A step that fails for a lasting reason (too wide
to hold, out of the arm's workspace) is avoided by every later plan of the run too; a passing
mishap (a slip, a knock) is not, so the same step may be tried again.

Every trace entry also says where the liquid is (`liquid.ledger`): in each container, spilled
and where, or in the hand. After a failed step the world is let settle before it is read back,
so what the skill dropped lands, and spills, within the step that dropped it.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field, replace

from rdflib import URIRef

from kgoal.check.verdict import CheckResult, check
from kgoal.model.environment import Environment
from kgoal.model.knowledge import Knowledge
from kgoal.planning.avoid import Avoided
from kgoal.planning.planner import PlanResult, PlanStatus, plan
from kgoal.planning.steps import Step
from kgoal.rdf.goals import GoalDocument
from kgoal.simulation.execution import Disturbance, Execution, SkillFailure, execute
from kgoal.simulation.feasibility import check_plan
from kgoal.simulation.liquid.ledger import LiquidLedger, litres_text
from kgoal.simulation.robot import Panda
from kgoal.simulation.scene import Scene, SimulationError, build_scene
from kgoal.simulation.trace import DONE, FAILED, START, LiquidEvent, TraceEntry, liquid_events, trace_graph

SETTLE_SECONDS = 0.5
FEASIBILITY_ROUNDS = 8  # plans checked in the private scene before the run says none is feasible


@dataclass(frozen=True)
class RunResult:
    satisfied: bool
    initial: Environment
    final: Environment
    entries: tuple[TraceEntry, ...]
    plans: tuple[PlanResult, ...]
    simulated: float  # seconds of simulated time
    wall: float  # seconds of wall time spent in the simulation
    message: str

    @property
    def replans(self) -> int:
        return max(0, len(self.plans) - 1)

    @property
    def real_time_factor(self) -> float:
        return self.simulated / self.wall if self.wall > 0 else 0.0

    @property
    def last_failure(self) -> TraceEntry | None:
        """The last step that failed (what a run that gave up could not get past)."""
        return next((e for e in reversed(self.entries) if e.status == FAILED), None)

    @property
    def liquid(self) -> LiquidLedger | None:
        """Where every litre is at the end: in containers, spilled and where, in the hand."""
        return self.entries[-1].liquid if self.entries else None

    @property
    def liquid_events(self) -> list[LiquidEvent]:
        """Each step's spills and pours into a container other than the target."""
        return liquid_events(list(self.entries))

    def to_json(self) -> dict:
        out = {"satisfied": self.satisfied, "message": self.message,
               "environment": str(self.initial.iri), "final_environment": str(self.final.iri),
               "plans": [p.to_json() for p in self.plans], "replans": self.replans,
               "trace": [e.to_json() for e in self.entries],
               "simulated_seconds": round(self.simulated, 3), "wall_seconds": round(self.wall, 3),
               "real_time_factor": round(self.real_time_factor, 1)}
        if self.last_failure is not None:
            last = self.last_failure
            out["last_failure"] = {"step": last.index, "description": last.description, "reason": last.reason}
        if self.liquid is not None:
            out["liquid"] = {**self.liquid.to_json(), "initial": litres_text(self.entries[0].liquid.total),
                             "events": [e.to_json() for e in self.liquid_events]}
        return out

    def trace_graph(self, iri: URIRef, goal: URIRef | None):
        return trace_graph(iri, list(self.entries), self.initial.iri, goal)


class Progress:
    """Told what happens, as it happens (the command line draws a progress bar)."""

    def planned(self, result: PlanResult, replanned: bool) -> None: ...

    def started(self, number: int, total: int, step: Step) -> None: ...

    def finished(self, entry: TraceEntry) -> None: ...


@dataclass
class _Run:
    doc: GoalDocument
    knowledge: Knowledge
    metric: str
    progress: Progress
    entries: list[TraceEntry] = field(default_factory=list)
    plans: list[PlanResult] = field(default_factory=list)
    latest: Environment | None = None  # the state last read back from the simulation
    avoided: list[Avoided] = field(default_factory=list)  # steps found infeasible or failed for good

    def record(self, status: str, step: Step | None, scene: Scene, panda: Panda, reason: str | None = None,
               measured=None) -> CheckResult:
        """Read the state back, account for the liquid and compare with the goal: one trace entry."""
        state = scene.read_back()
        self.latest = state
        verdict = check(state, self.doc, self.knowledge)
        liquid = scene.liquid.ledger(scene, _held(scene, panda))
        entry = TraceEntry(len(self.entries), status, step, verdict.satisfied, verdict.distance(),
                           scene.time, reason, measured=measured, liquid=liquid)
        self.entries.append(entry)
        if step is not None:
            self.progress.finished(entry)
        return verdict

    def plan_from(self, state: Environment) -> PlanResult:
        result = self._feasible_plan(state)
        self.progress.planned(result, replanned=bool(self.plans))
        self.plans.append(result)
        return result

    def _feasible_plan(self, state: Environment) -> PlanResult:
        """The cheapest plan whose steps the arm can carry out, avoiding what failed before."""
        for _ in range(FEASIBILITY_ROUNDS):
            result = plan(state, self.doc, self.knowledge, metric=self.metric, avoid=tuple(self.avoided))
            if result.status is not PlanStatus.PLANNED:
                return result
            verdict = check_plan(state, self.knowledge, result.steps)
            if verdict.feasible:
                return result
            self.avoided.append(Avoided.of(result.steps[verdict.infeasible], verdict.reason))
        tried = "; ".join(f"{a.describe()}: {a.reason}" for a in self.avoided[-FEASIBILITY_ROUNDS:])
        return PlanResult(PlanStatus.UNREACHABLE, metric=self.metric, proven=False,
                          explanation=f"none of the {FEASIBILITY_ROUNDS} cheapest plans is one the arm can "
                                      f"carry out ({tried})")

    def failed(self, step: Step, failure: SkillFailure) -> None:
        """A lasting failure becomes a fact every later plan of this run respects."""
        if failure.lasting:
            self.avoided.append(Avoided.of(step, failure.detail))


def run(env: Environment, doc: GoalDocument, knowledge: Knowledge, *, metric: str = "steps",
        gui: bool = False, realtime: bool = False, particles: bool = False, max_replans: int = 3,
        disturb: Disturbance | None = None, progress: Progress | None = None,
        observers: tuple[Callable[[Scene], None], ...] = ()) -> RunResult:
    """Plan, execute and verify in a fresh simulation of `env`; with `particles`, liquid is
    spheres and every amount read back is counted."""
    state = _Run(doc, knowledge, metric, progress or Progress())
    first = state.plan_from(env)
    with build_scene(env, knowledge, gui=gui, particles=particles) as scene:
        if not scene.robots:
            raise SimulationError("the environment has no kg:Robot to carry out the plan")
        panda = Panda(scene, next(iter(scene.robots.values())))
        try:
            scene.observers.extend(scene.liquid.observers())
            scene.observers.extend(observers)
            if realtime or gui:
                scene.observers.append(_RealTime())
            started = time.perf_counter()
            scene.settle(SETTLE_SECONDS)
            verdict = state.record(START, None, scene, panda)
            message = _execute(state, scene, panda, first, verdict, max_replans, disturb)
            wall = time.perf_counter() - started
        finally:
            panda.close()
    satisfied = state.entries[-1].satisfied
    return RunResult(satisfied, env, state.latest, tuple(state.entries), tuple(state.plans), scene.time, wall,
                     message)


def _execute(state: _Run, scene: Scene, panda: Panda, result: PlanResult, verdict: CheckResult,
             max_replans: int, disturb: Disturbance | None) -> str:
    execution = Execution(scene, panda, state.knowledge, disturb)
    if verdict.satisfied:
        return "the environment is already in the goal"
    steps = list(result.steps)
    while True:
        if result.status is PlanStatus.UNREACHABLE:
            said = "no plan was found" if result.gave_up else "the goal is unreachable"
            return f"{said}: {result.explanation}"
        for number, step in enumerate(steps, start=1):
            state.progress.started(number, len(steps), step)
            scene.caption = f"{number}/{len(steps)} {step.describe()}"
            execution.step_index = len(state.entries)
            try:
                execute(execution, step)
                status, reason = DONE, None
            except SkillFailure as failure:
                status, reason = FAILED, failure.detail
                state.failed(step, failure)
                scene.settle(SETTLE_SECONDS)  # what it dropped lands (and spills) within this step
            verdict = state.record(status, step, scene, panda, reason,
                                   execution.measured.get(execution.step_index))
            scene.caption = "goal reached" if verdict.satisfied else (f"failed: {reason}" if reason else "")
            if verdict.satisfied:
                return _summary(state)
            if status == FAILED:
                break
        if len(state.plans) > max_replans:
            return (f"gave up after {max_replans} replan{'s' if max_replans != 1 else ''}: the "
                    "goal is still not met")
        last = state.entries[-1]
        state.entries[-1] = replace(last, replanned=True)
        result = state.plan_from(state.latest)
        if result.status is PlanStatus.SATISFIED:  # the read-back state met it after all
            return _summary(state)
        steps = list(result.steps)


def _summary(state: _Run) -> str:
    """How the goal was reached. A step after which the goal holds did what it was for, even
    when it reported a failure of its own (a source not set back quite where it was)."""
    last = state.entries[-1]
    reached_by_failure = last.status == FAILED and last.satisfied
    done = sum(1 for e in state.entries if e.status == DONE) + reached_by_failure
    text = f"goal reached after {done} skill{'s' if done != 1 else ''}"
    if reached_by_failure:
        text += f": step {last.index} ({last.description}) reached it, though it reported: {last.reason}"
    failures = [e for e in state.entries if e.status == FAILED and not (reached_by_failure and e is last)]
    if failures:
        text += (f", recovering from {len(failures)} failure{'s' if len(failures) != 1 else ''} "
                 f"({'; '.join(e.reason or '' for e in failures)})")
    return text


def _held(scene: Scene, panda: Panda) -> frozenset:
    """The entities in the gripper now (a step that ends mid-skill may leave one there)."""
    if panda.grasp is None:
        return frozenset()
    return frozenset(iri for iri, body in scene.bodies.items() if body.body == panda.grasp.body)


class _RealTime:
    """Slows the simulation to the wall clock (for watching it)."""

    def __init__(self) -> None:
        self.start = None

    def __call__(self, scene: Scene) -> None:
        now = time.perf_counter()
        if self.start is None:
            self.start = now - scene.time
        ahead = scene.time - (now - self.start)
        if ahead > 0.002:
            time.sleep(ahead)
