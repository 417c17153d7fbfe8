"""One HTTP request and its whole answer within a total deadline, however slowly a server talks.

A socket timeout bounds each read, not the exchange: a server that trickles a byte every two
seconds would keep a per-read timeout of three seconds waiting for ever. Here connecting,
sending and the status line and headers are cut by a watchdog at the deadline, and each read
of the body waits only for what is left of it. Without a deadline from the user, the allowance
grows with the bytes sent and received (`BASE_SECONDS` plus one second per `BYTES_PER_SECOND`),
so a large graph is not cut off while a silent server is still named after a short wait.
A body given as a file's path is streamed from the file with its length announced, never read
into memory whole.
"""

from __future__ import annotations

import http.client
import os
import socket
import threading
import time
import urllib.parse
from dataclasses import dataclass
from pathlib import Path

BASE_SECONDS = 10.0
# the slowest a default deadline allows a store to take in or give out data: what it takes in it
# also parses and indexes (Virtuoso's Graph Store PUT took in 0.2-0.4 MB/s on a busy 2-core machine)
BYTES_PER_SECOND = 100_000
CHUNK = 1 << 16


class ExchangeTimeout(TimeoutError):
    """The deadline passed before the answer was complete."""


class UnreadableBody(Exception):
    """The file to send could not be opened (nothing was sent)."""


@dataclass(frozen=True)
class Answer:
    status: int
    body: bytes


@dataclass
class Deadline:
    """A fixed deadline (`seconds` given), or one that grows with the bytes moved."""

    seconds: float | None
    started: float

    def allowance(self, moved: int) -> float:
        if self.seconds is not None:
            return self.seconds
        return BASE_SECONDS + moved / BYTES_PER_SECOND

    def remaining(self, moved: int) -> float:
        return self.started + self.allowance(moved) - time.monotonic()


def exchange(url: str, method: str = "GET", body: bytes | Path | None = None,
             headers: dict[str, str] | None = None, seconds: float | None = None,
             weight: int = 0) -> Answer:
    """The status and the whole body of one request. `body`: bytes, or a file's path to stream.
    `weight`: bytes of work the request stands for beyond its body (removing part of a large
    graph), which the default deadline allows for as if they were sent. Raises
    `ExchangeTimeout` when the deadline passes and `OSError`/`http.client.HTTPException` when
    the connection fails or the file cannot be read."""
    headers = dict(headers or {})
    if not isinstance(body, Path):
        return _exchange(url, method, body, len(body or b""), headers, seconds, weight)
    try:
        stream = open(body, "rb")
    except OSError as exc:
        raise UnreadableBody(f"{body} cannot be read ({exc.strerror})") from None
    with stream:
        size = os.fstat(stream.fileno()).st_size
        headers["Content-Length"] = str(size)
        return _exchange(url, method, stream, size, headers, seconds, weight)


def _exchange(url: str, method: str, body, size: int, headers: dict[str, str],
              seconds: float | None, weight: int) -> Answer:
    deadline = Deadline(seconds, time.monotonic())
    sent = size + weight
    parts = urllib.parse.urlsplit(url)
    kind = http.client.HTTPSConnection if parts.scheme == "https" else http.client.HTTPConnection
    connection = kind(parts.hostname, parts.port, timeout=max(deadline.remaining(sent), 0.001),
                      blocksize=CHUNK)
    target = parts.path or "/"
    if parts.query:
        target += "?" + parts.query
    cut = threading.Event()
    watchdog = threading.Timer(max(deadline.remaining(sent), 0), _cut, (connection, cut))
    watchdog.daemon = True
    watchdog.start()
    try:
        connection.connect()
        raw = connection.sock
        connection.request(method, target, body=body, headers=headers)
        response = connection.getresponse()
        watchdog.cancel()
        chunks, received = [], 0
        while True:
            left = deadline.remaining(sent + received)
            if left <= 0:
                raise ExchangeTimeout()
            raw.settimeout(left)
            chunk = response.read1(CHUNK)
            if not chunk:
                break
            chunks.append(chunk)
            received += len(chunk)
        return Answer(response.status, b"".join(chunks))
    except (OSError, http.client.HTTPException):
        if cut.is_set() or deadline.remaining(sent) <= 0:
            raise ExchangeTimeout() from None
        raise
    finally:
        watchdog.cancel()
        connection.close()


def _cut(connection: http.client.HTTPConnection, cut: threading.Event) -> None:
    """Unblock whatever the exchange waits on: the deadline has passed."""
    cut.set()
    sock = connection.sock
    if sock is not None:
        try:
            sock.shutdown(socket.SHUT_RDWR)
        except OSError:
            pass
