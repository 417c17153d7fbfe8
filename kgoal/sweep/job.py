"""A whole sweep: what to evaluate, what is already done, the fan-out, the results and the report.

Two kinds of sweep share everything but their items: N variants of one environment (items are
variant indices), or many recorded states (items are (name, Turtle) pairs from files or from a
store's named graphs).
"""

from __future__ import annotations

import glob
import json
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

from kgoal.model.errors import InputFileError, KGoalError
from kgoal.model.files import read_bytes, write_text_atomically
from kgoal.sweep.episode import Mode, SweepContext, load_context
from kgoal.sweep.fanout import Workers, fan_out
from kgoal.sweep.results import ResultsFile, Summary, summarise
from kgoal.sweep.spec import SweepSpecError
from kgoal.sweep.variants import VariantError, draw_variant

SETTINGS_FILE = "sweep.json"


@dataclass
class SweepJob:
    context: SweepContext
    items: list  # variant indices, or (name, Turtle bytes) states
    output: Path
    workers: Workers = field(default_factory=Workers)
    batch: int | None = None

    def run(self, progress: Callable[[int, int, dict], None] | None = None
            ) -> tuple[list[dict], Summary, int]:
        """Evaluate what is not done yet; (all results in item order, summary, how many were
        already done)."""
        self.output.mkdir(parents=True, exist_ok=True)
        self._check_settings()
        results = ResultsFile(self.output)
        done = results.finished()
        keys = [_key(item) for item in self.items]
        todo = [item for item, key in zip(self.items, keys, strict=True) if key not in done]
        already = len(self.items) - len(todo)
        finished = dict(done)

        def receive(batch: list[dict]) -> None:
            fresh = [r for r in batch if r["variant"] not in finished]
            results.append(fresh)
            for result in fresh:
                finished[result["variant"]] = result
                if progress:
                    progress(len(finished), len(self.items), result)

        fan_out(self.context, todo, self.workers, self.batch, receive)
        ordered = [finished[key] for key in keys if key in finished]
        return ordered, summarise(ordered), already

    def _check_settings(self) -> None:
        """A folder holds one sweep: resuming with other settings would mix two sweeps."""
        settings = {"context": self.context.digest, "items": len(self.items)}
        path = self.output / SETTINGS_FILE
        if path.exists():
            try:
                before = json.loads(path.read_text(encoding="utf-8"))
            except ValueError:
                before = None
            if before and before.get("context") != settings["context"]:
                raise InputFileError("holds a sweep with other inputs or settings; choose another "
                                     "folder or remove it", file=self.output)
        write_text_atomically(path, json.dumps(settings))


def _key(item) -> int | str:
    return item if isinstance(item, int) else item[0]


def variant_job(env_file: str, goal_file: str, output: str, *, variants: int, seed: int, mode: Mode,
                spec_file: str | None = None, ontology=(), **options) -> SweepJob:
    if variants < 1:
        raise KGoalError(f"--variants must be 1 or more, not {variants}")
    context = SweepContext(goal=_named(goal_file), environment=_named(env_file),
                           ontology=tuple(_named(f) for f in ontology),
                           spec=_named(spec_file) if spec_file else None, seed=seed, mode=mode,
                           **_context_options(options))
    loaded = load_context(context)  # bad input stops the sweep here, with the user's file named
    # a spec asking for more room than the supports have fails every variant: say so once
    try:
        draw_variant(loaded.base, loaded.knowledge, loaded.spec, seed, 0)
    except VariantError as exc:
        raise SweepSpecError(f"cannot be drawn: {exc.detail}", file=loaded.spec.source) from None
    return SweepJob(context, list(range(variants)), Path(output), **_job_options(options))


def states_job(goal_file: str, output: str, *, mode: Mode, pattern: str | None = None,
               store: str | None = None, prefix: str = "", ontology=(), **options) -> SweepJob:
    if mode is Mode.RUN:
        raise KGoalError("recorded states are checked or planned (--mode check or plan), not run")
    states = _files(pattern) if pattern else _graphs(store, prefix)
    context = SweepContext(goal=_named(goal_file), environment=None,
                           ontology=tuple(_named(f) for f in ontology), mode=mode,
                           **_context_options(options))
    load_context(context)
    return SweepJob(context, states, Path(output), **_job_options(options))


def _named(path: str) -> tuple[str, bytes]:
    return str(path), read_bytes(path)


def _context_options(options: dict) -> dict:
    return {k: options[k] for k in ("metric", "particles", "max_replans", "goal_iri", "environment_iri")
            if k in options and options[k] is not None}


def _job_options(options: dict) -> dict:
    return {k: options[k] for k in ("workers", "batch") if k in options}


def _files(pattern: str) -> list[tuple[str, bytes]]:
    paths = sorted(glob.glob(pattern, recursive=True))
    if not paths:
        raise InputFileError("matches no file", file=pattern)
    return [_named(p) for p in paths]


def _graphs(store: str, prefix: str) -> list[tuple[str, bytes]]:
    from kgoal.rdf.store import open_store

    opened = open_store(store)
    names = sorted(g for g in opened.graphs() if g.startswith(prefix))
    if not names:
        raise InputFileError(f"has no named graph{f' starting with {prefix}' if prefix else ''}", file=store)
    return [(name, opened.get(name)) for name in names]
