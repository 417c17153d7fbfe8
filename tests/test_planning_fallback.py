"""The default planner's boundary (`fragment.outside_joint`) and what it does past it.

Inside the boundary are all the bundled examples and every user effect form the joint search
plans with; each case outside it is declared as a user would (a module with a skill, and its
precondition shape) and planned with: Kairos plans what it can encode and the answer says so
(text and JSON), a search that cannot decide never claims a proof, and without Kairos the
planner says it cannot decide in one sentence instead of answering "unreachable".
"""

from __future__ import annotations

import glob
import json
from pathlib import Path

import pytest
from helpers import run_cli
from rdflib import URIRef
from test_planning_effects import ENV, GOAL, PREFIXES, SKILLS, _skill

import kgoal.planning.fallback as fallback
from kgoal.model.terms import KG
from kgoal.planning.fragment import outside_joint
from kgoal.planning.kairos import KairosMissing
from kgoal.planning.skills import Effect, Parameter, SkillDefinition, load_skills
from kgoal.rdf.environment_file import read_environment
from kgoal.rdf.goals import read_goal
from kgoal.rdf.ontology import load_knowledge
from kgoal.variations.algebra import Fixed, InstanceVariation, Negation, PropertyVariation

EXAMPLES = Path(__file__).resolve().parent.parent / "examples"

# a tap that only tops up a cup already a third full: a precondition on a level skills change
TOPPING_UP = _skill("ToppingUp", [("topCup", "cup", "kg:Cup"),
                                  ("topAmount", "amount", "kg:NonNegativeNumber")],
                    ["kg:onParameter my:topCup ; kg:onProperty kg:contentLevel ; "
                     "kg:direction kg:Increase ; kg:byParameter my:topAmount"]).replace(
    "kg:durationBase 3 .", "kg:durationBase 3 ; kg:precondition my:TopCupStarted .") + """
my:TopCupStarted a <http://www.w3.org/ns/shacl#NodeShape>, kg:InstanceVariation ; kg:forParameter my:topCup ;
    <http://www.w3.org/ns/shacl#property> [ <http://www.w3.org/ns/shacl#path> kg:contentLevel ;
                                             <http://www.w3.org/ns/shacl#minInclusive> 0.1 ] .
"""
RELABELLING = _skill("Relabelling", [("relabelled", "cup", "kg:Cup")],
                     ["kg:onParameter my:relabelled ; kg:onProperty rdf:type ; "
                      "kg:direction kg:Assign ; kg:toValue kg:Bowl"])
ENLARGING = _skill("Enlarging", [("enlarged", "cup", "kg:Cup")],
                   ["kg:onParameter my:enlarged ; kg:onProperty kg:contentVolume ; "
                    "kg:direction kg:Assign ; kg:toValue 1.0"])
RDF_PREFIX = "@prefix rdf: <http://www.w3.org/1999/02/22-rdf-syntax-ns#> .\n"

CUP_GOAL = ("sh:class kg:Cup ; sh:property [ sh:path kg:contentLevel ; sh:minInclusive 0.28 ; "
            "sh:maxInclusive 0.3 ]")


def _files(tmp_path, skill: str, levels, shape: str):
    module = tmp_path / "my_skill.ttl"
    module.write_text(PREFIXES + RDF_PREFIX + skill)
    env = tmp_path / "env.ttl"
    env.write_text(ENV.replace("{c1}", levels[0]).replace("{c2}", levels[1]))
    goal = tmp_path / "goal.ttl"
    goal.write_text(GOAL.replace("{shape}", shape))
    return module, env, goal


def _outside(module, env, goal) -> tuple[str, ...]:
    knowledge = load_knowledge([module])
    doc = read_goal(goal, knowledge)
    return outside_joint(read_environment(env, knowledge), doc.goal.instance_variations, knowledge,
                         load_skills(knowledge).values())


@pytest.fixture
def no_kairos(monkeypatch):
    def missing(request):
        raise KairosMissing("the kairos strategy needs the optional extra: pip install 'kgoal[kairos]'")
    monkeypatch.setattr(fallback, "kairos_plan", missing)


def test_every_bundled_example_and_user_effect_form_is_inside(tmp_path):
    knowledge = load_knowledge()
    skills = load_skills(knowledge).values()
    checked = 0
    for folder in ("kitchen", "jam"):
        for env_file in glob.glob(str(EXAMPLES / folder / "*.ttl")):
            env = read_environment(env_file, knowledge)
            for goal in glob.glob(str(EXAMPLES / folder / "goals" / "*.ttl")):
                variations = read_goal(goal, knowledge).goal.instance_variations
                assert outside_joint(env, variations, knowledge, skills) == (), goal
                checked += 1
    assert checked >= 20
    for form, text in SKILLS.items():
        module = tmp_path / f"{form.replace(' ', '_')}.ttl"
        module.write_text(PREFIXES + text)
        mine = load_knowledge([module])
        env = read_environment(EXAMPLES / "kitchen" / "kitchen.ttl", mine)
        variations = read_goal(EXAMPLES / "kitchen" / "goals" / "interval.ttl", mine).goal.instance_variations
        assert outside_joint(env, variations, mine, load_skills(mine).values()) == (), form


def test_a_numeric_precondition_goes_to_kairos_and_says_so(tmp_path):
    pytest.importorskip("up_kairos")
    module, env, goal = _files(tmp_path, TOPPING_UP, ("0.05", "0.05"), CUP_GOAL)
    assert _outside(module, env, goal) == ("ToppingUp's precondition on contentLevel of its cup is one "
                                           "no sub-plan of the joint search establishes",)
    code, out, _ = run_cli("plan", "--json", "--ontology", module, env, goal)
    data = json.loads(out)
    assert code == 0 and data["status"] == "planned" and data["verified"] is True
    assert data["strategy"] == "joint" and data["planner"] == "kairos"
    assert data["fallback"].startswith("outside the joint planner's fragment (ToppingUp's precondition")
    assert data["fallback"].endswith("planned by Kairos instead")
    assert "urn:my:ToppingUp" in [s["skill"] for s in data["steps"]]
    code, out, _ = run_cli("plan", "--ontology", module, env, goal)
    assert code == 0 and out.startswith("plan (kairos): ")
    assert "\nfallback: outside the joint planner's fragment" in out


def test_without_kairos_the_joint_plan_is_kept_and_not_claimed_cheapest(tmp_path, no_kairos):
    module, env, goal = _files(tmp_path, TOPPING_UP, ("0.05", "0.05"), CUP_GOAL)
    code, out, _ = run_cli("plan", "--json", "--ontology", module, env, goal)
    data = json.loads(out)
    assert code == 0 and data["planner"] == "joint" and data["verified"] is True
    assert "Kairos is not installed" in data["fallback"]
    assert data["fallback"].endswith("the joint planner's plan, verified, not proven the cheapest")


def test_without_kairos_no_plan_is_one_sentence_not_unreachable(tmp_path, no_kairos):
    # both cups empty: the tap cannot start, nothing can be poured, and only Kairos could decide
    module, env, goal = _files(tmp_path, TOPPING_UP, ("0.0", "0.0"), CUP_GOAL)
    code, out, err = run_cli("plan", "--json", "--ontology", module, env, goal)
    assert code == 2 and out == "" and len(err.strip().splitlines()) == 1
    assert "outside the joint planner's fragment (ToppingUp's precondition" in err
    assert "found no plan, which proves nothing" in err and "pip install 'kgoal[kairos]'" in err


def test_undecided_outside_the_fragment_is_never_a_proof(tmp_path):
    pytest.importorskip("up_kairos")
    module, env, goal = _files(tmp_path, TOPPING_UP, ("0.0", "0.0"), CUP_GOAL)
    code, out, _ = run_cli("plan", "--json", "--ontology", module, env, goal)
    data = json.loads(out)
    assert code == 1 and data["status"] == "unreachable" and data["proven"] is False
    assert "verified" not in data and "no plan found, none proven impossible" in data["fallback"]


@pytest.mark.parametrize("skill, levels, shape, reason", [
    # a cup turned into a bowl: candidates are read once, so no search could find it
    (RELABELLING, ("0.2", "0.2"), "sh:class kg:Bowl ; sh:property [ sh:path kg:contentLevel ; "
     "sh:minInclusive 0.1 ]", "Relabelling changes what an entity is (rdf:type)"),
    # a cup enlarged to hold both: level sets are cut to the capacity at the start
    (ENLARGING, ("0.3", "0.3"), "sh:class kg:Cup ; sh:property [ sh:path kg:contentLevel ; "
     "sh:minInclusive 0.5 ; sh:maxInclusive 0.6 ]", "Enlarging changes a capacity (contentVolume)"),
], ids=["concept", "capacity"])
def test_effects_the_search_does_not_model_make_no_proof(tmp_path, skill, levels, shape, reason):
    module, env, goal = _files(tmp_path, skill, levels, shape)
    assert reason in _outside(module, env, goal)
    # without the skill the same goal is proven unreachable; with it nothing is proven
    _, out, _ = run_cli("plan", "--json", env, goal)
    assert json.loads(out)["proven"] is True
    code, out, err = run_cli("plan", "--json", "--ontology", module, env, goal)
    if code == 2:  # Kairos not installed: it says so
        assert "pip install 'kgoal[kairos]'" in err
        return
    data = json.loads(out)
    assert code == 1 and data["proven"] is False and reason in data["fallback"]


def _definition(name: str, parameters, effects, preconditions=()) -> SkillDefinition:
    iri = URIRef(f"urn:my:{name}")
    return SkillDefinition(iri, None, tuple(Parameter(URIRef(f"urn:my:{p}"), p, kind, i)
                                           for i, (p, kind) in enumerate(parameters, 1)),
                           tuple(Effect(URIRef(f"urn:my:{name}{i}"), *e) for i, e in enumerate(effects)),
                           tuple(preconditions))


def test_the_boundary_names_each_kind_outside(knowledge, kitchen):
    """Forms no user module above shows: a transfer of another quantity, a goal value a skill
    assigns from a parameter that no finite set names, a place kind no move aims at."""
    shifting = _definition("ShiftingMass", [("a", KG.Container), ("b", KG.Container), ("m", KG.Number)],
                           [("a", KG.mass, KG.Decrease, "m"), ("b", KG.mass, KG.Increase, "m")])
    painting = _definition("Painting", [("thing", KG.Container), ("paint", KG.Number)],
                           [("thing", KG.color, KG.Assign, None, None, "paint")])
    goal = (InstanceVariation(iri=URIRef("urn:x:V"), properties=(
        PropertyVariation(KG.color, Negation(Fixed("red"))),
        PropertyVariation(KG.location, Fixed(URIRef("urn:x:somewhere"))))),)
    builtin = tuple(load_skills(knowledge).values())
    reasons = outside_joint(kitchen, goal, knowledge, (*builtin, shifting, painting))
    assert reasons == (
        "ShiftingMass moves mass from one entity to another (transfers are modelled for contentLevel only)",
        "no move of the joint search aims at the goal's color (Negation)",
        "no move of the joint search aims at the goal's location (Fixed)")
    # the same goal with only the built-in skills: the colour is never changed, so it is inside
    # but for the place kind
    assert outside_joint(kitchen, goal, knowledge, builtin) == reasons[2:]


def test_a_cheaper_joint_plan_beats_kairos_and_says_so(tmp_path):
    """Kairos satisfices: asked only for a plan cheaper than Kairos's, the joint search finds one
    (four goals over a bowl and three cups, with the tap that tops up)."""
    pytest.importorskip("up_kairos")
    from kgoal.model.environment import build_environment, entity, location
    from kgoal.planning.planner import PlanStatus, plan
    from kgoal.rdf.goals import goal_from_graph, goal_to_graph
    from kgoal.variations.algebra import (
        CollectionTypeA,
        ConceptVariation,
        EnvironmentVariation,
        closed,
    )

    module = tmp_path / "topping_up.ttl"
    module.write_text(PREFIXES + RDF_PREFIX + TOPPING_UP)
    knowledge = load_knowledge([module])
    nodes = [entity("urn:x:T", KG.Table)]
    for i, (name, concept, volume, level) in enumerate(
            [("B", KG.Bowl, "1.0", "0"), ("C0", KG.Cup, "0.3", "0.09"), ("C1", KG.Cup, "0.3", "0.07"),
             ("C2", KG.Cup, "0.3", "0.13")]):
        nodes.append(entity(f"urn:x:{name}", concept, contentVolume=volume, contentLevel=level, isOpen=True,
                            location=location("urn:x:T", x=f"0.{i}")))
    env = build_environment("urn:x:env", nodes, knowledge)
    wanted = [(KG.Bowl, "urn:x:B", "0.28", "0.32"), (KG.Cup, None, "0.25", "0.30"),
              (KG.Cup, None, "0.25", "0.30"), (KG.Cup, None, "0", "0")]
    elements = [InstanceVariation(iri=URIRef(f"urn:x:V{i}"), concept=ConceptVariation(concept),
                                  entity=URIRef(pinned) if pinned else None,
                                  properties=(PropertyVariation(KG.contentLevel, closed(lo, hi)),))
                for i, (concept, pinned, lo, hi) in enumerate(wanted)]
    doc = goal_from_graph(goal_to_graph(EnvironmentVariation(URIRef("urn:x:G"), CollectionTypeA(elements))),
                          knowledge)
    kairos = plan(env, doc, knowledge, strategy="kairos")
    result = plan(env, doc, knowledge, timeout=None)  # bounded by states, not by a busy machine's clock
    assert kairos.status is PlanStatus.PLANNED and result.status is PlanStatus.PLANNED
    assert result.answered_by == "joint" and result.verified is True and result.cost < kairos.cost
    assert f"Kairos's plan costs {kairos.cost}, the joint search found this cheaper one" in result.fallback
