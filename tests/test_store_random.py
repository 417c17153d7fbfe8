"""Random sequences of puts (collected or left), drops, collects and reopenings on an embedded
store, on disk and in memory, against a plain dict of what each graph last held: every graph
reads back whole as its last put, the store lists exactly the model's graphs, a collect leaves
no garbage, and after a collecting put what waits stays below the bound a copy would pay for."""

from __future__ import annotations

import random

import pytest
from store_servers import values_of

from kgoal.rdf.store import COPY_COST, PAYBACK, POINTERS, EmbeddedStore


def _doc(mark, items):
    lines = ["@prefix kg: <https://w3id.org/kgoal#> .", "@prefix e: <https://example.org/e#> ."]
    lines += [f"e:I{i} a kg:Cup ; kg:contentLevel {mark} ; kg:pose [ kg:x {i}.0 ] ." for i in range(items)]
    return "\n".join(lines).encode()


OPERATIONS = ["put", "put-later", "drop", "collect", "collect-graph", "reopen"]
WEIGHTS = [6, 2, 1, 1, 1, 1]


@pytest.mark.parametrize("seed", range(12))
def test_random_operations_match_a_model(tmp_path, seed):
    rng = random.Random(seed)
    folder = tmp_path / "db"
    store = EmbeddedStore(folder if seed % 3 else None)
    model = {}
    for step in range(40):
        graph = f"https://example.org/g{rng.randrange(5)}"
        op = rng.choices(OPERATIONS, WEIGHTS)[0]
        if op.startswith("put"):
            mark = f"0.{rng.randrange(0, 99)}1"  # no trailing zero: the level reads back as written
            store.put(graph, _doc(mark, rng.choice([1, 5, 50, 400])), collect=op == "put")
            model[graph] = mark
        elif op == "drop":
            store.drop(graph)
            model.pop(graph, None)
        elif op == "collect":
            store.collect()
            assert not store._garbage(None).graphs
        elif op == "collect-graph":
            store.collect(graph)
            assert not store._garbage(None).of(graph).stale
        elif op == "reopen" and seed % 3:
            store.close()
            store = EmbeddedStore(folder)
        assert store.graphs() == sorted(model)
        for g, mark in model.items():
            assert values_of(store.get(g), "contentLevel") == {mark}, (seed, step, op, g)
        if op == "put" and store.collects_by_copy:
            garbage = store._garbage(None).graphs
            waiting, rest = store._weights(garbage, store._named() - garbage - {POINTERS})
            assert waiting < PAYBACK * COPY_COST * rest or waiting == 0
