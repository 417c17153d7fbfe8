"""Bounds relative to another property of the same entity (issue 18 spec item 8): membership
against exact arithmetic, pyshacl running the generated SPARQL (and SHACL core for a share of
1) with the same verdicts, the round trip, the explanation, and refused files."""

from __future__ import annotations

import json
from decimal import Decimal

import pytest
from helpers import KITCHEN_ENV, run_cli
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from rdflib import URIRef
from rdflib.compare import isomorphic

from kgoal.check.engines import NativeEngine, PyShaclEngine
from kgoal.check.verdict import check
from kgoal.model.environment import build_environment, entity
from kgoal.model.errors import VariationError
from kgoal.model.terms import KG
from kgoal.rdf.goals import goal_from_graph, goal_to_graph
from kgoal.variations.algebra import InstanceVariation
from kgoal.variations.concepts import ConceptVariation
from kgoal.variations.instances import CollectionTypeA, EnvironmentVariation
from kgoal.variations.shares import Comparator, RelativeBound

EX = "https://example.org/s#"
ENV = "https://example.org/s-env#"
KITCHEN = "https://w3id.org/kgoal/examples/kitchen#"


def goal_of(*bounds: RelativeBound) -> EnvironmentVariation:
    cup = InstanceVariation(URIRef(EX + "Filled"), ConceptVariation(KG.Cup), bounds=bounds)
    return EnvironmentVariation(URIRef(EX + "Goal"), CollectionTypeA([cup]))


def level(share: str, comparator: Comparator = Comparator.AT_LEAST) -> RelativeBound:
    return RelativeBound(KG.contentLevel, KG.contentVolume, Decimal(share), comparator)


def test_explained_with_the_product_and_a_signed_distance(knowledge):
    env = build_environment(ENV + "E", [entity(ENV + "C1", KG.Cup, contentLevel="0.05",
                                               contentVolume="0.3")], knowledge)
    doc = goal_from_graph(goal_to_graph(goal_of(level("0.3"))), knowledge)
    result = check(env, doc, knowledge)
    assert not result.satisfied
    [reason] = [r for r in result.instance_comparison(0, URIRef(ENV + "C1")).reasons
                if r.kind == "Share"]
    assert reason.message == "C1 contentLevel 0.05 is below 0.3 × contentVolume 0.3 = 0.09"
    assert reason.distance == Decimal("0.04")
    [pair] = reason.reasons
    assert pair.reasons[0].message == "LessEqual(bound=0.09, value=0.05) is false"
    at_most = check(env, goal_from_graph(goal_to_graph(goal_of(level("0.1", Comparator.AT_MOST))),
                                         knowledge), knowledge)
    [over] = [r for r in at_most.instance_comparison(0, URIRef(ENV + "C1")).reasons
              if r.kind == "Share"]
    assert over.distance == Decimal("-0.02") and "is above 0.1 × contentVolume" in over.message


def test_a_share_of_one_is_shacl_core_and_a_minimum_is_kept_flipped():
    full = level("1")  # contentLevel >= contentVolume is contentVolume <= contentLevel
    assert (full.path, full.other, full.comparator) == (KG.contentVolume, KG.contentLevel,
                                                        Comparator.AT_MOST)
    graph = goal_to_graph(goal_of(full, level("1", Comparator.LESS_THAN)))
    assert (None, URIRef("http://www.w3.org/ns/shacl#lessThanOrEquals"), KG.contentLevel) in graph
    assert (None, URIRef("http://www.w3.org/ns/shacl#lessThan"), KG.contentVolume) in graph
    assert not list(graph.objects(None, URIRef("http://www.w3.org/ns/shacl#sparql")))


@pytest.mark.parametrize("bad", [dict(share="-0.1"), dict(share="NaN"), dict(share="inf"),
                                 dict(other=KG.contentLevel), dict(comparator=">=")])
def test_python_api_refuses_bad_bounds(bad):
    args = dict(path=KG.contentLevel, other=KG.contentVolume, share="0.3",
                comparator=Comparator.AT_LEAST) | bad
    with pytest.raises(VariationError):
        RelativeBound(**args)


@st.composite
def cases(draw):
    amounts = st.sampled_from([Decimal(x) for x in ("0", "0.05", "0.09", "0.1", "0.15", "0.3", "0.5")])
    cups = [entity(ENV + f"C{i}", KG.Cup, contentLevel=draw(amounts), contentVolume=draw(amounts))
            for i in range(draw(st.integers(1, 4)))]
    bounds = tuple(RelativeBound(KG.contentLevel, KG.contentVolume,
                                 draw(st.sampled_from((Decimal("0.3"), Decimal("1"), Decimal("0.5"),
                                                       Decimal("0")))),
                                 draw(st.sampled_from(list(Comparator))))
                   for _ in range(draw(st.integers(1, 2))))
    return build_environment(ENV + "E", cups), goal_of(*bounds)


def exact(bound: RelativeBound, node) -> bool:
    value, other = node.value(bound.path), node.value(bound.other)
    product = bound.share * other
    return {">=": value >= product, ">": value > product, "<=": value <= product,
            "<": value < product}[bound.comparator.operator]


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(cases())
def test_native_pyshacl_and_exact_arithmetic_agree(knowledge, case):
    env, goal = case
    doc = goal_from_graph(goal_to_graph(goal), knowledge)
    assert doc.goal == goal and isomorphic(goal_to_graph(doc.goal), goal_to_graph(goal))
    [cup] = goal.instance_variations
    members = [n.id for n in env.entities.values() if all(exact(b, n) for b in cup.bounds)]
    native = NativeEngine(complete=True).evaluate(env, doc, knowledge)
    reference = PyShaclEngine().evaluate(env, doc, knowledge)
    assert native.members(0) == members == reference.members(0)
    assert native.keys() == reference.keys()
    assert reference.shacl_conforms is bool(members) is check(env, doc, knowledge).satisfied


QUERY = ("SELECT $this ?value WHERE {{ $this <https://w3id.org/kgoal#contentLevel> ?value . "
         "$this <https://w3id.org/kgoal#contentVolume> ?other . "
         "FILTER (!COALESCE(?value >= {share} * ?other, false)) }}")
HEAD = """@prefix sh: <http://www.w3.org/ns/shacl#> .
@prefix kg: <https://w3id.org/kgoal#> .
@prefix ex: <https://example.org/goal#> .
ex:Goal a sh:NodeShape, kg:Goal ; sh:targetClass kg:Environment ;
    sh:property [ sh:path kg:hasEntity ; sh:qualifiedValueShape ex:Filled ; sh:qualifiedMinCount 1 ] .
ex:Filled a sh:NodeShape ; sh:class kg:Cup ; sh:property [ sh:path kg:contentLevel ; {body} ] .
"""


def bound_text(share="0.3", query_share=None, key="kg:atLeastShareOf kg:contentVolume", extra=""):
    query = QUERY.format(share=query_share or share)
    return HEAD.format(body=f'{key} ; kg:share {share} ; {extra}'
                            f'sh:sparql [ a sh:SPARQLConstraint ; sh:select "{query}" ]')


def test_a_hand_written_bound_reads_and_checks(tmp_path):
    path = tmp_path / "goal.ttl"
    path.write_text(bound_text("0.3"))
    code, out, err = run_cli("check", "--json", KITCHEN_ENV, path)
    assert code == 0, err  # C1 holds 0.10 of 0.3 L: more than 0.3 x 0.3 = 0.09
    assert json.loads(out)["assignment"] == {"https://example.org/goal#Filled": KITCHEN + "C1"}
    path.write_text(bound_text("0.5"))
    code, out, _ = run_cli("check", KITCHEN_ENV, path)
    assert code == 1 and "C1 contentLevel 0.10 is below 0.5 × contentVolume 0.3 = 0.15" in out
    code, out, err = run_cli("plan", KITCHEN_ENV, path)  # the joint strategy plans the bound
    assert code == 0 and "pour 0.05 L from M into C1" in out, err
    code, out, err = run_cli("plan", "--strategy", "paper", KITCHEN_ENV, path)
    assert code == 2 and "does not plan for bounds relative to another property" in err


@pytest.mark.parametrize("what, text, words", [
    ("negative share", bound_text("-0.3"), "kg:share -0.3 must be a number, 0 or more"),
    ("NaN share", bound_text('"NaN"^^<http://www.w3.org/2001/XMLSchema#double>', "0.3"),
     "kg:share"),
    ("query disagrees", bound_text("0.3", "0.4"), "is not the one its kgoal terms give"),
    ("no query", HEAD.format(body="kg:atLeastShareOf kg:contentVolume ; kg:share 0.3"),
     "needs one sh:sparql constraint"),
    ("no share", HEAD.format(body="kg:atLeastShareOf kg:contentVolume"), "needs kg:share"),
    ("two comparators", bound_text(extra="kg:atMostShareOf kg:contentVolume ; "),
     "exactly one of"),
    ("not a property", bound_text(key="kg:atLeastShareOf kg:Cup"), "not a property"),
    ("other constraints", bound_text(extra="sh:minInclusive 0.1 ; "), "of their own"),
    ("share 1 with terms", bound_text("1"), "SHACL core"),
])
def test_bad_bounds_are_refused(tmp_path, what, text, words):
    path = tmp_path / "goal.ttl"
    path.write_text(text)
    code, out, err = run_cli("check", KITCHEN_ENV, path)
    assert code == 2 and out == "" and str(path) in err and words in err, err
    assert err.count("\n") == 1


def test_every_front_container_a_third_full_mixing_the_kinds(tmp_path):
    """A universal whose requirement is a relative bound, beside an "at least 2" part."""
    query = QUERY.format(share="0.3")
    text = f"""@prefix sh: <http://www.w3.org/ns/shacl#> .
@prefix kg: <https://w3id.org/kgoal#> .
@prefix ex: <https://example.org/goal#> .
@prefix env: <{KITCHEN}> .
ex:Goal a sh:NodeShape, kg:Goal ; sh:targetClass kg:Environment ;
    sh:property [ sh:path kg:hasEntity ; sh:qualifiedValueShape ex:Cup ; sh:qualifiedMinCount 2 ] ,
        [ sh:path kg:hasEntity ; sh:qualifiedMaxCount 0 ;
          sh:qualifiedValueShape [ sh:and ( ex:Front [ sh:not ex:AThird ] ) ] ] .
ex:Cup a sh:NodeShape ; sh:class kg:Cup .
ex:Front a sh:NodeShape ; sh:class kg:LiquidContainer ;
    sh:property [ sh:path ( kg:location kg:reference ) ; sh:hasValue env:FrontTable ] .
ex:AThird a sh:NodeShape ; sh:property [ sh:path kg:contentLevel ;
    kg:atLeastShareOf kg:contentVolume ; kg:share 0.3 ;
    sh:sparql [ a sh:SPARQLConstraint ; sh:select "{query}" ] ] .
"""
    path = tmp_path / "goal.ttl"
    path.write_text(text)
    answers = [json.loads(run_cli("check", "--json", *engine, KITCHEN_ENV, path)[1])
               for engine in ((), ("--engine", "pyshacl"))]
    for data in answers:
        assert not data["satisfied"]
        every = next(p for p in data["parts"] if p["quantifier"] == "every")
        # B holds 0.10 of 0.5 L (below 0.15); C1 0.10 of 0.3 (above 0.09); M 0.6 of 1.0
        assert every["failing"] == [KITCHEN + "B"]
        cups = next(p for p in data["parts"] if p["quantifier"] == "at least")
        assert cups["holds"] and sorted(cups["matched"]) == [KITCHEN + "C1", KITCHEN + "C2"]
    code, out, _ = run_cli("check", KITCHEN_ENV, path)
    assert "B contentLevel 0.10 is below 0.3 × contentVolume 0.5 = 0.15 (distance +0.05)" in out
