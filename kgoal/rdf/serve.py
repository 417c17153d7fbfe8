"""`kgoal serve`: a SPARQL 1.1 endpoint over the local knowledge graph, safe to leave running.

The ontology, the skill shapes and the data files are loaded into one Oxigraph store and served
on loopback: queries at `/query` (GET or POST, SPARQL 1.1 Protocol; JSON results, or Turtle for
CONSTRUCT), updates at `/update` only with the operator's token sent as
`Authorization: Bearer TOKEN`, and never without a token (an empty one counts as none).

What keeps it up under hostile or careless clients:
- every text passes `sparql_guard` first: size, nesting and length bounded so the engine cannot
  overflow its stack, and `SERVICE`/`LOAD` refused unless the operator allowed their target;
- each query and each update runs in a forked child (`forked.run_forked`) that is killed at the
  time limit, so slow work runs side by side instead of queueing, and nothing can hang the server;
- an update runs on the child's copy, which sends the whole resulting dataset back; the server
  loads it into a new store and swaps it in at once, so a query sees the store before an update
  or after it, never half of it, and a killed update changes nothing;
- connections are served by a bounded pool of threads with a real listen backlog, and a request
  must arrive whole within a deadline: a client that sends nothing, or less than its
  Content-Length, holds one worker for that long and is then cut off.
"""

from __future__ import annotations

import hmac
import io
import ipaddress
import re
import socket
import sys
import threading
import time
import urllib.parse
from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field
from functools import partial
from http.server import BaseHTTPRequestHandler, HTTPServer

import pyoxigraph as ox

from kgoal.model.knowledge import Knowledge
from kgoal.rdf import sparql_guard
from kgoal.rdf.forked import Ending, can_go_offline, run_forked
from kgoal.rdf.serve_settings import BACKLOG, PORT, REQUEST_TIMEOUT, TIME_LIMIT, WORKERS
from kgoal.rdf.sparql import PREFIXES, load

JSON = "application/sparql-results+json"
TEXT = "text/plain; charset=utf-8"
CHILD_MEMORY = 1 << 30  # what one query or update may allocate beyond the server's own memory
MAX_ANSWER = 64 << 20  # bytes of one answer
MAX_STORE = 512 << 20  # bytes of the whole store as N-Quads, which an update sends back
MAX_BODY = 4 * sparql_guard.MAX_BYTES  # a form-encoded query may triple in size


@dataclass(frozen=True)
class Answer:
    """One HTTP answer: status, content type, body and any extra headers."""

    status: int
    kind: str
    body: bytes
    headers: tuple[tuple[str, str], ...] = ()


def _text(status: int, sentence: str, *headers: tuple[str, str]) -> Answer:
    return Answer(status, TEXT, f"{sentence}\n".encode(), headers)


@dataclass(frozen=True)
class Policy:
    """What the operator allows: the update token, the time limit of a query or update, the
    bounds of a text, and the IRI prefixes SERVICE and LOAD may reach."""

    token: str | None = None
    time_limit: float = TIME_LIMIT
    limits: sparql_guard.QueryLimits = field(default_factory=sparql_guard.QueryLimits)
    allow_service: tuple[str, ...] = ()
    allow_load: tuple[str, ...] = ()
    memory: int = CHILD_MEMORY

    def __post_init__(self):
        object.__setattr__(self, "token", (self.token or "").strip() or None)

    @property
    def allowed(self) -> dict[str, tuple[str, ...]]:
        return {"SERVICE": self.allow_service, "LOAD": self.allow_load}


class Endpoint:
    def __init__(self, knowledge: Knowledge, data: list, policy: Policy = Policy()):
        self._store = load(knowledge, data)
        self.policy = policy
        self._writer = threading.Lock()
        # Children go offline unless the operator let SERVICE or LOAD reach out.
        self.offline = not (policy.allow_service or policy.allow_load) and can_go_offline()

    @property
    def read_only(self) -> bool:
        return self.policy.token is None

    def query(self, text: str) -> Answer:
        refused = self._refused(text)
        if refused:
            return refused
        store = self._store
        done = self._fork(partial(_answer, store, text), MAX_ANSWER, "query")
        return done if isinstance(done, Answer) else Answer(*done)

    def update(self, text: str, authorization: str | None) -> Answer:
        if self.read_only:
            return _text(403, "this endpoint is read-only: it was started without an update token")
        if not self._authorized(authorization):
            return _text(401, "updates need the endpoint's token as 'Authorization: Bearer TOKEN'",
                         ("WWW-Authenticate", 'Bearer realm="kgoal"'))
        refused = self._refused(text)
        if refused:
            return refused
        if not self._writer.acquire(timeout=self.policy.time_limit):
            return _text(503, f"another update kept the store for the whole time limit of "
                              f"{self.policy.time_limit:g} s; try again")
        try:
            done = self._fork(partial(_apply, self._store, text), MAX_STORE, "update")
            if isinstance(done, Answer):
                return done
            status, dump = done
            if status != 204:
                return _text(status, dump)
            store = ox.Store()
            store.load(dump, format=ox.RdfFormat.N_QUADS)
            self._store = store
            return Answer(204, TEXT, b"")
        finally:
            self._writer.release()

    def _authorized(self, authorization: str | None) -> bool:
        """Only `Bearer TOKEN`, compared in constant time."""
        scheme, _, offered = (authorization or "").strip().partition(" ")
        if scheme.lower() != "bearer":
            return False
        return hmac.compare_digest(offered.strip().encode(), self.policy.token.encode())

    def _refused(self, text: str) -> Answer | None:
        try:
            sparql_guard.check(text, self.policy.limits, allowed=self.policy.allowed,
                               default_prefixes=PREFIXES)
        except sparql_guard.QueryTooLarge as exc:
            return _text(413, str(exc))
        except sparql_guard.QueryGuardError as exc:
            return _text(400, str(exc))
        return None

    def _fork(self, work: Callable[[], tuple], max_bytes: int, what: str):
        """The work's own answer tuple, or the Answer that says why the child gave none."""
        limit = self.policy.time_limit
        result = run_forked(work, time_limit=limit, max_bytes=max_bytes, memory=self.policy.memory,
                            offline=self.offline)
        if result.ending is Ending.DONE:
            return result.value
        if result.ending is Ending.TIMED_OUT:
            return _text(503, f"the {what} ran past the time limit of {limit:g} s and was stopped"
                              + ("; nothing was changed" if what == "update" else ""))
        if result.ending is Ending.TOO_LARGE:
            return _text(507 if what == "update" else 413,
                         f"the {what} produced more than {max_bytes >> 20} MiB and was stopped"
                         + ("; nothing was changed" if what == "update" else "; add a LIMIT"))
        return _text(503, f"the {what} could not be evaluated: it needed more than "
                          f"{self.policy.memory >> 20} MiB or crashed the engine"
                          + ("; nothing was changed" if what == "update" else ""))


def _answer(store: ox.Store, text: str) -> tuple[int, str, bytes]:
    """In the child: the query's answer as (status, content type, body)."""
    try:
        result = store.query(text, prefixes=PREFIXES)
        if isinstance(result, ox.QueryTriples):
            return 200, "text/turtle", result.serialize(format=ox.RdfFormat.TURTLE)
        return 200, JSON, result.serialize(format=ox.QueryResultsFormat.JSON)
    except SyntaxError as exc:
        return 400, TEXT, f"malformed SPARQL: {exc}\n".encode()
    except (OSError, ValueError, RuntimeError) as exc:
        return 400, TEXT, f"the query failed: {exc}\n".encode()


def _apply(store: ox.Store, text: str) -> tuple[int, object]:
    """In the child: apply the update to this copy and send the whole dataset back."""
    try:
        store.update(text, prefixes=PREFIXES)
    except SyntaxError as exc:
        return 400, f"malformed SPARQL update: {exc}"
    except (OSError, ValueError, RuntimeError) as exc:
        return 400, f"the update failed: {exc}"
    return 204, store.dump(format=ox.RdfFormat.N_QUADS)


class _DeadlineReader(io.RawIOBase):
    """A socket's input that ends with TimeoutError once the request's deadline has passed, so a
    client trickling one byte a second cannot hold a worker longer than the deadline."""

    def __init__(self, connection: socket.socket, deadline: float, write_timeout: float):
        self.connection, self.deadline, self.write_timeout = connection, deadline, write_timeout

    def readable(self) -> bool:
        return True

    def readinto(self, buffer) -> int:
        remaining = self.deadline - time.monotonic()
        if remaining <= 0:
            raise TimeoutError("the request did not arrive in time")
        self.connection.settimeout(remaining)
        try:
            return self.connection.recv_into(buffer)
        finally:
            self.connection.settimeout(self.write_timeout)


class _BodyError(Exception):
    def __init__(self, answer: Answer):
        self.answer = answer


def handler_for(endpoint: Endpoint, request_timeout: float = REQUEST_TIMEOUT, max_body: int = MAX_BODY):
    class Handler(BaseHTTPRequestHandler):
        server_version = "kgoal-sparql"

        def setup(self):
            self.connection = self.request
            deadline = time.monotonic() + request_timeout
            self.rfile = io.BufferedReader(_DeadlineReader(self.connection, deadline, request_timeout))
            self.wfile = self.connection.makefile("wb")

        def log_message(self, format, *args):  # quiet: the terminal is the operator's
            pass

        def send_error(self, code, message=None, explain=None):
            """http.server's own refusals (bad request line, headers, method) as one sentence,
            with a status line even for what looked like HTTP/0.9."""
            if self.request_version == "HTTP/0.9":
                self.request_version = "HTTP/1.0"
            self.close_connection = True
            said = message or self.responses.get(code, ("",))[0]
            self._reply(_text(code, f"the request was refused: {said}"))

        def _reply(self, answer: Answer) -> None:
            self.send_response(answer.status)
            self.send_header("Content-Type", answer.kind)
            self.send_header("Content-Length", str(len(answer.body)))
            for name, value in answer.headers:
                self.send_header(name, value)
            self.end_headers()
            self.wfile.write(answer.body)

        def _body(self) -> bytes:
            if self.headers.get("Transfer-Encoding"):
                raise _BodyError(_text(411, "send the body with a Content-Length (no Transfer-Encoding)"))
            lengths = self.headers.get_all("Content-Length") or []
            if not lengths:
                raise _BodyError(_text(411, "a POST needs a Content-Length header"))
            if len(set(lengths)) > 1 or not re.fullmatch(r"[0-9]{1,18}", lengths[0].strip()):
                raise _BodyError(_text(400, f"Content-Length must be one whole number of bytes, "
                                            f"not {', '.join(lengths)[:40]!r}"))
            length = int(lengths[0])
            if length > max_body:
                raise _BodyError(_text(413, f"the body is {length} bytes, more than the {max_body} accepted"))
            try:
                body = self.rfile.read(length)
            except TimeoutError:
                sentence = f"the body did not arrive within {request_timeout:g} s"
                raise _BodyError(_text(408, sentence)) from None
            if len(body) < length:
                raise _BodyError(_text(400, f"the body ended after {len(body)} of its {length} bytes"))
            return body

        def _form(self) -> dict[str, str]:
            raw = self._body()
            try:
                text = raw.decode("utf-8")
                kind = self.headers.get("Content-Type", "").split(";")[0].strip().lower()
                if kind == "application/sparql-query":
                    return {"query": text}
                if kind == "application/sparql-update":
                    return {"update": text}
                return _single(text)
            except UnicodeDecodeError:
                raise _BodyError(_text(400, "the request is not UTF-8 text")) from None

        def do_GET(self):
            url = urllib.parse.urlparse(self.path)
            try:
                form = _single(url.query)
            except _BodyError as refused:
                return self._reply(refused.answer)
            if url.path not in ("/query", "/sparql") or "query" not in form:
                return self._reply(_text(404, "ask /query?query=..."))
            self._reply(endpoint.query(form["query"]))

        def do_POST(self):
            path = urllib.parse.urlparse(self.path).path
            try:
                form = self._form()
            except _BodyError as refused:
                self.close_connection = True
                return self._reply(refused.answer)
            if path in ("/query", "/sparql") and "query" in form:
                return self._reply(endpoint.query(form["query"]))
            if path in ("/update", "/sparql") and "update" in form:
                return self._reply(endpoint.update(form["update"], self.headers.get("Authorization")))
            self._reply(_text(404, "POST a query to /query or an update to /update"))

    return Handler


def _single(encoded: str) -> dict[str, str]:
    """A form's fields, each given once, percent-decoded as UTF-8."""
    try:
        form = urllib.parse.parse_qs(encoded, errors="strict", max_num_fields=16)
    except (UnicodeDecodeError, ValueError) as exc:
        raise _BodyError(_text(400, f"the form cannot be read: {exc}")) from None
    for name, values in form.items():
        if len(values) > 1:
            raise _BodyError(_text(400, f"give {name!r} once, not {len(values)} times"))
    return {name: values[0] for name, values in form.items()}


class BoundedServer(HTTPServer):
    """An HTTP server with `workers` threads and a listen backlog of `backlog`: a connection
    waits in the kernel's queue until a worker is free, and no client can take more than one."""

    def __init__(self, address, handler, workers: int = WORKERS, backlog: int = BACKLOG):
        self.address_family = socket.AF_INET6 if ":" in address[0] else socket.AF_INET
        self.request_queue_size = backlog
        self._slots = threading.BoundedSemaphore(workers)
        self._pool = ThreadPoolExecutor(max_workers=workers, thread_name_prefix="kgoal-serve")
        super().__init__(address, handler)

    def process_request(self, request, client_address):
        self._slots.acquire()
        self._pool.submit(self._serve_one, request, client_address)

    def _serve_one(self, request, client_address):
        try:
            self.finish_request(request, client_address)
        except Exception:
            self.handle_error(request, client_address)
        finally:
            self.shutdown_request(request)
            self._slots.release()

    def handle_error(self, request, client_address):
        """One line, no traceback: a client hanging up is not news, anything else is."""
        exc = sys.exc_info()[1]
        if not isinstance(exc, (ConnectionError, TimeoutError)):
            print(f"kgoal serve: a request from {client_address[0]} failed: {type(exc).__name__}: {exc}",
                  file=sys.stderr, flush=True)

    def server_close(self):
        super().server_close()
        self._pool.shutdown(wait=False, cancel_futures=True)


def is_loopback(host: str) -> bool:
    """Does `host` name only this machine (127.0.0.0/8, ::1, or a name resolving only to them)?"""
    try:
        return ipaddress.ip_address(host).is_loopback
    except ValueError:
        pass
    try:
        found = socket.getaddrinfo(host, None)
    except (socket.gaierror, UnicodeError):
        return False
    return bool(found) and all(ipaddress.ip_address(info[4][0].split("%")[0]).is_loopback for info in found)


def serve(endpoint: Endpoint, host: str = "127.0.0.1", port: int = PORT, ready=None, *,
          workers: int = WORKERS, request_timeout: float = REQUEST_TIMEOUT) -> None:
    """Serve until interrupted."""
    with BoundedServer((host, port), handler_for(endpoint, request_timeout), workers) as server:
        if ready is not None:
            ready(server)
        server.serve_forever()
