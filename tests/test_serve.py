"""`kgoal serve`: a SPARQL endpoint on loopback, read-only without the token, queries time-limited."""

from __future__ import annotations

import json
import subprocess
import sys
import time
import urllib.error
import urllib.parse
import urllib.request

import pytest
from helpers import KITCHEN_ENV, free_port

TOKEN = "s3cret-for-tests"


def _start(*extra):
    port = free_port()
    command = [sys.executable, "-m", "kgoal.cli", "serve", str(KITCHEN_ENV), "--port", str(port), *extra]
    process = subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    banner = process.stdout.readline()
    assert banner.startswith(f"serving SPARQL at http://127.0.0.1:{port}/query"), process.stderr.read()
    return process, f"http://127.0.0.1:{port}"


@pytest.fixture(scope="module")
def endpoint():
    process, url = _start("--update-token", TOKEN, "--timeout", "1")
    yield url
    process.terminate()
    process.wait(timeout=10)


def _post(url: str, form: dict, token: str | None = None) -> tuple[int, bytes]:
    headers = {"Content-Type": "application/x-www-form-urlencoded"}
    if token:
        headers["Authorization"] = f"Bearer {token}"
    request = urllib.request.Request(url, urllib.parse.urlencode(form).encode(), headers)
    try:
        with urllib.request.urlopen(request, timeout=30) as response:
            return response.status, response.read()
    except urllib.error.HTTPError as error:
        return error.code, error.read()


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


def test_a_query_past_the_time_limit_is_stopped_and_the_endpoint_goes_on(endpoint):
    heavy = "SELECT (COUNT(*) AS ?n) WHERE { ?a ?b ?c . ?d ?e ?f . ?g ?h ?i }"
    started = time.monotonic()
    status, body = _post(f"{endpoint}/query", {"query": heavy})
    assert status == 503 and b"time limit of 1 s" in body
    assert time.monotonic() - started < 10
    assert _post(f"{endpoint}/query", {"query": "ASK { ?s ?p ?o }"})[0] == 200


def test_without_a_token_the_endpoint_is_read_only():
    process, url = _start()
    try:
        status, body = _post(f"{url}/update", {"update": "CLEAR ALL"}, token="anything")
        assert status == 403 and b"read-only" in body
        status, body = _post(f"{url}/query", {"query": "ASK { ?s a kg:Bowl }"})
        assert json.loads(body)["boolean"] is True
    finally:
        process.terminate()
        process.wait(timeout=10)


def test_a_malformed_query_is_a_400(endpoint):
    status, body = _post(f"{endpoint}/query", {"query": "SELECT ?x WHERE {"})
    assert status == 400 and b"malformed SPARQL" in body
