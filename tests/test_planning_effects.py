"""Skills a user declares, one of each effect form, planned with and never proven away.

Each case declares one skill in a user ontology module (Turtle, and the same module saved as
RDF/XML, as Protégé saves it), plans with it from the command line, and checks the plan uses it:
increase only (a tap), decrease only (a drain), a transfer (ladling), assignment to a constant
(emptying), assignment to a parameter's value (filling to a level), relocation (sliding), and
a side effect on another entity (wiping the spoon dirties the cloth). Without the skill, the
same problems are proven unreachable, so each case shows a proof that no longer applies.
"""

from __future__ import annotations

import json

import pytest
from helpers import run_cli
from rdflib import Graph

PREFIXES = """
@prefix kg: <https://w3id.org/kgoal#> .
@prefix my: <urn:my:> .
@prefix owl: <http://www.w3.org/2002/07/owl#> .
@prefix rdfs: <http://www.w3.org/2000/01/rdf-schema#> .
@prefix xsd: <http://www.w3.org/2001/XMLSchema#> .
"""


def _parameter(iri: str, name: str, kind: str, order: int) -> str:
    return (f"my:{iri} a owl:NamedIndividual, kg:SkillParameter ; kg:parameterName \"{name}\" ; "
            f"kg:parameterType {kind} ; kg:parameterOrder {order} .\n")


def _skill(name: str, parameters: list[tuple[str, str, str]], effects: list[str]) -> str:
    """A skill class with its parameters (iri, name, type) and effects (Turtle bodies)."""
    text = (f"my:{name} a owl:Class ; rdfs:subClassOf kg:Skill ; rdfs:label \"{name}\" ;\n"
            f"    kg:hasParameter {', '.join('my:' + p[0] for p in parameters)} ;\n"
            f"    kg:hasEffect {', '.join(f'my:{name}Effect{i}' for i in range(len(effects)))} ;\n"
            "    kg:durationBase 3 .\n")
    for order, (iri, pname, kind) in enumerate(parameters, 1):
        text += _parameter(iri, pname, kind, order)
    for i, body in enumerate(effects):
        text += f"my:{name}Effect{i} a owl:NamedIndividual, kg:Effect ; {body} .\n"
    return text


SKILLS = {
    "increase only": _skill("FillingFromTap", [("tapCup", "cup", "kg:Container"),
                                               ("tapAmount", "amount", "kg:NonNegativeNumber")],
                            ["kg:onParameter my:tapCup ; kg:onProperty kg:contentLevel ; "
                             "kg:direction kg:Increase ; kg:byParameter my:tapAmount"]),
    "decrease only": _skill("Draining", [("drainCup", "cup", "kg:Container"),
                                         ("drainAmount", "amount", "kg:NonNegativeNumber")],
                            ["kg:onParameter my:drainCup ; kg:onProperty kg:contentLevel ; "
                             "kg:direction kg:Decrease ; kg:byParameter my:drainAmount"]),
    "transfer": _skill("Ladling", [("ladleFrom", "from", "kg:Container"),
                                   ("ladleInto", "into", "kg:Container"),
                                   ("ladleAmount", "amount", "kg:NonNegativeNumber")],
                       ["kg:onParameter my:ladleFrom ; kg:onProperty kg:contentLevel ; "
                        "kg:direction kg:Decrease ; kg:byParameter my:ladleAmount",
                        "kg:onParameter my:ladleInto ; kg:onProperty kg:contentLevel ; "
                        "kg:direction kg:Increase ; kg:byParameter my:ladleAmount"]),
    "assignment to a constant": _skill("Emptying", [("emptied", "cup", "kg:Container")],
                                       ["kg:onParameter my:emptied ; kg:onProperty kg:contentLevel ; "
                                        "kg:direction kg:Assign ; kg:toValue 0.0"]),
    "assignment to a parameter": _skill("FillingTo", [("filled", "cup", "kg:Container"),
                                                      ("mark", "level", "kg:NonNegativeNumber")],
                                        ["kg:onParameter my:filled ; kg:onProperty kg:contentLevel ; "
                                         "kg:direction kg:Assign ; kg:toParameter my:mark"]),
    "relocation": _skill("Sliding", [("slid", "object", "kg:Object"),
                                     ("slot", "destination", "kg:Location")],
                         ["kg:onParameter my:slid ; kg:onProperty kg:location ; "
                          "kg:direction kg:Assign ; kg:toParameter my:slot"]),
    "side effect": _skill("WipingWithCloth", [("cloth", "cloth", "kg:Utensil"),
                                              ("wiped", "spoon", "kg:Spoon")],
                          ["kg:onParameter my:wiped ; kg:onProperty kg:isDirty ; "
                           "kg:direction kg:Assign ; kg:toValue false",
                           "kg:onParameter my:cloth ; kg:onProperty kg:isDirty ; "
                           "kg:direction kg:Assign ; kg:toValue true"]),
}

ENV = PREFIXES + """
@prefix env: <urn:env:> .
env:Kitchen a kg:Environment ; kg:hasEntity env:T, env:C1, env:C2, env:S, env:Rag .
env:T a kg:Table ; kg:width 2.0 ; kg:depth 1.0 ; kg:height 0.75 .
env:C1 a kg:Cup ; kg:contentVolume 0.3 ; kg:contentLevel {c1} ; kg:isOpen true ;
    kg:location [ a kg:Location ; kg:reference env:T ;
                  kg:pose [ a kg:Pose ; kg:x 0.1 ; kg:y 0.0 ; kg:z 0.0 ] ] .
env:C2 a kg:Cup ; kg:contentVolume 0.3 ; kg:contentLevel {c2} ; kg:isOpen true ;
    kg:location [ a kg:Location ; kg:reference env:T ;
                  kg:pose [ a kg:Pose ; kg:x 0.3 ; kg:y 0.0 ; kg:z 0.0 ] ] .
env:S a kg:Spoon ; kg:isDirty true ;
    kg:location [ a kg:Location ; kg:reference env:T ;
                  kg:pose [ a kg:Pose ; kg:x 0.5 ; kg:y 0.0 ; kg:z 0.0 ] ] .
env:Rag a kg:Utensil ; kg:isDirty false ;
    kg:location [ a kg:Location ; kg:reference env:T ;
                  kg:pose [ a kg:Pose ; kg:x 0.7 ; kg:y 0.0 ; kg:z 0.0 ] ] .
"""

GOAL = PREFIXES + """
@prefix sh: <http://www.w3.org/ns/shacl#> .
@prefix ex: <urn:goal:> .
@prefix env: <urn:env:> .
ex:Goal a sh:NodeShape, kg:Goal ; sh:targetClass kg:Environment ;
    sh:property [ sh:path kg:hasEntity ; sh:qualifiedValueShape ex:V ; sh:qualifiedMinCount 1 ] .
ex:V a sh:NodeShape, kg:InstanceVariation ; {shape} .
"""

# (form, levels of C1 and C2, the goal's instance variation, what the plan must contain)
CASES = [
    ("increase only", ("0.1", "0.1"),
     "sh:class kg:Cup ; sh:property [ sh:path kg:contentLevel ; sh:minInclusive 0.25 ; sh:maxInclusive 0.3 ]",
     "urn:my:FillingFromTap"),
    ("decrease only", ("0.3", "0.3"),
     "sh:class kg:Cup ; sh:property [ sh:path kg:contentLevel ; sh:minExclusive 0.1 ; sh:maxExclusive 0.2 ]",
     "urn:my:Draining"),
    ("transfer", ("0.1", "0.1"),
     "sh:class kg:Cup ; sh:property [ sh:path kg:contentLevel ; sh:minInclusive 0.2 ; sh:maxInclusive 0.2 ]",
     "urn:my:Ladling"),
    ("assignment to a constant", ("0.3", "0.3"),
     "sh:class kg:Cup ; sh:property [ sh:path kg:contentLevel ; sh:maxInclusive 0.0 ]",
     "urn:my:Emptying"),
    ("assignment to a parameter", ("0.05", "0.05"),
     "sh:class kg:Cup ; sh:property [ sh:path kg:contentLevel ; sh:minInclusive 0.22 ; "
     "sh:maxInclusive 0.25 ]",
     "urn:my:FillingTo"),
    ("relocation", ("0.1", "0.1"),
     "sh:class kg:Spoon ; sh:property [ sh:path ( kg:location kg:pose kg:y ) ; sh:minInclusive 0.3 ; "
     "sh:maxInclusive 0.4 ]",
     "urn:my:Sliding"),
    ("side effect", ("0.1", "0.1"),
     "sh:class kg:Spoon ; sh:property [ sh:path kg:isDirty ; sh:hasValue false ]",
     "urn:my:WipingWithCloth"),
]


def _files(tmp_path, form, levels, shape, rdfxml: bool):
    module = tmp_path / "my_skill.ttl"
    module.write_text(PREFIXES + SKILLS[form])
    if rdfxml:  # the same module as Protégé saves it
        saved = tmp_path / "my_skill.owl"
        saved.write_text(Graph().parse(module, format="turtle").serialize(format="pretty-xml"))
        module = saved
    env = tmp_path / "env.ttl"
    env.write_text(ENV.replace("{c1}", levels[0]).replace("{c2}", levels[1]))
    goal = tmp_path / "goal.ttl"
    goal.write_text(GOAL.replace("{shape}", shape))
    return module, env, goal


@pytest.mark.parametrize("rdfxml", [False, True], ids=["turtle", "rdfxml"])
@pytest.mark.parametrize("form, levels, shape, skill", CASES, ids=[c[0] for c in CASES])
def test_a_declared_skill_of_every_effect_form_is_planned_with(tmp_path, form, levels, shape, skill,
                                                               rdfxml):
    module, env, goal = _files(tmp_path, form, levels, shape, rdfxml)
    if rdfxml:
        assert module.read_text().lstrip().startswith("<?xml")
    # by duration: each user skill (3 s) is cheaper than a built-in one that could do the same
    code, out, err = run_cli("plan", "--json", "--metric", "duration", "--ontology", module, env, goal)
    data = json.loads(out)
    assert code == 0 and data["status"] == "planned", (err, data)
    assert data["verified"] is True and "proven" not in data
    assert skill in [s["skill"] for s in data["steps"]]


# the same problems without the user's skill: the built-in skills cannot do them, and the
# proofs (or the search) say so; with the skill, those proofs must not be used
WITHOUT = ["increase only", "decrease only", "side effect"]


@pytest.mark.parametrize("form", WITHOUT)
def test_without_the_skill_the_same_goal_is_unreachable(tmp_path, form):
    _, levels, shape, _ = next(c for c in CASES if c[0] == form)
    _, env, goal = _files(tmp_path, form, levels, shape, False)
    code, out, _ = run_cli("plan", "--json", env, goal)
    data = json.loads(out)
    assert code == 1 and data["status"] == "unreachable" and data["proven"] is True
    assert "verified" not in data



def test_a_skill_the_moves_cannot_call_makes_no_proof(tmp_path):
    """A cleaning skill with a number no move gives a value (how hard to scrub): the search finds
    no plan, and says that proves nothing."""
    module = tmp_path / "scrubbing.ttl"
    module.write_text(PREFIXES + _skill("Scrubbing", [("scrubbed", "spoon", "kg:Spoon"),
                                                      ("force", "force", "kg:NonNegativeNumber")],
                                        ["kg:onParameter my:scrubbed ; kg:onProperty kg:isDirty ; "
                                         "kg:direction kg:Assign ; kg:toValue false"]))
    _, env, goal = _files(tmp_path, "side effect", ("0.1", "0.1"), CASES[-1][2], False)
    code, out, _ = run_cli("plan", "--json", "--ontology", module, env, goal)
    data = json.loads(out)
    assert code == 1 and data["status"] == "unreachable" and data["proven"] is False
    assert "not proven unreachable: Scrubbing has a parameter no move gives a value" in data["explanation"]


def test_skills_read_by_pyoxigraph_are_those_rdflib_reads(tmp_path, monkeypatch):
    """The planner reads skills with pyoxigraph (a cold start without rdflib's SPARQL); the same
    queries through rdflib must give the same skill definitions, user skills included."""
    import kgoal.planning.skills as skills
    from kgoal.rdf.ontology import load_knowledge
    from kgoal.rdf.queries import run_query

    module = tmp_path / "all_forms.ttl"
    module.write_text(PREFIXES + "".join(SKILLS.values()))
    knowledge = load_knowledge([module])
    fast = skills.load_skills(knowledge)
    monkeypatch.setattr(skills, "run_fast", run_query)
    skills._load_skills.cache_clear()
    assert skills.load_skills(knowledge) == fast and len(fast) == 4 + len(SKILLS)
    skills._load_skills.cache_clear()


@pytest.mark.parametrize("effect, words", [
    ("kg:direction kg:Increase ; kg:toValue 0.05", "is an increase with no kg:byParameter"),
    ("kg:direction kg:Assign", "assigns neither a kg:toValue nor a kg:toParameter"),
])
def test_an_effect_without_its_amount_or_value_is_refused(tmp_path, effect, words):
    module = tmp_path / "spooning.ttl"
    body = f"kg:onParameter my:spooned ; kg:onProperty kg:contentLevel ; {effect}"
    module.write_text(PREFIXES + _skill("Spooning", [("spooned", "cup", "kg:Cup")], [body]))
    _, env, goal = _files(tmp_path, "increase only", ("0.1", "0.1"), CASES[0][2], False)
    code, out, err = run_cli("plan", "--ontology", module, env, goal)
    assert code == 2 and out == "" and f"effect SpooningEffect0 of skill Spooning {words}" in err
