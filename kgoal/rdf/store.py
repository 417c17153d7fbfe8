"""One store interface, two backends: the embedded Oxigraph store and any remote SPARQL 1.1 store.

The environments, goals and traces of many robots and homes can live in one triple store, each
in its own named graph. `EmbeddedStore` keeps them in memory or, given a folder, on disk;
`RemoteStore` speaks the SPARQL 1.1 Protocol (query, update) and the Graph Store HTTP Protocol.

Writes are bulk loads, and still atomic: `put` bulk-loads the Turtle (streamed from its file)
into a fresh *version* graph no reader looks at, then one small update switches the graph's
pointer (in the bookkeeping graph `POINTERS`) to it, and the old version is collected. Readers
resolve the pointer and keep what they read only if the versions they read were still current
afterwards, so they see the old graph or the new one, never half of each, even while the old
version is being emptied. A graph written by another tool, without a pointer, is read as it is.
SPARQL queries run over the current versions only: a graph being loaded is invisible, and
`GRAPH ?g` binds version IRIs (`urn:kgoal:store:version:...`).

Removing quads costs more than bulk-loading them (Oxigraph: 1.3-2.5x the load here), so what
no reader resolves is collected the cheapest way each backend allows. The embedded store copies
what is still read into a fresh segment (`kgoal.rdf.segments`) and deletes the old one as files,
when the copy costs no more than loading what it frees; otherwise the old version waits, invisible,
until it does. A remote store cannot be copied from outside: there a version is emptied
`clear_chunk` quads at a time, each step one bounded update (in Oxigraph one DROP GRAPH of
1.36 M quads took twice as long as these steps and held every removal in memory; Virtuoso drops
a whole graph faster), and `kgoal store put` leaves that to a detached process. A version stays
recorded until it is empty, so a collection cut off half-way is finished by the next one.

Every wait on a remote store is a total deadline (`http_exchange`). Values for a remote query's
variables are appended as a VALUES block whose terms are written by the RDF library (escaped),
so a user's string is always one literal, never query text.
"""

from __future__ import annotations

import contextlib
import itertools
import json
import threading
import time
import urllib.parse
import uuid
from abc import ABC, abstractmethod
from dataclasses import dataclass
from pathlib import Path

import pyoxigraph as ox

from kgoal.model.errors import StoreError
from kgoal.rdf.segments import SegmentFolder
from kgoal.rdf.sparql import as_json

TURTLE = "text/turtle"
RESULTS_JSON = "application/sparql-results+json"
POINTERS = "urn:kgoal:store:versions"
CURRENT = "urn:kgoal:store:current"
VERSION_OF = "urn:kgoal:store:versionOf"
BYTES = "urn:kgoal:store:bytes"  # the size of the Turtle a version was loaded from
VERSION_PREFIX = "urn:kgoal:store:version:"
RESERVED = "urn:kgoal:store:"  # every name above starts so: a user's graph may not
READ_ATTEMPTS = 5  # a reader reads again when a version it read stopped being current meanwhile
CLEAR_CHUNK = 100_000  # quads one collection step removes: a bounded transaction
QUAD_BYTES = 100  # more than a quad weighs in Turtle: the deadline of a step that removes some
TURTLE_BYTES_PER_QUAD = 20  # what one weighs in the kitchens of benchmarks/check_scaling.py (17)
# what collecting costs per byte of Turtle, in bulk loads of that byte (measured here at 136 000 and
# 1.36 M triples in Oxigraph 0.5): copying a quad into a fresh store 1.4-1.5, removing it in
# bounded updates 1.3-2.5
COPY_COST = 1.5
REMOVE_COST = 2.0
# a put copies once what the copy frees weighs this many times what it costs, so collecting costs
# at most 1 / PAYBACK of a bulk load per byte freed (measured with 1: 2.1 x the bulk load per
# replace, counted over the writes)
PAYBACK = 2.0
# seconds a version graph no pointer records may still be loading before it counts as left by
# a write that was killed (a load of 1.36 M triples takes minutes; a day is far beyond any)
ORPHAN_SECONDS = 24 * 3600.0

Turtle = bytes | Path  # a document in memory, or a file the store reads as a stream

_CURRENT_QUERY = (f"SELECT ?graph ?version WHERE {{ GRAPH <{POINTERS}> {{ ?graph <{CURRENT}> ?version }} }}")


@dataclass(frozen=True)
class Garbage:
    """What no reader resolves any more."""

    stale: list[tuple[str, str]]  # versions that stopped being current, with the graph of each
    orphans: list[str]  # versions no pointer records, left by writes killed before their switch
    hidden: list[str]  # copies under a graph's own name that a pointer hides

    @property
    def graphs(self) -> set[str]:
        return {version for version, _ in self.stale} | set(self.orphans) | set(self.hidden)

    def of(self, name: str) -> Garbage:
        """What collecting the one graph `name` removes (killed writes' versions belong to none)."""
        return Garbage([(v, g) for v, g in self.stale if g == name], self.orphans,
                       [copy for copy in self.hidden if copy == name])


class GraphStore(ABC):
    """Named graphs of Turtle, each replaced atomically through a versioned pointer, and SPARQL
    over the current versions. A backend gives the four primitives below."""

    orphan_seconds = ORPHAN_SECONDS
    clear_chunk = CLEAR_CHUNK
    removes_in_chunks = True
    _lock: contextlib.AbstractContextManager = contextlib.nullcontext()  # a server keeps its own order

    # --- what a backend gives ------------------------------------------------------------------
    @abstractmethod
    def _load(self, version: str, turtle: Turtle) -> None:
        """Bulk-load Turtle into a fresh graph nobody reads yet (may be non-transactional),
        reading a file as a stream rather than into memory."""

    @abstractmethod
    def _update(self, update: str, weight: int = 0) -> None:
        """One SPARQL update, applied atomically; `weight` is the size in bytes of the data it
        removes, where known (a remote store's default deadline allows for it)."""

    @abstractmethod
    def _dump(self, graph: str) -> bytes:
        """A graph as Turtle, empty if it does not exist."""

    @abstractmethod
    def _query(self, query: str, graphs: list[str] | None, bindings: dict | None) -> dict:
        """SPARQL JSON results of a query whose default graph is the union of `graphs` (and
        whose named graphs are those), or of the whole store when `graphs` is None."""

    # --- the interface -------------------------------------------------------------------------
    def put(self, graph: str, turtle: Turtle, collect: bool = True) -> str | None:
        """Replace the named graph with the Turtle document (bytes, or a file's path), atomically;
        returns the version it replaced (None for a new graph, or one another tool wrote).
        The old version, invisible from the switch on, is then collected (an embedded store
        may keep it until copying pays, see `EmbeddedStore`). Without `collect` it is left for
        `collect()`: a write then costs its bulk load alone, and emptying the old version (longer
        than loading it, in Oxigraph) can wait for a quiet moment."""
        name, version = _user_graph(graph), _new_version()
        with self._lock:
            replaced = self._pointers().get(name)
            try:
                self._load(version, turtle)
            except BaseException:
                try:
                    self._remove(version)
                except StoreError:
                    pass  # the error that matters is the load's; the version is unreachable anyway
                raise
            self._update(_switch(name, version, _size(turtle)))  # readers see the old one or this
            if collect:
                self.collect(name)
        return replaced

    def get(self, graph: str) -> bytes:
        """The named graph as Turtle (empty if it does not exist), all of one version."""
        name = _iri(graph)
        with self._lock:
            for _ in range(READ_ATTEMPTS):
                version = self._pointers().get(name)
                data = self._dump(version or name)
                if _still_current([version or name], self._pointers()):
                    return data
        raise StoreError(f"graph {name} was replaced {READ_ATTEMPTS} times while it was read; "
                         "read it again")

    def graphs(self) -> list[str]:
        """The names of the graphs that hold something."""
        with self._lock:
            return sorted(self._unversioned() | set(self._pointers()))

    def drop(self, graph: str) -> None:
        """Remove the named graph: its pointer at once, its versions as `collect` removes them."""
        name = _user_graph(graph)
        with self._lock:
            self.collect(name)  # an unversioned copy goes while a pointer still hides it from readers
            self._update(f"DELETE WHERE {{ GRAPH <{POINTERS}> {{ <{name}> <{CURRENT}> ?v }} }} ;\n"
                         f"DROP SILENT GRAPH <{name}>")  # with any copy written since, at once
            self.collect(name)

    def select(self, query: str, bindings: dict[str, ox.NamedNode | ox.Literal] | None = None) -> dict:
        """A SELECT or ASK query over the union of the graphs' current versions, as SPARQL 1.1
        JSON results; run again if a graph was replaced while it ran."""
        with self._lock:
            for _ in range(READ_ATTEMPTS):
                dataset = self._dataset(self._pointers())
                result = self._query(query, dataset, bindings)
                if _still_current(dataset, self._pointers()):
                    return result
        raise StoreError(f"the graphs of the query were replaced {READ_ATTEMPTS} times while it "
                         "ran; run it again")

    # --- bookkeeping ---------------------------------------------------------------------------
    def _pointers(self) -> dict[str, str]:
        rows = self._query(_CURRENT_QUERY, None, None)["results"]["bindings"]
        return {r["graph"]["value"]: r["version"]["value"] for r in rows}

    def collect(self, graph: str | None = None) -> int:
        """Remove what no reader resolves any more, of the graph or (None) of every graph: old
        versions (read in one query, so a version that a concurrent writer has just made current
        is never among them: a version that stopped being current never becomes current again),
        versions left by killed writes, and unversioned copies that a pointer hides. A version's
        record goes last, once it is empty. Returns how many graphs were removed."""
        with self._lock:
            garbage = self._garbage(_iri(graph) if graph is not None else None)
            for version, _ in garbage.stale:
                self._remove(version, and_then=_forget(version))
            for orphan in garbage.orphans:
                self._remove(orphan)
            return (len(garbage.stale) + len(garbage.orphans)
                    + sum(self._remove(copy) > 0 for copy in garbage.hidden))

    def _garbage(self, name: str | None) -> Garbage:
        """What `collect` removes, of the graph `name` or (None) of every graph."""
        about = f"<{name}>" if name else "?g"
        rows = self._query(f"SELECT ?v ?g WHERE {{ GRAPH <{POINTERS}> {{ ?v <{VERSION_OF}> {about} "
                           f"FILTER NOT EXISTS {{ {about} <{CURRENT}> ?v }} }} }}", None, None)
        stale = [(r["v"]["value"], r.get("g", {}).get("value", name)) for r in rows["results"]["bindings"]]
        # a copy under the graph's own name is collected only while a pointer hides it: without
        # one, it is what readers read (a graph another tool wrote)
        hidden = sorted(({name} & self._named() if name else self._unversioned()) & set(self._pointers()))
        return Garbage(stale, self._orphans(), hidden)

    def _quads(self, graph: str) -> int:
        size = self._query(f"SELECT (COUNT(*) AS ?n) WHERE {{ GRAPH <{graph}> {{ ?s ?p ?o }} }}",
                           None, None)["results"]["bindings"]
        return int(size[0]["n"]["value"]) if size and "n" in size[0] else 0

    def _remove(self, graph: str, and_then: str | None = None) -> int:
        """Empty a graph whose readers do not keep what they read of it, `clear_chunk` quads an
        update where `removes_in_chunks`, then drop it (and run `and_then` in that update).
        Returns how many quads it held."""
        quads = self._quads(graph)
        chunked = self.removes_in_chunks and quads > self.clear_chunk
        if chunked:
            step = (f"DELETE {{ GRAPH <{graph}> {{ ?s ?p ?o }} }} WHERE {{ {{ SELECT ?s ?p ?o WHERE "
                    f"{{ GRAPH <{graph}> {{ ?s ?p ?o }} }} LIMIT {self.clear_chunk} }} }}")
            for _ in range(-(-quads // self.clear_chunk)):
                self._update(step, weight=self.clear_chunk * QUAD_BYTES)
            if self._query(f"ASK {{ GRAPH <{graph}> {{ ?s ?p ?o }} }}", None, None).get("boolean"):
                raise StoreError(f"graph {graph} still holds quads after {quads} were removed from it")
        self._update(" ;\n".join([f"DROP SILENT GRAPH <{graph}>", *([and_then] if and_then else [])]),
                     weight=0 if chunked else quads * QUAD_BYTES)
        return quads

    def _orphans(self) -> list[str]:
        """Version graphs that no pointer records and that were born more than ORPHAN_SECONDS
        ago: what a write killed between its load and its switch left behind (younger ones may
        be a concurrent writer's, still loading)."""
        rows = self._query(f"SELECT ?v WHERE {{ GRAPH <{POINTERS}> {{ ?v <{VERSION_OF}> ?g }} }}", None, None)
        recorded = {r["v"]["value"] for r in rows["results"]["bindings"]}
        now = time.time() * 1000
        return [g for g in self._named() if g.startswith(VERSION_PREFIX) and g not in recorded
                and (born := _born(g)) is not None and now - born > self.orphan_seconds * 1000]

    def _named(self) -> set[str]:
        """The IRIs of the store's non-empty named graphs, bookkeeping and versions included."""
        bindings = self._query("SELECT DISTINCT ?g WHERE { GRAPH ?g { } }", None, None)["results"]["bindings"]
        if any("g" not in b for b in bindings):  # a store that does not bind ?g to empty patterns
            # grouped, not DISTINCT: Virtuoso's DISTINCT here slowed with every graph ever dropped
            bindings = self._query("SELECT ?g WHERE { GRAPH ?g { ?s ?p ?o } } GROUP BY ?g",
                                   None, None)["results"]["bindings"]
        return {b["g"]["value"] for b in bindings if b.get("g", {}).get("type") == "uri"}

    def _unversioned(self) -> set[str]:
        """Named graphs that are neither kgoal's bookkeeping nor one of its versions."""
        return {g for g in self._named() if g != POINTERS and not g.startswith(VERSION_PREFIX)}

    def _dataset(self, pointers: dict[str, str]) -> list[str]:
        return sorted(self._unversioned() - set(pointers)) + sorted(pointers.values())


def open_store(location: str, timeout: float | None = None) -> GraphStore:
    """A remote store for an http(s) URL, else an embedded one on disk in that folder.
    `timeout`: seconds each exchange with a remote store may take in total (None: it grows
    with the size moved)."""
    if location.startswith(("http://", "https://")):
        return RemoteStore(location, timeout=timeout)
    return EmbeddedStore(location)


class EmbeddedStore(GraphStore):
    """An Oxigraph store in memory or in a folder on disk (`segments`), used by one thread at a
    time (a lock orders the threads; Oxigraph's own lock keeps other processes out).

    Old versions are collected by copying where that is cheaper than removing them: what is still
    read is copied into a fresh segment, which replaces the old one whole. A put whose old version
    outweighs the rest of the store (`payback` x `copy_cost` times over) loads the new version
    straight into the fresh segment and copies the rest beside it, so replacing the one big graph
    of a store costs one bulk load. Otherwise the put leaves its old version for later (readers no
    longer see it), and a later put collects everything left once it weighs that much: collecting
    then costs at most 1 / `payback` bulk loads of what it frees, so a replace costs at most
    1 + 1 / `payback` bulk loads, counted over the writes, and what waits stays below `payback` x
    `copy_cost` times the rest of the store. `collect()` removes everything now, by copying or by
    removal, whichever costs less. A folder without segments (an older layout) is collected by
    removal."""

    copy_cost = COPY_COST
    remove_cost = REMOVE_COST
    payback = PAYBACK
    orphan_seconds = 0.0  # no other writer can be loading: this object holds the folder alone

    def __init__(self, folder: str | Path | None = None):
        self._folder = SegmentFolder(Path(folder) if folder is not None else None)
        self._store = self._folder.open()
        self._lock = threading.RLock()
        self.collects_by_copy = not self._folder.legacy

    def close(self) -> None:
        """Let go of the folder now (Oxigraph's files and the lock), not when this object is
        collected; the store cannot be used afterwards."""
        with self._lock:
            self._store = None
            self._folder.release()

    def _load(self, version: str, turtle: Turtle, into: ox.Store | None = None) -> None:
        source = {"path": str(turtle)} if isinstance(turtle, Path) else {"input": turtle}
        try:  # the version graph is private until the switch: a bulk load is safe there
            (self._store if into is None else into).bulk_load(**source, format=ox.RdfFormat.TURTLE,
                                            to_graph=ox.NamedNode(version))
        except SyntaxError as exc:
            raise StoreError(f"malformed Turtle: {exc}") from None
        except OSError as exc:
            raise StoreError(f"the Turtle could not be loaded ({exc})") from None

    def _update(self, update: str, weight: int = 0) -> None:
        self._store.update(update)

    def _dump(self, graph: str) -> bytes:
        return self._store.dump(format=ox.RdfFormat.TURTLE, from_graph=ox.NamedNode(graph))

    def _query(self, query: str, graphs, bindings) -> dict:
        substitutions = {ox.Variable(k): v for k, v in (bindings or {}).items()}
        if graphs is None:
            result = self._store.query(query, substitutions=substitutions or None)
        else:
            nodes = [ox.NamedNode(g) for g in graphs]
            result = self._store.query(query, default_graph=nodes, named_graphs=nodes,
                                       substitutions=substitutions or None)
        return as_json(result)

    def put(self, graph: str, turtle: Turtle, collect: bool = True) -> str | None:
        name = _user_graph(graph)  # its own sentence, before the errors that name the graph below
        try:
            with self._lock:
                if not (collect and self.collects_by_copy):
                    return super().put(graph, turtle, collect)
                pointers, named = self._pointers(), self._named()
                # what this put leaves unread: the old garbage, the version it replaces, and a
                # copy under the graph's own name that its pointer will hide
                drop = self._garbage(None).graphs | ({pointers[name]} if name in pointers else set())
                drop |= {name} & named
                freed, copied = self._weights(drop, named - drop - {POINTERS})
                if self.payback * self.copy_cost * copied > freed:
                    return super().put(graph, turtle, collect=False)  # it waits until a copy pays
                self._copy_over(drop, (name, _new_version(), turtle))
                return pointers.get(name)
        except StoreError as exc:
            raise StoreError(f"graph {graph}: {exc}") from None

    def collect(self, graph: str | None = None) -> int:
        """As `GraphStore.collect`, by a copy where that costs less than removing what the graph
        (or every graph) left: a copy leaves every graph's garbage behind at once, and counts it."""
        with self._lock:
            if self.collects_by_copy:
                garbage = self._garbage(None)
                asked = garbage if graph is None else garbage.of(_iri(graph))
                removed, copied = self._weights(asked.graphs, self._named() - garbage.graphs - {POINTERS})
                if asked.graphs and self.copy_cost * copied <= self.remove_cost * removed:
                    self._copy_over(garbage.graphs)  # a copy leaves every graph's garbage behind
                    return len(garbage.graphs)
            return super().collect(graph)

    def _weights(self, *groups: set[str]) -> tuple[int, ...]:
        """What each group of graphs weighs in bytes of Turtle: recorded for the versions kgoal
        loaded, estimated from a count of quads for the rest."""
        rows = self._query(f"SELECT ?v ?b WHERE {{ GRAPH <{POINTERS}> {{ ?v <{BYTES}> ?b }} }}",
                           None, None)["results"]["bindings"]
        recorded = {r["v"]["value"]: int(r["b"]["value"]) for r in rows}
        return tuple(sum(recorded[g] if g in recorded else self._quads(g) * TURTLE_BYTES_PER_QUAD
                         for g in graphs) for graphs in groups)

    def _copy_over(self, drop: set[str], load: tuple[str, str, Turtle] | None = None) -> None:
        """Replace the segment with a fresh one holding everything but the graphs `drop` (and
        their records), and, for `load` = (graph, version, Turtle), that Turtle bulk-loaded as
        the graph's new current version. The switch is one rename; until it, nothing changed."""
        path, fresh = self._folder.fresh()
        old = self._folder.current
        try:
            if load is not None:
                self._load(load[1], load[2], into=fresh)
            fresh.bulk_extend(itertools.chain.from_iterable(  # one bulk load, however many graphs
                self._kept_quads(graph, drop) for graph in self._store.named_graphs()
                if graph.value not in drop))
            fresh.bulk_extend(self._store.quads_for_pattern(None, None, None, ox.DefaultGraph()))
            if load is not None:
                fresh.update(_switch(load[0], load[1], _size(load[2])))
            fresh.flush()
            self._folder.switch(path)
        except BaseException as exc:
            del fresh
            self._folder.discard(path)
            if isinstance(exc, OSError):
                raise StoreError(f"the store could not be copied into a fresh segment ({exc})") from None
            raise
        self._store = fresh  # the old segment's last reference: Oxigraph closes it
        self._folder.discard(old)

    def _kept_quads(self, graph: ox.NamedNode | ox.BlankNode, drop: set[str]):
        quads = self._store.quads_for_pattern(None, None, None, graph)
        if graph.value != POINTERS:
            return quads
        return (q for q in quads  # the bookkeeping, without the records of the versions dropped
                if q.subject.value not in drop or not q.subject.value.startswith(VERSION_PREFIX))


class RemoteStore(GraphStore):
    """A SPARQL 1.1 store over HTTP. The endpoints default to Oxigraph server's layout
    (`/query`, `/update`, `/store`) under the base URL, where a version graph is loaded with
    Oxigraph's `no_transaction` (a bulk load; the version is private until the switch); a base
    URL ending in `/sparql` is one endpoint for queries and updates with its Graph Store at
    `/sparql-graph-crud`, as in Virtuoso. `timeout` is each exchange's total deadline (None: it
    grows with the size moved)."""

    def __init__(self, base: str, query: str | None = None, update: str | None = None,
                 graph_store: str | None = None, timeout: float | None = None,
                 bulk_parameter: str | None = None):
        base = base.rstrip("/")
        self.base = base
        if base.endswith("/sparql"):  # one SPARQL endpoint for both, as Virtuoso has
            query, update = query or base, update or base
            graph_store = graph_store or f"{base}-graph-crud"
        self.query_url = query or f"{base}/query"
        self.update_url = update or f"{base}/update"
        self.store_url = graph_store or f"{base}/store"
        self.bulk_parameter = bulk_parameter if graph_store else (bulk_parameter or "no_transaction")
        # Virtuoso drops a whole graph faster than it deletes one chunk of it at a time
        self.removes_in_chunks = not base.endswith("/sparql")
        self.timeout = timeout

    def _request(self, url: str, method: str = "GET", body: Turtle | None = None,
                 headers: dict | None = None, weight: int = 0) -> bytes:
        from kgoal.rdf import http_exchange as http

        within = (f"{self.timeout:g} s" if self.timeout is not None
                  else f"{http.BASE_SECONDS:g} s and 1 s per {http.BYTES_PER_SECOND // 1000} kB")
        try:
            answer = http.exchange(url, method, body, headers, seconds=self.timeout, weight=weight)
        except http.UnreadableBody as exc:
            raise StoreError(str(exc)) from None
        except http.ExchangeTimeout:
            raise StoreError(f"the SPARQL store at {self.base} did not answer within {within} "
                             f"({method} {url})") from None
        except OSError as exc:
            raise StoreError(f"the SPARQL store at {self.base} did not answer within {within} "
                             f"({exc})") from None
        except Exception as exc:  # http.client's protocol errors
            raise StoreError(f"the SPARQL store at {self.base} broke off {method} {url} "
                             f"({type(exc).__name__}: {exc})") from None
        if answer.status == 404 and method == "GET":
            return b""
        if answer.status >= 300:
            detail = answer.body.decode("utf-8", "replace").strip()[:300]
            raise StoreError(f"the SPARQL store at {self.base} refused {method} {url}: "
                             f"HTTP {answer.status} {detail}")
        return answer.body

    def _graph_url(self, graph: str, bulk: bool = False) -> str:
        parameters = {"graph": graph}
        query = urllib.parse.urlencode(parameters)
        if bulk and self.bulk_parameter:
            query += "&" + self.bulk_parameter
        return f"{self.store_url}?{query}"

    def _load(self, version: str, turtle: Turtle) -> None:
        self._request(self._graph_url(version, bulk=True), "PUT", turtle, {"Content-Type": TURTLE})

    def _update(self, update: str, weight: int = 0) -> None:
        self._request(self.update_url, "POST", urllib.parse.urlencode({"update": update}).encode(),
                      {"Content-Type": "application/x-www-form-urlencoded"}, weight=weight)

    def _dump(self, graph: str) -> bytes:
        return self._request(self._graph_url(graph), headers={"Accept": TURTLE})

    def _query(self, query: str, graphs, bindings) -> dict:
        if bindings:
            names = list(bindings)
            values = " ".join(_sparql_term(bindings[n]) for n in names)
            query = f"{query}\nVALUES ({' '.join('?' + n for n in names)}) {{ ({values}) }}"
        fields: list[tuple[str, str]] = [("query", query)]
        if graphs is not None:
            # an empty dataset still needs one default graph: one that holds nothing
            fields += [("default-graph-uri", g) for g in graphs or [f"{VERSION_PREFIX}none"]]
            fields += [("named-graph-uri", g) for g in graphs or [f"{VERSION_PREFIX}none"]]
        raw = self._request(self.query_url, "POST", urllib.parse.urlencode(fields).encode(),
                            {"Content-Type": "application/x-www-form-urlencoded", "Accept": RESULTS_JSON})
        try:
            return _ask_as_boolean(json.loads(raw))
        except (json.JSONDecodeError, AttributeError, KeyError, TypeError):
            raise StoreError(f"the SPARQL store at {self.base} answered with something that is not "
                             "SPARQL JSON results") from None


def _ask_as_boolean(results: dict) -> dict:
    """ASK results as the standard's boolean. Virtuoso answers an ASK over a given dataset as a
    SELECT of one variable, `__ASK_RETVAL`, with a row of 1 when true and no row when false."""
    if results.get("head", {}).get("vars") != ["__ASK_RETVAL"]:
        return results
    rows = results["results"]["bindings"]
    true = any(r.get("__ASK_RETVAL", {}).get("value") not in (None, "0") for r in rows)
    return {"head": {}, "boolean": true}


def _new_version() -> str:
    return f"{VERSION_PREFIX}{time.time_ns() // 1_000_000}-{uuid.uuid4()}"  # born then


def _switch(name: str, version: str, size: int) -> str:
    """The update that makes `version` the graph's current one and records it with its size."""
    return (f"DELETE WHERE {{ GRAPH <{POINTERS}> {{ <{name}> <{CURRENT}> ?v }} }} ;\n"
            f"INSERT DATA {{ GRAPH <{POINTERS}> {{ <{name}> <{CURRENT}> <{version}> . "
            f"<{version}> <{VERSION_OF}> <{name}> . <{version}> <{BYTES}> {size} }} }}")


def _forget(version: str) -> str:
    """The update that removes a version's records, once the version is empty."""
    return f"DELETE WHERE {{ GRAPH <{POINTERS}> {{ <{version}> ?p ?o }} }}"


def _size(turtle: Turtle) -> int:
    return turtle.stat().st_size if isinstance(turtle, Path) else len(turtle)


def _still_current(dataset: list[str], pointers: dict[str, str]) -> bool:
    """Whether every graph read is still what readers resolve: each version still current, each
    graph read by its own name still without a pointer (else its copy is being collected)."""
    current = set(pointers.values())
    return all(g in current if g.startswith(VERSION_PREFIX) else g not in pointers for g in dataset)


def _born(version: str) -> int | None:
    """When a version graph was made (milliseconds since the epoch), from its IRI."""
    stamp = version[len(VERSION_PREFIX):].split("-", 1)[0]
    return int(stamp) if stamp.isdigit() else None


def _user_graph(name: str) -> str:
    """A graph's IRI that is not one of kgoal's own (its bookkeeping, or a version)."""
    iri = _iri(name)
    if iri.startswith(RESERVED):
        raise StoreError(f"graph {iri}: names starting with {RESERVED} are the store's own "
                         "bookkeeping and versions; choose another name")
    return iri


def _iri(name: str) -> str:
    """The graph's IRI as the RDF library writes it, which refuses anything that is not an IRI
    (so a name can never close the `<...>` it is written in)."""
    try:
        return ox.NamedNode(name).value
    except ValueError as exc:
        raise StoreError(f"{name!r} is not an IRI a graph can be named by ({exc})") from None


def _sparql_term(term) -> str:
    """A term in SPARQL syntax, escaped by the RDF library (never the caller's text as is)."""
    if not isinstance(term, (ox.NamedNode, ox.Literal)):
        raise StoreError(f"{term!r} is not an IRI or a literal")
    return str(term)
