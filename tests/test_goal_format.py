"""Goal files: the contract's form read exactly, written back exactly, and bad goals refused."""

from __future__ import annotations

from decimal import Decimal

import pytest
from helpers import GOALS, KITCHEN_ENV, run_cli
from rdflib import URIRef

from kgoal.model.errors import GoalFormatError, TurtleSyntaxError, UnknownTermError
from kgoal.model.terms import KG
from kgoal.rdf.goals import read_goal, write_goal_file
from kgoal.variations.algebra import (
    BallZone,
    BoxZone,
    CollectionTypeA,
    ConceptVariation,
    EnvironmentVariation,
    Fixed,
    InstanceVariation,
    Interval,
    Negation,
    PropertyVariation,
    Union,
    closed,
)

EX = "https://w3id.org/kgoal/examples/goals#"
ENV = "https://w3id.org/kgoal/examples/kitchen#"

CONTRACT_GOAL = """
@prefix sh: <http://www.w3.org/ns/shacl#> .
@prefix kg: <https://w3id.org/kgoal#> .
@prefix ex: <https://w3id.org/kgoal/examples/goals#> .
ex:Goal a sh:NodeShape, kg:Goal ;
    sh:targetClass kg:Environment ;
    sh:property [ sh:path kg:hasEntity ; sh:qualifiedValueShape ex:Bowlish ; sh:qualifiedMinCount 1 ] .
ex:Bowlish a sh:NodeShape, kg:InstanceVariation ;
    sh:class kg:LiquidContainer ;                       # concept incl. subconcepts
    sh:property [ sh:path kg:contentLevel ;
                  sh:or ( [ sh:minInclusive 0.28 ; sh:maxInclusive 0.32 ]
                          [ sh:minInclusive 0.45 ; sh:maxExclusive 0.5 ] ) ] .
"""


def test_contract_goal_is_read_exactly(tmp_path, knowledge):
    path = tmp_path / "goal.ttl"
    path.write_text(CONTRACT_GOAL)
    doc = read_goal(path, knowledge)
    assert doc.goal.iri == URIRef(EX + "Goal")
    (bowlish,) = doc.goal.instance_variations
    assert bowlish == InstanceVariation(
        iri=URIRef(EX + "Bowlish"),
        concept=ConceptVariation(KG.LiquidContainer),
        properties=(PropertyVariation(
            KG.contentLevel,
            Union([closed("0.28", "0.32"), Interval("0.45", "0.5", True, False)]),
            required=False),),
    )


def full_goal() -> EnvironmentVariation:
    return EnvironmentVariation(URIRef(EX + "Everything"), CollectionTypeA([
        InstanceVariation(
            iri=URIRef(EX + "Bowl"), concept=ConceptVariation([KG.Bowl, KG.Pot]),
            properties=(
                PropertyVariation(KG.contentLevel, Negation(closed(0, "0.2"))),
                PropertyVariation(KG.contentType, Fixed(KG.Milk)),
                PropertyVariation(KG.location, BoxZone(URIRef(ENV + "FrontTable"),
                                                       x=closed("-0.3", "0.3"), y=None,
                                                       z=Fixed(Decimal(0)))),
            )),
        InstanceVariation(
            iri=URIRef(EX + "Cup"), concept=ConceptVariation(KG.Cup, include_subconcepts=False),
            entity=URIRef(ENV + "C1"),
            properties=(
                PropertyVariation(KG.isOpen, Fixed(True), required=False),
                PropertyVariation(KG.location, BallZone(None, ("0.3", "-0.05", "0"), "0.05")),
            )),
    ]), comment="every kind at once")


def test_goals_round_trip_through_files(tmp_path, knowledge):
    goal = full_goal()
    path = tmp_path / "goal.ttl"
    write_goal_file(goal, path)
    assert read_goal(path, knowledge).goal == goal


def test_written_goals_check_the_same_with_both_engines(tmp_path, knowledge, kitchen):
    from kgoal.check.engines import NativeEngine, PyShaclEngine
    from kgoal.check.verdict import check

    path = tmp_path / "goal.ttl"
    write_goal_file(full_goal(), path)
    doc = read_goal(path, knowledge)
    native = check(kitchen, doc, knowledge, NativeEngine(complete=True))
    reference = check(kitchen, doc, knowledge, PyShaclEngine())
    assert native.report.keys() == reference.report.keys()
    assert native.assignment == reference.assignment
    # C1 is in the ball around (0.3, -0.05, 0): the ball's SPARQL constraint passes on it
    cup = doc.instance_nodes.index(URIRef(EX + "Cup"))
    assert reference.report.violations_of(cup, URIRef(ENV + "C1")) == []
    assert reference.report.violations_of(cup, URIRef(ENV + "C2"))


GOAL_HEAD = """@prefix sh: <http://www.w3.org/ns/shacl#> .
@prefix kg: <https://w3id.org/kgoal#> .
@prefix ex: <https://w3id.org/kgoal/examples/goals#> .
"""
WRAP = GOAL_HEAD + """ex:Goal a sh:NodeShape, kg:Goal ; sh:targetClass kg:Environment ;
    sh:property [ sh:path kg:hasEntity ; sh:qualifiedValueShape ex:V ; sh:qualifiedMinCount 1 ] .
ex:V a sh:NodeShape, kg:InstanceVariation ; {body} .
"""

BAD_GOALS = [
    ("no goal", GOAL_HEAD + "ex:V a sh:NodeShape .", GoalFormatError, "no kg:Goal"),
    ("unknown property", WRAP.format(body="sh:property [ sh:path kg:contentLevle ; sh:minInclusive 0 ]"),
     UnknownTermError, "kg:contentLevle"),
    ("foreign property", WRAP.format(body="sh:property [ sh:path <urn:x:level> ; sh:minInclusive 0 ]"),
     UnknownTermError, "level"),
    ("unknown concept", WRAP.format(body="sh:class kg:Bowll"), UnknownTermError, "kg:Bowll"),
    ("foreign concept", WRAP.format(body="sh:class <urn:x:Bowl>"), UnknownTermError, "Bowl"),
    ("unsupported constraint", WRAP.format(body='sh:property [ sh:path kg:color ; sh:pattern "^r" ]'),
     GoalFormatError, "sh:pattern"),
    ("two lower bounds", WRAP.format(
        body="sh:property [ sh:path kg:contentLevel ; sh:minInclusive 0 ; sh:minExclusive 0.1 ]"),
     GoalFormatError, "one lower bound"),
    ("bound not a number", WRAP.format(
        body='sh:property [ sh:path kg:contentLevel ; sh:minInclusive "low" ]'),
     GoalFormatError, "not a finite number"),
    ("NaN bound", WRAP.format(
        body='sh:property [ sh:path kg:contentLevel ; '
             'sh:minInclusive "NaN"^^<http://www.w3.org/2001/XMLSchema#double> ]'),
     GoalFormatError, "not a finite number"),
    ("count zero", WRAP.format(body="sh:class kg:Cup").replace("sh:qualifiedMinCount 1",
                                                                 "sh:qualifiedMinCount 0"),
     GoalFormatError, "qualifiedMinCount 0"),
    ("no variations", GOAL_HEAD + "ex:Goal a sh:NodeShape, kg:Goal ; sh:targetClass kg:Environment .",
     GoalFormatError, "no instance variation"),
    ("malformed", WRAP.format(body="sh:class kg:Cup ;;; ]"), TurtleSyntaxError, "line 6"),
]


@pytest.mark.parametrize("what, text, error, words", BAD_GOALS, ids=[b[0] for b in BAD_GOALS])
def test_bad_goals_are_refused(tmp_path, knowledge, what, text, error, words):
    path = tmp_path / "goal.ttl"
    path.write_text(text)
    with pytest.raises(error) as caught:
        read_goal(path, knowledge)
    assert words in str(caught.value) and str(path) in str(caught.value)
    code, out, err = run_cli("check", KITCHEN_ENV, path)
    assert (code, out) == (2, "")
    assert err.count("\n") == 1 and words in err and "Traceback" not in err


def test_missing_goal_file(tmp_path):
    code, _, err = run_cli("check", KITCHEN_ENV, tmp_path / "nope.ttl")
    assert code == 2 and "nope.ttl: no such file" in err


def test_empty_interval_is_a_legal_goal(knowledge):
    doc = read_goal(GOALS / "empty.ttl", knowledge)
    (variation,) = doc.goal.instance_variations
    assert variation.properties[0].variation == closed("0.5", "0.3")
