"""An independent optimum for pouring problems: every pour sequence, amounts by linear programming.

For each assignment of variations to distinct entities, each choice of one interval per
variation, and each sequence of k pours (ordered pairs of containers, at least one of them an
assigned entity), scipy's linprog decides whether amounts exist that keep every container
between empty and full after every pour and end each assigned entity inside its interval.
The least feasible k is the optimum in steps; minimising the litres poured over every feasible
sequence gives the optimum in duration (a pour costs base + per litre x amount). No pour
amounts are guessed, so this checks the planner's amount candidates too.

Opening and pick-and-place steps are counted on top (`optimum_steps_with_others`): each closed
container a pour sequence uses is opened once, and each assigned entity whose location a
variation's zone does not hold is carried once (the zones here never constrain a level, and
without a robot that declares its reach no place is out of reach).
"""

from __future__ import annotations

import itertools
from decimal import Decimal

import numpy as np
from scipy.optimize import linprog

from kgoal.model.environment import Environment
from kgoal.model.terms import KG
from kgoal.planning.unreachable import admitted
from kgoal.variations.intervals import interval_set

EPSILON = 1e-4  # strictness of open bounds


def optimum_steps(env: Environment, variations, knowledge, max_steps: int = 3) -> int | None:
    """The fewest pours that reach the goal, or None within `max_steps`."""
    for k, _ in _feasible_plans(env, variations, knowledge, max_steps, per_litre=None):
        return k
    return None


def optimum_steps_with_others(env: Environment, variations, knowledge, max_steps: int = 3) -> int | None:
    """The fewest pours, openings and moves that reach the goal, or None within `max_steps`
    pours: every feasible pour sequence of every assignment, with what it needs besides."""
    best = None
    for k, extra in _feasible_plans(env, variations, knowledge, max_steps, per_litre=None,
                                    extras=True):
        best = k + extra if best is None else min(best, k + extra)
    return best


def optimum_duration(env: Environment, variations, knowledge, base: float, per_litre: float,
                     max_steps: int = 3) -> float | None:
    """The least total duration (base + per_litre x amount per pour) over every pour sequence
    up to `max_steps` long, the amounts chosen by linear programming; None if none reaches."""
    costs = [k * base + per_litre * litres
             for k, litres in _feasible_plans(env, variations, knowledge, max_steps, per_litre)]
    return min(costs) if costs else None


def _feasible_plans(env: Environment, variations, knowledge, max_steps: int, per_litre, extras=False):
    """(pours, litres poured in all) of each feasible sequence, fewest pours first; the litres
    are the least possible when `per_litre` is given (else any feasible amounts). With `extras`,
    (pours, openings and moves the sequence and assignment need besides) instead."""
    containers = [n for n in env.entities.values() if isinstance(n.value(KG.contentLevel), Decimal)]
    names = [n.id for n in containers]
    index = {iri: i for i, iri in enumerate(names)}
    levels = [float(n.value(KG.contentLevel)) for n in containers]
    volumes = [float(n.value(KG.contentVolume)) for n in containers]
    options = [[n.id for n in admitted(v, env, knowledge)] for v in variations]
    levels_of = [next(p for p in v.properties if p.path == (KG.contentLevel,)) for v in variations]
    spans = [interval_set(p.variation).spans for p in levels_of]
    closed_ones = {index[n.id] for n in containers if n.value(KG.isOpen) is False}
    for k in range(max_steps + 1):
        for assignment in itertools.product(*options):
            if len(set(assignment)) < len(assignment):
                continue
            goal_ids = {index[e] for e in assignment}
            pairs = [(s, t) for s in range(len(names)) for t in range(len(names))
                     if s != t and (s in goal_ids or t in goal_ids)]
            moves = sum(1 for v, e in zip(variations, assignment, strict=True)
                        for p in v.properties if p.path[0] == KG.location
                        and not p.contains(env.entities[e], knowledge))
            for chosen in itertools.product(*spans):
                for sequence in itertools.product(pairs, repeat=k):
                    litres = _feasible(sequence, levels, volumes,
                                       [(index[e], span) for e, span in zip(assignment, chosen, strict=True)],
                                       minimise=per_litre is not None)
                    if litres is not None and extras:
                        used = {c for pair in sequence for c in pair}
                        yield k, len(used & closed_ones) + moves
                    elif litres is not None:
                        yield k, litres


def _feasible(sequence, levels, volumes, targets, minimise: bool = False) -> float | None:
    """None if no amounts make the sequence work, else the litres poured (least, if asked)."""
    k = len(sequence)
    rows, bounds = [], []
    # level of container c after pour j: levels[c] + sum_{i<=j} (a_i if t_i == c) - (a_i if s_i == c)
    def coefficients(c, upto):
        row = np.zeros(k)
        for i, (s, t) in enumerate(sequence[:upto + 1]):
            if t == c:
                row[i] += 1
            if s == c:
                row[i] -= 1
        return row
    for j in range(k):
        for c in {sequence[j][0], sequence[j][1]}:
            row = coefficients(c, j)
            rows.append(row)
            bounds.append(volumes[c] - levels[c])  # not above full
            rows.append(-row)
            bounds.append(levels[c])  # not below empty
    for c, span in targets:
        row = coefficients(c, k - 1) if k else np.zeros(0)
        if span.upper is not None:
            rows.append(row)
            bounds.append(float(span.upper) - levels[c] - (0 if span.upper_closed else EPSILON))
        if span.lower is not None:
            rows.append(-row)
            bounds.append(levels[c] - float(span.lower) - (0 if span.lower_closed else EPSILON))
    if k == 0:
        return 0.0 if all(b >= -1e-12 for b in bounds) else None
    objective = np.ones(k) if minimise else np.zeros(k)
    result = linprog(objective, A_ub=np.array(rows), b_ub=np.array(bounds),
                     bounds=[(1e-9, None)] * k, method="highs")
    return float(np.sum(result.x)) if result.status == 0 else None
