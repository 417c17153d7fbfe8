"""`check` on every kitchen example, both engines agreeing result by result, and the reasons."""

from __future__ import annotations

import json
from decimal import Decimal

import pytest
from helpers import ENV_NS, GOALS, KITCHEN_ENV, run_cli
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from rdflib import URIRef

from kgoal.check.engines import NativeEngine, PyShaclEngine
from kgoal.check.verdict import check
from kgoal.model.environment import location
from kgoal.model.terms import KG
from kgoal.rdf.goals import read_goal

EX = "https://w3id.org/kgoal/examples/goals#"

# goal file -> expected assignment (variation local name -> entity local name or None)
EXAMPLES = {
    "fixed": {"TenthCup": "C1"},
    "interval": {"Bowlish": None},
    "union": {"Bowlish": None},
    "union_met": {"Filled": "M"},
    "intersection": {"SomeMilk": "B"},
    "negation": {"NotEmptyBowl": None},
    "concept_generalised": {"MilkStore": "M"},
    "concept_exact": {"MugOrGlass": None},
    "zone": {"CupInFront": "C1"},
    "zone_back_table": {"BowlAtBack": None},
    "bowl_from_cup": {"BowlForCereal": None},
    "cup_by_the_bowl": {"CupByTheBowl": None},
    "two_cups": {"LowCup": "C2", "TenthCup": "C1"},
    "competing": {"MilkCup": "C1", "RedTenth": None},
    "empty": {"Impossible": None},
    "open_carton": {"OpenM": None},
    "cup_in_small_zone": {"C1InZone": None},
    "carton_open_cup_filled": {"OpenCarton": None, "FilledCup": None},
}


def _local(assignment: dict) -> dict:
    return {k.rsplit("#", 1)[1]: (v.rsplit("#", 1)[1] if v else None) for k, v in assignment.items()}


def test_every_example_goal_is_listed():
    assert {p.stem for p in GOALS.glob("*.ttl")} == set(EXAMPLES)


@pytest.mark.parametrize("name", sorted(EXAMPLES))
@pytest.mark.parametrize("engine", [NativeEngine, PyShaclEngine], ids=["native", "pyshacl"])
def test_kitchen_examples(name, engine, knowledge, kitchen):
    doc = read_goal(GOALS / f"{name}.ttl", knowledge)
    result = check(kitchen, doc, knowledge, engine())
    expected = EXAMPLES[name]
    assert _local(result.assignment) == expected
    assert result.satisfied == all(v is not None for v in expected.values())
    # the reasons tree agrees with the verdict at every variation
    assert result.reasons.holds == result.satisfied
    assert [r.holds for r in result.reasons.reasons] == [v is not None for v in
                                                         [expected[o.id.rsplit("#", 1)[1]]
                                                          for o in result.outcomes]]


@pytest.mark.parametrize("name", sorted(EXAMPLES))
def test_engines_agree_result_by_result(name, knowledge, kitchen):
    doc = read_goal(GOALS / f"{name}.ttl", knowledge)
    native = NativeEngine(complete=True).evaluate(kitchen, doc, knowledge)
    reference = PyShaclEngine().evaluate(kitchen, doc, knowledge)
    assert native.keys() == reference.keys()
    # distinctness is what kgoal adds: plain SHACL conforms whenever each variation has a member
    members_exist = all(reference.members(i) for i in range(reference.variation_count))
    assert reference.shacl_conforms == members_exist


levels = st.decimals(min_value=0, max_value="0.3", places=2)


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(b=levels, c1=levels, c2=levels, m_open=st.booleans(), x=st.decimals("-0.5", "0.5", places=2),
       name=st.sampled_from(sorted(EXAMPLES)))
def test_engines_agree_on_perturbed_kitchens(knowledge, kitchen, b, c1, c2, m_open, x, name):
    env = kitchen.with_value(ENV_NS + "B", KG.contentLevel, b)
    env = env.with_value(ENV_NS + "C1", KG.contentLevel, c1)
    env = env.with_value(ENV_NS + "C2", KG.contentLevel, c2)
    env = env.with_value(ENV_NS + "M", KG.isOpen, m_open)
    env = env.with_value(ENV_NS + "C1", KG.location, location(ENV_NS + "FrontTable", x=x, y="-0.2"))
    doc = read_goal(GOALS / f"{name}.ttl", knowledge)
    native = check(env, doc, knowledge, NativeEngine(complete=True))
    reference = check(env, doc, knowledge, PyShaclEngine())
    assert native.report.keys() == reference.report.keys()
    assert native.assignment == reference.assignment
    if native.satisfied:  # kgoal is stricter than plain SHACL, never looser
        assert reference.report.shacl_conforms


def _reasons_of(result, entity: str):
    (unmatched,) = [r for r in result.reasons.reasons if not r.holds]
    return next(c for c in unmatched.reasons if c.entity == URIRef(ENV_NS + entity))


def test_interval_reason_goes_down_to_booleans(knowledge, kitchen):
    result = check(kitchen, read_goal(GOALS / "interval.ttl", knowledge), knowledge)
    bowl = _reasons_of(result, "B")
    (level,) = bowl.failing()
    assert level.kind == "Property" and level.path == (KG.contentLevel,)
    assert level.entity == URIRef(ENV_NS + "B")
    assert level.distance == Decimal("0.18")
    assert level.component == URIRef("http://www.w3.org/ns/shacl#MinInclusiveConstraintComponent")
    (membership,) = level.reasons
    messages = [r.message for r in membership.reasons]
    assert messages == ["LessEqual(lower=0.28, value=0.10) is false",
                        "LessEqual(value=0.10, upper=0.32) is true"]
    assert "because LessEqual(lower=0.28, value=0.10) is false" in level.message


def test_union_reason_says_why_each_alternative_fails(knowledge, kitchen):
    result = check(kitchen, read_goal(GOALS / "union.ttl", knowledge), knowledge)
    (level,) = _reasons_of(result, "M").failing()
    (union,) = level.reasons
    assert union.kind == "Union" and len(union.reasons) == 2
    assert [r.failing()[0].message for r in union.reasons] == [
        "LessEqual(value=0.60, upper=0.32) is false", "Less(value=0.60, upper=0.5) is false"]
    assert level.distance == Decimal("-0.10")  # the nearest member is 0.5 (excluded bound)


def test_negation_reason_names_the_excluded_range(knowledge, kitchen):
    result = check(kitchen, read_goal(GOALS / "negation.ttl", knowledge), knowledge)
    (level,) = _reasons_of(result, "B").failing()
    assert "0.10 is in the excluded [0.0, 0.2]" in level.reasons[0].message
    assert level.distance == Decimal("0.10")  # up to 0.2+, not down to a negative volume


def test_competition_is_explained(knowledge, kitchen):
    result = check(kitchen, read_goal(GOALS / "competing.ttl", knowledge), knowledge)
    (unmatched,) = [r for r in result.reasons.reasons if not r.holds]
    assert unmatched.kind == "Competition"
    assert "competes with" in unmatched.message and "MilkCup" in unmatched.message
    assert [r.message for r in unmatched.reasons] == ["C1 satisfies it but is assigned to MilkCup"]


def test_empty_variation_is_said_plainly(knowledge, kitchen):
    result = check(kitchen, read_goal(GOALS / "empty.ttl", knowledge), knowledge)
    (unmatched,) = result.reasons.reasons
    assert unmatched.message == ("nothing can satisfy Impossible: contentLevel ∈ [0.5, 0.3] "
                                 "is an empty set")


def test_one_engine_run_validates_all_pairs(knowledge, kitchen, monkeypatch):
    import pyshacl

    calls = []
    real = pyshacl.validate
    monkeypatch.setattr(pyshacl, "validate", lambda *a, **k: calls.append(1) or real(*a, **k))
    check(kitchen, read_goal(GOALS / "two_cups.ttl", knowledge), knowledge, PyShaclEngine())
    assert calls == [1]


# --- the command line ---------------------------------------------------------------------


def test_cli_check_exit_codes_and_text():
    code, out, err = run_cli("check", KITCHEN_ENV, GOALS / "interval.ttl")
    assert code == 1 and err == ""
    assert "NOT SATISFIED" in out
    assert "contentLevel 0.10 is not in [0.28, 0.32] (distance +0.18)" in out
    assert "because LessEqual(lower=0.28, value=0.10) is false" in out
    code, out, _ = run_cli("check", KITCHEN_ENV, GOALS / "two_cups.ttl")
    assert code == 0 and "met by C2" in out and "met by C1" in out


def test_cli_check_json_contract():
    code, out, _ = run_cli("check", "--json", KITCHEN_ENV, GOALS / "competing.ttl")
    assert code == 1
    data = json.loads(out)
    assert data["satisfied"] is False
    assert data["assignment"] == {EX + "MilkCup": ENV_NS + "C1", EX + "RedTenth": None}
    assert data["reasons"]["kind"] == "Environment"
    assert {r["kind"] for r in data["reasons"]["reasons"]} == {"Assignment", "Competition"}


def test_cli_json_carries_the_whole_tree():
    _, out, _ = run_cli("check", "--json", KITCHEN_ENV, GOALS / "union.ttl")
    tree = json.loads(out)["reasons"]

    def kinds(node):
        yield node["kind"]
        for child in node.get("reasons", []):
            yield from kinds(child)

    found = set(kinds(tree))
    assert {"Environment", "Unmatched", "Instance", "Property", "Union", "Interval",
            "LessEqual", "Less", "Concept"} <= found


def test_cli_engines_give_the_same_verdicts():
    for goal in sorted(GOALS.glob("*.ttl")):
        native = run_cli("check", "--json", KITCHEN_ENV, goal)
        reference = run_cli("check", "--json", "--engine", "pyshacl", KITCHEN_ENV, goal)
        assert native[0] == reference[0], goal.name
        assert json.loads(native[1])["assignment"] == json.loads(reference[1])["assignment"]


def test_cli_usage_errors_exit_2():
    assert run_cli("check", KITCHEN_ENV)[0] == 2
    assert run_cli("check", "--engine", "fast", KITCHEN_ENV, GOALS / "fixed.ttl")[0] == 2
    assert run_cli("frobnicate")[0] == 2


def test_a_value_on_an_excluded_bound_is_not_shown_as_met(tmp_path):
    """C1 holds exactly 0.10 L and the goal wants (0.10, 0.2]: its distance is 0, and the text
    says why that still fails."""
    goal = tmp_path / "open.ttl"
    text = (GOALS / "interval.ttl").read_text()
    goal.write_text(text.replace("sh:minInclusive 0.28", "sh:minExclusive 0.10")
                    .replace("sh:maxInclusive 0.32", "sh:maxInclusive 0.2"))
    code, out, _ = run_cli("check", KITCHEN_ENV, goal)
    assert code == 1
    assert "contentLevel 0.10 is not in (0.10, 0.2] (distance 0.00: on a bound the goal excludes)" in out
