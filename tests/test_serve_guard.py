"""The endpoint's two walls against SERVICE and LOAD, each tested alone: the lexical guard
refuses every form the engine would act on, and a forked child cut off from the network could
not reach the host even if the guard let one through."""

from __future__ import annotations

from pathlib import Path

import pyoxigraph as ox
import pytest
from test_serve import FEDERATED, _Recorder

from kgoal.rdf import sparql_guard
from kgoal.rdf.forked import Ending, can_go_offline, run_forked
from kgoal.rdf.sparql import PREFIXES

ROOT = Path(__file__).resolve().parents[1]
# The forms pyoxigraph acts on when nothing stops it (the others it refuses itself).
LIVE = [q for q in FEDERATED if "\\u0053" not in q and "?far" not in q]


@pytest.fixture()
def recorder():
    running = _Recorder()
    yield running
    running.close()


def _store() -> ox.Store:
    store = ox.Store()
    store.add(ox.Quad(ox.NamedNode("https://example.org/s"), ox.NamedNode("https://example.org/p"),
                      ox.Literal("1")))
    return store


def _run(store: ox.Store, text: str) -> None:
    try:
        list(store.query(text, prefixes=PREFIXES))
    except (SyntaxError, OSError, ValueError, RuntimeError):
        pass


@pytest.mark.parametrize("query", LIVE)
def test_each_federated_form_is_a_real_call_that_the_guard_refuses(recorder, query):
    text = query.format(url=recorder.url)
    _run(_store(), text)
    assert recorder.hits, "this form would not reach the service anyway"
    with pytest.raises(sparql_guard.QueryGuardError):
        sparql_guard.check(text, default_prefixes=PREFIXES)


@pytest.mark.skipif(not can_go_offline(), reason="no unprivileged user and network namespaces here")
@pytest.mark.parametrize("offline", [False, True])
def test_an_offline_child_cannot_reach_a_service_even_unguarded(recorder, offline):
    text = LIVE[0].format(url=recorder.url)
    result = run_forked(lambda: _run(_store(), text), time_limit=10, max_bytes=1 << 16, offline=offline)
    assert result.ending is Ending.DONE
    assert bool(recorder.hits) is not offline


@pytest.mark.parametrize("text", [
    "SELECT ?e WHERE { ?e a/rdfs:subClassOf* kg:LiquidContainer } ORDER BY ?e",
    "SELECT * WHERE { ?s ?p ?o FILTER(?o = <http://a#x> || ?o IN (<http://b#y>, <http://c#z>)) }",
    "SELECT * WHERE { ?s ?p ?o FILTER(?o<?o) FILTER(?o < <http://a#b>) }",
    "SELECT * WHERE { VALUES (?a ?b) { (<http://x#1> <http://y#2>) (UNDEF 'it''s') } }",
    "INSERT DATA { <http://s#a> <http://p#b> (<http://a#x> <http://b#y>) ;"
    " rdfs:label '''LOAD the\nSERVICE''' }",
    "SELECT ?service ?load WHERE { ?service kg:load ?load ; kg:serviceLevel ?x } # SERVICE LOAD",
    "PREFIX ex: <http://example.org/> SELECT (COUNT(DISTINCT ?x) AS ?n)"
    " WHERE { ?x ex:p \"SERVICE <x> {\"@en }",
])
def test_ordinary_queries_pass(text):
    sparql_guard.check(text, default_prefixes=PREFIXES)


SHIPPED = sorted(ROOT.glob("queries/*.rq")) + sorted(ROOT.glob("kgoal/rdf/queries/*.rq"))


@pytest.mark.parametrize("path", SHIPPED)
def test_the_shipped_queries_pass(path):
    sparql_guard.check(path.read_text(encoding="utf-8"), default_prefixes=PREFIXES)


def test_limits_bind_at_their_values():
    limits = sparql_guard.QueryLimits(max_bytes=100, max_depth=3, max_terms=20)
    sparql_guard.check("ASK { { { } } }", limits)
    with pytest.raises(sparql_guard.QueryTooComplex, match="3 deep"):
        sparql_guard.check("ASK { { { { } } } }", limits)
    with pytest.raises(sparql_guard.QueryTooLarge):
        sparql_guard.check("ASK { }" + " " * 100, limits)
    with pytest.raises(sparql_guard.QueryTooComplex, match="20 terms"):
        sparql_guard.check("ASK { FILTER(" + "!" * 20 + "true) }", limits)


def test_the_cli_check_counts_brackets_past_what_it_cannot_read():
    text = "SELECT * WHERE { \\ " + "{" * 100 + "}" * 100 + " }"
    with pytest.raises(sparql_guard.QueryTooComplex) as refused:
        sparql_guard.bounded(text, "q.rq")
    assert str(refused.value).startswith("q.rq: ")


@pytest.mark.parametrize(("iri", "ok"), [
    ("http://127.0.0.1:7878/sparql", True), ("http://127.0.0.1:7878/sparql/x", True),
    ("HTTP://127.0.0.1:7878/sparql", True), ("https://127.0.0.1:7878/sparql", False),
    ("http://127.0.0.1:7879/sparql", False), ("http://127.0.0.1:7878/admin", False),
    ("http://127.0.0.1:7878/sparql/../admin", False), ("http://127.0.0.1:7878/sparql/%2e%2e/admin", False),
    ("http://evil@127.0.0.1:7878/sparql", False), ("http://127.0.0.1:7878@evil/sparql", False),
])
def test_under_an_allowed_prefix(iri, ok):
    assert sparql_guard.under(iri, "http://127.0.0.1:7878/sparql") is ok
