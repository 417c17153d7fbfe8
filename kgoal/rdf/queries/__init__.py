"""The SPARQL queries kgoal runs itself (skills, their parameters and effects), by name, stored as
`.rq` files beside this module. The queries shipped for users (`kgoal query --list`) are in
`queries/` at the top of the repository instead, so an example can change without touching
what the planner relies on.

Inputs are bound with `initBindings`, never pasted into the query text, so a user string can
never change what a query means.
"""

from __future__ import annotations

from functools import cache
from pathlib import Path

from rdflib import Graph

from kgoal.model.errors import KGoalError

_FOLDER = Path(__file__).resolve().parent


def query_names() -> list[str]:
    return sorted(p.stem for p in _FOLDER.glob("*.rq"))


@cache
def _prepared(name: str):
    from rdflib.plugins.sparql import prepareQuery

    path = _FOLDER / f"{name}.rq"
    if not path.is_file():
        raise KGoalError(f"no stored query named {name!r}; known: {', '.join(query_names())}")
    return prepareQuery(path.read_text(encoding="utf-8"))


def run_query(graph: Graph, name: str, **bindings) -> list[dict]:
    """Rows of the named query over `graph`, each a {variable: term or None} dict."""
    result = graph.query(_prepared(name), initBindings=bindings)
    names = [str(v) for v in result.vars]
    return [dict(zip(names, row, strict=True)) for row in result]
