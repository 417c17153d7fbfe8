"""Planning: the paper's experiment table, optimality against brute force, preconditions,
unreachability in words, metrics, user skills, and the command line."""

from __future__ import annotations

import json
from decimal import Decimal

import pytest
from brute_force import optimum_duration, optimum_steps
from helpers import ENV_NS, GOALS, KITCHEN_ENV, run_cli
from paper_expectations import expected_cells
from rdflib import URIRef

from kgoal.check.verdict import check
from kgoal.model.environment import build_environment, entity, location
from kgoal.model.terms import KG
from kgoal.planning.experiment import kitchen
from kgoal.planning.planner import PlanStatus, plan
from kgoal.planning.steps import apply_plan, reach_failures
from kgoal.rdf.goals import goal_from_graph, goal_to_graph
from kgoal.variations.algebra import (
    CollectionTypeA,
    ConceptVariation,
    EnvironmentVariation,
    InstanceVariation,
    PropertyVariation,
    closed,
)

CELLS = expected_cells()


def _outcome(result):
    if result.status is PlanStatus.UNREACHABLE:
        return ("unreachable", 0)
    return (result.status.value, len(result.steps))


@pytest.mark.parametrize("cell", CELLS, ids=[c.name for c in CELLS])
def test_experiment_table(cell, knowledge):
    env, doc = kitchen(cell.environment, knowledge), cell.goal(knowledge)
    joint = plan(env, doc, knowledge)
    assert _outcome(joint) == cell.joint
    if joint.status is PlanStatus.PLANNED:  # verified: its effects reach the goal
        assert check(apply_plan(env, joint.steps), doc, knowledge).satisfied
        assert joint.verified
    else:
        assert joint.explanation
    paper = plan(env, doc, knowledge, strategy="paper")
    verified = paper.verified if paper.status is not PlanStatus.UNREACHABLE else False
    assert (*_outcome(paper), verified) == cell.paper
    if paper.status is PlanStatus.PLANNED and not paper.verified:
        assert "independently" in paper.explanation


@pytest.mark.parametrize("cell", CELLS, ids=[c.name for c in CELLS])
def test_joint_plans_are_optimal(cell, knowledge):
    env, doc = kitchen(cell.environment, knowledge), cell.goal(knowledge)
    result = plan(env, doc, knowledge)
    best = optimum_steps(env, doc.goal.instance_variations, knowledge, max_steps=3)
    if result.status is PlanStatus.PLANNED:
        assert len(result.steps) == best
    else:
        assert best is None


@pytest.mark.parametrize("cell", [c for c in CELLS if c.joint[0] == "planned"], ids=lambda c: c.name)
def test_joint_plans_are_optimal_in_duration(cell, knowledge):
    from kgoal.planning.skills import load_skills

    pouring = load_skills(knowledge)[KG.Pouring]
    env, doc = kitchen(cell.environment, knowledge), cell.goal(knowledge)
    result = plan(env, doc, knowledge, metric="duration")
    best = optimum_duration(env, doc.goal.instance_variations, knowledge, float(pouring.duration_base),
                            float(pouring.duration_per_litre), max_steps=len(result.steps) + 1)
    # open bounds: the planner stays 1 mL inside, the linear program 0.1 mL (10 s/L: 0.009 s)
    assert best is not None and float(result.cost) == pytest.approx(best, abs=0.011)


def test_the_papers_three_pour_plan(knowledge):
    (cell,) = [c for c in CELLS if c.name == "C1.3 C2.3 C3.1"]
    result = plan(kitchen(cell.environment, knowledge), cell.goal(knowledge), knowledge)
    assert sorted(s.describe() for s in result.steps) == sorted([
        "pour 0.10 L from M into B", "pour 0.10 L from C1 into B", "pour 0.02 L from C2 into B"])


def test_the_papers_procedure_prints_the_papers_plan_step_by_step(knowledge):
    """III-D: "1) pouring 0.1L from M into B, 2) pouring 0.1L from C1 into B, and, finally,
    3) pouring 0.02L from C2 into B" — equal containers taken in the environment's order."""
    (cell,) = [c for c in CELLS if c.name == "C1.3 C2.3 C3.1"]
    result = plan(kitchen(cell.environment, knowledge), cell.goal(knowledge), knowledge, strategy="paper")
    assert [s.describe() for s in result.steps] == [
        "pour 0.10 L from M into B", "pour 0.10 L from C1 into B", "pour 0.02 L from C2 into B"]
    assert result.verified is True


@pytest.mark.parametrize("cell", [c for c in CELLS if c.name.endswith("C3.2")], ids=lambda c: c.name)
def test_not_achievable_cells_have_no_plan_at_all(cell, knowledge):
    env, doc = kitchen(cell.environment, knowledge), cell.goal(knowledge)
    assert optimum_steps(env, doc.goal.instance_variations, knowledge, max_steps=3) is None
    result = plan(env, doc, knowledge)
    assert result.status is PlanStatus.UNREACHABLE and result.proven is True


def test_a_closed_carton_is_opened_first(knowledge, kitchen):
    from kgoal.rdf.goals import read_goal

    result = plan(kitchen, read_goal(GOALS / "interval.ttl", knowledge), knowledge)
    assert [s.describe() for s in result.steps] == ["open M", "pour 0.18 L from M into B"]
    assert result.cost == 2


def _goal(knowledge, *variations):
    elements = [InstanceVariation(iri=URIRef(f"urn:goal:V{i}"), concept=ConceptVariation(c),
                                  properties=tuple(PropertyVariation(p, v) for p, v in props))
                for i, (c, props) in enumerate(variations)]
    graph = goal_to_graph(EnvironmentVariation(URIRef("urn:goal:G"), CollectionTypeA(elements)))
    return goal_from_graph(graph, knowledge)


def _cups(knowledge, levels, carton=None):
    nodes = [entity("urn:e:T", KG.Table)]
    nodes += [entity(f"urn:e:C{i}", KG.Cup, contentVolume="0.3", contentLevel=lv, isOpen=True,
                     location=location("urn:e:T", x=i)) for i, lv in enumerate(levels, 1)]
    if carton is not None:
        nodes.append(entity("urn:e:M", KG.Carton, contentVolume="1.0", contentLevel=carton,
                            isOpen=False, location=location("urn:e:T", y=1)))
    return build_environment("urn:e:env", nodes, knowledge)


def test_three_cups_of_a_tenth_into_one(knowledge):
    env = _cups(knowledge, ["0.1", "0.1", "0.1"])
    doc = _goal(knowledge, (KG.Cup, [(KG.contentLevel, closed("0.3", "0.3"))]))
    result = plan(env, doc, knowledge)
    assert len(result.steps) == 2 and all(s.skill.iri == KG.Pouring for s in result.steps)
    assert optimum_steps(env, doc.goal.instance_variations, knowledge) == 2


def test_duration_metric_counts_seconds(knowledge):
    env = _cups(knowledge, ["0", "0.12", "0.12"], carton="0.6")
    doc = _goal(knowledge, (KG.Cup, [(KG.contentLevel, closed("0.25", "0.3"))]))
    by_steps = plan(env, doc, knowledge, metric="steps")
    by_time = plan(env, doc, knowledge, metric="duration")
    assert len(by_steps.steps) == 2 and by_steps.cost == 2
    # the least liquid poured is the fastest: open (5 s) and pour 0.13 L (8 s + 1.3 s)
    assert [s.describe() for s in by_time.steps] == ["open M", "pour 0.13 L from M into C2"]
    assert by_time.cost == Decimal("14.30")


def test_interacting_variations_are_planned_jointly(knowledge):
    env = _cups(knowledge, ["0.1", "0.1", "0.2"])
    doc = _goal(knowledge, (KG.Cup, [(KG.contentLevel, closed("0.2", "0.2"))]),
                (KG.Cup, [(KG.contentLevel, closed("0.0", "0.0"))]),
                (KG.Cup, [(KG.contentLevel, closed("0.2", "0.2"))]))
    result = plan(env, doc, knowledge)
    assert len(result.steps) == 1  # pour C1 into C2: both variations at once
    assert optimum_steps(env, doc.goal.instance_variations, knowledge) == 1


UNREACHABLE = [
    ("not enough in the kitchen",
     lambda k: (_cups(k, ["0.1", "0.18", "0.2"]),
                _goal(k, (KG.Cup, [(KG.contentLevel, closed("0.3", "0.3"))]),
                      (KG.Cup, [(KG.contentLevel, closed("0.25", "0.3"))]))),
     "0.48 L in the whole environment, 0.55 L needed"),
    ("capacity below the bound",
     lambda k: (_cups(k, ["0.1", "0.1"]), _goal(k, (KG.Cup, [(KG.contentLevel, closed("0.4", "0.5"))]))),
     "capacity 0.3 L is below the lower bound 0.4 L"),
    ("no entity of the concept",
     lambda k: (_cups(k, ["0.1"]), _goal(k, (KG.Mug, [(KG.contentLevel, closed("0.1", "0.2"))]))),
     "no entity is kg:Mug or a subconcept"),
    ("no skill changes the property",
     lambda k: (_cups(k, ["0.1"]), _goal(k, (KG.Cup, [(KG.width, closed("0.1", "0.2"))]))),
     "no skill changes width"),
]


@pytest.mark.parametrize("make, words", [(m, w) for _, m, w in UNREACHABLE],
                         ids=[u[0] for u in UNREACHABLE])
def test_unreachable_says_why(knowledge, make, words):
    env, doc = make(knowledge)
    result = plan(env, doc, knowledge)
    assert result.status is PlanStatus.UNREACHABLE
    assert words in result.explanation
    assert result.expanded == 0  # proven before any search


USER_SKILL = """
@prefix kg: <https://w3id.org/kgoal#> .
@prefix my: <urn:my:> .
@prefix owl: <http://www.w3.org/2002/07/owl#> .
@prefix rdfs: <http://www.w3.org/2000/01/rdf-schema#> .
@prefix sh: <http://www.w3.org/ns/shacl#> .
my:Ladling a owl:Class ; rdfs:subClassOf kg:Skill ; rdfs:label "ladling" ;
    kg:implements kg:TransferringContents ;
    kg:hasParameter my:from, my:into, my:howMuch ;
    kg:hasEffect my:lowers, my:raises ;
    kg:precondition my:FromReady ;
    kg:durationBase 2 ; kg:durationPerLitre 10 .
my:from a owl:NamedIndividual, kg:SkillParameter ; kg:parameterName "from" ;
    kg:parameterType kg:Container ; kg:parameterOrder 1 .
my:into a owl:NamedIndividual, kg:SkillParameter ; kg:parameterName "into" ;
    kg:parameterType kg:Container ; kg:parameterOrder 2 .
my:howMuch a owl:NamedIndividual, kg:SkillParameter ; kg:parameterName "amount" ;
    kg:parameterType kg:NonNegativeNumber ; kg:parameterOrder 3 .
my:lowers a owl:NamedIndividual, kg:Effect ; kg:onParameter my:from ; kg:onProperty kg:contentLevel ;
    kg:direction kg:Decrease ; kg:byParameter {by} .
my:raises a owl:NamedIndividual, kg:Effect ; kg:onParameter my:into ; kg:onProperty kg:contentLevel ;
    kg:direction kg:Increase ; kg:byParameter my:howMuch .
my:FromReady a sh:NodeShape ; kg:forParameter my:from ; sh:class kg:Container ; {shape} .
"""


def _user_module(tmp_path, by="my:howMuch", shape="sh:property [ sh:path kg:isOpen ; sh:hasValue true ]",
                 name="my_skills.ttl"):
    path = tmp_path / name
    path.write_text(USER_SKILL.replace("{by}", by).replace("{shape}", shape))
    return path


def test_a_users_skill_is_found_and_used(tmp_path):
    module = _user_module(tmp_path)
    code, out, _ = run_cli("skills", "--property", "kg:contentLevel", "--ontology", module)
    assert code == 0 and "Ladling(from: kg:Container, into: kg:Container" in out
    code, out, _ = run_cli("plan", "--json", "--metric", "duration", "--ontology", module,
                           KITCHEN_ENV, GOALS / "interval.ttl")
    data = json.loads(out)
    assert code == 0 and data["status"] == "planned"
    assert data["steps"][-1]["skill"] == "urn:my:Ladling"  # 2 s base beats pouring's 8 s


def test_cli_plan_json_contract():
    code, out, _ = run_cli("plan", "--json", KITCHEN_ENV, GOALS / "interval.ttl")
    data = json.loads(out)
    assert code == 0 and data["status"] == "planned" and data["cost"] == "2"
    assert data["steps"] == [
        {"skill": str(KG.OpeningContainer), "parameters": {"container": ENV_NS + "M"}},
        {"skill": str(KG.Pouring), "parameters": {"amount": "0.18", "source": ENV_NS + "M",
                                                  "target": ENV_NS + "B"}},
    ]
    code, out, _ = run_cli("plan", "--json", KITCHEN_ENV, GOALS / "fixed.ttl")
    assert code == 0 and json.loads(out)["status"] == "satisfied"
    code, out, _ = run_cli("plan", "--json", KITCHEN_ENV, GOALS / "empty.ttl")
    data = json.loads(out)
    assert code == 1 and data["status"] == "unreachable" and data["explanation"]


def test_cli_plan_text():
    code, out, _ = run_cli("plan", KITCHEN_ENV, GOALS / "interval.ttl")
    assert code == 0
    assert "1. open M" in out and "2. pour 0.18 L from M into B" in out and "cost 2" in out


@pytest.mark.parametrize("argv, words", [
    (["--metric", "fast"], "unknown metric 'fast'"),
    (["--strategy", "magic"], "unknown strategy 'magic'"),
])
def test_cli_plan_bad_options(argv, words):
    code, out, err = run_cli("plan", *argv, KITCHEN_ENV, GOALS / "interval.ttl")
    assert code == 2 and out == "" and words in err and err.count("\n") == 1


def test_cli_plan_on_an_invalid_environment(tmp_path):
    bad = tmp_path / "bad.ttl"
    bad.write_text(KITCHEN_ENV.read_text().replace("kg:contentLevel 0.60", "kg:contentLevel 1.60"))
    code, _, err = run_cli("plan", bad, GOALS / "interval.ttl")
    assert code == 2 and "above its contentVolume" in err


def test_cli_plan_with_a_broken_user_skill(tmp_path):
    wrong_parameter = _user_module(tmp_path, by="my:nothing")
    code, _, err = run_cli("plan", "--ontology", wrong_parameter, KITCHEN_ENV, GOALS / "interval.ttl")
    assert code == 2 and "names parameter nothing, which is not one of the skill's parameters" in err
    malformed = _user_module(tmp_path, shape='sh:property [ sh:path kg:isOpen ; sh:pattern "x" ]',
                             name="malformed.ttl")
    code, _, err = run_cli("plan", "--ontology", malformed, KITCHEN_ENV, GOALS / "interval.ttl")
    assert code == 2 and "precondition" in err and "sh:pattern" in err


KITCHEN_PLANS = {
    "fixed": ("satisfied", 0), "two_cups": ("satisfied", 0), "union_met": ("satisfied", 0),
    "intersection": ("satisfied", 0), "concept_generalised": ("satisfied", 0),
    "zone": ("satisfied", 0),
    "interval": ("planned", 2), "union": ("planned", 2), "negation": ("planned", 2),
    "open_carton": ("planned", 1), "bowl_from_cup": ("planned", 1), "cup_by_the_bowl": ("planned", 1),
    "zone_back_table": ("unreachable", 0),  # the back table is beyond the Panda's reach
    "empty": ("unreachable", 0), "competing": ("unreachable", 0), "concept_exact": ("unreachable", 0),
}


@pytest.mark.parametrize("name", sorted(KITCHEN_PLANS))
def test_every_kitchen_goal_plans(name, knowledge, kitchen):
    from kgoal.rdf.goals import read_goal

    doc = read_goal(GOALS / f"{name}.ttl", knowledge)
    result = plan(kitchen, doc, knowledge)
    assert (result.status.value, len(result.steps)) == KITCHEN_PLANS[name]
    if result.status is PlanStatus.PLANNED:
        assert check(apply_plan(kitchen, result.steps), doc, knowledge).satisfied
    if result.status is PlanStatus.UNREACHABLE:
        assert result.explanation


def test_moving_into_a_zone_costs_by_distance(knowledge, kitchen):
    from kgoal.rdf.goals import read_goal

    # a robot that declares no reach (nor gripper opening) constrains nothing: the back table
    # can be served, and the bowl carried
    panda = URIRef(ENV_NS + "Panda")
    unbounded = kitchen.with_value(panda, KG.reach, None).with_value(panda, KG.gripperOpening, None)
    result = plan(unbounded, read_goal(GOALS / "zone_back_table.ttl", knowledge), knowledge,
                  metric="duration")
    (step,) = result.steps
    assert step.skill.iri == KG.PickAndPlace
    assert step.describe() == "move B onto BackTable at (x=0.10, y=0.12, z=0.0)"
    # 6 s + 5 s/m x 1.507 m: the back table stands 1.5 m behind and its top 0.15 m higher
    assert result.cost == Decimal("13.535")


def test_out_of_reach_a_container_is_carried_closer_and_a_far_place_is_refused(knowledge, kitchen):
    from kgoal.rdf.environment_file import read_environment
    from kgoal.rdf.goals import read_goal

    far = read_environment(KITCHEN_ENV.parent / "kitchen_far_carton.ttl", knowledge)
    result = plan(far, read_goal(GOALS / "interval.ttl", knowledge), knowledge)
    first, *rest = result.steps
    assert first.skill.iri == KG.PickAndPlace and first.argument("object") == URIRef(ENV_NS + "M")
    assert [s.describe() for s in rest] == ["open M", "pour 0.18 L from M into B"]
    # the carton ends within the 0.8 x 0.855 m that pouring allows, on the front table
    moved = apply_plan(far, (first,))
    assert reach_failures(moved, rest[-1]) == []
    assert reach_failures(far, rest[-1])[0].describe() == (
        "M is 0.77 m from Panda, further than the 0.684 m Pouring allows for its source")
    refused = plan(kitchen, read_goal(GOALS / "zone_back_table.ttl", knowledge), knowledge)
    assert refused.status is PlanStatus.UNREACHABLE
    assert "out of reach: the destination is 1.99 m from Panda" in refused.explanation


def test_skills_may_have_more_effects_than_their_action(knowledge):
    from kgoal.planning.skills import load_skills

    skills = load_skills(knowledge)
    transferring = {KG.contentLevel}
    assert [e.prop for e in skills[KG.Scooping].side_effects(transferring)] == [KG.isDirty]
    assert skills[KG.Pouring].side_effects(transferring) == []


def test_interchangeable_cups_are_pruned_without_losing_the_optimum(knowledge):
    env = _cups(knowledge, ["0.1", "0.1", "0.1", "0.1"])
    doc = _goal(knowledge, (KG.Cup, [(KG.contentLevel, closed("0.3", "0.3"))]),
                (KG.Cup, [(KG.contentLevel, closed("0", "0"))]))
    result = plan(env, doc, knowledge)
    assert len(result.steps) == optimum_steps(env, doc.goal.instance_variations, knowledge) == 2
    assert result.verified


def test_planner_is_another_name_for_strategy():
    """The issue's `--planner joint|paper|kairos` and the README's `--strategy` are one option."""
    by_strategy = run_cli("plan", KITCHEN_ENV, GOALS / "interval.ttl", "--strategy", "joint", "--json")
    by_planner = run_cli("plan", KITCHEN_ENV, GOALS / "interval.ttl", "--planner", "joint", "--json")
    assert by_strategy[0] == 0 and by_planner == by_strategy
    code, _, err = run_cli("plan", KITCHEN_ENV, GOALS / "interval.ttl", "--planner", "astar")
    assert code == 2 and "unknown strategy 'astar'; choose one of joint, paper, kairos" in err
