"""The `kairos` strategy: the problem compiled for Kairos behind the same plan contract.

Its plans are verified and never cheaper than the joint planner's (Kairos is satisficing); what
it leaves out of the encoding (pick-and-place) makes its "unsolvable" no proof; what the
encoding cannot express is refused in one sentence.
"""

from __future__ import annotations

import json

import pytest
from helpers import GOALS, KITCHEN_ENV, run_cli
from test_planning import _cups, _goal

from kgoal.model.errors import KGoalError
from kgoal.model.terms import KG
from kgoal.planning.planner import PlanStatus, plan
from kgoal.rdf.goals import read_goal
from kgoal.variations.algebra import closed

pytest.importorskip("up_kairos")

JAM = KITCHEN_ENV.parent.parent / "jam"


@pytest.mark.parametrize("name", ["interval", "union", "negation", "open_carton", "bowl_from_cup"])
def test_kairos_plans_the_kitchen_goals_verified_and_never_cheaper(knowledge, kitchen, name):
    doc = read_goal(GOALS / f"{name}.ttl", knowledge)
    joint = plan(kitchen, doc, knowledge)
    kairos = plan(kitchen, doc, knowledge, strategy="kairos")
    assert kairos.status is PlanStatus.PLANNED and kairos.verified is True
    assert kairos.strategy == "kairos" and kairos.cost >= joint.cost


def test_kairos_scoops_jam_and_says_its_unsolvable_is_no_proof(knowledge):
    from kgoal.rdf.environment_file import read_environment

    env = read_environment(JAM / "jam.ttl", knowledge)
    scooped = plan(env, read_goal(JAM / "goals" / "jam_in_bowl.ttl", knowledge), knowledge, strategy="kairos")
    assert [s.skill.iri for s in scooped.steps] == [KG.Scooping] and scooped.verified
    clean = plan(env, read_goal(JAM / "goals" / "jam_with_clean_spoon.ttl", knowledge), knowledge,
                 strategy="kairos")
    assert clean.status is PlanStatus.UNREACHABLE and clean.proven is False
    assert "PickAndPlace is left out" in clean.explanation


def test_levels_finer_than_a_millilitre_are_refused(knowledge):
    env = _cups(knowledge, ["0.1005", "0.1"])
    doc = _goal(knowledge, (KG.Cup, [(KG.contentLevel, closed("0.2", "0.25"))]))
    with pytest.raises(KGoalError, match="finer than the kairos strategy's 1 mL"):
        plan(env, doc, knowledge, strategy="kairos")


def test_the_command_line_plans_with_kairos():
    code, out, _ = run_cli("plan", "--json", "--strategy", "kairos", KITCHEN_ENV, GOALS / "interval.ttl")
    data = json.loads(out)
    assert code == 0 and data["strategy"] == "kairos" and data["verified"] is True
    assert data["steps"][0]["skill"] == str(KG.OpeningContainer)
