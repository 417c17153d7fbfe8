"""Named graphs in a shared store: a real Oxigraph server on loopback, and the embedded store."""

from __future__ import annotations

import json
import socket
import subprocess
import sys
import threading
import time
import urllib.parse

import pytest
from helpers import ENV_NS, GOALS, KITCHEN_ENV, free_port, run_cli
from store_servers import subjects

from kgoal.rdf.store import EmbeddedStore, RemoteStore, StoreError

HOMES = "https://example.org/homes/"


def test_graphs_are_put_read_listed_and_dropped(server):
    store = RemoteStore(server)
    graph = HOMES + "bob/kitchen"
    store.put(graph, KITCHEN_ENV.read_bytes())
    assert graph in store.graphs()
    assert ENV_NS + "B" in subjects(store.get(graph))
    store.drop(graph)
    assert graph not in store.graphs() and store.get(graph).strip() == b""


def test_a_failed_or_interrupted_write_leaves_the_graph_as_it_was(server):
    store = RemoteStore(server)
    graph = HOMES + "carol/kitchen"
    store.put(graph, KITCHEN_ENV.read_bytes())
    before = store.get(graph)
    with pytest.raises(StoreError, match="refused PUT"):
        store.put(graph, b"@prefix kg: <https://w3id.org/kgoal#> . kg:a kg:b")  # malformed
    # a client that dies half-way through its upload
    body = KITCHEN_ENV.read_bytes().replace(b"0.10", b"0.99")
    where = urllib.parse.urlsplit(store.store_url)
    host, port = where.hostname, where.port
    with socket.create_connection((host, port)) as raw:
        raw.sendall(f"PUT {where.path}?graph={graph} HTTP/1.1\r\nHost: {host}\r\n"
                    f"Content-Type: text/turtle\r\nContent-Length: {len(body)}\r\n\r\n".encode()
                    + body[: len(body) // 2])
    time.sleep(0.5)
    assert store.get(graph) == before


def test_a_store_that_is_down_or_slow_is_named_after_a_bounded_wait():
    down = RemoteStore(f"http://127.0.0.1:{free_port()}", timeout=1)
    with pytest.raises(StoreError, match=r"did not answer within 1 s"):
        down.graphs()
    silent = socket.socket()  # accepts, never answers
    silent.bind(("127.0.0.1", 0))
    silent.listen()
    try:
        slow = RemoteStore(f"http://127.0.0.1:{silent.getsockname()[1]}", timeout=1)
        started = time.monotonic()
        with pytest.raises(StoreError, match=r"http://127.0.0.1:\d+ did not answer within 1 s"):
            slow.get(HOMES + "x")
        assert time.monotonic() - started < 5
    finally:
        silent.close()
    code, _, err = run_cli("check", "--store", down.base, HOMES + "x", GOALS / "interval.ttl")
    assert code == 2 and f"the SPARQL store at {down.base} did not answer" in err


def test_two_robots_write_check_run_and_query_their_own_graphs_at_once(server, tmp_path):
    homes = [HOMES + "dana/kitchen", HOMES + "erik/kitchen"]
    for graph in homes:
        assert run_cli("store", "put", server, graph, KITCHEN_ENV)[0] == 0
    code, out, _ = run_cli("check", "--store", server, homes[0], GOALS / "interval.ttl")
    assert code == 1 and "NOT SATISFIED" in out
    clients = [subprocess.Popen([sys.executable, "-m", "kgoal.cli", "run", "--store", server, graph,
                                 str(GOALS / "interval.ttl"), "-o", str(tmp_path / str(i))],
                                stdout=subprocess.PIPE, stderr=subprocess.PIPE)
               for i, graph in enumerate(homes)]
    for client in clients:
        out, err = client.communicate(timeout=300)
        assert client.returncode == 0, err.decode()
    graphs = RemoteStore(server).graphs()
    for graph in homes:
        assert f"{graph}/final" in graphs and f"{graph}/trace" in graphs
        code, out, _ = run_cli("query", "--store", server, "trace_distance", "--format", "json",
                               "--bind", f"trace=<{graph}/trace>")
        rows = json.loads(out)["results"]["bindings"]
        assert [r["status"]["value"] for r in rows] == ["start", "done", "done"]
        satisfied = rows[-1]["satisfied"]
        # xsd:boolean's lexical forms: Oxigraph writes "true", Virtuoso its canonical "1"
        assert satisfied["datatype"].endswith("#boolean") and satisfied["value"] in ("true", "1")


def test_a_hostile_value_stays_a_literal_in_a_remote_query(server):
    store = RemoteStore(server)
    store.put(HOMES + "fay/kitchen", KITCHEN_ENV.read_bytes())
    hostile = '" } } DROP ALL ; SELECT * { ?s ?p "'
    code, out, err = run_cli("query", "--store", server, "trace_distance", "--format", "json",
                             "--bind", f"step={hostile}")
    assert code == 0, err
    assert json.loads(out)["results"]["bindings"] == []
    assert HOMES + "fay/kitchen" in store.graphs()


def test_clients_in_threads_share_one_embedded_store_on_disk(tmp_path):
    store = EmbeddedStore(tmp_path / "db")
    errors = []

    def client(name: str) -> None:
        try:
            store.put(HOMES + name, KITCHEN_ENV.read_bytes())
        except Exception as exc:  # pragma: no cover - reported below
            errors.append(exc)

    threads = [threading.Thread(target=client, args=(f"home{i}",)) for i in range(4)]
    for thread in threads:
        thread.start()
    for thread in threads:
        thread.join()
    assert not errors
    assert store.graphs() == [HOMES + f"home{i}" for i in range(4)]
    rows = store.select("SELECT (COUNT(DISTINCT ?g) AS ?n) "
                        "WHERE { GRAPH ?g { ?e a <https://w3id.org/kgoal#Bowl> } }")
    assert rows["results"]["bindings"][0]["n"]["value"] == "4"
    with pytest.raises(StoreError, match="malformed Turtle"):
        store.put(HOMES + "home0", b"not turtle at all")
    assert ENV_NS + "B" in subjects(store.get(HOMES + "home0"))  # unchanged


def test_store_put_streams_the_file_and_collect_later_leaves_the_old_version_to_store_collect(tmp_path):
    folder, graph = str(tmp_path / "db"), HOMES + "gus/kitchen"
    assert run_cli("store", "put", folder, graph, KITCHEN_ENV)[0] == 0
    code, out, _ = run_cli("store", "put", folder, graph, KITCHEN_ENV, "--collect-later")
    assert code == 0 and out.startswith("stored")
    assert run_cli("store", "collect", folder)[1].strip() == "removed 1 graph no reader resolves any more"
    assert run_cli("store", "collect", folder, graph)[1].startswith("removed 0 graphs")
    assert ENV_NS + "B" in subjects(EmbeddedStore(folder).get(graph))


def test_a_file_that_cannot_be_read_is_named_and_nothing_is_sent(server, tmp_path):
    store = RemoteStore(server)
    with pytest.raises(StoreError, match=r"missing\.ttl cannot be read"):
        store.put(HOMES + "hal/kitchen", tmp_path / "missing.ttl")
    assert HOMES + "hal/kitchen" not in store.graphs()
    code, _, err = run_cli("store", "put", server, HOMES + "hal/kitchen", tmp_path / "missing.ttl")
    assert code == 2 and "missing.ttl: no such file" in err


def test_a_remote_put_ends_at_the_switch_and_a_detached_collect_empties_the_old_version(server):
    store, graph = RemoteStore(server), HOMES + "ivy/kitchen"
    assert run_cli("store", "put", server, graph, KITCHEN_ENV, "--collect-now")[0] == 0
    first = store._pointers()[graph]
    code, out, _ = run_cli("store", "put", server, graph, KITCHEN_ENV)
    assert code == 0 and out.strip().endswith("its old version is collected in the background")
    assert store._pointers()[graph] != first and ENV_NS + "B" in subjects(store.get(graph))
    deadline = time.monotonic() + 60
    while first in store._named() and time.monotonic() < deadline:
        time.sleep(0.2)
    assert first not in store._named()  # emptied by the process the put left behind
    code, _, err = run_cli("store", "put", server, graph, KITCHEN_ENV, "--collect-now", "--collect-later")
    assert code == 2 and "not allowed with" in err


def test_an_embedded_put_with_collect_now_leaves_no_old_version_even_in_a_store_of_many_graphs(tmp_path):
    folder, graph = str(tmp_path / "db"), HOMES + "jan/kitchen"
    for home in ("a", "b", "c"):
        assert run_cli("store", "put", folder, HOMES + home, KITCHEN_ENV)[0] == 0
    assert run_cli("store", "put", folder, graph, KITCHEN_ENV)[0] == 0
    assert run_cli("store", "put", folder, graph, KITCHEN_ENV)[0] == 0
    waiting = EmbeddedStore(folder)
    assert waiting._garbage(None).graphs  # the old version outweighs no copy of three homes: it waits
    del waiting
    assert run_cli("store", "put", folder, graph, KITCHEN_ENV, "--collect-now")[0] == 0
    store = EmbeddedStore(folder)
    assert not store._garbage(None).graphs and len(store.graphs()) == 4
