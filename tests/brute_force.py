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

from kgoal.check.verdict import check
from kgoal.model.environment import Environment
from kgoal.model.terms import KG
from kgoal.planning.unreachable import admitted
from kgoal.variations.intervals import Span, interval_set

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


# --- goals with counted and universal parts and relative bounds, decided by the check itself ---


def optimum_with_parts(env: Environment, doc, knowledge, max_steps: int = 2, base: float | None = None,
                       per_litre: float | None = None) -> float | None:
    """The fewest pours (or, with `base` and `per_litre`, the least duration) that reach the goal
    of `doc`, whatever its parts, or None within `max_steps` pours.

    Pours change levels only, so an entity's membership in every shape of the goal depends only
    on which cell of its level line it ends in: the points where some contentLevel variation or
    relative bound of the goal changes its verdict split [0, volume] into points and open gaps.
    Each combination of cells (for the containers some shape admits) is judged once by
    `kgoal.check.verdict.check` on a copy of the environment with a level inside each cell; a
    pour sequence reaches the goal if linear programming finds amounts that end its containers
    in the cells of a combination that holds (the containers it does not touch keep theirs)."""
    containers = [n for n in env.entities.values() if isinstance(n.value(KG.contentLevel), Decimal)]
    levels = [float(n.value(KG.contentLevel)) for n in containers]
    volumes = [float(n.value(KG.contentVolume)) for n in containers]
    shapes = doc.goal.evaluated
    judged = {n.id for v in shapes for n in admitted(v, env, knowledge)}
    cells = [_cells(n, shapes) if n.id in judged else [_whole(n)] for n in containers]
    current = [next(j for j, c in enumerate(row) if c.contains(n.value(KG.contentLevel)))
               for n, row in zip(containers, cells, strict=True)]
    holding = []
    for choice in itertools.product(*(range(len(row)) for row in cells)):
        changed = env
        for n, row, j in zip(containers, cells, choice, strict=True):
            if n.id in judged:
                changed = changed.with_value(n.id, KG.contentLevel, _inside(row[j]))
        if check(changed, doc, knowledge).satisfied:
            holding.append(choice)
    best = None
    for k in range(max_steps + 1):
        for sequence in itertools.product(itertools.permutations(range(len(containers)), 2), repeat=k):
            if any(a == b for a, b in itertools.pairwise(sequence)):
                continue  # two pours in a row between the same pair are one pour, shorter and quicker
            touched = {c for pair in sequence for c in pair}
            raised, lowered = {t for _, t in sequence}, {s for s, _ in sequence}
            for choice in holding:
                if any(choice[c] != current[c] for c in range(len(containers)) if c not in touched):
                    continue
                if any(_must_rise(cells[c][choice[c]], levels[c]) and c not in raised
                       or _must_fall(cells[c][choice[c]], levels[c]) and c not in lowered for c in touched):
                    continue  # a container only poured from cannot end higher, nor one only filled lower
                targets = [(c, cells[c][choice[c]]) for c in sorted(touched)]
                litres = _feasible(sequence, levels, volumes, targets, minimise=base is not None)
                if litres is None:
                    continue
                if base is None:
                    return k
                cost = k * base + per_litre * litres
                best = cost if best is None else min(best, cost)
    return best


def _must_rise(span, level: float) -> bool:
    return span.lower is not None and (float(span.lower) > level or
                                       (float(span.lower) == level and not span.lower_closed))


def _must_fall(span, level: float) -> bool:
    return span.upper is not None and (float(span.upper) < level or
                                       (float(span.upper) == level and not span.upper_closed))


def _cells(node, shapes):
    """The points and open gaps of [0, volume] between which no verdict on the level changes."""
    volume = node.value(KG.contentVolume)
    points = {Decimal(0), volume}
    for shape in shapes:
        for prop in shape.properties:
            if prop.path == (KG.contentLevel,):
                for span in interval_set(prop.variation).spans:
                    points |= {b for b in (span.lower, span.upper) if b is not None}
        for bound in shape.bounds:
            if bound.path == KG.contentLevel and isinstance(node.value(bound.other), Decimal):
                points.add(bound.share * node.value(bound.other))
    points = sorted(p for p in points if 0 <= p <= volume)
    out = [Span(points[0], points[0], True, True)]
    for lo, hi in itertools.pairwise(points):
        out += [Span(lo, hi, False, False), Span(hi, hi, True, True)]
    return out


def _whole(node):
    return Span(Decimal(0), node.value(KG.contentVolume), True, True)


def _inside(span) -> Decimal:
    return span.lower if span.lower == span.upper else (span.lower + span.upper) / 2


def optimum_related(env: Environment, doc, knowledge, max_pours: int = 2) -> int | None:
    """The fewest steps into a goal whose parts' references are the entities matched to other
    parts (and whose other properties are contentLevel intervals): over every assignment of
    parts to distinct entities of their concepts, one pick-and-place for each part whose entity
    does not stand on the entity assigned to its reference's part (a carry changes nothing
    else, and moving the reference keeps what stands on it there), plus the fewest pours that
    end every assigned entity in its level interval (as `optimum_steps`)."""
    from kgoal.variations.relations import part_relations
    from kgoal.variations.values import location_parts

    variations = doc.goal.instance_variations
    relations = part_relations(variations)
    options = [[n.id for n in admitted(v, env, knowledge)] for v in variations]
    best = None
    for assignment in itertools.product(*options):
        if len(set(assignment)) < len(assignment):
            continue
        carries = sum(1 for r in relations if location_parts(
            env.entities[assignment[r.source]].value(KG.location))[0] != assignment[r.target])
        leveled = [(v, e) for v, e in zip(variations, assignment, strict=True)
                   if any(p.path == (KG.contentLevel,) for p in v.properties)]
        pours = _fewest_pours(env, leveled, max_pours)
        if pours is not None:
            best = carries + pours if best is None else min(best, carries + pours)
    return best


def _fewest_pours(env: Environment, leveled, max_pours: int) -> int | None:
    """The fewest pours that end each (variation, entity) of `leveled` in its level interval."""
    containers = [n for n in env.entities.values() if isinstance(n.value(KG.contentLevel), Decimal)]
    index = {n.id: i for i, n in enumerate(containers)}
    levels = [float(n.value(KG.contentLevel)) for n in containers]
    volumes = [float(n.value(KG.contentVolume)) for n in containers]
    spans = [interval_set(next(p for p in v.properties if p.path == (KG.contentLevel,)).variation).spans
             for v, _ in leveled]
    for k in range(max_pours + 1):
        for chosen in itertools.product(*spans):
            targets = [(index[e], span) for (_, e), span in zip(leveled, chosen, strict=True)]
            for sequence in itertools.product(itertools.permutations(range(len(containers)), 2), repeat=k):
                if _feasible(sequence, levels, volumes, targets) is not None:
                    return k
    return None
