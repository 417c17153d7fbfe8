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
def _text(name: str) -> str:
    path = _FOLDER / f"{name}.rq"
    if not path.is_file():
        raise KGoalError(f"no stored query named {name!r}; known: {', '.join(query_names())}")
    return path.read_text(encoding="utf-8")


@cache
def _prepared(name: str):
    from rdflib.plugins.sparql import prepareQuery

    return prepareQuery(_text(name))


def run_query(graph: Graph, name: str, **bindings) -> list[dict]:
    """Rows of the named query over `graph`, each a {variable: term or None} dict."""
    result = graph.query(_prepared(name), initBindings=bindings)
    names = [str(v) for v in result.vars]
    return [dict(zip(names, row, strict=True)) for row in result]


def run_fast(graph: Graph, name: str, **bindings) -> list[dict]:
    """`run_query`'s rows computed by pyoxigraph over a copy of the graph: the same query text
    and answers, without rdflib's SPARQL parser, whose import and parsing take most of a cold
    `kgoal plan` (the planner's skill queries run once per process). The graph must not change
    after its first query (the copy is kept per graph)."""
    import pyoxigraph as ox

    from kgoal.rdf.turtle import _term

    store = _store(graph)
    substitutions = {ox.Variable(k): _ox_term(v) for k, v in bindings.items()}
    solutions = store.query(_text(name), substitutions=substitutions or None)
    names = [v.value for v in solutions.variables]
    return [{n: (None if (t := row[n]) is None else _term(t)) for n in names} for row in solutions]


_STORES: dict[int, tuple[Graph, object]] = {}


def _store(graph: Graph):
    import pyoxigraph as ox

    found = _STORES.get(id(graph))
    if found is None or found[0] is not graph:
        store = ox.Store()
        store.bulk_extend(ox.Quad(_ox_term(s), _ox_term(p), _ox_term(o)) for s, p, o in graph)
        found = _STORES[id(graph)] = (graph, store)
    return found[1]


def _ox_term(term):
    import pyoxigraph as ox
    from rdflib import BNode, Literal, URIRef

    if isinstance(term, URIRef):
        return ox.NamedNode(str(term))
    if isinstance(term, BNode):
        return ox.BlankNode(str(term))
    if isinstance(term, Literal):
        if term.language:
            return ox.Literal(str(term), language=term.language)
        if term.datatype is not None:
            return ox.Literal(str(term), datatype=ox.NamedNode(str(term.datatype)))
        return ox.Literal(str(term))
    raise TypeError(f"unsupported RDF term {term!r}")
