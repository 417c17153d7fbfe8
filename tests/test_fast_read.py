"""The fast read and check path: what it remembers must never change an answer.

The validator remembers passed checks, the native engine remembers property outcomes per shared
value, knowledge is indexed from triples and the collector is paused while large structures are
built. Each case here would fail if one of those shortcuts leaked an answer from one value,
entity or property to another.
"""

from __future__ import annotations

import gc
from decimal import Decimal

import pytest
from helpers import KITCHEN_ENV
from rdflib import Graph, URIRef

from kgoal.check.engines import NativeEngine, property_violations
from kgoal.model.collection import paused_collection
from kgoal.model.errors import EnvironmentDataError
from kgoal.model.knowledge import Knowledge
from kgoal.model.terms import KG
from kgoal.rdf.environment_file import read_environment
from kgoal.rdf.goals import read_goal
from kgoal.rdf.turtle import parse_turtle

HEAD = """@prefix kg: <https://w3id.org/kgoal#> .
@prefix env: <urn:test:env#> .
env:K a kg:Environment ; kg:hasEntity env:T, env:A, env:B, env:C .
env:T a kg:Table .
"""


def cup(name: str, level: str, volume: str = "0.5", x: str = "0.1") -> str:
    return (f"env:{name} a kg:Cup ; kg:contentVolume {volume} ; kg:contentLevel {level} ; "
            f"kg:location [ kg:reference env:T ; kg:pose [ kg:x {x} ; kg:y 0.0 ; kg:z 0.0 ] ] .\n")


def write(tmp_path, text: str, name: str = "env.ttl"):
    path = tmp_path / name
    path.write_text(HEAD + text)
    return path


def test_a_value_passed_for_one_property_is_checked_again_for_another(tmp_path, knowledge):
    # -0.2 is a fine x coordinate (a Number) but never a contentLevel (NonNegativeNumber)
    text = cup("A", "0.1", x="-0.2") + cup("B", "-0.2") + cup("C", "0.1")
    with pytest.raises(EnvironmentDataError, match="B kg:contentLevel is -0.2, but it cannot be negative"):
        read_environment(write(tmp_path, text), knowledge)


def test_a_passed_number_does_not_let_an_equal_boolean_through(tmp_path, knowledge):
    # Decimal(1) == True in Python: the remembered pass is keyed by the value's type too
    text = cup("A", "0.1", volume="1") + cup("B", "0.1", volume="true") + cup("C", "0.1")
    with pytest.raises(EnvironmentDataError, match="B kg:contentVolume is True, which is not a number"):
        read_environment(write(tmp_path, text), knowledge)


def test_a_count_passed_for_one_entity_is_checked_again_for_more_values(tmp_path, knowledge):
    text = cup("A", "0.1") + cup("B", "0.1").replace("kg:contentLevel 0.1", "kg:contentLevel 0.1, 0.2") \
        + cup("C", "0.1")
    with pytest.raises(EnvironmentDataError, match="B has 2 values for kg:contentLevel, which takes one"):
        read_environment(write(tmp_path, text), knowledge)


def test_a_unit_quaternion_remembered_does_not_pass_another(tmp_path, knowledge):
    unit = "kg:qx 0.0 ; kg:qy 0.0 ; kg:qz 0.0 ; kg:qw 1.0"
    text = (cup("A", "0.1").replace("kg:z 0.0", f"kg:z 0.0 ; {unit}")
            + cup("B", "0.1").replace("kg:z 0.0", "kg:z 0.0 ; kg:qx 0.0 ; kg:qy 0.0 ; kg:qz 0.0 ; kg:qw 0.5")
            + cup("C", "0.1"))
    with pytest.raises(EnvironmentDataError, match=r"B's orientation quaternion \(0.0, 0.0, 0.0, 0.5\)"):
        read_environment(write(tmp_path, text), knowledge)


GOAL = """@prefix sh: <http://www.w3.org/ns/shacl#> .
@prefix kg: <https://w3id.org/kgoal#> .
@prefix ex: <urn:test:goal#> .
ex:Goal a sh:NodeShape, kg:Goal ; sh:targetClass kg:Environment ;
  sh:property [ sh:path kg:hasEntity ; sh:qualifiedValueShape ex:Full ; sh:qualifiedMinCount 1 ] .
ex:Full a sh:NodeShape, kg:InstanceVariation ; sh:class kg:Cup ;
  sh:property [ sh:path kg:contentLevel ; sh:minCount 1 ; sh:minInclusive 0.4 ] ;
  sh:property [ sh:path ( kg:location kg:pose kg:x ) ; sh:maxInclusive 0.0 ] .
"""


def test_remembered_outcomes_name_each_entity_s_own_value(tmp_path, knowledge):
    # 0.10 and 0.1 are equal numbers written differently: each violation names its entity's own
    text = cup("A", "0.10") + cup("B", "0.1") + cup("C", "0.10", x="0.10")
    env = read_environment(write(tmp_path, text), knowledge)
    goal_path = tmp_path / "goal.ttl"
    goal_path.write_text(GOAL)
    doc = read_goal(goal_path, knowledge)
    report = NativeEngine(complete=True).evaluate(env, doc, knowledge)
    variation = doc.goal.instance_variations[0]
    for iri, node in env.entities.items():
        fresh = [v for p in variation.properties for v in property_violations(0, node, p, knowledge)]
        remembered = report.violations.get((0, iri), [])
        assert [(v.component, v.path, str(v.value)) for v in remembered] == \
            [(v.component, v.path, str(v.value)) for v in fresh], iri
    def shown(name: str) -> dict:
        return {v.path[-1]: str(v.value) for v in report.violations[(0, URIRef(f"urn:test:env#{name}"))]}

    assert shown("A") == {KG.contentLevel: "0.10", KG.x: "0.1"}
    assert shown("B") == {KG.contentLevel: "0.1", KG.x: "0.1"}
    assert shown("C") == {KG.contentLevel: "0.10", KG.x: "0.10"}


def test_knowledge_from_triples_answers_as_from_a_graph(knowledge):
    graph = Graph()
    for path in knowledge.sources:
        graph.addN((s, p, o, graph) for s, p, o in parse_turtle(path))
    from_graph = Knowledge(graph)
    assert knowledge.classes == from_graph.classes
    assert knowledge.properties == from_graph.properties
    assert knowledge.annotation_properties == from_graph.annotation_properties
    terms = {t for triple in graph for t in triple if isinstance(t, URIRef)} | {URIRef("urn:test:nothing")}
    for term in terms:
        assert knowledge.is_declared(term) == from_graph.is_declared(term), term
        assert knowledge.label(term) == from_graph.label(term), term
        if term in knowledge.classes:
            assert knowledge.ancestors(term) == from_graph.ancestors(term), term
    assert len(knowledge.graph) == len(graph)


def test_paused_collection_restores_the_collector_and_loses_no_garbage():
    assert gc.isenabled()

    class Cycle:
        pass

    with paused_collection():
        assert not gc.isenabled()
        with paused_collection():
            assert not gc.isenabled()
        assert not gc.isenabled()  # an inner block leaves the outer pause alone
        first = Cycle()
        first.other = Cycle()
        first.other.other = first
        del first
    assert gc.isenabled()
    gc.collect()
    assert not [o for o in gc.get_objects() if isinstance(o, Cycle)]
    gc.disable()
    try:
        with paused_collection():
            pass
        assert not gc.isenabled()  # a collector that was off stays off
    finally:
        gc.enable()


def test_checking_twice_gives_the_same_answer(knowledge):
    # what a validator or an engine remembers lives in one run: a second run starts afresh
    from helpers import GOALS

    from kgoal.check.verdict import check

    doc = read_goal(GOALS / "interval.ttl", knowledge)
    answers = [check(read_environment(KITCHEN_ENV, knowledge), doc, knowledge).to_json() for _ in range(2)]
    assert answers[0] == answers[1]
    assert answers[0]["satisfied"] is False
    assert read_environment(KITCHEN_ENV, knowledge).entity(
        URIRef("https://w3id.org/kgoal/examples/kitchen#B")).value(KG.contentLevel) == Decimal("0.10")
