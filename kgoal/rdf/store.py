"""One store interface, two backends: the embedded Oxigraph store and any remote SPARQL 1.1 store.

The environments, goals and traces of many robots and homes can live in one triple store, each
in its own named graph. `EmbeddedStore` keeps them in memory or, given a folder, on disk;
`RemoteStore` speaks the SPARQL 1.1 Protocol (query, update) and the Graph Store HTTP Protocol
(a whole graph read or replaced in one request, which the server applies atomically: a write
that fails or is cut off half-way leaves the graph as it was). Waits are bounded and a store that
is down or slow gives an error naming the endpoint.

Values for a remote query's variables are appended as a VALUES block whose terms are written by
the RDF library (escaped), so a user's string is always one literal, never query text.
"""

from __future__ import annotations

import json
import urllib.error
import urllib.parse
import urllib.request
import uuid
from abc import ABC, abstractmethod
from pathlib import Path

import pyoxigraph as ox

from kgoal.model.errors import KGoalError
from kgoal.rdf.sparql import as_json

TURTLE = "text/turtle"
RESULTS_JSON = "application/sparql-results+json"


class StoreError(KGoalError):
    """A store could not be reached, refused a request or answered with an error."""


class GraphStore(ABC):
    """Named graphs of Turtle, and SPARQL over all of them."""

    @abstractmethod
    def put(self, graph: str, turtle: bytes) -> None:
        """Replace the named graph with the Turtle document, atomically."""

    @abstractmethod
    def get(self, graph: str) -> bytes:
        """The named graph as Turtle (empty if it does not exist)."""

    @abstractmethod
    def graphs(self) -> list[str]:
        """The names of the graphs that hold something."""

    @abstractmethod
    def drop(self, graph: str) -> None: ...

    @abstractmethod
    def select(self, query: str, bindings: dict[str, ox.NamedNode | ox.Literal] | None = None) -> dict:
        """A SELECT or ASK query over the union of the graphs, as SPARQL 1.1 JSON results."""


def open_store(location: str, timeout: float = 10.0) -> GraphStore:
    """A remote store for an http(s) URL, else an embedded one on disk in that folder."""
    if location.startswith(("http://", "https://")):
        return RemoteStore(location, timeout=timeout)
    return EmbeddedStore(location)


class EmbeddedStore(GraphStore):
    def __init__(self, folder: str | Path | None = None):
        try:
            self._store = ox.Store(str(folder)) if folder is not None else ox.Store()
        except OSError as exc:
            raise StoreError(f"the store in {folder} cannot be opened: {exc}") from None

    def put(self, graph: str, turtle: bytes) -> None:
        """Loaded into a staging graph first (all or nothing), then swapped in by one update,
        which Oxigraph applies as one transaction: the graph is the old one or the new one."""
        name = _graph(graph)
        staging = ox.NamedNode(f"urn:kgoal:staging:{uuid.uuid4()}")
        try:  # the staging graph is private: a bulk load (fast, not transactional) is safe there
            self._store.bulk_load(turtle, format=ox.RdfFormat.TURTLE, to_graph=staging)
        except SyntaxError as exc:
            self._store.update(f"DROP SILENT GRAPH {staging}")
            raise StoreError(f"graph {graph}: malformed Turtle: {exc}") from None
        # both IRIs are written by the RDF library, which refuses anything that is not an IRI
        self._store.update(f"DROP SILENT GRAPH {name} ; MOVE SILENT {staging} TO {name}")

    def get(self, graph: str) -> bytes:
        return self._store.dump(format=ox.RdfFormat.TURTLE, from_graph=_graph(graph))

    def graphs(self) -> list[str]:
        return sorted(g.value for g in self._store.named_graphs() if isinstance(g, ox.NamedNode))

    def drop(self, graph: str) -> None:
        self._store.update(f"DROP SILENT GRAPH {_graph(graph)}")

    def select(self, query: str, bindings=None) -> dict:
        substitutions = {ox.Variable(k): v for k, v in (bindings or {}).items()}
        result = self._store.query(query, use_default_graph_as_union=True,
                                   substitutions=substitutions or None)
        return as_json(result)


class RemoteStore(GraphStore):
    """A SPARQL 1.1 store over HTTP. The endpoints default to Oxigraph server's layout
    (`/query`, `/update`, `/store`) under the base URL."""

    def __init__(self, base: str, query: str | None = None, update: str | None = None,
                 graph_store: str | None = None, timeout: float = 10.0):
        base = base.rstrip("/")
        self.base = base
        self.query_url = query or f"{base}/query"
        self.update_url = update or f"{base}/update"
        self.store_url = graph_store or f"{base}/store"
        self.timeout = timeout

    def _request(self, url: str, method: str = "GET", body: bytes | None = None,
                 headers: dict | None = None) -> bytes:
        request = urllib.request.Request(url, data=body, method=method, headers=headers or {})
        try:
            with urllib.request.urlopen(request, timeout=self.timeout) as response:
                return response.read()
        except urllib.error.HTTPError as exc:
            if exc.code == 404 and method == "GET":
                return b""
            detail = exc.read().decode("utf-8", "replace").strip()[:300]
            raise StoreError(f"the SPARQL store at {self.base} refused {method} {url}: "
                             f"HTTP {exc.code} {detail}") from None
        except (urllib.error.URLError, TimeoutError, OSError) as exc:
            reason = getattr(exc, "reason", exc)
            raise StoreError(f"the SPARQL store at {self.base} did not answer within {self.timeout:g} s "
                             f"({reason})") from None

    def _graph_url(self, graph: str) -> str:
        return f"{self.store_url}?{urllib.parse.urlencode({'graph': graph})}"

    def put(self, graph: str, turtle: bytes) -> None:
        self._request(self._graph_url(graph), "PUT", turtle, {"Content-Type": TURTLE})

    def get(self, graph: str) -> bytes:
        return self._request(self._graph_url(graph), headers={"Accept": TURTLE})

    def graphs(self) -> list[str]:
        rows = self.select("SELECT DISTINCT ?g WHERE { GRAPH ?g { ?s ?p ?o } }")
        return sorted(b["g"]["value"] for b in rows["results"]["bindings"])

    def drop(self, graph: str) -> None:
        self._request(self._graph_url(graph), "DELETE")

    def select(self, query: str, bindings=None) -> dict:
        if bindings:
            names = list(bindings)
            values = " ".join(_sparql_term(bindings[n]) for n in names)
            query = f"{query}\nVALUES ({' '.join('?' + n for n in names)}) {{ ({values}) }}"
        body = urllib.parse.urlencode({"query": query, "union-default-graph": ""}).encode()
        raw = self._request(self.query_url, "POST", body,
                            {"Content-Type": "application/x-www-form-urlencoded", "Accept": RESULTS_JSON})
        try:
            return json.loads(raw)
        except json.JSONDecodeError:
            raise StoreError(f"the SPARQL store at {self.base} answered with something that is not "
                             "SPARQL JSON results") from None


def _graph(name: str) -> ox.NamedNode:
    try:
        return ox.NamedNode(name)
    except ValueError as exc:
        raise StoreError(f"{name!r} is not an IRI a graph can be named by ({exc})") from None


def _sparql_term(term) -> str:
    """A term in SPARQL syntax, escaped by the RDF library (never the caller's text as is)."""
    if not isinstance(term, (ox.NamedNode, ox.Literal)):
        raise StoreError(f"{term!r} is not an IRI or a literal")
    return str(term)
