"""Atomic replacement through versioned graphs: each put is a bulk load into a fresh version
and one switch of the graph's pointer; readers never see half of two versions, old versions are
collected, and a graph written by another tool is still read."""

from __future__ import annotations

import threading
import time
import urllib.request

import pyoxigraph as ox
import pytest
from helpers import ENV_NS, KITCHEN_ENV
from store_servers import subjects, values_of

from kgoal.rdf.store import POINTERS, VERSION_PREFIX, EmbeddedStore, RemoteStore, StoreError

HOMES = "https://example.org/homes/"
ITEMS = 300


def _document(mark: str) -> bytes:
    """ITEMS entities whose every level is `mark`: a mix of two documents shows at once."""
    lines = ["@prefix kg: <https://w3id.org/kgoal#> .", "@prefix e: <https://example.org/e#> ."]
    lines += [f"e:I{i} a kg:Cup ; kg:contentLevel {mark} ." for i in range(ITEMS)]
    return "\n".join(lines).encode()


@pytest.fixture(params=["embedded", "oxigraph", "virtuoso"])
def store(request, tmp_path):
    if request.param == "embedded":
        return EmbeddedStore(tmp_path / "db")
    return RemoteStore(request.getfixturevalue(f"{request.param}_server"))


def _raw_graphs(store) -> set[str]:
    return store._named()


def test_a_replaced_graph_keeps_one_version_and_lists_by_its_name(store):
    graph = HOMES + "gil/kitchen"
    versions = []
    for mark in ("0.1", "0.2", "0.3"):
        store.put(graph, _document(mark))
        versions.append(store._pointers()[graph])
    assert graph in store.graphs()
    assert not [g for g in store.graphs() if g.startswith(VERSION_PREFIX) or g == POINTERS]
    assert len(set(versions)) == 3 and versions[-1] in _raw_graphs(store)
    assert not set(versions[:-1]) & _raw_graphs(store)  # the old versions are collected
    assert values_of(store.get(graph), "contentLevel") == {"0.3"}
    store.drop(graph)
    assert graph not in store.graphs() and store.get(graph).strip() == b""


def test_a_reader_sees_the_old_graph_or_the_new_one_never_half_of_each(store):
    graph = HOMES + "hana/kitchen"
    store.put(graph, _document("0.1"))
    stop, seen, errors = threading.Event(), [], []

    def writer() -> None:
        try:
            for round_ in range(6):
                store.put(graph, _document("0.2" if round_ % 2 == 0 else "0.1"))
        except Exception as exc:  # pragma: no cover - reported below
            errors.append(exc)
        finally:
            stop.set()

    thread = threading.Thread(target=writer)
    thread.start()
    while not stop.is_set() or not seen:
        data = ox.Store()
        data.load(store.get(graph), format=ox.RdfFormat.TURTLE)
        levels = {q.object.value for q in data.quads_for_pattern(None, None, None)
                  if q.predicate.value.endswith("contentLevel")}
        count = len(list(data.quads_for_pattern(None, None, None)))
        seen.append((frozenset(levels), count))
    thread.join()
    assert not errors
    assert {levels for levels, _ in seen} <= {frozenset({"0.1"}), frozenset({"0.2"})}
    assert {count for _, count in seen} == {2 * ITEMS}


def test_a_query_sees_only_current_versions_not_one_being_loaded(store):
    graph = HOMES + "ivo/kitchen"
    store.put(graph, _document("0.71"))  # levels no other test writes (the servers are shared)
    store._load(VERSION_PREFIX + "loading", _document("0.99"))  # a put half-way, not switched
    rows = store.select("SELECT DISTINCT ?level WHERE { ?e <https://w3id.org/kgoal#contentLevel> ?level }")
    levels = {b["level"]["value"] for b in rows["results"]["bindings"]}
    assert "0.71" in levels and "0.99" not in levels
    store._update(f"DROP SILENT GRAPH <{VERSION_PREFIX}loading>")


def test_a_failed_put_leaves_the_graph_and_no_version_behind(store):
    graph = HOMES + "jo/kitchen"
    store.put(graph, KITCHEN_ENV.read_bytes())
    before = set(_raw_graphs(store))
    with pytest.raises(StoreError):
        store.put(graph, b"@prefix kg: <https://w3id.org/kgoal#> . kg:a kg:b")
    assert set(_raw_graphs(store)) == before
    assert ENV_NS + "B" in subjects(store.get(graph))


def test_a_graph_written_without_a_pointer_is_read_then_replaced(server):
    graph = HOMES + "kim/kitchen"
    store = RemoteStore(server)
    request = urllib.request.Request(f"{store.store_url}?graph={graph}", data=_document("0.4"),
                                     method="PUT", headers={"Content-Type": "text/turtle"})
    urllib.request.urlopen(request, timeout=10).close()
    assert graph in store.graphs() and values_of(store.get(graph), "contentLevel") == {"0.4"}
    assert store.collect(graph) == 0  # no pointer hides it: it is what readers read
    assert values_of(store.get(graph), "contentLevel") == {"0.4"}
    store.put(graph, _document("0.5"))
    assert graph not in _raw_graphs(store)  # the unversioned copy is collected
    assert values_of(store.get(graph), "contentLevel") == {"0.5"} and store.graphs().count(graph) == 1


def test_a_write_killed_between_load_and_switch_leaves_nothing_that_grows_the_store(oxigraph_server):
    """A process killed after its bulk load and before its switch leaves a version graph no
    pointer records; the next write to a server collects it once it is older than any load
    could take, and leaves a younger one alone (it may be a concurrent writer's, still loading)."""
    store, graph = RemoteStore(oxigraph_server), HOMES + "kim/killed"
    store.put(graph, KITCHEN_ENV.read_bytes())
    killed = f"{VERSION_PREFIX}1000-00000000-0000-0000-0000-000000000000"  # born in 1970
    loading = f"{VERSION_PREFIX}{int(time.time() * 1000)}-11111111-1111-1111-1111-111111111111"
    for version in (killed, loading):
        store._load(version, KITCHEN_ENV.read_bytes())  # loaded, never switched to
    store.put(graph, KITCHEN_ENV.read_bytes())
    left = set(_raw_graphs(store))
    assert killed not in left and loading in left
    assert ENV_NS + "B" in subjects(store.get(graph))
    store._update(f"DROP SILENT GRAPH <{loading}>")


def test_an_embedded_store_collects_a_killed_writes_version_at_once(tmp_path):
    """An embedded store's folder is held by one process, whose writes take turns: a version no
    pointer records cannot be another writer's still loading, so it goes, young or old."""
    folder, graph = tmp_path / "store", HOMES + "kim/kitchen"
    store = EmbeddedStore(folder)
    store.put(graph, KITCHEN_ENV.read_bytes())
    young = f"{VERSION_PREFIX}{int(time.time() * 1000)}-11111111-1111-1111-1111-111111111111"
    store._load(young, KITCHEN_ENV.read_bytes())  # loaded, never switched to
    store.close()  # the process that held it is gone
    again = EmbeddedStore(folder)
    again.put(graph, KITCHEN_ENV.read_bytes())
    assert young not in _raw_graphs(again) and len(_raw_graphs(again)) == 2  # the version, the records
    assert ENV_NS + "B" in subjects(again.get(graph))


@pytest.fixture(params=["embedded", "oxigraph"])
def chunked_store(request, tmp_path):
    """A store that empties an old version a step at a time (Virtuoso drops it whole)."""
    if request.param == "embedded":
        store = EmbeddedStore(tmp_path / "db")
        store.collects_by_copy = False  # its removal, as in a folder without segments
    else:
        store = RemoteStore(request.getfixturevalue("oxigraph_server"))
    store.clear_chunk = 40  # a document of 600 quads takes 15 steps
    return store


def _levels(turtle: bytes) -> tuple[int, set[str]]:
    quads = list(ox.parse(turtle, format=ox.RdfFormat.TURTLE))
    return len(quads), {q.object.value for q in quads if q.predicate.value.endswith("contentLevel")}


def _replace_cut_off_after_one_step(store, graph: str, mark: str) -> None:
    """A put whose collection of the old version stops after its first step (a killed writer)."""
    real = store._update

    def one_step(update: str, weight: int = 0) -> None:
        real(update, weight)
        if update.startswith("DELETE {"):
            raise StoreError("killed")

    store._update = one_step
    try:
        with pytest.raises(StoreError, match="killed"):
            store.put(graph, _document(mark))
    finally:
        del store._update


def test_a_reader_of_a_version_emptied_half_way_reads_again(chunked_store):
    """get and select resolve the old version, the old version is switched away from and half
    emptied, then they read it: they must notice and read the new one whole."""
    store, graph = chunked_store, HOMES + "lia/kitchen"
    store.put(graph, _document("0.61"))
    old = store._pointers()[graph]
    real_dump, real_query = store._dump, store._query

    def dump_after_a_replace(name: str) -> bytes:
        if name == old:
            _replace_cut_off_after_one_step(store, graph, "0.62")
        return real_dump(name)

    store._dump = dump_after_a_replace
    assert _levels(store.get(graph)) == (2 * ITEMS, {"0.62"})
    del store._dump
    half, _ = _levels(real_dump(old))
    assert 0 < half < 2 * ITEMS  # the old version really was read half-emptied
    current = store._pointers()[graph]

    def query_after_a_replace(query: str, graphs, bindings) -> dict:
        if graphs is not None and current in graphs:
            _replace_cut_off_after_one_step(store, graph, "0.63")
        return real_query(query, graphs, bindings)

    store._query = query_after_a_replace
    levels = ("SELECT ?level (COUNT(*) AS ?n) WHERE { ?e <https://w3id.org/kgoal#contentLevel> ?level "
              "FILTER(?level IN (0.61, 0.62, 0.63)) } GROUP BY ?level")
    rows = store.select(levels)["results"]["bindings"]
    del store._query
    assert [(r["level"]["value"], r["n"]["value"]) for r in rows] == [("0.63", str(ITEMS))]


def test_a_collection_cut_off_half_way_is_finished_by_the_next_write(chunked_store):
    store, graph = chunked_store, HOMES + "mai/kitchen"
    store.put(graph, _document("0.64"))
    old = store._pointers()[graph]
    _replace_cut_off_after_one_step(store, graph, "0.65")
    assert old in _raw_graphs(store)  # half-emptied, still recorded
    store.put(graph, _document("0.66"))
    versions = {g for g in _raw_graphs(store) if g.startswith(VERSION_PREFIX)}
    assert old not in versions and store._pointers()[graph] in versions
    assert _levels(store.get(graph)) == (2 * ITEMS, {"0.66"})


def test_a_put_that_collects_later_hides_the_old_version_until_collect_removes_it(store):
    graph = HOMES + "noa/kitchen"
    store.put(graph, _document("0.67"))
    old = store._pointers()[graph]
    store.put(graph, _document("0.68"), collect=False)
    assert old in _raw_graphs(store)  # still there, but no reader resolves it
    assert values_of(store.get(graph), "contentLevel") == {"0.68"}
    ask = "ASK {{ ?e <https://w3id.org/kgoal#contentLevel> {} }}"
    assert store.select(ask.format("0.67"))["boolean"] is False  # Virtuoso's own form, normalised
    assert store.select(ask.format("0.68"))["boolean"] is True
    assert store.collect(graph) == 1 and old not in _raw_graphs(store)
    assert store.collect(graph) == 0
    assert _levels(store.get(graph)) == (2 * ITEMS, {"0.68"})
