"""`kgoal ontology check FILE...`: a user's module with the bundled ontology, through HermiT and
the OWL 2 DL profile check, as an ontology editor would run it on a Protégé module."""

from __future__ import annotations

import json

from helpers import run_cli
from rdflib import Graph

PREFIXES = """\
@prefix kg: <https://w3id.org/kgoal#> .
@prefix owl: <http://www.w3.org/2002/07/owl#> .
@prefix rdfs: <http://www.w3.org/2000/01/rdf-schema#> .
@prefix ex: <https://example.org/module#> .
<https://example.org/module> a owl:Ontology .
"""


def module(tmp_path, name: str, body: str):
    path = tmp_path / name
    path.write_text(PREFIXES + body)
    return path


def test_the_bundled_ontology_alone_is_consistent_and_owl2_dl():
    code, out, err = run_cli("ontology", "check", "--json")
    assert code == 0, err
    assert json.loads(out) == {"modules": [], "owl2_dl": True, "violations": [], "consistent": True,
                               "unsatisfiable": [], "sound": True}


def test_a_class_under_two_disjoint_classes_is_named_in_a_protege_module(tmp_path):
    turtle = module(tmp_path, "robots.ttl", "ex:RoboCup a owl:Class ; rdfs:subClassOf kg:Agent, kg:Object .\n"
                                            "ex:Helper a owl:Class ; rdfs:subClassOf kg:Robot .\n")
    saved = tmp_path / "robots.owl"  # as Protégé saves it: RDF/XML
    Graph().parse(turtle).serialize(saved, format="xml")
    code, out, _ = run_cli("ontology", "check", saved)
    assert code == 1
    assert out.splitlines() == ["unsatisfiable class: <https://example.org/module#RoboCup>"]


def test_an_individual_of_disjoint_classes_makes_it_inconsistent(tmp_path):
    path = module(tmp_path, "things.ttl", "ex:thing a owl:NamedIndividual, kg:Person, kg:Robot .\n")
    code, out, _ = run_cli("ontology", "check", path)
    assert code == 1
    assert out.startswith("inconsistent: no model satisfies the bundled ontology + ") and "things.ttl" in out


def test_a_property_both_object_and_datatype_property_is_outside_owl2_dl(tmp_path):
    path = module(tmp_path, "weights.ttl", "ex:weight a owl:ObjectProperty, owl:DatatypeProperty .\n")
    code, out, _ = run_cli("ontology", "check", path)
    assert code == 1
    lines = out.splitlines()
    assert lines[0].startswith("not OWL 2 DL: Cannot pun between properties") and "module#weight" in lines[0]
    assert lines[-1] == "not reasoned over: HermiT's answers hold for OWL 2 DL only"
    report = json.loads(run_cli("ontology", "check", path, "--json")[1])
    assert report["owl2_dl"] is False and report["consistent"] is None and not report["sound"]


def test_a_malformed_or_missing_module_is_one_sentence(tmp_path):
    broken = module(tmp_path, "broken.ttl", "ex:Thing a owl:Class ;\n")
    code, out, err = run_cli("ontology", "check", broken)
    assert code == 2 and out == "" and err.count("\n") == 1
    assert f"{broken}: malformed Turtle at line" in err
    code, _, err = run_cli("ontology", "check", tmp_path / "absent.ttl")
    assert code == 2 and "absent.ttl: no such file" in err
