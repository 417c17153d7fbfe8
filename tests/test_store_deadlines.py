"""Every wait on a remote store is a total deadline: a server that trickles its answer a byte at
a time is cut off when the deadline passes, not kept waiting one read timeout per byte."""

from __future__ import annotations

import socket
import threading
import time

import pytest
from helpers import GOALS, run_cli

from kgoal.rdf import http_exchange
from kgoal.rdf.store import RemoteStore, StoreError

HOMES = "https://example.org/homes/"
HEADERS = b"HTTP/1.1 200 OK\r\nContent-Type: text/turtle\r\nContent-Length: 100000\r\n\r\n"


class Trickler:
    """A loopback server that answers every request one byte per `every` seconds, the status
    line included (`phase="headers"`) or after prompt headers (`phase="body"`); it stops by
    itself after `limit` bytes."""

    def __init__(self, phase: str, every: float = 0.4, limit: int = 40):
        self.phase, self.every, self.limit = phase, every, limit
        self.listener = socket.socket()
        self.listener.bind(("127.0.0.1", 0))
        self.listener.listen()
        self.url = f"http://127.0.0.1:{self.listener.getsockname()[1]}"
        self.thread = threading.Thread(target=self._serve, daemon=True)
        self.thread.start()

    def _serve(self) -> None:
        try:
            connection, _ = self.listener.accept()
        except OSError:
            return
        with connection:
            connection.recv(65536)
            slow = HEADERS if self.phase == "headers" else b"@" * self.limit
            if self.phase == "body":
                connection.sendall(HEADERS)
            for byte in slow[: self.limit]:
                try:
                    connection.sendall(bytes([byte]))
                except OSError:
                    return
                time.sleep(self.every)

    def close(self) -> None:
        self.listener.close()


@pytest.fixture(params=["headers", "body"])
def trickler(request):
    server = Trickler(request.param)
    yield server
    server.close()


def test_a_trickling_store_is_cut_off_at_the_deadline(trickler):
    started = time.monotonic()
    with pytest.raises(StoreError, match=r"did not answer within 1 s"):
        RemoteStore(trickler.url, timeout=1).get(HOMES + "x")
    assert time.monotonic() - started < 1.8


def test_store_get_takes_a_total_timeout_on_the_command_line(trickler):
    started = time.monotonic()
    code, _, err = run_cli("store", "get", trickler.url, HOMES + "x", "--timeout", "1")
    assert code == 2 and f"the SPARQL store at {trickler.url} did not answer within 1 s" in err
    assert time.monotonic() - started < 1.8


@pytest.mark.parametrize("command", [
    ("check", "--store", "{url}", HOMES + "x", GOALS / "interval.ttl"),
    ("plan", "--store", "{url}", HOMES + "x", GOALS / "interval.ttl"),
    ("query", "--store", "{url}", "trace_distance"),
])
def test_check_plan_and_query_take_the_timeout_too(command):
    server = Trickler("headers")
    try:
        started = time.monotonic()
        argv = [str(a).format(url=server.url) for a in command]
        code, _, err = run_cli(*argv, "--timeout", "1")
        assert code == 2 and "did not answer within 1 s" in err, err
        assert time.monotonic() - started < 3
    finally:
        server.close()


def test_the_default_deadline_grows_with_the_size_moved():
    deadline = http_exchange.Deadline(None, started=0.0)
    assert deadline.allowance(0) == http_exchange.BASE_SECONDS
    moved = 50_000_000
    assert deadline.allowance(moved) == http_exchange.BASE_SECONDS + moved / http_exchange.BYTES_PER_SECOND
    assert http_exchange.Deadline(3.0, started=0.0).allowance(50_000_000) == 3.0


@pytest.mark.parametrize("text", ["0", "-2", "nan", "inf", "soon"])
def test_a_timeout_that_is_not_a_positive_number_is_a_usage_error(text):
    code, _, err = run_cli("store", "get", "http://127.0.0.1:9", HOMES + "x", "--timeout", text)
    assert code == 2 and "--timeout wants" in err and repr(text) in err
