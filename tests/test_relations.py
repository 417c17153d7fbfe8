"""Relations between goal parts (issue 18, forms 6 and 7): reading and writing them, the verdict
and its reasons, pyshacl's reading of the same files, bad input, and the commands."""

from __future__ import annotations

import json
from decimal import Decimal

import pytest
from helpers import GOALS, KITCHEN_ENV, run_cli
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from rdflib import BNode, Graph, URIRef

from kgoal.check.engines import PyShaclEngine
from kgoal.check.verdict import check
from kgoal.model.environment import Node, build_environment, entity, location
from kgoal.model.errors import GoalFormatError, UnplannableGoalError, VariationError
from kgoal.model.knowledge import short
from kgoal.model.terms import KG
from kgoal.planning.planner import plan
from kgoal.rdf.environment_file import read_environment
from kgoal.rdf.goals import goal_from_graph, goal_to_graph, read_goal, write_goal_file
from kgoal.variations.algebra import (
    CollectionTypeA,
    ConceptVariation,
    EnvironmentVariation,
    InstanceVariation,
    NextTo,
)
from kgoal.variations.relations import MatchedReference, next_to_query, part_relations
from kgoal.world.layout import LayoutError, layout

ENV = "https://w3id.org/kgoal/tests/relations#"
EX = "https://w3id.org/kgoal/examples/goals#"
PREFIXES = f"""@prefix sh:  <http://www.w3.org/ns/shacl#> .
@prefix kg:  <https://w3id.org/kgoal#> .
@prefix env: <{ENV}> .
@prefix ex:  <{EX}> .
"""


def goal_text(cup: str = "", saucer: str = "") -> str:
    """The cup on the saucer: a cup part whose reference is the entity matched to the saucer
    part (a bowl), standing on it."""
    return PREFIXES + f"""
ex:Goal a sh:NodeShape, kg:Goal ;
    sh:targetClass kg:Environment ;
    sh:property [ sh:path kg:hasEntity ; sh:qualifiedValueShape ex:CupOnSaucer ; sh:qualifiedMinCount 1 ] ;
    sh:property [ sh:path kg:hasEntity ; sh:qualifiedValueShape ex:Saucer ; sh:qualifiedMinCount 1 ] .
ex:CupOnSaucer a sh:NodeShape, kg:InstanceVariation ;
    sh:class kg:Cup ;
    sh:property [ sh:path ( kg:location kg:reference ) ; sh:minCount 1 ; sh:node ex:Saucer ] ;
    sh:property [ sh:path ( kg:location kg:relation ) ; sh:hasValue kg:OnTop ] {cup}.
ex:Saucer a sh:NodeShape, kg:InstanceVariation ;
    sh:class kg:Bowl {saucer}.
"""


def with_part(text: str, name: str, body: str) -> str:
    """The goal with one more part, ex:`name`, described by `body`."""
    return text + (f"ex:Goal sh:property [ sh:path kg:hasEntity ; sh:qualifiedValueShape ex:{name} ; "
                   f"sh:qualifiedMinCount 1 ] .\nex:{name} a sh:NodeShape, kg:InstanceVariation ; {body} .\n")


def doc_of(text: str, knowledge, source: str = "goal.ttl"):
    return goal_from_graph(Graph().parse(data=text, format="turtle"), knowledge, source=source)


def on(reference: str, pose: bool = True, x="0", y="0") -> Node:
    """A location on `reference`, standing on top of it, with or without a pose."""
    if pose:
        loc = location(ENV + reference, x=x, y=y)
        return Node(loc.id, loc.types, {**loc.values, KG.relation: (KG.OnTop,)})
    return Node(BNode(), frozenset({KG.Location}),
                {KG.reference: (URIRef(ENV + reference),), KG.relation: (KG.OnTop,)})


def tableware(knowledge, cups: dict[str, Node], bowls: dict[str, Node] | None = None, levels=None):
    """A table T with bowls (on T unless given) and cups on what `cups` says."""
    bowls = bowls if bowls is not None else {"S1": on("T"), "S2": on("T", x="0.3")}
    levels = levels or {}
    nodes = [entity(ENV + "T", KG.Table)]
    nodes += [entity(ENV + b, KG.Bowl, location=loc, contentVolume="0.5",
                     contentLevel=levels.get(b, "0")) for b, loc in bowls.items()]
    nodes += [entity(ENV + c, KG.Cup, location=loc) for c, loc in cups.items()]
    return build_environment(ENV + "K", nodes, knowledge)


def relation_reasons(result, part: str):
    (outcome,) = [o for o in result.outcomes if o.id == EX + part]
    return outcome


# --- form 6: the reference is the entity matched to another part -----------------------------


def test_the_reference_must_be_the_matched_entity(knowledge):
    doc = doc_of(goal_text(saucer="; sh:hasValue env:S1 "), knowledge)
    env = tableware(knowledge, {"C1": on("T"), "C2": on("S2")})
    result = check(env, doc, knowledge)
    assert not result.satisfied
    outcome = relation_reasons(result, "CupOnSaucer")
    assert outcome.entity is None
    messages = [r.message for rel in outcome.relations for r in rel.reasons]
    assert messages == ["C1's reference is T, not the entity matched to Saucer (S1)",
                        "C2's reference is S2, not the entity matched to Saucer (S1)"]
    # plain SHACL reads "the reference satisfies ex:Saucer": C2 on S2 does not either
    assert not check(env, doc, knowledge, PyShaclEngine()).report.shacl_conforms


def test_the_relation_decides_which_cup_and_which_saucer(knowledge):
    doc = doc_of(goal_text(), knowledge)
    env = tableware(knowledge, {"C1": on("T"), "C2": on("S2")})
    result = check(env, doc, knowledge)
    assert result.satisfied
    assert result.assignment == {EX + "CupOnSaucer": ENV + "C2", EX + "Saucer": ENV + "S2"}
    (holds,) = relation_reasons(result, "CupOnSaucer").relations
    assert holds.holds and holds.message == "C2's reference S2 is the entity matched to Saucer"


def test_a_reference_satisfying_the_part_is_not_enough(knowledge):
    """Plain SHACL accepts the cup on S2, which satisfies the saucer part, though S2 is needed
    for the second saucer part; kgoal asks for the entity matched to the part."""
    text = with_part(goal_text(saucer="; sh:property [ sh:path kg:contentLevel ; sh:maxInclusive 0.1 ] "),
                     "Full", "sh:class kg:Bowl ; "
                     "sh:property [ sh:path kg:contentLevel ; sh:minInclusive 0.0 ]")
    doc = doc_of(text, knowledge)
    env = tableware(knowledge, {"C1": on("S1")}, {"S1": on("T")})
    result = check(env, doc, knowledge)
    assert not result.satisfied  # S1 is the only bowl: Saucer and Full cannot both have it
    env = tableware(knowledge, {"C1": on("S1")}, {"S1": on("T"), "S2": on("T", x="0.3")},
                    levels={"S1": "0.2"})
    result = check(env, doc, knowledge)
    assert not result.satisfied  # S1 holds too much for Saucer; the cup is not on S2
    assert check(env, doc, knowledge, PyShaclEngine()).report.shacl_conforms is False


def test_no_assignment_names_the_relation_and_the_pairs_that_meet_it(knowledge):
    """Two cups on the saucer part, one saucer candidate with one cup on it: the second cup's
    relation cannot hold without the first cup's entity."""
    text = with_part(goal_text(saucer="; sh:hasValue env:S1 "), "SecondCup",
                     "sh:class kg:Cup ; "
                     "sh:property [ sh:path ( kg:location kg:reference ) ; sh:node ex:Saucer ]")
    doc = doc_of(text, knowledge)
    env = tableware(knowledge, {"C1": on("S1"), "C2": on("T")})
    result = check(env, doc, knowledge)
    assert not result.satisfied
    unmet = [o for o in result.outcomes if o.entity is None]
    assert len(unmet) == 1  # a minimal reason: one relation, not both
    (relation,) = unmet[0].relations
    assert "holds only for C1 with S1" in relation.message
    assert "distinct entities" in relation.message


def test_a_part_without_relations_keeps_the_matching_explanation(knowledge):
    """No bowl at all: the saucer part is unmet for want of a candidate, not for a relation."""
    doc = doc_of(goal_text(), knowledge)
    env = tableware(knowledge, {"C1": on("T")}, bowls={})
    result = check(env, doc, knowledge)
    kinds = {r.variation: r.kind for r in result.reasons.reasons}
    assert kinds[EX + "Saucer"] == "Unmatched"


def test_form_6_round_trips(knowledge):
    doc = doc_of(goal_text(), knowledge)
    (reference,) = [p for p in doc.goal.instance_variations[0].properties
                    if isinstance(p.variation, MatchedReference)]
    assert reference.variation.part == URIRef(EX + "Saucer")
    again = goal_from_graph(goal_to_graph(doc.goal), knowledge)
    assert again.goal == doc.goal


def test_a_pose_region_relative_to_the_matched_reference(knowledge):
    """A box zone with no reference of its own: the pose relative to whatever the saucer is."""
    doc = doc_of(goal_text(cup="; sh:property [ sh:path ( kg:location kg:pose kg:x ) ; sh:minCount 1 ; "
                               "sh:minInclusive -0.02 ; sh:maxInclusive 0.02 ] "), knowledge)
    centred = tableware(knowledge, {"C1": on("S1", x="0.01")})
    assert check(centred, doc, knowledge).satisfied
    off = tableware(knowledge, {"C1": on("S1", x="0.05")})
    assert not check(off, doc, knowledge).satisfied


# --- states without poses ----------------------------------------------------------------------


def test_a_state_without_poses_is_checked(knowledge, tmp_path):
    path = tmp_path / "no_poses.ttl"
    path.write_text(PREFIXES + """
env:K a kg:Environment ; kg:hasEntity env:T, env:S1, env:C1 .
env:T a kg:Table .
env:S1 a kg:Bowl ; kg:location [ a kg:Location ; kg:reference env:T ; kg:relation kg:OnTop ] .
env:C1 a kg:Cup ; kg:location [ a kg:Location ; kg:reference env:S1 ; kg:relation kg:OnTop ] .
""")
    env = read_environment(path, knowledge)
    assert check(env, doc_of(goal_text(), knowledge), knowledge).satisfied
    with pytest.raises(LayoutError, match="S1 has no pose: its location says only that its "
                                          "reference is T and that it is on top of it"):
        layout(env, knowledge)


def test_a_location_needs_a_pose_or_a_relation(knowledge, tmp_path):
    path = tmp_path / "bare.ttl"
    path.write_text(PREFIXES + """
env:K a kg:Environment ; kg:hasEntity env:T, env:C1 .
env:T a kg:Table .
env:C1 a kg:Cup ; kg:location [ a kg:Location ; kg:reference env:T ] .
""")
    code, _, err = run_cli("check", path, GOALS / "interval.ttl")
    assert code == 2 and "C1's location has no kg:pose" in err and str(path) in err


# --- form 7: next to within d --------------------------------------------------------------------


def near_goal(within: str, of=KG.Bowl) -> EnvironmentVariation:
    bowl = InstanceVariation(iri=URIRef(EX + "Bowlish"), concept=ConceptVariation(KG.Bowl))
    cup = InstanceVariation(iri=URIRef(EX + "CupNearBowl"), concept=ConceptVariation(KG.Cup),
                            relations=(NextTo(URIRef(EX + "Bowlish"), Decimal(within), of),))
    return EnvironmentVariation(URIRef(EX + "Goal"), CollectionTypeA([bowl, cup]))


def test_next_to_round_trips_and_is_measured_in_the_world(knowledge, kitchen, tmp_path):
    path = tmp_path / "near.ttl"
    write_goal_file(near_goal("0.3"), path)
    doc = read_goal(path, knowledge)
    assert doc.goal == near_goal("0.3")
    result = check(kitchen, doc, knowledge)
    assert result.satisfied and result.assignment[EX + "CupNearBowl"] == ENV_KITCHEN + "C1"
    write_goal_file(near_goal("0.2"), path)
    result = check(kitchen, read_goal(path, knowledge), knowledge)
    (relation,) = relation_reasons(result, "CupNearBowl").relations
    assert [r.message for r in relation.reasons] == [
        "C1 is 0.262 m from the entity matched to Bowlish (B), farther than 0.2 m",
        "C2 is 1.518 m from the entity matched to Bowlish (B), farther than 0.2 m"]


ENV_KITCHEN = "https://w3id.org/kgoal/examples/kitchen#"


def test_an_entity_without_a_pose_is_next_to_nothing(knowledge, tmp_path):
    path = tmp_path / "near.ttl"
    write_goal_file(near_goal("5"), path)
    env = tableware(knowledge, {"C1": on("T", pose=False)})
    result = check(env, read_goal(path, knowledge), knowledge)
    (relation,) = relation_reasons(result, "CupNearBowl").relations
    (reason,) = relation.reasons
    assert reason.message == ("C1 has no pose: its location says only that its reference is T and "
                              "that it is on top of it, not where it is; an entity without a pose cannot "
                              "be within 5 m of anything")


def test_a_query_that_is_not_kgoals_is_refused(knowledge, tmp_path):
    path = tmp_path / "near.ttl"
    write_goal_file(near_goal("0.3"), path)
    path.write_text(path.read_text().replace("<= 0.09", "<= 0.9"))
    code, _, err = run_cli("check", KITCHEN_ENV, path)
    assert code == 2 and len(err.strip().splitlines()) == 1
    assert str(path) in err and "is not the query kgoal writes for kg:nextToPart Bowlish" in err


# --- pyshacl reads the same files ------------------------------------------------------------------

places = st.sampled_from(["T", "S1", "S2", "S3"])


@settings(max_examples=30, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(cups=st.lists(places, min_size=1, max_size=3), pinned=st.sampled_from([None, "S1", "S2"]),
       posed=st.booleans())
def test_pyshacl_agrees_on_matched_references(knowledge, cups, pinned, posed):
    """kgoal-satisfied implies pyshacl-conforms; equal when the saucer part has one candidate."""
    saucer = f"; sh:hasValue env:{pinned} " if pinned else ""
    doc = doc_of(goal_text(saucer=saucer), knowledge)
    bowls = {"S1": on("T", posed), "S2": on("T", posed, x="0.3"), "S3": on("S1", posed)}
    env = tableware(knowledge, {f"C{i}": on(p, posed) for i, p in enumerate(cups)}, bowls)
    ours = check(env, doc, knowledge)
    theirs = check(env, doc, knowledge, PyShaclEngine())
    assert ours.satisfied == theirs.satisfied
    if ours.satisfied:
        assert theirs.report.shacl_conforms
    if pinned:
        assert ours.satisfied == theirs.report.shacl_conforms


coordinate = st.sampled_from(["-0.3", "-0.1", "0", "0.1", "0.3"])


@settings(max_examples=8, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(cups=st.lists(st.tuples(st.sampled_from(["T", "S1", "S2"]), coordinate, coordinate, st.booleans()),
                     min_size=1, max_size=2),
       within=st.sampled_from(["0.1", "0.25", "0.5"]), two_bowls=st.booleans())
def test_pyshacl_agrees_on_next_to(knowledge, tmp_path_factory, cups, within, two_bowls):
    """kgoal-satisfied implies pyshacl-conforms. SPARQL measures the pairs whose poses share a
    frame (here every pair: the cups stand on T or on a bowl, the bowls on T), so with a single
    bowl, which is the one candidate of the bowl part, the two readings are equal. (pyshacl
    takes about a second per example here: rdflib runs the query per entity and shape.)"""
    path = tmp_path_factory.mktemp("near") / "near.ttl"
    write_goal_file(near_goal(within), path)
    doc = read_goal(path, knowledge)
    bowls = {"S1": on("T", x="0.2"), **({"S2": on("T", y="0.3")} if two_bowls else {})}
    placed = {f"C{i}": on(r if r in bowls or r == "T" else "T", posed, x, y)
              for i, (r, x, y, posed) in enumerate(cups)}
    env = tableware(knowledge, placed, bowls)
    ours = check(env, doc, knowledge)
    theirs = check(env, doc, knowledge, PyShaclEngine())
    if ours.satisfied:
        assert theirs.report.shacl_conforms
    if not two_bowls:
        assert ours.satisfied == theirs.report.shacl_conforms
    assert ours.satisfied == theirs.satisfied


def test_next_to_query_bounds_the_squared_distance():
    assert "<= 0.0625" in next_to_query(Decimal("0.25"), None)
    assert f"<{KG.Bowl}>" in next_to_query(Decimal("1"), KG.Bowl)


@pytest.mark.parametrize("x, met", [("0.5", True), ("0.5000000000000000001", False),
                                    ("0.4999999999999999999", True)])
def test_next_to_is_exact_on_its_bound_as_sparql_is(knowledge, tmp_path, x, met):
    """A pose a hair beyond the distance is beyond it for both engines: in one frame the
    distance is computed from the decimals (floating point would round 0.5 + 1e-19 to 0.5)."""
    path = tmp_path / "near.ttl"
    write_goal_file(near_goal("0.5"), path)
    doc = read_goal(path, knowledge)
    env = tableware(knowledge, {"C1": on("T", x=x)}, {"S1": on("T")})
    ours, theirs = check(env, doc, knowledge), check(env, doc, knowledge, PyShaclEngine())
    assert ours.satisfied is met and theirs.report.shacl_conforms is met
    if not met:
        (relation,) = relation_reasons(ours, "CupNearBowl").relations
        assert [r.message for r in relation.reasons] == [
            f"C1 is {x} m from the entity matched to Bowlish (S1), farther than 0.5 m"]


# --- bad input: exit 2 with one sentence naming the file and the term ----------------------------


BAD_GOALS = {
    "unknown shape": (goal_text().replace("sh:node ex:Saucer", "sh:node ex:Sauce"),
                      "Sauce is used as a shape, but the file does not describe it"),
    "itself": (goal_text().replace("sh:node ex:Saucer", "sh:node ex:CupOnSaucer"),
               "CupOnSaucer relates to itself"),
    "loop": (goal_text(saucer="; sh:property [ sh:path ( kg:location kg:reference ) ; "
                              "sh:node ex:CupOnSaucer ] "),
             "the parts' references form a loop (CupOnSaucer -> Saucer -> CupOnSaucer)"),
    "elsewhere": (goal_text(saucer="; sh:not ex:CupOnSaucer "),
                  "CupOnSaucer is a part of the goal; another part may name it only as sh:node"),
}


def bad_next_to(within: str) -> str:
    return goal_text().replace(
        "sh:class kg:Cup ;",
        "sh:class kg:Cup ; sh:sparql [ a sh:SPARQLConstraint, kg:NextToVariation ; "
        f"kg:nextToPart ex:Saucer ; kg:within {within} ; sh:select \"SELECT $this WHERE {{ }}\" ] ;")


def every_mug(requirement: str = "sh:property [ sh:path ( kg:location kg:reference ) ; "
                                   "sh:node ex:Saucer ]", scope: str = "sh:class kg:Mug") -> str:
    """The cup on the saucer, and every entity in `scope` meeting `requirement` (by default:
    every mug stands on the entity matched to ex:Saucer), a universal anchored to that part."""
    return goal_text() + (
        "ex:Goal sh:property [ sh:path kg:hasEntity ; sh:qualifiedMaxCount 0 ; "
        f"sh:qualifiedValueShape ex:EveryMug ] .\nex:EveryMug sh:and ( [ {scope} ] "
        f"[ sh:not [ {requirement} ] ] ) .\n")


NESTED = "is a part of the goal; another part may name it only as sh:node"
BAD_GOALS["inside an instance-level sh:or"] = (goal_text(
    cup="; sh:or ( [ sh:property [ sh:path ( kg:location kg:reference ) ; sh:node ex:Saucer ] ] "
        "[ sh:class kg:Mug ] ) "), NESTED)
BAD_GOALS["inside sh:not"] = (goal_text(
    cup="; sh:not [ sh:property [ sh:path ( kg:location kg:reference ) ; sh:node ex:Saucer ] ] "), NESTED)
BAD_GOALS["inside a property's sh:or"] = (goal_text(
    cup="; sh:property [ sh:path ( kg:location kg:reference ) ; "
        "sh:or ( [ sh:node ex:Saucer ] [ sh:class kg:Table ] ) ] "), NESTED)
BAD_GOALS["from a counted part"] = (
    goal_text() + "ex:Goal sh:property [ sh:path kg:hasEntity ; sh:qualifiedMinCount 2 ; "
    "sh:qualifiedValueShape [ sh:class kg:Mug ; sh:property [ sh:path ( kg:location kg:reference ) ; "
    "sh:node ex:Saucer ] ] ] .\n",
    "relates a counted part, or a universal's scope, to another part")
BAD_GOALS["from a universal's scope"] = (
    every_mug(scope="sh:class kg:Mug ; sh:property [ sh:path ( kg:location kg:reference ) ; "
                    "sh:node ex:Saucer ]", requirement="sh:class kg:Cup"),
    "relates a counted part, or a universal's scope, to another part")
BAD_GOALS["to a universal"] = (
    every_mug(requirement="sh:property [ sh:path ( kg:location kg:reference ) ; sh:node ex:EveryMug ]"),
    "EveryMug's requirement relates to EveryMug, which is not a one-entity part")
BAD_GOALS["to a counted part"] = (
    goal_text().replace("sh:qualifiedValueShape ex:Saucer ; sh:qualifiedMinCount 1",
                        "sh:qualifiedValueShape ex:Saucer ; sh:qualifiedMinCount 2"),
    "CupOnSaucer relates to Saucer, a counted or universal part; a relation names one entity")
BAD_GOALS["negative distance"] = (bad_next_to("-0.1"), "has kg:within -0.1, a negative distance")
BAD_GOALS["NaN distance"] = (bad_next_to('"NaN"^^xsd:decimal'), "kg:within")
BAD_GOALS["next to itself"] = (bad_next_to("0.1").replace("kg:nextToPart ex:Saucer",
                                                          "kg:nextToPart ex:CupOnSaucer"),
                               "CupOnSaucer relates to itself")


@pytest.mark.parametrize("name", sorted(BAD_GOALS))
def test_bad_relations_are_refused(name, tmp_path, knowledge):
    text, expected = BAD_GOALS[name]
    if name == "next to itself":  # a valid query, so that the relation itself is what is refused
        own = next_to_query(Decimal("0.1"), KG.Cup).replace('"', '\\"')
        text = text.replace('"SELECT $this WHERE { }"', f'"{own}"')
    path = tmp_path / "goal.ttl"
    path.write_text(text.replace("@prefix ex:", "@prefix xsd: <http://www.w3.org/2001/XMLSchema#> .\n"
                                                "@prefix ex:"))
    code, out, err = run_cli("check", KITCHEN_ENV, path)
    assert code == 2 and out == ""
    assert len(err.strip().splitlines()) == 1 and str(path) in err
    assert expected in err


# --- the commands ---------------------------------------------------------------------------------


def test_check_command_in_process(knowledge, tmp_path):
    env = tableware(knowledge, {"C1": on("T"), "C2": on("S2")})
    env_path, goal_path = tmp_path / "env.ttl", tmp_path / "goal.ttl"
    env.write(env_path, knowledge)
    goal_path.write_text(goal_text())
    code, out, _ = run_cli("check", env_path, goal_path, "--json")
    assert code == 0
    answer = json.loads(out)
    assert answer["assignment"] == {EX + "CupOnSaucer": ENV + "C2", EX + "Saucer": ENV + "S2"}
    goal_path.write_text(goal_text(saucer="; sh:hasValue env:S1 "))
    code, out, _ = run_cli("check", env_path, goal_path)
    assert code == 1
    assert "C1's reference is T, not the entity matched to Saucer (S1)" in out


def test_plan_refuses_a_relation_it_cannot_plan(knowledge, tmp_path):
    """The joint strategy plans the cup onto a saucer (tests/test_planning_relations.py); the
    paper strategy refuses it, and next-to is refused by every strategy."""
    env = tableware(knowledge, {"C1": on("T")})
    doc = doc_of(goal_text(), knowledge)
    with pytest.raises(UnplannableGoalError, match="part CupOnSaucer needs one"):
        plan(env, doc, knowledge, strategy="paper")
    env_path, goal_path = tmp_path / "env.ttl", tmp_path / "goal.ttl"
    env.write(env_path, knowledge)
    goal_path.write_text(goal_text())
    code, out, err = run_cli("plan", "--strategy", "paper", env_path, goal_path)
    assert code == 2 and out == "" and len(err.strip().splitlines()) == 1
    assert "paper strategy does not plan relations between parts: part CupOnSaucer" in err
    code, out, err = run_cli("plan", env_path, goal_path)
    assert code == 0 and "move C1 onto S1" in out, err
    far = tableware(knowledge, {"C1": on("T", x="0.9")})
    with pytest.raises(UnplannableGoalError, match="does not plan next-to relations between parts: "
                                                   "part CupNearBowl needs one"):
        plan(far, goal_from_graph(goal_to_graph(near_goal("0.2")), knowledge), knowledge)


def test_plan_of_a_relation_that_holds_is_satisfied(knowledge, tmp_path):
    env = tableware(knowledge, {"C1": on("S1")})
    env_path, goal_path = tmp_path / "env.ttl", tmp_path / "goal.ttl"
    env.write(env_path, knowledge)
    goal_path.write_text(goal_text())
    code, out, _ = run_cli("plan", env_path, goal_path, "--json")
    assert code == 0 and json.loads(out)["status"] == "satisfied"


def test_goal_format_error_is_the_error_class(knowledge):
    with pytest.raises(GoalFormatError):
        doc_of(BAD_GOALS["itself"][0], knowledge)


def no_poses_kitchen(tmp_path):
    """The bundled kitchen with every pose replaced by "on top of its reference"."""
    import re

    text = re.sub(r"kg:pose \[ a kg:Pose ;[^\]]*\] \]", "kg:relation kg:OnTop ]", KITCHEN_ENV.read_text())
    path = tmp_path / "kitchen_no_poses.ttl"
    path.write_text(text)
    return path


def test_plan_and_run_in_a_state_without_poses(tmp_path):
    path = no_poses_kitchen(tmp_path)
    code, out, _ = run_cli("plan", path, GOALS / "interval.ttl")
    assert code == 0 and "pour 0.18 L from M into B" in out  # pouring needs no place
    code, out, err = run_cli("plan", path, GOALS / "zone.ttl")
    assert code == 2 and out == "" and len(err.strip().splitlines()) == 1
    assert f"{path}: kgoal plan cannot plan where things go in this state: B has no pose" in err
    code, _, err = run_cli("run", path, GOALS / "interval.ttl", "-o", tmp_path / "run")
    assert code == 2 and f"{path}: B has no pose: its location says only that its reference is " \
                         "FrontTable and that it is on top of it, not where it is" in err


def test_next_to_without_a_concept_round_trips_and_a_wrong_one_is_refused(knowledge, tmp_path):
    path = tmp_path / "near.ttl"
    write_goal_file(near_goal("0.3", of=None), path)
    assert read_goal(path, knowledge).goal == near_goal("0.3", of=None)
    with pytest.raises(GoalFormatError, match="next-to query asks for kg:Cup, which is not the "
                                              "concept of Bowlish"):
        part_relations(near_goal("0.3", of=KG.Cup).instance_variations)
    write_goal_file(near_goal("0.3", of=KG.Cup), path)
    with pytest.raises(GoalFormatError, match="is not the query kgoal writes"):
        read_goal(path, knowledge)


def brute_force_satisfied(env, doc, knowledge) -> bool:
    """Some injective assignment of the goal's parts to entities meets every part and every
    matched reference (each part's entity satisfies it, the cup's reference is the saucer's)."""
    import itertools

    parts = doc.goal.instance_variations
    index = {v.iri: i for i, v in enumerate(parts)}
    nodes = list(env.entities.values())
    for chosen in itertools.permutations(nodes, len(parts)):
        if not all(v.contains(n, knowledge) for v, n in zip(parts, chosen, strict=True)):
            continue
        if all(n.value(KG.location).value(KG.reference) == chosen[index[p.variation.part]].id
               for v, n in zip(parts, chosen, strict=True) for p in v.properties
               if isinstance(p.variation, MatchedReference)):
            return True
    return False


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(cups=st.lists(places, min_size=1, max_size=4), levels=st.lists(st.sampled_from(["0", "0.2"]),
                                                                       min_size=3, max_size=3),
       second=st.sampled_from(["Saucer", "Other"]))
def test_check_agrees_with_brute_force(knowledge, cups, levels, second):
    """Two cup parts on saucer parts (the same one or two different ones, each holding at most
    0.1 L) in random tableware: check's verdict is that of every injective assignment tried."""
    text = with_part(with_part(goal_text(saucer="; sh:property [ sh:path kg:contentLevel ; "
                                                "sh:maxInclusive 0.1 ] "),
                               "Other", "sh:class kg:Bowl ; "
                                        "sh:property [ sh:path kg:contentLevel ; sh:maxInclusive 0.1 ]"),
                     "SecondCup", "sh:class kg:Cup ; sh:property [ sh:path ( kg:location kg:reference ) ; "
                                  f"sh:node ex:{second} ]")
    doc = doc_of(text, knowledge)
    assert len(doc.goal.instance_variations) == 4
    bowls = {"S1": on("T"), "S2": on("T", x="0.3"), "S3": on("S1")}
    env = tableware(knowledge, {f"C{i}": on(p) for i, p in enumerate(cups)}, bowls,
                    levels=dict(zip(bowls, levels, strict=True)))
    assert check(env, doc, knowledge).satisfied == brute_force_satisfied(env, doc, knowledge)


def brute_force_with_counted(env, doc, knowledge, least: int) -> bool:
    """brute_force_satisfied, and `least` more distinct bowls (ex:Bowls, the counted part)
    besides the entities the one-entity parts took."""
    import itertools

    parts = doc.goal.instance_variations
    index = {v.iri: i for i, v in enumerate(parts)}
    nodes = list(env.entities.values())
    bowls = [n for n in nodes if KG.Bowl in n.types]
    for chosen in itertools.permutations(nodes, len(parts)):
        if not all(v.contains(n, knowledge) for v, n in zip(parts, chosen, strict=True)):
            continue
        if not all(n.value(KG.location).value(KG.reference) == chosen[index[p.variation.part]].id
                   for v, n in zip(parts, chosen, strict=True) for p in v.properties
                   if isinstance(p.variation, MatchedReference)):
            continue
        if len([b for b in bowls if b not in chosen]) >= least:
            return True
    return False


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(cups=st.lists(places, min_size=1, max_size=3), least=st.integers(1, 3))
def test_relations_beside_a_counted_part_agree_with_brute_force(knowledge, cups, least):
    """The cup on the saucer beside "at least n bowls": one assignment meets the relation and
    gives the counted part n distinct bowls of its own (the solver takes its capacity)."""
    text = goal_text() + ("ex:Goal sh:property [ sh:path kg:hasEntity ; sh:qualifiedValueShape ex:Bowls ; "
                          f"sh:qualifiedMinCount {least} ] .\n"
                          "ex:Bowls a sh:NodeShape, kg:InstanceVariation ; sh:class kg:Bowl .\n")
    doc = doc_of(text, knowledge)
    env = tableware(knowledge, {f"C{i}": on(p) for i, p in enumerate(cups)},
                    {"S1": on("T"), "S2": on("T", x="0.3"), "S3": on("S1")})
    expected = brute_force_with_counted(env, doc, knowledge, least)
    result = check(env, doc, knowledge)
    assert result.satisfied == expected == doc.goal.contains(env, knowledge)
    assert result.reasons.holds == expected
    if expected:
        saucer = result.assignment[EX + "Saucer"]
        assert saucer not in result.matched[EX + "Bowls"] and len(result.matched[EX + "Bowls"]) == least


def test_answers_bound_the_candidates_a_relation_explains(knowledge, tmp_path):
    env = tableware(knowledge, {f"C{i}": on("T") for i in range(5)})
    env_path, goal_path = tmp_path / "env.ttl", tmp_path / "goal.ttl"
    env.write(env_path, knowledge)
    goal_path.write_text(goal_text(saucer="; sh:hasValue env:S1 "))
    code, out, _ = run_cli("check", env_path, goal_path)
    assert code == 1 and out.count("'s reference is T, not the entity matched to Saucer (S1)") == 3
    assert "... and 2 more candidates (--verbose shows all)" in out
    _, out, _ = run_cli("check", env_path, goal_path, "--json")
    (relation,) = [r for r in json.loads(out)["reasons"]["reasons"] if r["kind"] == "Relation"]
    assert [r["kind"] for r in relation["reasons"]] == ["Relation"] * 3 + ["Omitted"]
    assert relation["reasons"][-1]["count"] == 2
    _, out, _ = run_cli("check", env_path, goal_path, "--json", "--all-reasons")
    (relation,) = [r for r in json.loads(out)["reasons"]["reasons"] if r["kind"] == "Relation"]
    assert len(relation["reasons"]) == 5


def test_goal_membership_meets_matched_references(knowledge):
    """The algebra's own membership (EnvironmentVariation.contains) agrees with check."""
    doc = doc_of(goal_text(saucer="; sh:hasValue env:S1 "), knowledge)
    on_s2 = tableware(knowledge, {"C1": on("S2")})
    on_s1 = tableware(knowledge, {"C1": on("S1")})
    assert not doc.goal.contains(on_s2, knowledge) and not check(on_s2, doc, knowledge).satisfied
    assert doc.goal.contains(on_s1, knowledge) and check(on_s1, doc, knowledge).satisfied
    with pytest.raises(VariationError, match="next-to relation is measured between world frames"):
        near_goal("0.3").contains(on_s1, knowledge)


def test_a_pose_without_z_is_not_measured(knowledge, tmp_path):
    """SPARQL needs x, y and z of both poses; kgoal does not fill a missing one with 0."""
    path = tmp_path / "near.ttl"
    write_goal_file(near_goal("5"), path)
    cup = on("T")
    pose = cup.value(KG.pose)
    flat = Node(pose.id, pose.types, {k: v for k, v in pose.values.items() if k != KG.z})
    env = tableware(knowledge, {"C1": Node(cup.id, cup.types, {**cup.values, KG.pose: (flat,)})})
    result = check(env, read_goal(path, knowledge), knowledge)
    (relation,) = relation_reasons(result, "CupNearBowl").relations
    assert relation.reasons[0].message.startswith("C1's pose gives no kg:z; an entity without a pose")
    assert not check(env, read_goal(path, knowledge), knowledge, PyShaclEngine()).report.shacl_conforms


def test_a_part_needing_two_entities_has_each_on_the_saucer(knowledge):
    """The capacities the counting parts will pass: two cups, each on the saucer's entity."""
    from kgoal.check.relations import assign_related
    from kgoal.variations.relations import part_relations as relations_of

    doc = doc_of(goal_text(saucer="; sh:hasValue env:S1 "), knowledge)
    env = tableware(knowledge, {"C1": on("S1"), "C2": on("T"), "C3": on("S1")})
    parts = doc.goal.instance_variations
    candidates = {i: [e for e, n in env.entities.items() if v.contains(n, knowledge)]
                  for i, v in enumerate(parts)}
    cups = next(i for i, v in enumerate(parts) if v.iri == URIRef(EX + "CupOnSaucer"))
    found = assign_related(env, knowledge, candidates, relations_of(parts), ["cups", "saucer"],
                           ["cups", "saucer"], capacity={cups: 2})
    assert found.entities[cups] == (URIRef(ENV + "C1"), URIRef(ENV + "C3"))
    assert [r.entity for r in found.reasons[cups]] == [URIRef(ENV + "C1"), URIRef(ENV + "C3")]


def test_a_part_with_a_relation_that_holds_and_one_that_cannot(knowledge):
    """The cup must stand on the saucer part's entity and be next to the bowl part's; it is on
    the saucer but far from every bowl: the part is unmet for the next-to alone."""
    goal = doc_of(goal_text(saucer="; sh:hasValue env:S1 "), knowledge).goal
    cup, saucer = goal.instance_variations
    far = InstanceVariation(iri=URIRef(EX + "Bowlish"), concept=ConceptVariation(KG.Bowl),
                            entity=URIRef(ENV + "S2"))
    cup = InstanceVariation(iri=cup.iri, concept=cup.concept, properties=cup.properties,
                            relations=(NextTo(far.iri, Decimal("0.01")),))
    goal = EnvironmentVariation(goal.iri, CollectionTypeA([cup, saucer, far]))
    doc = goal_from_graph(goal_to_graph(goal), knowledge)
    env = tableware(knowledge, {"C1": on("S1")})
    result = check(env, doc, knowledge)
    outcome = relation_reasons(result, "CupOnSaucer")
    assert outcome.entity is None
    (failing,) = [r for r in outcome.relations if not r.holds]
    assert "within 0.01 m of the entity matched to Bowlish" in failing.message


# --- a universal anchored to a part: every mug on the saucer matched to ex:Saucer ---------------


def mugs_and_cups(knowledge, cups: dict[str, Node], mugs: dict[str, Node]):
    env = tableware(knowledge, cups, {"S1": on("T"), "S2": on("T", x="0.3"), "S3": on("S1")})
    nodes = list(env.entities.values()) + [entity(ENV + m, KG.Mug, location=loc) for m, loc in mugs.items()]
    return build_environment(ENV + "K", nodes, knowledge)


def brute_force_anchored(env, doc, knowledge) -> bool:
    """Some injective assignment of the one-entity parts meets them and their matched
    references, and every mug (the universal's scope) stands on the saucer's entity."""
    import itertools

    parts = doc.goal.instance_variations
    index = {v.iri: i for i, v in enumerate(parts)}
    (universal,) = doc.goal.parts
    nodes = list(env.entities.values())

    def ref(n):
        return n.value(KG.location).value(KG.reference)
    for chosen in itertools.permutations(nodes, len(parts)):
        if not all(v.contains(n, knowledge) for v, n in zip(parts, chosen, strict=True)):
            continue
        if not all(ref(n) == chosen[index[p.variation.part]].id
                   for v, n in zip(parts, chosen, strict=True) for p in v.properties
                   if isinstance(p.variation, MatchedReference)):
            continue
        saucer = chosen[index[URIRef(EX + "Saucer")]].id
        if all(universal.requirement.contains(n, knowledge) and ref(n) == saucer
               for n in nodes if universal.scope.contains(n, knowledge)):
            return True
    return False


def test_every_mug_on_the_saucer_matched_to_the_part(knowledge):
    doc = doc_of(every_mug(), knowledge)
    together = mugs_and_cups(knowledge, {"C1": on("S2")}, {"M1": on("S2"), "M2": on("S2")})
    assert check(together, doc, knowledge).satisfied and doc.goal.contains(together, knowledge)
    assert check(together, doc, knowledge).assignment[EX + "Saucer"] == ENV + "S2"
    # each mug on some bowl, as SHACL reads sh:node, is not enough: not on the same one
    apart = mugs_and_cups(knowledge, {"C1": on("S2")}, {"M1": on("S2"), "M2": on("S1")})
    result = check(apart, doc, knowledge)
    assert not result.satisfied and not doc.goal.contains(apart, knowledge)
    (universal,) = [p for p in result.reasons.reasons if p.kind == "Universal"]
    saucer = short(URIRef(result.assignment[EX + "Saucer"]))  # a mug is a cup too: S1 or S2
    other = {"S1": "S2", "S2": "S1"}[saucer]
    assert f"'s reference is {other}, not {saucer}, the entity matched to Saucer" in universal.message
    # no mug: the universal holds vacuously, the cup still needs its saucer
    assert check(mugs_and_cups(knowledge, {"C1": on("S1")}, {}), doc, knowledge).satisfied


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(cups=st.lists(places, min_size=1, max_size=3), mugs=st.lists(places, max_size=3))
def test_anchored_universals_agree_with_brute_force(knowledge, cups, mugs):
    """check, the algebra's membership and an enumeration of the assignments agree, and what
    kgoal accepts pyshacl accepts (it reads the anchor as "on some bowl")."""
    doc = doc_of(every_mug(), knowledge)
    env = mugs_and_cups(knowledge, {f"C{i}": on(p) for i, p in enumerate(cups)},
                        {f"M{i}": on(p) for i, p in enumerate(mugs)})
    expected = brute_force_anchored(env, doc, knowledge)
    result = check(env, doc, knowledge)
    assert result.satisfied == expected == doc.goal.contains(env, knowledge)
    assert result.reasons.holds == expected
    if expected:
        assert check(env, doc, knowledge, PyShaclEngine()).satisfied
