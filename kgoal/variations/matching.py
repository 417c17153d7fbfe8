"""Type-A matching: every instance variation needs its own, different entity.

A maximum bipartite matching decides membership; when it is not
perfect, König's theorem gives the reason: a set of variations whose candidates are fewer than
they are (Hall's condition fails), which is what "the variations compete" means. The planner
also needs the cheapest such matching (`min_cost_assignment`).
"""

from __future__ import annotations

from collections.abc import Hashable, Mapping, Sequence
from decimal import Decimal

NO_EDGE = float("inf")  # the cost of pairing a row with a column it has no edge to


def maximum_matching(candidates: Mapping[Hashable, Sequence[Hashable]]) -> dict:
    """A maximum matching {variation: entity} by augmenting paths (Kuhn's algorithm).

    Goals have a handful of variations, so O(variations x edges) is microseconds; it replaces
    networkx here because importing networkx alone costs 90 ms of the CLI's start-up.
    Deterministic: variations and their candidates are tried in the given order.
    """
    owner: dict[Hashable, Hashable] = {}

    def augment(v, seen: set) -> bool:
        for e in candidates[v]:
            if e in seen:
                continue
            seen.add(e)
            if e not in owner or augment(owner[e], seen):
                owner[e] = v
                return True
        return False

    for v in candidates:
        augment(v, set())
    return {v: e for e, v in sorted(owner.items(), key=lambda item: list(candidates).index(item[1]))}


def competing_group(candidates: Mapping[Hashable, Sequence[Hashable]], matching: Mapping,
                    unmatched: Hashable) -> tuple[set, set]:
    """The variations that compete with `unmatched` and the entities they share.

    Following alternating paths from the unmatched variation reaches every variation that could
    give up its entity; together they need more entities than they have candidates (Hall).
    """
    return _alternating(candidates, {e: v for v, e in matching.items()}, unmatched)


def _alternating(candidates: Mapping[Hashable, Sequence[Hashable]], owner: Mapping,
                 start: Hashable) -> tuple[set, set]:
    """The variations and entities reached from `start` by alternating paths (candidate edge,
    then the edge of the entity's owner)."""
    variations, entities = {start}, set()
    frontier = [start]
    while frontier:
        v = frontier.pop()
        for e in candidates.get(v, ()):
            if e not in entities:
                entities.add(e)
                w = owner.get(e)
                if w is not None and w not in variations:
                    variations.add(w)
                    frontier.append(w)
    return variations, entities


def b_matching(candidates: Mapping[Hashable, Sequence[Hashable]],
               capacities: Mapping[Hashable, int]) -> dict[Hashable, list]:
    """A maximum b-matching {variation: [entities]}: variation v takes up to `capacities[v]`
    distinct entities (1 when not given), and no entity serves two variations.

    Each unit of a variation's capacity is filled by an augmenting path found breadth first,
    without recursion: "at least 3 000 cups" would otherwise chase a path through 3 000 of its
    own slots. A variation takes the next free candidate directly when it has one (a path of
    length one, found with a pointer into its candidates, so the greedy part is linear). Once a
    variation has no augmenting path it never gets one later, so stopping there gives a
    maximum b-matching (the slot argument of Kuhn's algorithm). Deterministic: variations and
    candidates are tried in the given order.
    """
    owner: dict[Hashable, Hashable] = {}
    taken: dict[Hashable, list] = {v: [] for v in candidates}
    for v in candidates:
        options, cursor = candidates[v], 0
        for _ in range(min(capacities.get(v, 1), len(options))):
            while cursor < len(options) and options[cursor] in owner:
                cursor += 1
            if cursor < len(options):
                owner[options[cursor]] = v
                taken[v].append(options[cursor])
                continue
            if not _augment(v, candidates, owner, taken):
                break
    return taken


def shared_matching(candidates: Mapping[Hashable, Sequence[Hashable]],
                    capacities: Mapping[Hashable, int]) -> dict[Hashable, list]:
    """{variation: [entities]} when variations may share entities (a goal with
    kg:partsMayShare): each takes its first `capacities[v]` candidates (1 when not given),
    whoever else takes them, which is SHACL's reading of qualified counts side by side."""
    return {v: list(options[:capacities.get(v, 1)]) for v, options in candidates.items()}


def _augment(start: Hashable, candidates: Mapping[Hashable, Sequence[Hashable]],
             owner: dict, taken: dict) -> bool:
    """One more entity for `start` along a shortest alternating path, if there is one: each
    variation on the path takes the next one's entity and passes its own on, the last takes a
    free entity."""
    parent: dict[Hashable, tuple[Hashable, Hashable]] = {}  # variation -> (came from, its entity)
    frontier, seen, visited = [start], {start}, set()
    while frontier:
        following = []
        for u in frontier:
            for e in candidates[u]:
                w = owner.get(e)
                if e in visited or w == u:
                    continue
                visited.add(e)
                if w is None:
                    while True:
                        owner[e] = u
                        taken[u].append(e)
                        if u == start:
                            return True
                        u, given = parent[u]
                        taken[owner[given]].remove(given)
                        e = given
                if w not in seen:
                    seen.add(w)
                    parent[w] = (u, e)
                    following.append(w)
        frontier = following
    return False


def b_competing_group(candidates: Mapping[Hashable, Sequence[Hashable]],
                      matching: Mapping[Hashable, Sequence], short: Hashable) -> tuple[set, set]:
    """`competing_group` for a b-matching: the variations that could give up an entity to
    `short` and the entities they share (together they have fewer entities than their
    capacities add up to: Hall's condition with capacities fails)."""
    return _alternating(candidates, {e: v for v, es in matching.items() for e in es}, short)


def min_cost_assignment(costs: Sequence[Mapping[Hashable, Decimal | float | int]]) -> list | None:
    """The least-cost choice of a distinct column per row, or None if no choice covers every row.

    `costs[i]` maps the columns row i may take to the cost of taking it; a column a row does not
    map is no edge (`NO_EDGE`), never merely expensive. Columns are ordered by their text, so ties
    break the same way on every run. scipy's Hungarian method (imported here, as it costs the
    CLI's start-up time when only checking).
    """
    if any(not row for row in costs):
        return None
    columns = sorted({c for row in costs for c in row}, key=str)
    if len(columns) < len(costs):
        return None
    import numpy as np
    from scipy.optimize import linear_sum_assignment

    matrix = np.full((len(costs), len(columns)), NO_EDGE)
    for i, row in enumerate(costs):
        for j, column in enumerate(columns):
            if column in row:
                matrix[i, j] = float(row[column])
    try:
        rows, chosen = linear_sum_assignment(matrix)
    except ValueError:  # scipy: "cost matrix is infeasible", only edges that do not exist remain
        return None
    return [columns[c] for c in chosen]  # rows come back in order 0..n-1
