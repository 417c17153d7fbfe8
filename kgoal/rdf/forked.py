"""Run one piece of work in a forked copy of this process that can be killed.

Why a fork: pyoxigraph evaluates a query or an update in native code that no Python thread can
interrupt, so a time limit needs a process to kill. A fork starts in about 2 ms, shares the
parent's store copy-on-write, and sees it exactly as it was at the fork, so work running while the
parent swaps in a new store reads one consistent state. The child's memory is capped, its
stderr goes nowhere (a native abort must not reach the server's log) and, where the kernel lets
an unprivileged process make a user and network namespace, it is cut off from the network, so
even a query that slipped past the SERVICE guard could not reach another host.
"""

from __future__ import annotations

import ctypes
import enum
import os
import pickle
import resource
import select
import signal
import time
from collections.abc import Callable
from dataclasses import dataclass

CLONE_NEWUSER = 0x10000000
CLONE_NEWNET = 0x40000000
_PAGE = os.sysconf("SC_PAGE_SIZE")
LONG_RUNNING = 0.5  # seconds after which a child counts as heavy work
NICER = 10  # how much lower its CPU priority then goes
_LIBC = ctypes.CDLL(None, use_errno=True)


class Ending(enum.Enum):
    DONE = "done"
    TIMED_OUT = "timed out"
    TOO_LARGE = "too large"
    CRASHED = "crashed"  # killed by a signal (stack overflow, out of memory) or failed in Python


@dataclass(frozen=True)
class Forked:
    """How the child ended and, when DONE, what its work returned."""

    ending: Ending
    value: object = None


def run_forked(work: Callable[[], object], *, time_limit: float, max_bytes: int,
               memory: int | None = None, offline: bool = False) -> Forked:
    """`work()` in a child, killed after `time_limit` seconds or once its pickled answer passes
    `max_bytes`; `memory` caps what the child may allocate beyond what it inherits."""
    read_end, write_end = os.pipe()
    pid = os.fork()
    if pid == 0:  # the child: never returns into the caller's code
        code = 1
        try:
            _keep_only(write_end)
            _confine(memory, offline)
            _write_all(write_end, pickle.dumps(work(), protocol=pickle.HIGHEST_PROTOCOL))
            code = 0
        finally:
            os._exit(code)
    os.close(write_end)
    ending, chunks = _collect(read_end, pid, time.monotonic() + time_limit, max_bytes)
    if ending is not None:
        os.kill(pid, signal.SIGKILL)
    _, status = os.waitpid(pid, 0)
    if ending is not None:
        return Forked(ending)
    if not (os.WIFEXITED(status) and os.WEXITSTATUS(status) == 0 and chunks):
        return Forked(Ending.CRASHED)
    return Forked(Ending.DONE, pickle.loads(b"".join(chunks)))


def _collect(read_end: int, pid: int, deadline: float, max_bytes: int) -> tuple[Ending | None, list[bytes]]:
    chunks, size = [], 0
    poller = select.poll()
    poller.register(read_end, select.POLLIN)
    patient = time.monotonic() + LONG_RUNNING
    try:
        while True:
            now = time.monotonic()
            if now >= deadline:
                return Ending.TIMED_OUT, chunks
            wake = min(deadline, patient) if patient else deadline
            if not poller.poll(max(0.0, wake - now) * 1000):
                if patient and time.monotonic() >= patient:
                    _yield_to_short_work(pid)
                    patient = None
                continue
            chunk = os.read(read_end, 1 << 20)
            if not chunk:
                return None, chunks
            size += len(chunk)
            if size > max_bytes:
                return Ending.TOO_LARGE, chunks
            chunks.append(chunk)
    finally:
        os.close(read_end)


def _yield_to_short_work(pid: int) -> None:
    """A child still running after LONG_RUNNING seconds gets a lower CPU priority, so that on a
    small machine one heavy query or update does not slow every short one beside it."""
    try:
        os.setpriority(os.PRIO_PROCESS, pid, os.getpriority(os.PRIO_PROCESS, 0) + NICER)
    except OSError:
        pass  # it has just ended


def _write_all(fd: int, payload: bytes) -> None:
    view = memoryview(payload)
    while view:
        view = view[os.write(fd, view):]
    os.close(fd)


def _keep_only(fd: int) -> None:
    """Close every inherited descriptor but stdio and `fd`: a sibling's pipe or a client's socket
    held open here would keep that sibling's reader (or that client) waiting until this child ends."""
    os.closerange(3, fd)
    os.closerange(fd + 1, os.sysconf("SC_OPEN_MAX"))


def _confine(memory: int | None, offline: bool) -> None:
    quiet = os.open(os.devnull, os.O_WRONLY)
    os.dup2(quiet, 2)
    if memory is not None:
        with open("/proc/self/statm") as statm:
            inherited = int(statm.read().split()[0]) * _PAGE
        try:
            resource.setrlimit(resource.RLIMIT_AS, (inherited + memory, inherited + memory))
        except (ValueError, OSError):
            pass  # a lower hard limit already binds
    if offline:
        _LIBC.unshare(CLONE_NEWUSER | CLONE_NEWNET)


def can_go_offline() -> bool:
    """Can a forked child cut itself off from the network here (unprivileged user namespaces)?"""
    def probe() -> bool:
        return _LIBC.unshare(CLONE_NEWUSER | CLONE_NEWNET) == 0

    result = run_forked(probe, time_limit=5.0, max_bytes=64)
    return result.ending is Ending.DONE and bool(result.value)
