"""Type-A matching: every instance variation needs its own, different entity.

A maximum bipartite matching (Hopcroft-Karp via networkx) decides membership; when it is not
perfect, König's theorem gives the reason: a set of variations whose candidates are fewer than
they are (Hall's condition fails), which is what "the variations compete" means.
"""

from __future__ import annotations

from collections.abc import Hashable, Mapping, Sequence

import networkx as nx
from networkx.algorithms import bipartite


def maximum_matching(candidates: Mapping[Hashable, Sequence[Hashable]]) -> dict:
    """A maximum matching {variation: entity}; deterministic for the same input order."""
    graph = nx.Graph()
    left = [("v", v) for v in candidates]
    graph.add_nodes_from(left, bipartite=0)
    for v, entities in candidates.items():
        for e in entities:
            graph.add_edge(("v", v), ("e", e))
    if not graph.number_of_edges():
        return {}
    matching = bipartite.hopcroft_karp_matching(graph, top_nodes=left)
    return {v: matching[("v", v)][1] for v in candidates if ("v", v) in matching}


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
