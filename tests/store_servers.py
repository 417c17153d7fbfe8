"""Real SPARQL stores on loopback for the store tests, each started once for the session by the
`server` fixture (every test writes graphs of its own names): Oxigraph server and Virtuoso Open
Source, so that the same tests show "any SPARQL 1.1 Protocol + Graph Store server" rather
than assume it. The fixture yields the URL a user would give `--store` (Virtuoso's is its
`/sparql` endpoint)."""

from __future__ import annotations

import shutil
import subprocess
import sys
import time
from pathlib import Path

import pytest
from helpers import free_port

from kgoal.rdf.store import RemoteStore, StoreError

VIRTUOSO_INI = """[Database]
DatabaseFile = {folder}/virtuoso.db
ErrorLogFile = {folder}/virtuoso.log
LockFile = {folder}/virtuoso.lck
TransactionFile = {folder}/virtuoso.trx
xa_persistent_file = {folder}/virtuoso.pxa
[TempDatabase]
DatabaseFile = {folder}/virtuoso-temp.db
TransactionFile = {folder}/virtuoso-temp.trx
[Parameters]
ServerPort = 127.0.0.1:{sql_port}
DisableUnixSocket = 1
NumberOfBuffers = 10000
MaxDirtyBuffers = 6000
DirsAllowed = .
[HTTPServer]
ServerPort = 127.0.0.1:{http_port}
ServerRoot = {folder}
ServerThreads = 8
[SPARQL]
ResultSetMaxRows = 1000000
MaxQueryExecutionTime = 120
DefaultQuery = ASK {{}}
"""
# Anonymous SPARQL users may update and use the Graph Store endpoint (loopback only).
VIRTUOSO_GRANTS = "GRANT SPARQL_UPDATE TO \"SPARQL\"; DB.DBA.RDF_DEFAULT_USER_PERMS_SET ('nobody', 7);"


def _wait_for(url: str, process: subprocess.Popen, name: str, seconds: float = 60) -> None:
    deadline = time.monotonic() + seconds
    while time.monotonic() < deadline:
        if process.poll() is not None:
            pytest.fail(f"{name} exited with code {process.returncode} before it answered")
        try:
            RemoteStore(url, timeout=1).graphs()
            return
        except StoreError:
            time.sleep(0.2)
    process.kill()
    pytest.fail(f"{name} did not answer within {seconds:g} s")


def _oxigraph(folder: Path):
    binary = shutil.which("oxigraph") or str(Path(sys.executable).parent / "oxigraph")
    if not Path(binary).exists():
        pytest.fail("the oxigraph server is not installed (pip install oxigraph)")
    port = free_port()
    process = subprocess.Popen([binary, "serve", "--location", str(folder), "--bind", f"127.0.0.1:{port}"],
                               stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    url = f"http://127.0.0.1:{port}"
    _wait_for(url, process, "the oxigraph server")
    return process, url


def _virtuoso(folder: Path):
    binary, isql = shutil.which("virtuoso-t"), shutil.which("isql-vt")
    if binary is None or isql is None:
        pytest.skip("Virtuoso is not installed (Debian's virtuoso-opensource, which .ci/run installs)")
    sql_port, http_port = free_port(), free_port()
    ini = folder / "virtuoso.ini"
    ini.write_text(VIRTUOSO_INI.format(folder=folder, sql_port=sql_port, http_port=http_port))
    process = subprocess.Popen([binary, "+foreground", "+configfile", str(ini)], cwd=folder,
                               stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    url = f"http://127.0.0.1:{http_port}/sparql"
    _wait_for(url, process, "Virtuoso")
    granted = subprocess.run([isql, f"127.0.0.1:{sql_port}", "dba", "dba", f"exec={VIRTUOSO_GRANTS}"],
                             capture_output=True, text=True, timeout=60)
    if granted.returncode != 0:
        process.kill()
        pytest.fail(f"Virtuoso refused the grants: {granted.stdout}{granted.stderr}")
    return process, url


SERVERS = {"oxigraph": _oxigraph, "virtuoso": _virtuoso}


def _serve(name: str, tmp_path_factory):
    process, url = SERVERS[name](tmp_path_factory.mktemp(name))
    yield url
    process.terminate()
    try:
        process.wait(timeout=20)
    except subprocess.TimeoutExpired:
        process.kill()
        process.wait(timeout=10)


@pytest.fixture(scope="session")
def oxigraph_server(tmp_path_factory):
    yield from _serve("oxigraph", tmp_path_factory)


@pytest.fixture(scope="session")
def virtuoso_server(tmp_path_factory):
    yield from _serve("virtuoso", tmp_path_factory)


@pytest.fixture(scope="session", params=sorted(SERVERS))
def server(request):
    """Each real SPARQL store in turn, on a free loopback port, its data in a temporary folder."""
    return request.getfixturevalue(f"{request.param}_server")


def parsed(turtle: bytes) -> list:
    """The triples of a store's answer: stores write the same graph differently (Virtuoso uses
    prefixed names and its own prefixes), so tests compare triples, not text."""
    import pyoxigraph as ox

    return [(q.subject.value, q.predicate.value, q.object.value)
            for q in ox.parse(turtle, format=ox.RdfFormat.TURTLE)]


def subjects(turtle: bytes) -> set[str]:
    return {s for s, _, _ in parsed(turtle)}


def values_of(turtle: bytes, predicate_end: str) -> set[str]:
    return {o for _, p, o in parsed(turtle) if p.endswith(predicate_end)}
