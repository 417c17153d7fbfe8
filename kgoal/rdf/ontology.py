"""Loading the ontology: the bundled `ontology/*.ttl` plus any modules a user adds.

Cached per set of files and their modification times, so a process reads the ontology once
and an edited module is read again.
"""

from __future__ import annotations

from collections.abc import Iterable
from functools import cache
from pathlib import Path

from kgoal.model.knowledge import Knowledge
from kgoal.model.resources import ontology_files
from kgoal.rdf.turtle import parse_turtle, rdf_format


def load_knowledge(extra: Iterable[str | Path] = ()) -> Knowledge:
    """The ontology plus optional user modules (Turtle), cached per set of files and their
    modification times (an edited module is read again)."""
    paths = tuple(Path(p).resolve() for p in extra)
    return _load(paths, tuple(_stamp(p) for p in paths))


def _stamp(path: Path) -> tuple[int, int] | None:
    try:
        status = path.stat()
    except OSError:
        return None  # read_graph reports the missing file
    return status.st_mtime_ns, status.st_size


@cache
def _load(extra: tuple[Path, ...], stamps: tuple) -> Knowledge:
    files = (*ontology_files(), *extra)
    return Knowledge.from_triples((t for f in files for t in parse_turtle(f, format=rdf_format(f))),
                                  sources=tuple(files))
