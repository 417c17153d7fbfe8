"""`kgoal serve`: a SPARQL endpoint on loopback, read-only without the token, queries and updates
time-limited, attacked here as a careless or hostile client would, over real sockets."""

from __future__ import annotations

import http.server
import json
import os
import socket
import subprocess
import sys
import threading
import time
import urllib.error
import urllib.parse
import urllib.request
from concurrent.futures import ThreadPoolExecutor

import pytest
from helpers import KITCHEN_ENV, free_port, run_cli

TOKEN = "s3cret-for-tests"
HEAVY = "SELECT (COUNT(*) AS ?n) WHERE { ?a ?b ?c . ?d ?e ?f . ?g ?h ?i }"
HEAVY_UPDATE = "INSERT { ?a ?b ?c } WHERE { ?a ?b ?c . ?d ?e ?f . ?g ?h ?i }"


class Server:
    def __init__(self, *extra, env=None, host="127.0.0.1"):
        self.port = free_port()
        command = [sys.executable, "-m", "kgoal.cli", "serve", str(KITCHEN_ENV), "--host", host,
                   "--port", str(self.port), *extra]
        self.process = subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                                        text=True, env=env)
        self.banner = self.process.stdout.readline()
        assert self.banner.startswith(f"serving SPARQL at http://{host}:{self.port}/query"), \
            self.process.stderr.read()
        self.url = f"http://127.0.0.1:{self.port}"

    def stop(self) -> str:
        """Stop the server; its stderr."""
        self.process.terminate()
        self.process.wait(timeout=10)
        return self.process.stderr.read()


@pytest.fixture(scope="module")
def server():
    running = Server("--update-token", TOKEN, "--timeout", "1", "--request-timeout", "1")
    yield running
    log = running.stop()
    assert "Traceback" not in log and "Error" not in log, log


@pytest.fixture(scope="module")
def endpoint(server):
    return server.url


def _post(url: str, form: dict, token: str | None = None, headers=None) -> tuple[int, bytes]:
    sent = {"Content-Type": "application/x-www-form-urlencoded", **(headers or {})}
    if token:
        sent["Authorization"] = f"Bearer {token}"
    request = urllib.request.Request(url, urllib.parse.urlencode(form).encode(), sent)
    try:
        with urllib.request.urlopen(request, timeout=30) as response:
            return response.status, response.read()
    except urllib.error.HTTPError as error:
        return error.code, error.read()


def _ask(url: str, query: str) -> bool:
    status, body = _post(f"{url}/query", {"query": query})
    assert status == 200, body
    return json.loads(body)["boolean"]


def _raw(port: int, data: bytes, wait: float = 10.0) -> bytes:
    """Send raw bytes, read everything until the server closes."""
    with socket.create_connection(("127.0.0.1", port), timeout=wait) as sock:
        sock.sendall(data)
        chunks = []
        while chunk := sock.recv(65536):
            chunks.append(chunk)
    return b"".join(chunks)


def test_queries_see_the_ontology_and_the_data(endpoint):
    query = "SELECT ?e WHERE { ?e a/rdfs:subClassOf* kg:LiquidContainer } ORDER BY ?e"
    status, body = _post(f"{endpoint}/query", {"query": query})
    assert status == 200
    found = {b["e"]["value"].split("#")[1] for b in json.loads(body)["results"]["bindings"]}
    assert {"B", "M", "C1", "C2"} <= found
    asked = urllib.parse.urlencode({"query": "ASK { ?s kg:isOpen false }"})
    with urllib.request.urlopen(f"{endpoint}/query?{asked}", timeout=30) as response:
        assert json.loads(response.read())["boolean"] is True


def test_updates_need_the_token(endpoint):
    update = "INSERT DATA { <https://example.org/note> rdfs:label \"hello\" }"
    assert _post(f"{endpoint}/update", {"update": update})[0] == 401
    assert _post(f"{endpoint}/update", {"update": update}, token="wrong")[0] == 401
    assert _post(f"{endpoint}/update", {"update": update}, token=TOKEN)[0] == 204
    asked = 'ASK { <https://example.org/note> rdfs:label "hello" }'
    status, body = _post(f"{endpoint}/query", {"query": asked})
    assert json.loads(body)["boolean"] is True


@pytest.mark.parametrize("authorization", [TOKEN, f"Basic {TOKEN}", f"Token {TOKEN}", f"Bearer{TOKEN}",
                                           f"Bearer {TOKEN}x", f"Bearer {TOKEN[:-1]}", "Bearer ", ""])
def test_the_token_counts_only_as_bearer(endpoint, authorization):
    update = f"INSERT DATA {{ <https://example.org/not-bearer> rdfs:label {json.dumps(authorization)} }}"
    status, body = _post(f"{endpoint}/update", {"update": update}, headers={"Authorization": authorization})
    assert status == 401 and b"Bearer" in body
    assert not _ask(endpoint, "ASK { <https://example.org/not-bearer> ?p ?o }")


@pytest.mark.parametrize("how", ["empty variable", "empty option", "blank option"])
def test_an_empty_token_means_no_updates_ever(how):
    env = {**os.environ, "KGOAL_UPDATE_TOKEN": ""}
    extra = {"empty variable": (), "empty option": ("--update-token", ""),
             "blank option": ("--update-token", "   ")}[how]
    running = Server(*extra, env=env)
    try:
        assert "read-only" in running.banner
        for headers in ({}, {"Authorization": "Bearer "}, {"Authorization": "Bearer"},
                        {"Authorization": ""}, {"Authorization": "Bearer    "}):
            for update in ("DROP ALL", "INSERT DATA { <https://example.org/x> rdfs:label \"x\" }"):
                status, body = _post(f"{running.url}/update", {"update": update}, headers=headers)
                assert status == 403 and b"read-only" in body
        assert _ask(running.url, "ASK { ?s a kg:Bowl }")
        assert not _ask(running.url, "ASK { <https://example.org/x> ?p ?o }")
    finally:
        running.stop()


def test_without_a_token_the_endpoint_is_read_only():
    running = Server(env={k: v for k, v in os.environ.items() if k != "KGOAL_UPDATE_TOKEN"})
    try:
        status, body = _post(f"{running.url}/update", {"update": "CLEAR ALL"}, token="anything")
        assert status == 403 and b"read-only" in body
        status, body = _post(f"{running.url}/query", {"query": "ASK { ?s a kg:Bowl }"})
        assert json.loads(body)["boolean"] is True
    finally:
        running.stop()


def test_a_malformed_query_is_a_400(endpoint):
    status, body = _post(f"{endpoint}/query", {"query": "SELECT ?x WHERE {"})
    assert status == 400 and b"malformed SPARQL" in body


class _Recorder:
    """A loopback SPARQL service that records every request it gets."""

    def __init__(self):
        hits = self.hits = []

        class Handler(http.server.BaseHTTPRequestHandler):
            def do_GET(self):
                hits.append(self.path)
                body = (b'{"head":{"vars":["x"]},"results":{"bindings":'
                        b'[{"x":{"type":"literal","value":"far"}}]}}')
                self.send_response(200)
                self.send_header("Content-Type", "application/sparql-results+json")
                self.send_header("Content-Length", str(len(body)))
                self.end_headers()
                self.wfile.write(body)

            do_POST = do_GET

            def log_message(self, *args):
                pass

        self.server = http.server.ThreadingHTTPServer(("127.0.0.1", 0), Handler)
        self.url = f"http://127.0.0.1:{self.server.server_address[1]}"
        threading.Thread(target=self.server.serve_forever, daemon=True).start()

    def close(self):
        self.server.shutdown()
        self.server.server_close()


@pytest.fixture()
def recorder():
    running = _Recorder()
    yield running
    running.close()


FEDERATED = [
    "SELECT * WHERE {{ SERVICE <{url}/plain> {{ ?x ?y ?z }} }}",
    "select * where {{ sErViCe silent <{url}/case> {{ ?x ?y ?z }} }}",
    "PREFIX far: <{url}/> SELECT * WHERE {{ SERVICE far:prefixed {{ ?x ?y ?z }} }}",
    "PREFIX far: <{url}/> SELECT * WHERE {{ SERVICEfar:glued{{ ?x ?y ?z }} }}",
    "SELECT * WHERE {{ ?s ?p ?o OPTIONAL {{ SERVICESILENT<{url}/silent-glued>{{ ?x ?y ?z }} }} }}",
    "SELECT * WHERE {{ # SERVICE in a comment hides nothing on the next line\n"
    " SERVICE <{url}/after-comment> {{ ?x ?y ?z }} }}",
    "SELECT * WHERE {{ BIND(CONCAT(STR(?a<?b),'x>') AS ?z) SERVICE <{url}/hidden> {{ ?s ?p ?o }} }} # '",
    "SELECT * WHERE {{ BIND(1<<{url}/x#> AS ?z) SERVICE <{url}/double-angle> {{ ?x ?y ?z }} }} #",
    "SELECT * WHERE {{ \\u0053ERVICE <{url}/escaped> {{ ?x ?y ?z }} }}",
    "BASE <{url}/> SELECT * WHERE {{ SERVICE <relative> {{ ?x ?y ?z }} }}",
    "SELECT * WHERE {{ BIND(<{url}/var> AS ?far) SERVICE ?far {{ ?x ?y ?z }} }}",
]


@pytest.mark.parametrize("query", FEDERATED)
def test_service_is_refused_without_an_allow_list(endpoint, recorder, query):
    status, body = _post(f"{endpoint}/query", {"query": query.format(url=recorder.url)})
    assert status == 400, body
    assert b"SERVICE" in body or b"malformed" in body or b"parentheses" in body
    assert recorder.hits == []


def test_load_is_refused_even_with_the_token(endpoint, recorder, tmp_path):
    secret = tmp_path / "secret.ttl"
    secret.write_text("<https://example.org/secret> <https://example.org/p> 1 .\n")
    for update in (f"LOAD <{secret.as_uri()}>", f"LOAD <{recorder.url}/data.ttl>",
                   f"PREFIX f: <{tmp_path.as_uri()}/> LOADf:secret.ttl",
                   f"CLEAR SILENT GRAPH <https://example.org/g> ; load silent <{secret.as_uri()}> INTO GRAPH <https://example.org/g>"):
        status, body = _post(f"{endpoint}/update", {"update": update}, token=TOKEN)
        assert status == 400 and b"LOAD" in body and b"--allow-load" in body, body
    assert recorder.hits == []
    assert not _ask(endpoint, "ASK { GRAPH ?g { <https://example.org/secret> ?p ?o } }")
    assert not _ask(endpoint, "ASK { <https://example.org/secret> ?p ?o }")


def test_service_reaches_only_what_the_operator_allowed(recorder):
    other = _Recorder()
    running = Server("--allow-service", f"{recorder.url}/sparql")
    try:
        query = "SELECT ?x WHERE {{ SERVICE <{}> {{ ?x ?y ?z }} }}"
        status, body = _post(f"{running.url}/query", {"query": query.format(f"{recorder.url}/sparql")})
        assert status == 200, body
        assert recorder.hits and recorder.hits[0].startswith("/sparql")
        for target in (f"{other.url}/sparql", f"{recorder.url}/admin", f"{recorder.url}/sparql/../admin",
                       f"http://x@{recorder.url[7:]}/sparql"):
            status, body = _post(f"{running.url}/query", {"query": query.format(target)})
            assert status == 400 and b"refused" in body, (target, body)
        assert other.hits == [] and len(recorder.hits) == 1
    finally:
        running.stop()
        other.close()


def test_a_query_past_the_time_limit_is_stopped_and_the_endpoint_goes_on(endpoint):
    started = time.monotonic()
    status, body = _post(f"{endpoint}/query", {"query": HEAVY})
    assert status == 503 and b"time limit of 1 s" in body
    assert time.monotonic() - started < 10
    assert _post(f"{endpoint}/query", {"query": "ASK { ?s ?p ?o }"})[0] == 200


def test_an_update_past_the_time_limit_is_stopped_and_changes_nothing(endpoint):
    before = _post(f"{endpoint}/query", {"query": "SELECT (COUNT(*) AS ?n) WHERE { ?s ?p ?o }"})[1]
    with ThreadPoolExecutor(2) as pool:
        started = time.monotonic()
        update = pool.submit(_post, f"{endpoint}/update", {"update": HEAVY_UPDATE}, TOKEN)
        time.sleep(0.2)
        assert _ask(endpoint, "ASK { ?s a kg:Bowl }")  # queries go on while it runs
        answered_during = time.monotonic() - started
        status, body = update.result()
    assert status == 503 and b"nothing was changed" in body
    assert answered_during < 1.0
    assert _post(f"{endpoint}/query", {"query": "SELECT (COUNT(*) AS ?n) WHERE { ?s ?p ?o }"})[1] == before


def test_queries_in_flight_when_a_slow_update_starts_are_not_held_up_by_it(endpoint):
    """The update's child must not keep the pipes (or sockets) of queries running beside it."""
    stop, statuses = threading.Event(), []

    def client():
        while not stop.is_set():
            statuses.append(_post(f"{endpoint}/query", {"query": "ASK { ?s a kg:Bowl }"})[0])

    with ThreadPoolExecutor(6) as pool:
        clients = [pool.submit(client) for _ in range(6)]
        try:
            for _ in range(2):
                assert _post(f"{endpoint}/update", {"update": HEAVY_UPDATE}, token=TOKEN)[0] == 503
        finally:
            stop.set()
        for running in clients:
            running.result()
    assert statuses and set(statuses) == {200}


def test_slow_queries_run_side_by_side_not_one_behind_another(endpoint):
    started = time.monotonic()
    with ThreadPoolExecutor(5) as pool:
        slow = [pool.submit(_post, f"{endpoint}/query", {"query": HEAVY}) for _ in range(4)]
        time.sleep(0.2)
        quick = pool.submit(_ask, endpoint, "ASK { ?s a kg:Cup }")
        assert quick.result() is True
        quick_done = time.monotonic() - started
        assert [f.result()[0] for f in slow] == [503] * 4
    assert quick_done < 1.5
    assert time.monotonic() - started < 3.5  # four 1 s queries in a queue would take 4 s


def test_a_query_sees_the_store_before_an_update_or_after_it_never_between(endpoint):
    """Each update adds two triples; a count taken at any moment is even."""
    counts, stop = [], threading.Event()
    pair = "SELECT (COUNT(*) AS ?n) WHERE { ?s <https://example.org/pair> ?o }"

    def watch():
        while not stop.is_set():
            status, body = _post(f"{endpoint}/query", {"query": pair})
            counts.append(int(json.loads(body)["results"]["bindings"][0]["n"]["value"]))

    watcher = threading.Thread(target=watch)
    watcher.start()
    try:
        for i in range(8):
            update = (f"INSERT DATA {{ <https://example.org/a{i}> <https://example.org/pair> 1 . "
                      f"<https://example.org/b{i}> <https://example.org/pair> 2 }}")
            assert _post(f"{endpoint}/update", {"update": update}, token=TOKEN)[0] == 204
    finally:
        stop.set()
        watcher.join()
    assert counts and all(n % 2 == 0 for n in counts)
    assert _post(f"{endpoint}/query", {"query": pair})[1].count(b'"16"') == 1


def test_an_idle_or_half_sent_connection_is_cut_off_and_blocks_no_one(server):
    idle = socket.create_connection(("127.0.0.1", server.port))
    trickle = socket.create_connection(("127.0.0.1", server.port))
    half = socket.create_connection(("127.0.0.1", server.port))
    try:
        half.sendall(b"POST /query HTTP/1.1\r\nHost: x\r\nContent-Type: application/sparql-query\r\n"
                     b"Content-Length: 100\r\n\r\nASK {")
        started = time.monotonic()
        for _ in range(3):  # others are served while the three hold their connections
            trickle.sendall(b"G")
            assert _ask(server.url, "ASK { ?s a kg:Bowl }")
        assert time.monotonic() - started < 1.0
        for sock in (idle, trickle, half):
            sock.settimeout(5)
        assert b" 408 " in half.recv(4096)
        for _ in range(10):  # a byte every 0.2 s does not extend the 1 s deadline
            try:
                trickle.sendall(b"E")
            except OSError:
                break
            time.sleep(0.2)
        assert idle.recv(4096) == b""
        assert _closed(trickle)
        assert time.monotonic() - started < 4.0
    finally:
        for sock in (idle, trickle, half):
            sock.close()


def _closed(sock: socket.socket) -> bool:
    """Has the server closed this connection (rather than left it waiting)?"""
    try:
        return sock.recv(4096) == b""
    except ConnectionResetError:
        return True


@pytest.mark.parametrize(("length", "status"), [("abc", 400), ("-5", 400), ("1e3", 400), ("٣", 400),
                                                ("99999999999999", 413), ("", 400), (None, 411)])
def test_a_bad_content_length_is_answered_not_a_dropped_connection(server, length, status):
    header = b"" if length is None else f"Content-Length: {length}\r\n".encode()
    head = b"POST /query HTTP/1.1\r\nHost: x\r\nContent-Type: application/sparql-query\r\n"
    answer = _raw(server.port, head + header + b"\r\nASK {}")
    assert answer.startswith(f"HTTP/1.0 {status} ".encode()), answer
    assert b"Content-Length" in answer.split(b"\r\n\r\n", 1)[1] or status == 413


def test_other_malformed_requests_are_answered(server):
    post = b"POST /query HTTP/1.1\r\nHost: x\r\n"
    cases = {
        post + b"Content-Length: 5\r\nContent-Length: 6\r\n\r\nquery": 400,
        post + b"Transfer-Encoding: chunked\r\n\r\n5\r\nquery\r\n0\r\n\r\n": 411,
        post + b"Content-Type: application/sparql-query\r\nContent-Length: 2\r\n\r\n\xff\xfe": 400,
        b"GET /query?query=%FF HTTP/1.1\r\nHost: x\r\n\r\n": 400,
        b"GET /query?query=ASK{}&query=ASK{} HTTP/1.1\r\nHost: x\r\n\r\n": 400,
        b"GET /query?" + b"a=1&" * 100 + b" HTTP/1.1\r\nHost: x\r\n\r\n": 400,
        b"\x16\x03\x01\x02\x00\x01\x00\x01\xfc\x03\x03\r\n\r\n": 400,
    }
    for request, status in cases.items():
        answer = _raw(server.port, request)
        assert answer.startswith(f"HTTP/1.0 {status} ".encode()) or answer.startswith(
            f"HTTP/1.1 {status} ".encode()), (request[:60], answer[:200])


@pytest.mark.parametrize("text", [
    "SELECT * WHERE " + "{" * 3000 + "}" * 3000,
    "ASK { FILTER(" + "(" * 3000 + "true" + ")" * 3000 + ") }",
    "ASK { FILTER(" + "!" * 20000 + "true) }",
    "ASK { " + " UNION ".join(["{ ?s ?p ?o }"] * 10000) + " }",
    "ASK { ?s " + "/".join(["rdfs:label"] * 30000) + " ?o }",
])
def test_a_query_too_deep_or_too_long_is_refused_before_evaluation(endpoint, text):
    status, body = _post(f"{endpoint}/query", {"query": text})
    assert status == 400 and (b"deep" in body or b"terms" in body), body[:200]
    assert body.count(b"\n") == 1
    update = f"DELETE WHERE {{ ?s ?p ?o }} ; INSERT {{ ?s ?p ?o }} WHERE {{ {text[text.index('{') + 1:]}"
    status, body = _post(f"{endpoint}/update", {"update": update}, token=TOKEN)
    assert status == 400, body[:200]
    assert _ask(endpoint, "ASK { ?s a kg:Bowl }")


def test_a_query_too_large_is_a_413(endpoint):
    text = "ASK { VALUES ?x { " + "1 " * 600_000 + "} }"
    status, body = _post(f"{endpoint}/query", {"query": text},
                         headers={"Content-Type": "application/x-www-form-urlencoded"})
    assert status == 413 and b"bytes" in body


def test_kgoal_query_refuses_a_deep_query_in_one_sentence(tmp_path):
    query = tmp_path / "deep.rq"
    query.write_text("SELECT * WHERE " + "{" * 3000 + "}" * 3000 + "\n")
    code, out, err = run_cli("query", query, KITCHEN_ENV)
    assert code == 2 and out == ""
    assert err.count("\n") == 1 and str(query) in err and "64 deep" in err


def test_binding_beyond_loopback_needs_a_flag_and_warns():
    port = free_port()
    command = [sys.executable, "-m", "kgoal.cli", "serve", "--host", "0.0.0.0", "--port", str(port)]
    refused = subprocess.run(command, capture_output=True, text=True, timeout=60)
    assert refused.returncode == 2 and "--allow-remote" in refused.stderr
    assert refused.stderr.count("\n") == 1
    running = Server("--allow-remote", host="0.0.0.0")
    try:
        assert _ask(running.url, "ASK { ?s a kg:Bowl }")
    finally:
        log = running.stop()
    assert "warning" in log and "plain HTTP" in log and "token" in log


def test_loopback_names_need_no_flag():
    from kgoal.rdf.serve import is_loopback

    assert all(is_loopback(host) for host in ("localhost", "127.0.0.2", "::1"))
    assert not is_loopback("0.0.0.0") and not is_loopback("::") and not is_loopback("192.0.2.1")
