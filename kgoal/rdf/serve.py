"""`kgoal serve`: a SPARQL 1.1 endpoint over the local knowledge graph.

The ontology, the skill shapes and the data files are loaded into one Oxigraph store and served
on loopback (127.0.0.1 unless told otherwise): queries at `/query` (GET or POST, SPARQL 1.1
Protocol; JSON results, or Turtle for CONSTRUCT), updates at `/update` only with the update
token (`Authorization: Bearer TOKEN`) and not at all without one. Each query runs in a forked
copy of the server that is killed when it overruns the time limit, so one heavy query can
neither hang the endpoint nor change anything.
"""

from __future__ import annotations

import hmac
import multiprocessing
import urllib.parse
from http.server import BaseHTTPRequestHandler, HTTPServer
from pathlib import Path

import pyoxigraph as ox

from kgoal.model.knowledge import Knowledge
from kgoal.rdf.sparql import PREFIXES, load

JSON = "application/sparql-results+json"


class Endpoint:
    def __init__(self, knowledge: Knowledge, data: list[str | Path], token: str | None = None,
                 time_limit: float = 5.0):
        self.store = load(knowledge, data)
        self.token = token
        self.time_limit = time_limit

    def query(self, text: str) -> tuple[int, str, bytes]:
        """(HTTP status, content type, body) of a query, run in a child with a time limit."""
        context = multiprocessing.get_context("fork")
        receive, send = context.Pipe(duplex=False)
        child = context.Process(target=_answer, args=(self.store, text, send), daemon=True)
        child.start()
        send.close()
        if not receive.poll(self.time_limit):
            child.kill()
            child.join()
            return 503, "text/plain", f"the query ran past the time limit of {self.time_limit:g} s\n".encode()
        status, kind, body = receive.recv()
        child.join()
        return status, kind, body

    def update(self, text: str, authorization: str | None) -> tuple[int, str, bytes]:
        if self.token is None:
            return 403, "text/plain", b"this endpoint is read-only (start it with --update-token)\n"
        offered = (authorization or "").removeprefix("Bearer ").strip()
        if not hmac.compare_digest(offered.encode(), self.token.encode()):
            return 401, "text/plain", b"updates need the endpoint's token (Authorization: Bearer ...)\n"
        try:
            self.store.update(text, prefixes=PREFIXES)
        except SyntaxError as exc:
            return 400, "text/plain", f"malformed SPARQL update: {exc}\n".encode()
        return 204, "text/plain", b""


def _answer(store: ox.Store, text: str, send) -> None:
    try:
        result = store.query(text, prefixes=PREFIXES)
        if isinstance(result, ox.QueryTriples):
            answer = (200, "text/turtle", result.serialize(format=ox.RdfFormat.TURTLE))
        else:
            answer = (200, JSON, result.serialize(format=ox.QueryResultsFormat.JSON))
    except SyntaxError as exc:
        answer = (400, "text/plain", f"malformed SPARQL: {exc}\n".encode())
    except (OSError, ValueError, RuntimeError) as exc:
        answer = (400, "text/plain", f"the query failed: {exc}\n".encode())
    send.send(answer)
    send.close()


def handler_for(endpoint: Endpoint):
    class Handler(BaseHTTPRequestHandler):
        server_version = "kgoal-sparql"

        def log_message(self, format, *args):  # quiet: the terminal is the user's
            pass

        def _reply(self, status: int, kind: str, body: bytes) -> None:
            self.send_response(status)
            self.send_header("Content-Type", kind)
            self.send_header("Content-Length", str(len(body)))
            self.end_headers()
            self.wfile.write(body)

        def _form(self) -> dict[str, str]:
            length = int(self.headers.get("Content-Length") or 0)
            raw = self.rfile.read(length).decode("utf-8", "replace")
            kind = self.headers.get("Content-Type", "")
            if kind.startswith("application/sparql-query"):
                return {"query": raw}
            if kind.startswith("application/sparql-update"):
                return {"update": raw}
            return {k: v[0] for k, v in urllib.parse.parse_qs(raw).items()}

        def do_GET(self):
            url = urllib.parse.urlparse(self.path)
            text = urllib.parse.parse_qs(url.query).get("query", [None])[0]
            if url.path not in ("/query", "/sparql") or text is None:
                return self._reply(404, "text/plain", b"ask /query?query=...\n")
            self._reply(*endpoint.query(text))

        def do_POST(self):
            path = urllib.parse.urlparse(self.path).path
            form = self._form()
            if path in ("/query", "/sparql") and "query" in form:
                return self._reply(*endpoint.query(form["query"]))
            if path in ("/update", "/sparql") and "update" in form:
                return self._reply(*endpoint.update(form["update"], self.headers.get("Authorization")))
            self._reply(404, "text/plain", b"POST a query to /query or an update to /update\n")

    return Handler


def serve(endpoint: Endpoint, host: str = "127.0.0.1", port: int = 7879, ready=None) -> None:
    """Serve until interrupted (one request at a time: each query is its own bounded process)."""
    with HTTPServer((host, port), handler_for(endpoint)) as server:
        if ready is not None:
            ready(server)
        server.serve_forever()
