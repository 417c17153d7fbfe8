"""Counted and universal goal parts (issue 18 item 1): at least n, at most m, exactly, between,
none, every. Membership against a brute-force oracle, verdicts against plain pyshacl, the SHACL
round trip, the reasons, the JSON answer, and bad input."""

from __future__ import annotations

import itertools
import json
from decimal import Decimal

import pytest
from helpers import KITCHEN_ENV, run_cli
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from rdflib import Graph, URIRef
from rdflib.compare import isomorphic

from kgoal.check.engines import NativeEngine, PyShaclEngine
from kgoal.check.verdict import check
from kgoal.model.environment import build_environment, entity
from kgoal.model.errors import VariationError
from kgoal.model.terms import KG
from kgoal.rdf.goals import goal_from_graph, goal_to_graph
from kgoal.variations.algebra import Fixed, InstanceVariation, PropertyVariation, at_least
from kgoal.variations.concepts import ConceptVariation
from kgoal.variations.instances import CollectionTypeA, EnvironmentVariation
from kgoal.variations.matching import b_matching
from kgoal.variations.quantifiers import CountedPart, Quantifier, Universal

EX = "https://example.org/q#"
ENV = "https://example.org/q-env#"

HEAD = """@prefix sh: <http://www.w3.org/ns/shacl#> .
@prefix kg: <https://w3id.org/kgoal#> .
@prefix ex: <https://example.org/goal#> .
@prefix env: <https://w3id.org/kgoal/examples/kitchen#> .
ex:Goal a sh:NodeShape, kg:Goal ; sh:targetClass kg:Environment ;
"""
SHAPES = """
ex:Bowl a sh:NodeShape ; sh:class kg:Bowl .
ex:Cups a sh:NodeShape ; sh:class kg:Cup .
ex:MilkCup a sh:NodeShape ; sh:class kg:Cup ; sh:property [ sh:path kg:contentType ; sh:hasValue kg:Milk ] .
ex:Dirty a sh:NodeShape ; sh:class kg:Object ; sh:property [ sh:path kg:isDirty ; sh:hasValue true ] .
ex:FrontContainer a sh:NodeShape ; sh:class kg:LiquidContainer ;
    sh:property [ sh:path ( kg:location kg:reference ) ; sh:hasValue env:FrontTable ] .
ex:Holds a sh:NodeShape ; sh:property [ sh:path kg:contentLevel ; sh:minInclusive 0.2 ] .
ex:Small a sh:NodeShape ; sh:property [ sh:path kg:contentLevel ; sh:maxInclusive 0.7 ] .
"""


def part(shape: str, counts: str) -> str:
    return f"[ sh:path kg:hasEntity ; sh:qualifiedValueShape {shape} ; {counts} ]"


def goal_text(*parts: str) -> str:
    return HEAD + "    sh:property " + " ,\n        ".join(parts) + " .\n" + SHAPES


UNIVERSAL = "[ sh:and ( ex:FrontContainer [ sh:not ex:Holds ] ) ]"


def write(tmp_path, text: str, name: str = "goal.ttl"):
    path = tmp_path / name
    path.write_text(text)
    return path


def answer(tmp_path, text: str, *extra):
    code, out, err = run_cli("check", "--json", *extra, KITCHEN_ENV, write(tmp_path, text))
    assert code in (0, 1), err
    return code, json.loads(out)


# --- the kitchen: each kind, its verdict and its reasons ---------------------------------------


def test_at_least_two_is_short_by_one_and_names_the_only_match(tmp_path):
    code, data = answer(tmp_path, goal_text(part("ex:MilkCup", "sh:qualifiedMinCount 2")))
    assert code == 1 and not data["satisfied"]
    milk = "https://example.org/goal#MilkCup"
    assert data["matched"] == {milk: [ENV_C1]}
    entry = data["parts"][0]
    assert (entry["quantifier"], entry["short"], entry["over"]) == ("at least", 1, 0)
    reasons = data["reasons"]["reasons"][0]
    assert reasons["kind"] == "Count" and reasons["distance"] == "1"
    assert "only C1 does, 1 short" in reasons["message"]
    # C2 is the closest failing candidate: it has no contentType
    assert any("C2 has no contentType" in r["message"] for r in reasons["reasons"])
    assert data["assignment"] == {}


def test_at_least_counts_distinct_from_other_parts(tmp_path):
    """"at least 2 cups" and "some cup" need three cups; the kitchen has two (Hall's condition
    fails), and the reason names the cup the other part took."""
    code, data = answer(tmp_path, goal_text(part("ex:Cups", "sh:qualifiedMinCount 2"),
                                            part("ex:MilkCup", "sh:qualifiedMinCount 1")))
    assert code == 1
    count = next(r for r in data["reasons"]["reasons"] if r["kind"] == "Count")
    assert "1 short" in count["message"] and "needed by MilkCup" in count["message"]
    assert data["matched"]["https://example.org/goal#MilkCup"] == [ENV_C1]
    assert data["matched"]["https://example.org/goal#Cups"] == [ENV_C2]
    taken = [r for r in count["reasons"] if r["kind"] == "Taken"]
    assert [t["entity"] for t in taken] == [ENV_C1]


def test_at_most_counts_every_member_and_says_how_many_over(tmp_path):
    code, data = answer(tmp_path, goal_text(part("ex:Cups", "sh:qualifiedMaxCount 1")))
    assert code == 1
    count = data["reasons"]["reasons"][0]
    assert count["distance"] == "-1" and "2 are (C1, C2), 1 over" in count["message"]
    assert data["parts"][0]["member_count"] == 2 and data["matched"] == {}
    code, data = answer(tmp_path, goal_text(part("ex:Cups", "sh:qualifiedMaxCount 2")))
    assert code == 0 and data["parts"][0]["quantifier"] == "at most"


@pytest.mark.parametrize("counts, holds, quantifier", [
    ("sh:qualifiedMinCount 2 ; sh:qualifiedMaxCount 2", True, "exactly"),
    ("sh:qualifiedMinCount 3 ; sh:qualifiedMaxCount 3", False, "exactly"),
    ("sh:qualifiedMinCount 1 ; sh:qualifiedMaxCount 3", True, "between"),
    ("sh:qualifiedMaxCount 0", False, "none"),
])
def test_exactly_between_none(tmp_path, counts, holds, quantifier):
    code, data = answer(tmp_path, goal_text(part("ex:Cups", counts)))
    assert (code == 0) is holds and data["parts"][0]["quantifier"] == quantifier


def test_none_holds_without_dirty_objects_and_names_each_dirty_one(tmp_path, knowledge, kitchen):
    code, data = answer(tmp_path, goal_text(part("ex:Dirty", "sh:qualifiedMaxCount 0")))
    assert code == 0
    dirty = kitchen.with_value(URIRef(ENV_C2), KG.isDirty, True)
    doc = goal_from_graph(Graph().parse(data=goal_text(part("ex:Dirty", "sh:qualifiedMaxCount 0")),
                                        format="turtle"), knowledge)
    result = check(dirty, doc, knowledge)
    assert not result.satisfied
    count = result.reasons.reasons[0]
    assert count.distance == Decimal(-1)
    [counted] = [r for r in count.reasons if r.kind == "Counted"]
    assert counted.entity == URIRef(ENV_C2)
    assert any(r.kind == "Property" and r.path == (KG.isDirty,) and r.holds
               for r in counted.reasons[0].reasons)


def test_universal_names_each_failing_entity_with_its_comparison(tmp_path):
    code, data = answer(tmp_path, goal_text(part(UNIVERSAL, "sh:qualifiedMaxCount 0")))
    assert code == 1
    universal = data["reasons"]["reasons"][0]
    assert universal["kind"] == "Universal"
    failing = {r["entity"]: r for r in universal["reasons"]}
    assert set(failing) == {ENV_B, ENV_C1}  # on the front table and below 0.2 L; M holds 0.6 L
    [level] = [r for r in failing[ENV_C1]["reasons"] if r["kind"] == "Property"]
    assert level["distance"] == "0.10" and "LessEqual(lower=0.2, value=0.10)" in json.dumps(level)
    entry = data["parts"][0]
    assert entry["quantifier"] == "every" and entry["failing_count"] == 2
    assert entry["scope_count"] == 3 and not entry["vacuous"]


def test_universal_with_an_empty_scope_holds(tmp_path):
    vacuous = "[ sh:and ( ex:Dirty [ sh:not ex:Holds ] ) ]"
    code, data = answer(tmp_path, goal_text(part(vacuous, "sh:qualifiedMaxCount 0")))
    assert code == 0 and data["parts"][0]["vacuous"]
    assert "holds, as no entity is in" in data["reasons"]["reasons"][0]["message"]


def test_mixed_goal_text_and_both_engines(tmp_path):
    text = goal_text(part("ex:Bowl", "sh:qualifiedMinCount 1"),
                     part("ex:MilkCup", "sh:qualifiedMinCount 1"),
                     part("ex:Cups", "sh:qualifiedMinCount 1 ; sh:qualifiedMaxCount 2"),
                     part("ex:Dirty", "sh:qualifiedMaxCount 0"),
                     part("[ sh:and ( ex:FrontContainer [ sh:not ex:Small ] ) ]",
                          "sh:qualifiedMaxCount 0"))
    path = write(tmp_path, text)
    code, out, _ = run_cli("check", KITCHEN_ENV, path)
    assert code == 0, out
    assert "between 1 and 2 entities in Cups" in out and "no entities in Dirty" in out
    native = json.loads(run_cli("check", "--json", KITCHEN_ENV, path)[1])
    reference = json.loads(run_cli("check", "--json", "--engine", "pyshacl", KITCHEN_ENV, path)[1])
    for key in ("satisfied", "assignment", "matched"):
        assert native[key] == reference[key]
    # a blank node's label differs between two reads of the file
    assert [{k: v for k, v in p.items() if k != "part"} for p in native["parts"]] == \
        [{k: v for k, v in p.items() if k != "part"} for p in reference["parts"]]


def test_plan_refuses_an_unmet_counted_goal_and_accepts_a_met_one(tmp_path):
    """The joint strategy plans counted parts (tests/test_planning_parts.py): two milk cups are
    proven out of reach (no skill gives C2 a content type); the paper strategy still refuses."""
    goal = write(tmp_path, goal_text(
        part("ex:Bowl", "sh:qualifiedMinCount 1"), part("ex:MilkCup", "sh:qualifiedMinCount 2")))
    code, out, err = run_cli("plan", KITCHEN_ENV, goal)
    assert code == 1 and "MilkCup asks for at least 2 entities" in out and "only 1" in out, (out, err)
    code, out, err = run_cli("plan", "--strategy", "paper", KITCHEN_ENV, goal)
    assert code == 2 and "goal.ttl" in err and '"at least" parts' in err and "MilkCup" in err
    assert err.count("\n") == 1
    code, out, err = run_cli("plan", "--json", KITCHEN_ENV, write(tmp_path, goal_text(
        part("ex:Bowl", "sh:qualifiedMinCount 1"), part("ex:Dirty", "sh:qualifiedMaxCount 0"))))
    assert code == 0 and json.loads(out)["status"] == "satisfied"


# --- bad input: exit 2, one sentence naming the file and the term -------------------------------


@pytest.mark.parametrize("what, counts, shape, words", [
    ("min 0", "sh:qualifiedMinCount 0", "ex:Cups", "sh:qualifiedMinCount 0"),
    ("min negative", "sh:qualifiedMinCount -1", "ex:Cups", "sh:qualifiedMinCount -1 must be a whole"),
    ("min fraction", "sh:qualifiedMinCount 1.5", "ex:Cups", "sh:qualifiedMinCount 1.5 must be a whole"),
    ("min text", 'sh:qualifiedMinCount "two"', "ex:Cups", "sh:qualifiedMinCount"),
    ("min double", "sh:qualifiedMinCount 2e0", "ex:Cups", "written as an integer (2, an xsd:integer)"),
    ("max decimal", "sh:qualifiedMaxCount 2.0", "ex:Cups", "written as an integer (2, an xsd:integer)"),
    ("max below min", "sh:qualifiedMinCount 3 ; sh:qualifiedMaxCount 2", "ex:Cups",
     "at least 3 and at most 2"),
    ("no count", "sh:name \"x\"", "ex:Cups", "needs sh:qualifiedMinCount"),
    ("universal counted 1", "sh:qualifiedMaxCount 1", UNIVERSAL, "sh:qualifiedMaxCount 0"),
    ("universal with min", "sh:qualifiedMinCount 1 ; sh:qualifiedMaxCount 2", UNIVERSAL,
     "no sh:qualifiedMinCount"),
    ("universal reversed", "sh:qualifiedMaxCount 0",
     "[ sh:and ( [ sh:not ex:Holds ] ex:FrontContainer ) ]", "exactly the scope, then"),
    ("universal of three", "sh:qualifiedMaxCount 0",
     "[ sh:and ( ex:Cups ex:FrontContainer [ sh:not ex:Holds ] ) ]", "found 3 members"),
    ("universal with more", "sh:qualifiedMaxCount 0",
     "[ sh:and ( ex:FrontContainer [ sh:not ex:Holds ] ) ; sh:class kg:Cup ]", "nothing else"),
])
def test_bad_counts_and_patterns_are_refused(tmp_path, what, counts, shape, words):
    path = write(tmp_path, goal_text(part(shape, counts)))
    code, out, err = run_cli("check", KITCHEN_ENV, path)
    assert code == 2 and out == ""
    assert str(path) in err and words in err, err
    assert err.count("\n") == 1


def test_python_api_checks_at_construction():
    cup = InstanceVariation(URIRef(EX + "Cup"), ConceptVariation(KG.Cup))
    assert CountedPart(cup, 2).quantifier is Quantifier.AT_LEAST
    assert CountedPart(cup, 0, 0).quantifier is Quantifier.NONE
    assert CountedPart(cup, 2, 2).quantifier is Quantifier.EXACTLY
    for bad in [dict(least=0), dict(least=1), dict(least=-1, most=2), dict(least=3, most=2),
                dict(least=True), dict(least=2.0), dict(most=-1)]:
        with pytest.raises(VariationError):
            CountedPart(cup, **bad)
    with pytest.raises(VariationError):
        Universal(cup, "not a variation")
    with pytest.raises(VariationError):
        EnvironmentVariation(None, CollectionTypeA(()), parts=(cup,))
    part_ = CountedPart(cup, 2)
    with pytest.raises(AttributeError):
        part_.least = 3  # frozen


# --- random goals and environments: brute force, pyshacl, round trip ----------------------------

CONCEPTS = (KG.Cup, KG.Bowl, KG.Mug)
LEVELS = tuple(Decimal(x) for x in ("0", "0.1", "0.2", "0.3"))


def _shape(draw, name: str) -> InstanceVariation:
    concept = draw(st.sampled_from((None, KG.Cup, KG.LiquidContainer, KG.Bowl)))
    level = draw(st.sampled_from((None, "0.1", "0.2")))
    dirty = draw(st.sampled_from((None, True, False)))
    props = []
    if level is not None:
        props.append(PropertyVariation((KG.contentLevel,), at_least(Decimal(level))))
    if dirty is not None:
        props.append(PropertyVariation((KG.isDirty,), Fixed(dirty)))
    return InstanceVariation(URIRef(EX + name), ConceptVariation(concept)
                             if concept is not None else None, tuple(props))


@st.composite
def worlds(draw):
    entities = [entity(ENV + f"E{i}", draw(st.sampled_from(CONCEPTS)),
                       contentLevel=draw(st.sampled_from(LEVELS)), contentVolume="0.3",
                       isDirty=draw(st.booleans()))
                for i in range(draw(st.integers(0, 5)))]
    env = build_environment(ENV + "Env", entities)
    elements = [_shape(draw, f"P{i}") for i in range(draw(st.integers(0, 2)))]
    parts = []
    for i in range(draw(st.integers(0, 2))):
        least = draw(st.integers(0, 3))
        most = draw(st.sampled_from((None, least, least + 1, 0, 2)))
        if (most is None and least <= 1) or (most is not None and most < least):
            most, least = (None, 2) if most is None else (most, min(least, most))
        parts.append(CountedPart(_shape(draw, f"N{i}"), least, most))
    if draw(st.booleans()):
        parts.append(Universal(_shape(draw, "S"), _shape(draw, "R")))
    if not elements and not parts:
        elements = [_shape(draw, "P0")]
    return env, EnvironmentVariation(URIRef(EX + "Goal"), CollectionTypeA(elements),
                                     parts=tuple(parts))


def brute_force(env, goal: EnvironmentVariation, knowledge) -> bool:
    """Every way to give each slot (one per one-entity part, `least` per counted part) its own
    entity, tried one by one; then the counts and universals straight from membership."""
    nodes = list(env.entities.values())

    def members(v):
        return {n.id for n in nodes if v.contains(n, knowledge)}

    for p in goal.parts:
        if isinstance(p, CountedPart) and p.most is not None and len(members(p.variation)) > p.most:
            return False
        if isinstance(p, Universal) and members(p.scope) - members(p.requirement):
            return False
    slots = [members(v) for v in goal.instance_variations]
    slots += [members(p.variation) for p in goal.parts if isinstance(p, CountedPart)
              for _ in range(p.least)]
    if len(slots) > len(nodes):
        return False
    return any(all(e in s for e, s in zip(choice, slots, strict=True))
               for choice in itertools.permutations([n.id for n in nodes], len(slots)))


def _document(goal, knowledge):
    return goal_from_graph(goal_to_graph(goal), knowledge)


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(worlds())
def test_membership_equals_brute_force_and_round_trips(knowledge, world):
    env, goal = world
    doc = _document(goal, knowledge)
    assert doc.goal == goal  # read back exactly as built
    assert isomorphic(goal_to_graph(doc.goal), goal_to_graph(goal))
    expected = brute_force(env, goal, knowledge)
    result = check(env, doc, knowledge)
    assert result.satisfied is expected
    assert goal.contains(env, knowledge) is expected
    # the reasons agree with the verdict, part by part, and the answer and distance are whole
    assert result.reasons.holds is expected
    parts = result.reasons.reasons[len(result.outcomes):]
    assert [r.holds for r in parts] == [p.holds for p in result.parts]
    distance = result.distance()
    assert (distance.unmet == 0) is expected
    data = json.loads(json.dumps(result.to_json()))
    assert set(data["matched"]) >= set(data["assignment"]) if goal.parts else "matched" not in data


def _distinctness_bites(goal: EnvironmentVariation) -> bool:
    takers = len(goal.instance_variations) + sum(1 for p in goal.parts if p.capacity)
    return takers > 1


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(worlds())
def test_verdict_agrees_with_plain_pyshacl(knowledge, world):
    env, goal = world
    doc = _document(goal, knowledge)
    ours = check(env, doc, knowledge)
    report = PyShaclEngine().evaluate(env, doc, knowledge)
    if ours.satisfied:
        assert report.shacl_conforms
    if not _distinctness_bites(goal):
        assert report.shacl_conforms is ours.satisfied
    assert check(env, doc, knowledge, PyShaclEngine()).satisfied is ours.satisfied
    assert NativeEngine(complete=True).evaluate(env, doc, knowledge).keys() == report.keys()


@settings(deadline=None)
@given(st.dictionaries(st.integers(0, 3), st.lists(st.integers(0, 5), unique=True), min_size=1),
       st.dictionaries(st.integers(0, 3), st.integers(1, 3)))
def test_b_matching_is_maximum(candidates, capacities):
    matched = b_matching(candidates, capacities)
    used = [e for es in matched.values() for e in es]
    assert len(used) == len(set(used))
    assert all(e in candidates[v] for v, es in matched.items() for e in es)
    assert all(len(es) <= capacities.get(v, 1) for v, es in matched.items())
    # every way for each entity to serve one variation it is a candidate of, or none
    entities = sorted({e for es in candidates.values() for e in es})
    choices = [[None] + [v for v in candidates if e in candidates[v]] for e in entities]
    best = max(sum(min(list(choice).count(v), capacities.get(v, 1)) for v in candidates)
               for choice in itertools.product(*choices))
    assert len(used) == best


ENV_B = "https://w3id.org/kgoal/examples/kitchen#B"
ENV_C1 = "https://w3id.org/kgoal/examples/kitchen#C1"
ENV_C2 = "https://w3id.org/kgoal/examples/kitchen#C2"


BREAKFAST = KITCHEN_ENV.parent / "quantified" / "breakfast.ttl"


@pytest.mark.parametrize("engine", ["native", "pyshacl"])
def test_the_breakfast_example(engine):
    """examples/kitchen/quantified/breakfast.ttl, as the README shows it."""
    code, out, _ = run_cli("check", "--json", "--engine", engine, KITCHEN_ENV, BREAKFAST)
    data = json.loads(out)
    assert code == 1 and not data["satisfied"]
    assert {p["quantifier"]: p["holds"] for p in data["parts"]} == {
        "at least": True, "at most": True, "none": True, "every": False}
    every = next(p for p in data["parts"] if p["quantifier"] == "every")
    assert every["failing"] == [ENV_B] and every["scope_count"] == 3
    goals = "https://w3id.org/kgoal/examples/goals#"
    assert data["matched"] == {goals + "Bowl": [ENV_B], goals + "Cup": [ENV_C1, ENV_C2]}
    assert data["assignment"] == {goals + "Bowl": ENV_B}
    code, out, err = run_cli("plan", KITCHEN_ENV, BREAKFAST)  # the joint strategy plans parts
    assert code == 0 and "pour 0.05 L from M into B" in out, err  # B to 30 % of its 0.5 L
    code, _, err = run_cli("plan", "--strategy", "paper", KITCHEN_ENV, BREAKFAST)
    assert code == 2 and '"every" parts' in err


def test_b_matching_of_thousands_needs_no_deep_recursion():
    """A part asking for 3 000 of 3 001 entities beside a part that can take only the first:
    the last unit is found along a long alternating path, breadth first."""
    entities = list(range(3001))
    matched = b_matching({"many": entities, "first": [0]}, {"many": 3000})
    assert matched["first"] == [0] and len(matched["many"]) == 3000 and 0 not in matched["many"]
    shuffled = {"a": entities[::-1], "b": entities[:2], "c": entities[1:3]}
    matched = b_matching(shuffled, {"a": 2999})
    assert sum(map(len, matched.values())) == 3001


def test_hand_written_goals_round_trip(knowledge):
    """A goal file as people write it reads, writes and reads back to the same goal; the file
    kgoal writes is read back to an isomorphic graph."""
    from kgoal.rdf.goals import read_goal

    texts = [BREAKFAST.read_text(), goal_text(
        part("ex:Bowl", "sh:qualifiedMinCount 1"), part("ex:Cups", "sh:qualifiedMinCount 1 ; "
                                                        "sh:qualifiedMaxCount 3"),
        part("ex:Dirty", "sh:qualifiedMaxCount 0"), part(UNIVERSAL, "sh:qualifiedMaxCount 0"))]
    for text in texts:
        doc = goal_from_graph(Graph().parse(data=text, format="turtle"), knowledge)
        written = goal_to_graph(doc.goal)
        again = goal_from_graph(written, knowledge)
        assert again.goal == doc.goal and again.goal.parts
        assert isomorphic(goal_to_graph(again.goal), written)
    assert read_goal(BREAKFAST, knowledge).goal.describe().count("every entity in") == 1


def test_the_goal_variation_explains_itself_per_part(knowledge, kitchen):
    doc = goal_from_graph(Graph().parse(data=BREAKFAST.read_text(), format="turtle"), knowledge)
    comparison = doc.goal.explain(kitchen, knowledge)
    assert not comparison.holds
    holds = {(r.target.quantifier.value if r.kind == "Part" else "some"): r.holds
             for r in comparison.reasons}
    assert holds == {"some": True, "at least": True, "at most": True, "none": True, "every": False}
    assert "every entity in" in comparison.failing()[0].message
