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
    return store._weights(garbage, store._named() - garbage - {POINTERS})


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
    store.close()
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
    gone = "1-00000000-0000-0000-0000-000000000000"
    (folder / MARK).write_text(gone + "\n")
    with pytest.raises(StoreError, match=rf"db/segment names the segment {gone}, which is not in"):
        EmbeddedStore(folder)
    for garbage, why in ((b"\xff\xfe", "cannot be read"), (b"x" * 300, "names no segment"),
                         (b"../elsewhere", "names no segment")):
        (folder / MARK).write_bytes(garbage)
        with pytest.raises(StoreError, match=rf"db/segment {why}"):
            EmbeddedStore(folder)
    (folder / MARK).unlink()
    with pytest.raises(StoreError, match=r"has segments \(.*\) but no mark .*db/segment naming"):
        EmbeddedStore(folder)  # a lost mark is refused, not read as a new, empty store


def test_an_in_memory_store_copies_too(tmp_path):
    store, graph = EmbeddedStore(), HOMES + "fay"
    for mark in ("0.1", "0.2", "0.3"):
        store.put(graph, _document(mark))
    assert len(_versions(store)) == 1 and values_of(store.get(graph), "contentLevel") == {"0.3"}


def test_a_store_folder_that_is_a_file_is_refused_naming_it(tmp_path):
    (tmp_path / "notes.txt").write_text("not a store")
    with pytest.raises(StoreError, match=r"notes\.txt is a file, not a folder"):
        EmbeddedStore(tmp_path / "notes.txt")
    with pytest.raises(StoreError, match=r"notes\.txt/db cannot be written"):
        EmbeddedStore(tmp_path / "notes.txt" / "db")


def test_one_process_holds_the_folder_and_a_new_one_is_made_once(tmp_path):
    folder = tmp_path / "db"
    held = EmbeddedStore(folder)
    with pytest.raises(StoreError, match=r"db is open in another process"):
        EmbeddedStore(folder)
    held.put(HOMES + "gia", _document("0.1"))
    del held
    assert values_of(EmbeddedStore(folder).get(HOMES + "gia"), "contentLevel") == {"0.1"}


def test_two_processes_opening_a_new_folder_at_once_never_lose_a_write(tmp_path):
    """Both start `kgoal store put` on a folder that does not exist yet: one writes, the other
    is refused (the folder is held), and whatever the one said it stored is there."""
    import subprocess
    import sys

    for trial in range(4):
        folder = tmp_path / f"db{trial}"
        runs = [subprocess.Popen([sys.executable, "-m", "kgoal.cli", "store", "put", str(folder),
                                  HOMES + who, str(KITCHEN_ENV)], stdout=subprocess.PIPE,
                                 stderr=subprocess.PIPE, text=True) for who in ("a", "b")]
        outcomes = [(run.wait(timeout=120), run.stdout.read(), run.stderr.read()) for run in runs]
        stored = {HOMES + who for who, (code, _, _) in zip("ab", outcomes, strict=True) if code == 0}
        assert stored and all(code == 0 or "open in another process" in err for code, _, err in outcomes)
        assert set(EmbeddedStore(folder).graphs()) == stored


def test_a_half_written_first_open_and_leftovers_are_cleaned_and_dotfiles_are_not_an_old_store(tmp_path):
    folder = tmp_path / "db"
    folder.mkdir()
    (folder / ".gitkeep").write_text("")
    (folder / MARK).write_text("1-00000000-0000-0000-0000-000000000000\n")  # killed before its segment
    (folder / f".{MARK}.x1y2z3").write_text("half")  # a mark's rename cut short
    store = EmbeddedStore(folder)
    assert store.collects_by_copy and _segments(folder) == ["1-00000000-0000-0000-0000-000000000000"]
    assert not list(folder.glob(f".{MARK}.*"))
    store.put(HOMES + "hal", _document("0.1"))
    assert store.graphs() == [HOMES + "hal"]


OWN_NAME = r"^graph urn:kgoal:store:\S+: names starting with urn:kgoal:store: are the store's own"


def test_names_of_the_stores_own_graphs_are_refused(tmp_path):
    store = EmbeddedStore(tmp_path / "db")
    store.put(HOMES + "ida", _document("0.1"))
    for name in (POINTERS, VERSION_PREFIX + "1-x"):
        with pytest.raises(StoreError, match=OWN_NAME):
            store.put(name, _document("0.2"))
        with pytest.raises(StoreError, match=OWN_NAME):
            store.drop(name)
    assert values_of(store.get(HOMES + "ida"), "contentLevel") == {"0.1"}


def test_a_failed_switch_leaves_no_copy_behind(tmp_path, monkeypatch):
    folder, graph = tmp_path / "db", HOMES + "jon"
    store = EmbeddedStore(folder)
    store.put(graph, _document("0.1"))
    segment = _segments(folder)

    def refused(path):
        raise StoreError("could not switch segments: denied")

    monkeypatch.setattr(store._folder, "switch", refused)
    for _ in range(3):
        with pytest.raises(StoreError, match="denied"):
            store.put(graph, _document("0.2"))
    assert _segments(folder) == segment and values_of(store.get(graph), "contentLevel") == {"0.1"}


def test_a_killed_put_left_waiting_is_collected_at_once_and_a_graph_named_by_a_blank_node_is_copied(tmp_path):
    store = EmbeddedStore(tmp_path / "db")
    for home in ("a", "b", "c"):
        store.put(HOMES + home, _document("0.1"))
    store._load(VERSION_PREFIX + "1797000000000-00000000-0000-0000-0000-000000000000", _document("0.9"))
    node = ox.BlankNode()
    store._store.add(ox.Quad(ox.NamedNode("https://example.org/e#x"), ox.NamedNode("https://example.org/e#p"),
                             ox.Literal("kept"), node))
    assert store.collect() == 1  # the killed put's version: no other writer can be loading it
    store.put(HOMES + "a", _document("0.2", items=2000))
    store.put(HOMES + "a", _document("0.3"))  # the old version outweighs the rest: a copy
    assert [q.object.value for q in store._store.quads_for_pattern(None, None, None, node)] == ["kept"]
