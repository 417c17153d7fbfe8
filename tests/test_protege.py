"""The Protégé round trip: the ontology extended with owlready2, as a user's OWL tool would, saved
as RDF/XML, and picked up by kgoal with no code change."""

from __future__ import annotations

import json

import pytest
from helpers import GOALS, KITCHEN_ENV, run_cli

from kgoal.model.resources import ontology_path
from kgoal.rdf.owl_checks import to_rdfxml

EXTRAS = "https://example.org/kitchen-extras"

THERMOS_KITCHEN_LINES = """
env:T a <https://example.org/kitchen-extras#Thermos> ; rdfs:label "thermos T" ;
    kg:contentVolume 0.5 ; kg:contentLevel 0.40 ; kg:contentType kg:Milk ; kg:isOpen true ;
    kg:location [ a kg:Location ; kg:reference env:FrontTable ;
                  kg:pose [ a kg:Pose ; kg:x 0.20 ; kg:y 0.20 ; kg:z 0.0 ;
                            kg:qx 0.0 ; kg:qy 0.0 ; kg:qz 0.0 ; kg:qw 1.0 ] ] .
"""

THERMOS_GOAL = """
@prefix sh: <http://www.w3.org/ns/shacl#> . @prefix kg: <https://w3id.org/kgoal#> .
@prefix ex: <https://example.org/goal#> .
ex:Goal a sh:NodeShape, kg:Goal ; sh:targetClass kg:Environment ;
    sh:property [ sh:path kg:hasEntity ; sh:qualifiedValueShape ex:Warm ; sh:qualifiedMinCount 1 ] .
ex:Warm a sh:NodeShape, kg:InstanceVariation ; sh:class <https://example.org/kitchen-extras#Thermos> ;
    sh:property [ sh:path kg:contentLevel ; sh:minCount 1 ; sh:minInclusive 0.35 ] .
"""


@pytest.fixture(scope="module")
def extras(tmp_path_factory):
    """A thermos concept and a fast decanting skill, made with owlready2 and saved as RDF/XML."""
    owlready2 = pytest.importorskip("owlready2")
    folder = tmp_path_factory.mktemp("protege")
    world = owlready2.World()
    ontology = world.get_ontology(to_rdfxml(ontology_path(), folder / "kgoal.owl").as_uri()).load()
    kg = ontology.get_namespace("https://w3id.org/kgoal#")
    user = world.get_ontology(EXTRAS)
    with user:
        class Thermos(kg.Bottle):
            label = [owlready2.locstr("thermos", lang="en")]
            comment = [owlready2.locstr("A bottle that keeps drinks warm.", lang="en")]

        class Decanting(kg.Skill):
            pass

        decanting = Decanting
        decanting.label = [owlready2.locstr("decanting", lang="en")]
        decanting.comment = [owlready2.locstr("Pouring slowly from a bottle, without a spill.", lang="en")]
        decanting.implements = [kg.TransferringContents]
        source, target, amount = (kg.SkillParameter(f"Decanting{n}") for n in ("Source", "Target", "Amount"))
        for parameter, name, kind, order in ((source, "source", kg.Container, 1),
                                             (target, "target", kg.LiquidContainer, 2),
                                             (amount, "amount", kg.NonNegativeNumber, 3)):
            parameter.parameterName = [name]
            parameter.parameterType = [kind]
            parameter.parameterOrder = [order]
        lowers, raises = kg.Effect("DecantingLowersSource"), kg.Effect("DecantingRaisesTarget")
        for effect, on, direction in ((lowers, source, kg.Decrease), (raises, target, kg.Increase)):
            effect.onParameter = [on]
            effect.onProperty = [kg.contentLevel]
            effect.direction = [direction]
            effect.byParameter = [amount]
        decanting.hasParameter = [source, target, amount]
        decanting.hasEffect = [lowers, raises]
        decanting.durationBase = [1]
        decanting.durationPerLitre = [2]
    module = folder / "extras.owl"
    user.save(file=str(module), format="rdfxml")
    kitchen = folder / "kitchen.ttl"
    kitchen.write_text(KITCHEN_ENV.read_text().replace(", env:Person, env:Panda .",
                                                       ", env:Person, env:Panda, env:T .")
                       + THERMOS_KITCHEN_LINES)
    goal = folder / "warm.ttl"
    goal.write_text(THERMOS_GOAL)
    return module, kitchen, goal


def test_the_saved_module_is_rdf_xml_as_protege_writes_it(extras):
    module, _, _ = extras
    assert module.read_text().lstrip().startswith("<?xml")


def test_a_goal_on_the_new_concept_checks(extras):
    module, kitchen, goal = extras
    code, out, err = run_cli("check", "--ontology", module, kitchen, goal)
    assert code == 0, err
    assert "met by T" in out
    # without the module the concept is unknown, and kgoal says so
    code, _, err = run_cli("check", kitchen, goal)
    assert code == 2 and "Thermos" in err


def test_a_plan_uses_the_new_skill(extras):
    module, kitchen, _ = extras
    code, out, err = run_cli("plan", "--ontology", module, "--metric", "duration", "--json", kitchen,
                             GOALS / "interval.ttl")
    assert code == 0, err
    plan = json.loads(out)
    (step,) = plan["steps"]
    assert step["skill"] == f"{EXTRAS}#Decanting"  # 1 s + 2 s/L beats pouring's 8 s + 10 s/L
    # cheapest of all: decant 0.08 L out of the thermos, which is a liquid container too
    assert step["parameters"]["source"].endswith("#T") and step["parameters"]["amount"] == "0.08"
    assert list(plan["assignment"].values()) == ["https://w3id.org/kgoal/examples/kitchen#T"]
    assert plan["verified"] is True
    code, out, _ = run_cli("skills", "--ontology", module, "--property", "kg:contentLevel")
    assert "Decanting(source: kg:Container, target: kg:LiquidContainer, amount: kg:NonNegativeNumber)" in out
