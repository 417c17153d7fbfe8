"""`kgoal query`: shipped and own SPARQL over the ontology, the skills and data files."""

from __future__ import annotations

import json

import pytest
from helpers import GOALS, KITCHEN_ENV, run_cli


def _rows(stdout: str) -> list[dict]:
    result = json.loads(stdout)
    return [{k: v["value"] for k, v in b.items()} for b in result["results"]["bindings"]]


def test_the_shipped_queries_are_listed_with_what_they_answer():
    code, out, _ = run_cli("query", "--list")
    assert code == 0
    for name in ("skills_changing", "goal_violations", "skill_preconditions", "trace_distance"):
        assert name in out


def test_the_queries_kgoal_runs_itself_are_not_listed_or_run_by_name():
    listed = run_cli("query", "--list")[1].split()
    assert "skill_parameters" not in listed and "skills_for_action" not in listed
    code, _, err = run_cli("query", "skill_parameters")
    assert code == 2 and "is neither a query file nor a shipped query" in err


def test_which_skills_can_change_a_property_with_a_bound_value():
    code, out, _ = run_cli("query", "skills_changing", "--format", "json")
    assert code == 0
    assert {(r["skill"].split("#")[1], r["parameter"]) for r in _rows(out)} == {
        ("Pouring", "source"), ("Pouring", "target"), ("Scooping", "source"), ("Scooping", "target")}
    code, out, _ = run_cli("query", "skills_changing", "--bind", "property=kg:isOpen", "--format", "json")
    assert [r["skill"].split("#")[1] for r in _rows(out)] == ["OpeningContainer"]


def test_which_entities_violate_a_goal_and_by_how_much():
    code, out, _ = run_cli("query", "goal_violations", KITCHEN_ENV, GOALS / "interval.ttl", "--format", "csv")
    assert code == 0
    lines = out.splitlines()
    assert lines[0] == "variation,entity,property,value,bound,limit,by"
    assert "https://w3id.org/kgoal/examples/kitchen#B,https://w3id.org/kgoal#contentLevel,0.1,at least," \
           "0.28,0.18" in out
    assert len(lines) == 5  # B, C1, C2 too low; M too full


def test_each_skills_preconditions():
    code, out, _ = run_cli("query", "skill_preconditions")
    assert code == 0
    assert "the source is an open container with something in it" in out


def test_the_distance_after_each_step_of_a_trace(tmp_path):
    code, _, err = run_cli("run", KITCHEN_ENV, GOALS / "open_carton.ttl", "-o", tmp_path)
    assert code == 0, err
    code, out, _ = run_cli("query", "trace_distance", tmp_path / "trace.ttl", "--format", "json")
    rows = _rows(out)
    assert [(r["index"], r["status"], r["satisfied"]) for r in rows] == [
        ("0", "start", "false"), ("1", "done", "true")]


def test_own_queries_ask_and_construct(tmp_path):
    ask = tmp_path / "open.rq"
    ask.write_text("ASK { ?c kg:isOpen false }")
    assert run_cli("query", ask, KITCHEN_ENV)[:2] == (0, "true\n")
    assert run_cli("query", ask)[:2] == (1, "false\n")  # no data: nothing is closed
    construct = tmp_path / "levels.rq"
    construct.write_text("CONSTRUCT { ?c kg:contentLevel ?l } WHERE { ?c a kg:Cup ; kg:contentLevel ?l }")
    code, out, _ = run_cli("query", construct, KITCHEN_ENV)
    assert code == 0 and out.count("kg:contentLevel") == 2


def test_a_bound_value_is_a_term_never_query_text():
    hostile = 'property=x" } } ; DROP ALL ; SELECT * { ?s ?p "'
    code, out, err = run_cli("query", "skills_changing", "--bind", hostile, "--format", "json")
    assert code == 0, err
    assert _rows(out) == []  # just a string no effect is on
    code, out, _ = run_cli("query", "skills_changing", "--format", "json")
    assert len(_rows(out)) == 4  # and nothing was dropped


@pytest.mark.parametrize("arguments, words", [
    (("nonesuch",), "is neither a query file nor a shipped query"),
    (("skills_changing", "--bind", "no value"), "--bind 'no value' is not NAME=VALUE"),
    (("skills_changing", "--format", "xml"), "unknown format 'xml'"),
])
def test_bad_requests(arguments, words):
    code, out, err = run_cli("query", *arguments)
    assert code == 2 and words in err and out == ""


def test_malformed_query_and_data(tmp_path):
    broken = tmp_path / "broken.rq"
    broken.write_text("SELECT ?x WHERE { ?x ")
    code, _, err = run_cli("query", broken)
    assert code == 2 and "broken.rq: malformed SPARQL" in err
    data = tmp_path / "data.ttl"
    data.write_text("@prefix kg: <https://w3id.org/kgoal#> .\nkg:a kg:b .\n")
    code, _, err = run_cli("query", "skills_changing", data)
    assert code == 2 and "data.ttl: malformed Turtle at line 2" in err
