"""Sending a sweep's episodes to workers: in this process, a local Dask cluster or a remote one.

Episodes go in batches, so that checks taking a millisecond are not drowned in scheduling, and
the context (the environment, goal and ontology bytes) is scattered to the workers once. Dask
moves the tasks of a worker that dies to the others; a batch that still fails is sent again,
and only after that are its items reported as errors: every item is reported exactly once.
"""

from __future__ import annotations

import logging
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass

from kgoal.model.errors import KGoalError
from kgoal.sweep.episode import Mode, SweepContext, evaluate_batch
from kgoal.sweep.results import EpisodeResult, EpisodeStatus

RESENDS = 2  # a batch whose worker died this often more is reported, not sent again
BATCH_SECONDS = 2.0  # aim for batches of about this much work


class ClusterError(KGoalError):
    """The Dask scheduler cannot be reached or the local cluster does not start."""


@dataclass(frozen=True)
class Workers:
    """Where episodes run: `count` local worker processes (0: this process), or a scheduler."""

    count: int = 2
    scheduler: str | None = None

    def describe(self) -> str:
        if self.scheduler:
            return f"the Dask cluster at {self.scheduler}"
        return "this process" if self.count == 0 else f"a local Dask cluster of {self.count} workers"


def batch_size(mode: Mode, items: int, workers: int) -> int:
    """Items per batch: about BATCH_SECONDS of work, and at least a few batches per worker so
    that the load evens out."""
    by_time = max(1, int(BATCH_SECONDS / mode.typical_seconds))
    by_spread = max(1, -(-items // max(1, 4 * workers)))
    return min(by_time, by_spread)


def batches(items: Sequence, size: int) -> list[list]:
    return [list(items[i:i + size]) for i in range(0, len(items), size)]


def fan_out(context: SweepContext, items: Sequence, workers: Workers, size: int | None,
            on_results: Callable[[list[dict]], None]) -> None:
    """Evaluate every item, handing each finished batch's results to `on_results`."""
    if not items:
        return
    size = size or batch_size(context.mode, len(items), max(1, workers.count))
    chunks = batches(items, size)
    if workers.count == 0 and workers.scheduler is None:
        for chunk in chunks:
            on_results(evaluate_batch(context, chunk))
        return
    with _client(workers) as client:
        for results in _distributed(client, context, chunks):
            on_results(results)


def _client(workers: Workers):
    from distributed import Client, LocalCluster

    logging.getLogger("distributed").setLevel(logging.ERROR)
    try:
        if workers.scheduler:
            return Client(workers.scheduler, timeout="15s")
        cluster = LocalCluster(n_workers=workers.count, threads_per_worker=1, processes=True,
                               dashboard_address=":0", silence_logs=logging.ERROR)  # any free port
        return _OwningClient(Client(cluster), cluster)
    except (OSError, RuntimeError, TimeoutError) as exc:
        where = workers.scheduler or "a local cluster"
        raise ClusterError(f"cannot connect to {where}: {exc}") from None


class _OwningClient:
    """A client that closes the local cluster it was made for."""

    def __init__(self, client, cluster):
        self.client, self.cluster = client, cluster

    def __enter__(self):
        return self.client

    def __exit__(self, *exc):
        self.client.close()
        self.cluster.close()


def _distributed(client, context: SweepContext, chunks: list[list]) -> Iterator[list[dict]]:
    from distributed import as_completed

    shared = client.scatter(context, broadcast=True)
    tries: dict[str, int] = {}
    chunk_of: dict[str, list] = {}

    def send(chunk: list, attempt: int):
        future = client.submit(evaluate_batch, shared, chunk, pure=False)
        tries[future.key], chunk_of[future.key] = attempt, chunk
        return future

    pending = as_completed([send(chunk, 0) for chunk in chunks])
    for future in pending:
        chunk, attempt = chunk_of.pop(future.key), tries.pop(future.key)
        if future.status == "finished":
            yield future.result()
        elif attempt < RESENDS:
            pending.add(send(chunk, attempt + 1))
        else:
            reason = f"lost: its worker failed {attempt + 1} times ({future.exception()!r})"
            yield [EpisodeResult(EpisodeStatus.ERROR, key=item if isinstance(item, int) else item[0],
                                 reason=reason).to_json() for item in chunk]
