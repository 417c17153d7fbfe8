"""Plans the arm can carry out, as far as the planner knows without simulating: grasps no wider
than the robot's gripper, no step that a run saw fail (avoid), and scooping with its side
effect. Every plan here is also checked by applying its effects."""

from __future__ import annotations

import json
from decimal import Decimal

import pytest
from helpers import ENV_NS, GOALS, ROOT, run_cli
from paper_expectations import expected_cells
from rdflib import URIRef

from kgoal.check.verdict import check
from kgoal.model.environment import build_environment, entity, location
from kgoal.model.errors import KGoalError
from kgoal.model.terms import KG
from kgoal.planning.avoid import Avoided, first_match
from kgoal.planning.experiment import kitchen as experiment_kitchen
from kgoal.planning.grasp import grasp_failures, width_across
from kgoal.planning.planner import PlanStatus, plan
from kgoal.planning.steps import apply_plan
from kgoal.rdf.environment_file import read_environment
from kgoal.rdf.goals import goal_from_graph, goal_to_graph, read_goal
from kgoal.variations.algebra import (
    CollectionTypeA,
    ConceptVariation,
    EnvironmentVariation,
    Fixed,
    InstanceVariation,
    PropertyVariation,
    closed,
)
from kgoal.world.layout import Shape, solid

JAM = ROOT / "examples" / "jam"
JAM_NS = "https://w3id.org/kgoal/examples/jam#"
E = "urn:e:"
STRATEGIES = ("joint", "paper")


def _iri(name: str) -> URIRef:
    return URIRef(E + name)


def _goal(knowledge, *variations):
    """A goal of instance variations, each (concept or entity, [(property, variation)])."""
    elements = []
    for i, (what, props) in enumerate(variations):
        pinned = not isinstance(what, URIRef)  # a name pins that entity, an IRI is a concept
        elements.append(InstanceVariation(
            iri=URIRef(f"urn:goal:V{i}"), concept=None if pinned else ConceptVariation(what),
            entity=_iri(what) if pinned else None,
            properties=tuple(PropertyVariation(p, v) for p, v in props)))
    graph = goal_to_graph(EnvironmentVariation(URIRef("urn:goal:G"), CollectionTypeA(elements)))
    return goal_from_graph(graph, knowledge)


def _cup_wants(knowledge, name="C", low="0.05", high="0.1"):
    return _goal(knowledge, (name, [(KG.contentLevel, closed(low, high))]))


def _table(knowledge, *nodes, gripper: str | None = "0.08"):
    """A table with the given containers on it and a robot (with a gripper opening if given)."""
    robot = entity(E + "R", KG.Robot, **({"gripperOpening": gripper} if gripper else {}))
    return build_environment(E + "env", [entity(E + "T", KG.Table), robot, *nodes], knowledge)


def _container(name, concept, volume, level, is_open=True, x=0.0):
    return entity(E + name, concept, contentVolume=volume, contentLevel=level, isOpen=is_open,
                  location=location(E + "T", x=x))


def _bowl_carton_cup(knowledge, carton=True, gripper="0.08"):
    nodes = [_container("B", KG.Bowl, "0.5", "0.1", x=0.1), _container("C", KG.Cup, "0.3", "0.0", x=0.3)]
    if carton:
        nodes.append(_container("M", KG.Carton, "1.0", "0.6", is_open=False, x=-0.2))
    return _table(knowledge, *nodes, gripper=gripper)


def _verified(env, doc, knowledge, result, avoid=()):
    """The plan reaches the goal by its effects, grasps nothing too wide, repeats no failure."""
    assert result.status is PlanStatus.PLANNED and result.verified
    assert check(apply_plan(env, result.steps), doc, knowledge).satisfied
    state = env
    for step in result.steps:
        assert first_match(avoid, step) is None
        assert grasp_failures(state, step, knowledge) == []
        state = apply_plan(state, (step,))


def _described(result) -> list[str]:
    return [s.describe() for s in result.steps]


# --- grasps ----------------------------------------------------------------------------------


def test_the_width_across_is_what_the_simulators_solids_give(knowledge):
    env = _bowl_carton_cup(knowledge)
    for name in ("B", "C", "M"):
        node = env.entities[_iri(name)]
        body = solid(node.id, node, knowledge)
        expected = body.size[0] if body.shape is Shape.CYLINDER else min(body.size[:2])
        assert float(width_across(node, knowledge)) == pytest.approx(expected)
    tray = entity(E + "Tray", KG.Object, width="0.3", depth="0.05", height="0.02")
    assert width_across(tray, knowledge) == Decimal("0.05")  # the smaller horizontal side


def test_a_bowl_too_wide_for_the_gripper_is_not_poured_from(knowledge):
    env, doc = _bowl_carton_cup(knowledge), _cup_wants(knowledge)
    result = plan(env, doc, knowledge)
    assert _described(result) == ["open M", "pour 0.05 L from M into C"]
    _verified(env, doc, knowledge, result)


def test_without_a_gripper_opening_nothing_is_too_wide(knowledge):
    env, doc = _bowl_carton_cup(knowledge, gripper=None), _cup_wants(knowledge)
    result = plan(env, doc, knowledge)
    assert [s.argument("source") for s in result.steps] == [_iri("B")]
    _verified(env, doc, knowledge, result)


def test_when_only_the_bowl_could_serve_the_goal_is_unreachable_in_words(knowledge):
    env, doc = _bowl_carton_cup(knowledge, carton=False), _cup_wants(knowledge)
    result = plan(env, doc, knowledge)
    assert result.status is PlanStatus.UNREACHABLE
    assert result.explanation == ("no sequence of skills reaches the goal; no grasp of B: 12.3 cm "
                                  "across is wider than the 8 cm gripper of R")


def test_the_kitchen_bowl_cannot_be_carried(knowledge, kitchen):
    result = plan(kitchen, read_goal(GOALS / "zone_back_table.ttl", knowledge), knowledge)
    assert result.status is PlanStatus.UNREACHABLE
    assert "no grasp of B: 12.3 cm across is wider than the 8 cm gripper of Panda" in result.explanation
    # without the gripper's opening the planner would carry it (and the arm would fail)
    free = kitchen.with_value(URIRef(ENV_NS + "Panda"), KG.gripperOpening, None)
    free = free.with_value(URIRef(ENV_NS + "Panda"), KG.reach, None)
    carried = plan(free, read_goal(GOALS / "zone_back_table.ttl", knowledge), knowledge)
    assert [s.skill.iri for s in carried.steps] == [KG.PickAndPlace]


def test_pouring_into_the_bowl_needs_no_grasp_of_it(knowledge, kitchen):
    doc = read_goal(GOALS / "interval.ttl", knowledge)
    result = plan(kitchen, doc, knowledge)
    assert _described(result) == ["open M", "pour 0.18 L from M into B"]
    _verified(kitchen, doc, knowledge, result)


# --- avoid -----------------------------------------------------------------------------------


def _three_cups(knowledge):
    cups = [_container(f"C{i}", KG.Cup, "0.3", level, x=0.1 * i)
            for i, level in enumerate(("0.1", "0.1", "0.0"), 1)]
    return _table(knowledge, *cups)


@pytest.mark.parametrize("strategy", STRATEGIES)
@pytest.mark.parametrize("failed", ["C1", "C2"])
def test_an_avoided_pour_is_replaced_by_another(knowledge, strategy, failed):
    env, doc = _three_cups(knowledge), _cup_wants(knowledge, "C3")
    avoid = [Avoided(KG.Pouring, (("source", _iri(failed)), ("target", _iri("C3"))), "it slipped")]
    result = plan(env, doc, knowledge, strategy=strategy, avoid=avoid)
    other = _iri("C2" if failed == "C1" else "C1")
    assert [s.argument("source") for s in result.steps] == [other]
    _verified(env, doc, knowledge, result, avoid)
    assert result.to_json()["avoided"] == [{
        "skill": str(KG.Pouring), "parameters": {"source": E + failed, "target": E + "C3"},
        "reason": "it slipped"}]


@pytest.mark.parametrize("strategy", STRATEGIES)
def test_amounts_do_not_matter_and_the_reason_is_given(knowledge, strategy):
    env = _table(knowledge, _container("C1", KG.Cup, "0.3", "0.1"), _container("C2", KG.Cup, "0.3", "0.0"))
    doc = _cup_wants(knowledge, "C2")
    first = plan(env, doc, knowledge, strategy=strategy)
    (step,) = first.steps
    failed = Avoided.of(step, "C1 is 12.0 cm wide, too wide for the gripper")
    assert failed.bindings == (("source", _iri("C1")), ("target", _iri("C2")))
    result = plan(env, doc, knowledge, strategy=strategy, avoid=[failed])
    assert result.status is PlanStatus.UNREACHABLE
    assert result.explanation.endswith(
        "every plan left needs a pour from C1 into C2, which failed: C1 is 12.0 cm wide, too wide for the "
        "gripper")


def test_an_avoided_opening_drops_the_pours_that_need_it(knowledge, kitchen):
    doc = read_goal(GOALS / "interval.ttl", knowledge)
    avoid = [Avoided(KG.OpeningContainer, (("container", URIRef(ENV_NS + "M")),), "the cap is stuck")]
    result = plan(kitchen, doc, knowledge, avoid=avoid)
    # the carton stays closed; the cups cannot fill the bowl to 0.28 L and B cannot be held
    assert result.status is PlanStatus.UNREACHABLE
    assert "opening M, which failed: the cap is stuck" in result.explanation


def test_avoid_takes_avoided_steps_only(knowledge, kitchen):
    with pytest.raises(KGoalError, match="avoid takes Avoided steps"):
        plan(kitchen, _cup_wants(knowledge), knowledge, avoid=[("Pouring", "B")])
    with pytest.raises(KGoalError, match="binds entities only"):
        Avoided(KG.Pouring, (("amount", Decimal("0.1")),), "no")


CELLS = [c for c in expected_cells() if c.joint[0] == "planned"]


@pytest.mark.parametrize("cell", CELLS, ids=[c.name for c in CELLS])
def test_avoiding_a_planned_step_costs_at_least_as_much_and_still_verifies(cell, knowledge):
    """An oracle for avoid: fewer moves never make the optimum cheaper, and the plan found
    without them still reaches the goal by its effects."""
    env, doc = experiment_kitchen(cell.environment, knowledge), cell.goal(knowledge)
    first = plan(env, doc, knowledge)
    avoid = [Avoided.of(first.steps[0], "failed in the test")]
    again = plan(env, doc, knowledge, avoid=avoid)
    if again.status is PlanStatus.PLANNED:
        assert again.cost >= first.cost
        _verified(env, doc, knowledge, again, avoid)
    else:
        assert "which failed: failed in the test" in again.explanation


# --- scooping --------------------------------------------------------------------------------


def test_jam_is_scooped_into_the_bowl(knowledge):
    env = read_environment(JAM / "jam.ttl", knowledge)
    doc = read_goal(JAM / "goals" / "jam_in_bowl.ttl", knowledge)
    result = plan(env, doc, knowledge)
    assert _described(result) == ["scoop 0.01 L with S from J into B"]
    _verified(env, doc, knowledge, result)
    after = apply_plan(env, result.steps)
    assert after.entities[URIRef(JAM_NS + "S")].value(KG.isDirty) is True  # the side effect
    assert after.entities[URIRef(JAM_NS + "J")].value(KG.contentLevel) == Decimal("0.29")


def test_the_jam_plan_on_the_command_line(tmp_path):
    code, out, _ = run_cli("plan", "--json", JAM / "jam.ttl", JAM / "goals" / "jam_in_bowl.ttl")
    assert code == 0
    result = json.loads(out)
    assert result["status"] == "planned" and result["verified"] is True
    assert result["steps"] == [{"skill": str(KG.Scooping), "parameters": {
        "amount": "0.01", "source": JAM_NS + "J", "target": JAM_NS + "B", "utensil": JAM_NS + "S"}}]


def test_a_jar_is_not_poured_from(knowledge):
    jam = read_environment(JAM / "jam.ttl", knowledge)
    env = build_environment(jam.iri, [n for k, n in jam.entities.items() if k != URIRef(JAM_NS + "S")],
                            knowledge)  # no spoon: only pouring could fill the bowl
    result = plan(env, read_goal(JAM / "goals" / "jam_in_bowl.ttl", knowledge), knowledge)
    assert result.status is PlanStatus.UNREACHABLE
    assert result.explanation == "no sequence of skills reaches the goal"


@pytest.mark.parametrize("strategy", ["joint"])
def test_a_clean_spoon_is_not_kept_by_scooping(knowledge, strategy):
    env = read_environment(JAM / "jam.ttl", knowledge)
    doc = read_goal(JAM / "goals" / "jam_with_clean_spoon.ttl", knowledge)
    result = plan(env, doc, knowledge, strategy=strategy)
    assert result.status is PlanStatus.UNREACHABLE
    assert result.explanation.startswith(
        "no sequence of skills reaches the goal; Scooping leaves S with isDirty true and no skill sets it "
        "back to false, as CleanSpoon needs")
    code, out, _ = run_cli("plan", "--json", JAM / "jam.ttl", JAM / "goals" / "jam_with_clean_spoon.ttl")
    assert code == 1 and "no skill sets it back to false" in json.loads(out)["explanation"]


def test_a_dirty_spoon_that_must_be_clean_is_proven_unreachable(knowledge):
    env = read_environment(JAM / "jam.ttl", knowledge).with_value(URIRef(JAM_NS + "S"), KG.isDirty, True)
    doc = _goal(knowledge, (KG.Spoon, [(KG.isDirty, Fixed(False))]))
    result = plan(env, doc, knowledge)
    assert result.status is PlanStatus.UNREACHABLE and result.expanded == 0
    assert result.explanation.endswith("no skill makes S's isDirty false (S has true)")


def _milk_cup_spoon_bowl(knowledge):
    nodes = [_container("C", KG.Cup, "0.3", "0.2", x=0.1), _container("B", KG.Bowl, "0.5", "0.0", x=0.3),
             entity(E + "S", KG.Spoon, isDirty=False, location=location(E + "T"))]
    return _table(knowledge, *nodes)


@pytest.mark.parametrize("low, high, skill", [
    ("0.004", "0.004", KG.Scooping),  # a spoonful: 6 s + 400 s/L x 0.004 L = 7.6 s, a pour 8.04 s
    ("0.1", "0.1", KG.Pouring),  # 0.1 L: a pour 9 s, scooping 46 s
])
def test_pouring_or_scooping_whichever_is_cheaper(knowledge, low, high, skill):
    env = _milk_cup_spoon_bowl(knowledge)
    doc = _goal(knowledge, ("B", [(KG.contentLevel, closed(low, high))]))
    result = plan(env, doc, knowledge, metric="duration")
    assert [s.skill.iri for s in result.steps] == [skill]
    _verified(env, doc, knowledge, result)


def test_scooping_is_left_out_without_a_spoon(knowledge):
    env = _table(knowledge, _container("C", KG.Cup, "0.3", "0.2"), _container("B", KG.Bowl, "0.5", "0.0"))
    doc = _goal(knowledge, ("B", [(KG.contentLevel, closed("0.004", "0.004"))]))
    result = plan(env, doc, knowledge, metric="duration")
    assert [s.skill.iri for s in result.steps] == [KG.Pouring]


WASHING = """
@prefix kg: <https://w3id.org/kgoal#> .
@prefix my: <urn:my:> .
@prefix owl: <http://www.w3.org/2002/07/owl#> .
@prefix rdfs: <http://www.w3.org/2000/01/rdf-schema#> .
my:Washing a owl:Class ; rdfs:subClassOf kg:Skill ; rdfs:label "washing" ;
    kg:hasParameter my:washed ; kg:hasEffect my:cleans ; kg:durationBase 20 .
my:washed a owl:NamedIndividual, kg:SkillParameter ; kg:parameterName "utensil" ;
    kg:parameterType kg:Utensil ; kg:parameterOrder 1 ; kg:grasped true .
my:cleans a owl:NamedIndividual, kg:Effect ; kg:onParameter my:washed ; kg:onProperty kg:isDirty ;
    kg:direction kg:Assign ; kg:toValue false .
"""


def test_a_skill_that_cleans_the_spoon_makes_the_clean_spoon_goal_reachable(tmp_path):
    module = tmp_path / "washing.ttl"
    module.write_text(WASHING)
    code, out, _ = run_cli("plan", "--json", "--ontology", module, JAM / "jam.ttl",
                           JAM / "goals" / "jam_with_clean_spoon.ttl")
    result = json.loads(out)
    assert code == 0 and result["verified"] is True
    assert [s["skill"] for s in result["steps"]] == [str(KG.Scooping), "urn:my:Washing"]
