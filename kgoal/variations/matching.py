"""Type-A matching: every instance variation needs its own, different entity.

A maximum bipartite matching decides membership; when it is not
perfect, König's theorem gives the reason: a set of variations whose candidates are fewer than
they are (Hall's condition fails), which is what "the variations compete" means.
"""

from __future__ import annotations

from collections.abc import Hashable, Mapping, Sequence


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
    owner = {e: v for v, e in matching.items()}
    variations, entities = {unmatched}, set()
    frontier = [unmatched]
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
