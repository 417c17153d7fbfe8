"""The embedded store collects old versions by copying what is still read into a fresh segment:
cheaper than removing quads, atomic (one rename), bounded (what waits never outweighs a copy),
and safe when a copy is cut off or the folder predates segments."""

from __future__ import annotations

import pyoxigraph as ox
import pytest
import rdflib
from helpers import ENV_NS, KITCHEN_ENV
from rdflib.compare import isomorphic
from store_servers import subjects, values_of

from kgoal.rdf.segments import MARK, SEGMENTS
from kgoal.rdf.store import COPY_COST, PAYBACK, POINTERS, VERSION_PREFIX, EmbeddedStore, StoreError

HOMES = "https://example.org/homes/"


def _document(mark: str, items: int = 50) -> bytes:
    lines = ["@prefix kg: <https://w3id.org/kgoal#> .", "@prefix e: <https://example.org/e#> ."]
    lines += [f"e:I{i} a kg:Cup ; kg:contentLevel {mark} ; kg:pose [ kg:x {i}.0 ] ." for i in range(items)]
    return "\n".join(lines).encode()


def _segments(folder) -> list[str]:
    return sorted(p.name for p in (folder / SEGMENTS).iterdir())


def _versions(store) -> set[str]:
    return {g for g in store._named() if g.startswith(VERSION_PREFIX)}


def _garbage_weight(store) -> tuple[int, int]:
    """What waits to be collected, and what a copy would have to copy, in bytes of Turtle."""
    garbage = store._garbage(None).graphs
    return store._weight(garbage), store._weight(store._named() - garbage - {POINTERS})


def test_replacing_the_one_graph_of_a_store_swaps_segments_and_leaves_nothing_behind(tmp_path):
    folder, graph = tmp_path / "db", HOMES + "ada/kitchen"
    store = EmbeddedStore(folder)
    store.put(graph, _document("0.1"))
    first = _segments(folder)
    store.put(graph, _document("0.2"))
    assert len(first) == 1 and len(_segments(folder)) == 1 and _segments(folder) != first
    assert (folder / MARK).read_text().strip() == _segments(folder)[0]
    assert len(_versions(store)) == 1 and values_of(store.get(graph), "contentLevel") == {"0.2"}
    del store
    again = EmbeddedStore(folder)  # the folder opens on the segment its mark names
    assert values_of(again.get(graph), "contentLevel") == {"0.2"} and again.graphs() == [graph]


def test_the_other_graphs_survive_a_copy_whole_blank_nodes_and_all(tmp_path):
    store = EmbeddedStore(tmp_path / "db")
    store.put(HOMES + "kitchen", KITCHEN_ENV.read_bytes())
    big = HOMES + "big"
    store.put(big, _document("0.1", items=2000))
    before = store.get(HOMES + "kitchen")
    store.put(big, _document("0.2", items=10))  # the old version outweighs the kitchen: a copy
    assert len(_versions(store)) == 2
    kept = rdflib.Graph().parse(data=store.get(HOMES + "kitchen"), format="turtle")
    assert isomorphic(kept, rdflib.Graph().parse(data=before, format="turtle"))
    assert ENV_NS + "B" in subjects(store.get(HOMES + "kitchen"))


def test_in_a_store_of_many_graphs_old_versions_wait_until_a_copy_pays_and_never_outweigh_it(tmp_path):
    store = EmbeddedStore(tmp_path / "db")
    for i in range(8):
        store.put(HOMES + f"home{i}", _document("0.5"))
    graph, waited, copied = HOMES + "home0", 0, 0
    for round_ in range(30):
        store.put(graph, _document(f"0.{round_ % 9 + 1}"))
        waiting, rest = _garbage_weight(store)
        assert waiting < PAYBACK * COPY_COST * rest  # else this put would have copied
        waited += waiting > 0
        copied += waiting == 0
        assert values_of(store.get(graph), "contentLevel") == {f"0.{round_ % 9 + 1}"}
    assert waited and copied  # both happened: old versions waited, then a copy took them all
    assert len(store.graphs()) == 8
    store.collect()
    assert _garbage_weight(store)[0] == 0 and len(_versions(store)) == 8


def test_a_copy_cut_off_half_way_leaves_the_store_as_it_was_and_its_segment_is_deleted(tmp_path, monkeypatch):
    folder, graph = tmp_path / "db", HOMES + "bo/kitchen"
    store = EmbeddedStore(folder)
    store.put(graph, _document("0.1"))
    segment = _segments(folder)
    real = store._folder.fresh

    def fresh_that_fails():
        path, fresh = real()

        class Failing:
            def __getattr__(self, name):
                if name == "bulk_extend":
                    raise OSError("disk full")
                return getattr(fresh, name)

        return path, Failing()

    monkeypatch.setattr(store._folder, "fresh", fresh_that_fails)
    with pytest.raises(StoreError, match=r"graph .*bo/kitchen: .*disk full"):
        store.put(graph, _document("0.2"))
    monkeypatch.undo()
    assert _segments(folder) == segment and values_of(store.get(graph), "contentLevel") == {"0.1"}
    (folder / SEGMENTS / "1-left-by-a-killed-copy").mkdir()
    del store
    again = EmbeddedStore(folder)
    assert _segments(folder) == segment and values_of(again.get(graph), "contentLevel") == {"0.1"}


def test_malformed_turtle_in_a_copying_put_changes_nothing(tmp_path):
    folder, graph = tmp_path / "db", HOMES + "cy/kitchen"
    store = EmbeddedStore(folder)
    store.put(graph, _document("0.1"))
    segment = _segments(folder)
    with pytest.raises(StoreError, match="malformed Turtle"):
        store.put(graph, b"@prefix kg: <https://w3id.org/kgoal#> . kg:a kg:b")
    assert _segments(folder) == segment and values_of(store.get(graph), "contentLevel") == {"0.1"}


def test_a_folder_written_before_segments_is_read_and_collected_by_removal(tmp_path):
    folder, graph = tmp_path / "old", HOMES + "dee/kitchen"
    written = ox.Store(str(folder))  # an Oxigraph store straight in the folder, as kgoal once wrote
    written.load(_document("0.3"), format=ox.RdfFormat.TURTLE, to_graph=ox.NamedNode(graph))
    del written
    store = EmbeddedStore(folder)
    assert not store.collects_by_copy and values_of(store.get(graph), "contentLevel") == {"0.3"}
    store.put(graph, _document("0.4"))
    store.put(graph, _document("0.5"))
    assert len(_versions(store)) == 1 and graph not in store._named()  # removed, not copied
    assert values_of(store.get(graph), "contentLevel") == {"0.5"} and not (folder / SEGMENTS).exists()


def test_a_mark_naming_a_missing_segment_is_refused_naming_the_mark(tmp_path):
    folder = tmp_path / "db"
    EmbeddedStore(folder).put(HOMES + "eve", _document("0.1"))
    (folder / MARK).write_text("gone\n")
    with pytest.raises(StoreError, match=r"db/segment names the segment gone, which is not in"):
        EmbeddedStore(folder)


def test_an_in_memory_store_copies_too(tmp_path):
    store, graph = EmbeddedStore(), HOMES + "fay"
    for mark in ("0.1", "0.2", "0.3"):
        store.put(graph, _document(mark))
    assert len(_versions(store)) == 1 and values_of(store.get(graph), "contentLevel") == {"0.3"}
