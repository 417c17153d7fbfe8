"""One episode of a sweep: a variant (or a recorded state) checked, planned or run, as a result.

Everything a worker needs travels in a `SweepContext` of plain bytes (the environment, the goal
and any ontology modules as their Turtle), so a worker on another machine needs kgoal installed
and nothing else; each worker process parses a context once and keeps it.
"""

from __future__ import annotations

import hashlib
import tempfile
import time
from dataclasses import dataclass
from decimal import Decimal
from enum import Enum
from pathlib import Path

from kgoal.check.verdict import check
from kgoal.model.environment import Environment, validate_environment
from kgoal.model.errors import KGoalError
from kgoal.model.knowledge import Knowledge, short
from kgoal.planning.planner import PlanStatus, plan
from kgoal.planning.steps import litres_held
from kgoal.rdf.environment_file import read_environment
from kgoal.rdf.goals import GoalDocument, read_goal
from kgoal.rdf.ontology import load_knowledge
from kgoal.sweep.results import EpisodeResult, EpisodeStatus
from kgoal.sweep.spec import VarySpec, read_spec
from kgoal.sweep.variants import draw_variant


class Mode(Enum):
    """How far an episode goes: as far as `kgoal check`, `kgoal plan` or `kgoal run` would."""

    CHECK = "check"
    PLAN = "plan"
    RUN = "run"

    @property
    def typical_seconds(self) -> float:
        """About how long one episode takes on one core (the kitchen: 2 ms, 50 ms, 5 s)."""
        return {Mode.CHECK: 0.002, Mode.PLAN: 0.05, Mode.RUN: 5.0}[self]


@dataclass(frozen=True)
class SweepContext:
    """What every episode of one sweep shares, as bytes that pickle and travel well."""

    goal: tuple[str, bytes]  # (name, Turtle)
    environment: tuple[str, bytes] | None  # the environment varied; None for recorded states
    ontology: tuple[tuple[str, bytes], ...] = ()
    spec: tuple[str, bytes] | None = None  # --vary (name, text); None: the default
    seed: int = 0
    mode: Mode = Mode.RUN
    metric: str = "steps"
    particles: bool = False
    max_replans: int = 3
    goal_iri: str | None = None
    environment_iri: str | None = None

    @property
    def digest(self) -> str:
        return hashlib.sha256(repr(self).encode()).hexdigest()[:16]


@dataclass
class _Loaded:
    knowledge: Knowledge
    doc: GoalDocument
    base: Environment | None
    spec: VarySpec | None


_LOADED: dict[str, _Loaded] = {}


def load_context(context: SweepContext) -> _Loaded:
    """The context parsed, once per process. The readers take files (and name them in their
    messages), so on a machine without the user's files the bytes are written to a private
    folder first."""
    loaded = _LOADED.get(context.digest)
    if loaded is not None:
        return loaded
    folder: list[Path] = []  # made only when some file is not here as it was sent

    def materialise(name: str, data: bytes, index: int) -> Path:
        own = Path(name)
        if own.is_file() and own.read_bytes() == data:
            return own  # on the machine that started the sweep: messages name the user's file
        folder or folder.append(Path(tempfile.mkdtemp(prefix="kgoal-sweep-")))
        path = folder[0] / f"{index}-{own.name}"
        path.write_bytes(data)
        return path

    knowledge = load_knowledge([materialise(n, d, i) for i, (n, d) in enumerate(context.ontology)])
    doc = read_goal(materialise(*context.goal, 90), knowledge, goal=context.goal_iri)
    base = spec = None
    if context.environment is not None:
        name, data = context.environment
        base = read_environment(name, knowledge, environment=context.environment_iri, data=data)
        spec_path = materialise(*context.spec, 91) if context.spec is not None else None
        spec = read_spec(spec_path, base, knowledge)
    loaded = _Loaded(knowledge, doc, base, spec)
    _LOADED[context.digest] = loaded
    return loaded


def evaluate_batch(context: SweepContext, items: list) -> list[dict]:
    """The results of a batch of items (variant indices, or (name, Turtle) recorded states),
    as JSON objects; an item that fails is reported, never raised."""
    loaded = load_context(context)
    return [evaluate(context, loaded, item).to_json() for item in items]


def evaluate(context: SweepContext, loaded: _Loaded, item) -> EpisodeResult:
    started = time.perf_counter()
    key = item if isinstance(item, int) else item[0]
    quantities, placed = {}, ()
    try:
        if isinstance(item, int):
            variant = drawn_variant(context, loaded, item)
            env, quantities, placed = variant.environment, variant.quantities, variant.placed
        else:
            env = read_environment(item[0], loaded.knowledge, data=item[1])
        result = _episode(context, loaded, env)
    except KGoalError as exc:
        result = EpisodeResult(EpisodeStatus.ERROR, reason=str(exc))
    except Exception as exc:  # one episode's bug must not end a sweep of thousands: report it
        result = EpisodeResult(EpisodeStatus.ERROR, reason=f"internal error: {type(exc).__name__}: {exc}")
    return result.with_context(key, quantities, placed, time.perf_counter() - started)


REDRAWS = 20  # variants redrawn at most this often to keep the goal reachable


def drawn_variant(context: SweepContext, loaded: _Loaded, index: int):
    """Variant `index`; with keep_goal_reachable, drawn again (up to REDRAWS times) while the
    planner proves the goal unreachable from it, the last draw kept whatever it is."""
    keep = loaded.spec.contents is not None and loaded.spec.contents.keep_goal_reachable
    for attempt in range(REDRAWS if keep else 1):
        variant = draw_variant(loaded.base, loaded.knowledge, loaded.spec, context.seed, index, attempt)
        validate_environment(variant.environment, loaded.knowledge)
        found = plan(variant.environment, loaded.doc, loaded.knowledge, context.metric) if keep else None
        if found is None or not (found.status is PlanStatus.UNREACHABLE and found.proven):
            return variant
    return variant


def _episode(context: SweepContext, loaded: _Loaded, env: Environment) -> EpisodeResult:
    if context.mode is Mode.CHECK:
        verdict = check(env, loaded.doc, loaded.knowledge)
        status = EpisodeStatus.SATISFIED if verdict.satisfied else EpisodeStatus.NOT_SATISFIED
        return EpisodeResult(status, satisfied=verdict.satisfied, gap=verdict.distance().gap)
    if context.mode is Mode.PLAN:
        return _planned(context, loaded, env)
    return _ran(context, loaded, env)


def _planned(context, loaded, env) -> EpisodeResult:
    verdict = check(env, loaded.doc, loaded.knowledge)
    result = plan(env, loaded.doc, loaded.knowledge, context.metric)
    status = {PlanStatus.SATISFIED: EpisodeStatus.SATISFIED, PlanStatus.PLANNED: EpisodeStatus.PLANNED,
              PlanStatus.UNREACHABLE: _unreachable(result)}[result.status]
    return EpisodeResult(status, satisfied=verdict.satisfied, gap=verdict.distance().gap,
                         plan=[s.describe() for s in result.steps], reason=result.explanation)


def _unreachable(result) -> EpisodeStatus:
    """A planner's `unreachable` as a sweep counts it: a proof, or a search that gave up."""
    return EpisodeStatus.UNREACHABLE if result.proven else EpisodeStatus.GAVE_UP


def _ran(context, loaded, env) -> EpisodeResult:
    from kgoal.simulation.run import run
    from kgoal.simulation.trace import FAILED

    result = run(env, loaded.doc, loaded.knowledge, metric=context.metric, particles=context.particles,
                 max_replans=context.max_replans)
    first = result.plans[0] if result.plans else None
    if result.satisfied:
        status = EpisodeStatus.SATISFIED if len(result.entries) == 1 else EpisodeStatus.REACHED
    elif first is not None and first.status is PlanStatus.UNREACHABLE:
        status = _unreachable(first)
    else:
        status = EpisodeStatus.NOT_REACHED
    failed = next((e for e in result.entries if e.status == FAILED), None)
    ledger, initial = result.liquid, litres_held(result.initial)
    skill_seconds: dict[str, list[float]] = {}
    for before, entry in zip(result.entries, result.entries[1:], strict=False):
        skill_seconds.setdefault(short(entry.step.skill.iri), []).append(entry.simulated - before.simulated)
    return EpisodeResult(
        status, satisfied=result.satisfied, gap=result.entries[-1].distance.gap,
        plan=[s.describe() for s in first.steps] if first else [],
        failed_skill=short(failed.step.skill.iri) if failed else None,
        reason=(failed.reason if failed else None) or (None if result.satisfied else result.message),
        litres_lost=initial - litres_held(result.final), replans=result.replans,
        litres_spilled=ledger.spilled if ledger else Decimal(0),
        litres_unaccounted=initial - ledger.total if ledger else Decimal(0),
        simulated=result.simulated, skill_seconds=skill_seconds)
