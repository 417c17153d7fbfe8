"""The joint search: A* over environment states, its goal test the type-A check.

Solving one variation can therefore never silently break another (the paper's stated
limitation). The heuristic is admissible, so the first plan found is optimal; it is evaluated
lazily, only for states that reach the front of the queue, and a state's children are made
one at a time, only while its bound is the least in the queue. A state is keyed by its
difference from the start in the properties skills change.
"""

from __future__ import annotations

import heapq
import itertools
import time
from dataclasses import dataclass
from decimal import Decimal

from rdflib import URIRef

from kgoal.model.environment import Environment, Node
from kgoal.model.terms import KG
from kgoal.planning.heuristic import heuristic
from kgoal.planning.moves import MoveGenerator, hashable_arguments
from kgoal.planning.problem import JointProblem
from kgoal.planning.results import MAX_EXPANSIONS, MAX_GENERATED
from kgoal.planning.steps import InfeasibleStep, Step, apply_step

CLOCK_EVERY = 64  # queue entries taken between two looks at the clock and the memory


@dataclass(frozen=True)
class SearchOutcome:
    """The plan found, or None; `stopped` names the budget that ended a search without one
    ("states", "time", "memory"), None when every state was searched (`exhausted`)."""

    steps: tuple[Step, ...] | None
    cost: Decimal
    expanded: int
    exhausted: bool
    stopped: str | None = None


class JointSearch:
    """One A* search over the states of one problem."""

    def __init__(self, problem: JointProblem, max_expansions: int = MAX_EXPANSIONS,
                 timeout: float | None = None, max_generated: int = MAX_GENERATED,
                 ceiling: Decimal | None = None):
        self.problem = problem
        self.ceiling = ceiling  # only plans cheaper than this are looked for
        self.moves = MoveGenerator(problem)
        self.max_expansions = max_expansions
        self.timeout = timeout
        self.max_generated = max_generated
        self._key_parts: dict[int, tuple[Node, tuple]] = {}
        self._places: dict[int, tuple[Node, tuple]] = {}
        self._start_parts: dict[URIRef, tuple] = {}

    def _part(self, node: Node) -> tuple:
        """What tells an entity's states apart: the properties skills change. Entity nodes are
        immutable and shared between states until a step replaces them, so each node's part is
        computed once (the cache holds the node, which keeps its id unique)."""
        cached = self._key_parts.get(id(node))
        if cached is None or cached[0] is not node:
            changed = tuple((p, v) for p in self.problem.changed if p != KG.location
                            for v in node.values.get(p, ()))
            cached = self._key_parts[id(node)] = (node, (
                hashable_arguments(changed), self._place(node.value(KG.location))))
        return cached[1]

    def _place(self, at) -> tuple | None:
        """A location as a key, computed once per location node (a pour keeps it)."""
        if at is None:
            return None
        cached = self._places.get(id(at))
        if cached is None or cached[0] is not at:
            cached = self._places[id(at)] = (at, hashable_arguments((("at", at),)))
        return cached[1]

    def _delta(self, parent: dict, env: Environment, macro) -> dict:
        """A state as its difference from the start: only the entities a step names can change,
        so a child's difference is its parent's, updated for those (not a scan of every entity)."""
        delta = dict(parent)
        for step in macro:
            for _, value in step.arguments:
                if isinstance(value, URIRef) and value in env.entities:
                    part = self._part(env.entities[value])
                    if part == self._start_parts[value]:
                        delta.pop(value, None)
                    else:
                        delta[value] = part
        return delta

    def search(self, env: Environment) -> SearchOutcome:
        """A* with lazy heuristic evaluation and lazy expansion. A child is queued under a
        bound inherited from its parent and gets its own (costlier) heuristic only when it
        reaches the front; if that is larger it goes back in line. A state's children are
        generated one at a time: the state being expanded waits in the queue under its own
        bound, which no child's is below, so it resumes only when nothing cheaper is left.
        With a good estimate the search dives along children that keep the bound and never
        generates the rest (most moves of a state with many containers are never made)."""
        problem = self.problem
        counter = itertools.count()
        self._start_parts = {iri: self._part(node) for iri, node in env.entities.items()}
        # (bound, -cost, tie, state, steps, evaluated, delta, the state's children once expanded)
        frontier = [(Decimal(0), Decimal(0), next(counter), env, (), False, {}, None)]
        best_cost: dict[frozenset, Decimal] = {frozenset(): Decimal(0)}
        # no plan costs less than the start's admissible estimate: a child that reaches the goal
        # at that cost is optimal, and the search can stop as soon as it is generated; a child
        # that costs less cannot be in the goal, so only children at the floor are tested here
        floor = heuristic(problem, env)
        expanded = popped = 0
        deadline = None if self.timeout is None else time.monotonic() + self.timeout
        while frontier:
            entry = heapq.heappop(frontier)
            bound, negative_g, _, state, steps, evaluated, delta, children = entry
            cost = -negative_g
            if self.ceiling is not None and bound >= self.ceiling:
                break  # every plan left costs at least the ceiling
            popped += 1
            if popped % CLOCK_EVERY == 0:
                if deadline is not None and time.monotonic() > deadline:
                    return SearchOutcome(None, Decimal(0), expanded, False, "time")
                if len(best_cost) > self.max_generated:
                    return SearchOutcome(None, Decimal(0), expanded, False, "memory")
            if best_cost.get(frozenset(delta.items()), cost) < cost:
                continue  # reached more cheaply since: that copy has (or will have) its children
            if children is None:
                if not evaluated:
                    estimate = cost + heuristic(problem, state)
                    if estimate > bound:
                        heapq.heappush(frontier, (estimate, negative_g, next(counter), state, steps,
                                                  True, delta, None))
                        continue
                    bound = estimate
                if problem.satisfied(state):
                    return SearchOutcome(tuple(steps), cost, expanded, False)
                expanded += 1
                if expanded > self.max_expansions:
                    return SearchOutcome(None, Decimal(0), expanded, False, "states")
                if deadline is not None and time.monotonic() > deadline:
                    return SearchOutcome(None, Decimal(0), expanded, False, "time")
                children = self._children(state, cost, bound, steps, delta, floor, best_cost)
            child = next(children, None)
            if child is None:
                continue  # every child generated
            if child[0] is None:  # a child in the goal at the floor: optimal
                return SearchOutcome(child[1], child[2], expanded, False)
            inherited, g, nxt, path, child_delta = child
            heapq.heappush(frontier, (inherited, -g, next(counter), nxt, path, False, child_delta, None))
            heapq.heappush(frontier, (bound, negative_g, next(counter), state, steps, True, delta, children))
        return SearchOutcome(None, Decimal(0), expanded, True)

    def _children(self, state: Environment, cost: Decimal, bound: Decimal, steps, delta: dict,
                  floor: Decimal, best_cost: dict):
        """The state's children not reached as cheaply before, one at a time: (inherited bound,
        cost, state, steps, delta), or (None, steps, cost) for one in the goal at the floor."""
        problem = self.problem
        remaining = bound - cost
        members = None  # the state's, computed once some child could be a cheapest plan
        for macro in self.moves.moves(state):
            applied = _apply_macro(problem, state, macro)
            if applied is None:
                continue
            nxt, added = applied
            g = cost + added
            if g == floor:
                members = problem.members(state) if members is None else members
                if problem.matched(problem.members_after(members, nxt, macro), nxt):
                    yield None, (*steps, *macro), g
                    return
            child = self._delta(delta, nxt, macro)
            key = frozenset(child.items())
            if key in best_cost and best_cost[key] <= g:
                continue
            best_cost[key] = g
            yield g + max(remaining - added, Decimal(0)), g, nxt, (*steps, *macro), child


def _apply_macro(problem: JointProblem, env: Environment, macro) -> tuple[Environment, Decimal] | None:
    """The state after the macro and what its steps cost, or None if one is infeasible."""
    added = Decimal(0)
    try:
        for step in macro:
            added += problem.step_cost(env, step)
            env = apply_step(env, step)
    except InfeasibleStep:
        return None
    return env, added
