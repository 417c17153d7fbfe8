"""The kg:Scooping executor, run directly with hand-made steps on a small table (tests/data/jam_table.ttl):
the spoon is picked up, dipped, tipped over the bowl as often as the amount needs, put back, and
left dirty; what a spoonful does not bring to the bowl is in the liquid ledger."""

from __future__ import annotations

import math
from decimal import Decimal

import pytest
from helpers import DATA, ROOT, person_moves, run_cli
from rdflib import URIRef

from kgoal.model.terms import KG
from kgoal.planning.skills import load_skills
from kgoal.planning.steps import Step
from kgoal.rdf.environment_file import read_environment
from kgoal.simulation.execution import Execution, SkillFailure, execute
from kgoal.simulation.robot import Panda
from kgoal.simulation.scene import build_scene
from kgoal.simulation.skills.scooping import scoop_volume

NS = "https://example.org/jam-table#"
J, S, B, TABLE = (URIRef(NS + n) for n in ("J", "S", "B", "Table"))


@pytest.fixture(scope="module")
def jam_table(knowledge):
    return read_environment(DATA / "jam_table.ttl", knowledge)


def _scoop(knowledge, env, amount: str, disturb=None, particles: bool = False):
    """Execute one scooping step: (failure or None, state read back, ledger, measured, spoon moved)."""
    step = Step(load_skills(knowledge)[KG.Scooping],
                (("utensil", S), ("source", J), ("target", B), ("amount", Decimal(amount))))
    with build_scene(env, knowledge, particles=particles) as scene:
        panda = Panda(scene, next(iter(scene.robots.values())))
        scene.observers.extend(scene.liquid.observers())
        scene.settle(0.5)
        home, _ = scene.world_frame(S)
        run = Execution(scene, panda, knowledge, disturb)
        failure = None
        try:
            execute(run, step)
        except SkillFailure as error:
            failure = error.detail
        scene.settle(0.5)
        state = scene.read_back()
        ledger = scene.liquid.ledger(scene) if not particles else None
        moved = math.dist(scene.world_frame(S)[0], home)
        panda.close()
    return failure, state, ledger, run.measured.get(0), moved


def test_the_spoon_holds_what_the_ontology_says(knowledge, jam_table):
    with build_scene(jam_table, knowledge, robots=False) as scene:
        assert scoop_volume(knowledge, scene, S) == Decimal("0.015")


def test_scooping_moves_the_amount_in_spoonfuls_and_dirties_the_spoon(knowledge, jam_table):
    # three scoops: 15 + 15 + 10 mL
    failure, state, ledger, measured, moved = _scoop(knowledge, jam_table, "0.04")
    assert failure is None
    assert state.entity(J).value(KG.contentLevel) == Decimal("0.21")
    assert state.entity(B).value(KG.contentLevel) == Decimal("0.04")
    assert measured == Decimal("0.04")
    assert jam_table.entity(S).value(KG.isDirty) is False
    assert state.entity(S).value(KG.isDirty) is True  # the side effect, read back
    assert moved < 0.03  # the spoon is back about where it was taken from
    assert ledger.total == Decimal("0.25") and ledger.spilled == 0 and ledger.held == 0


def test_a_spoonful_that_misses_the_bowl_is_spilled_on_the_table_not_lost(knowledge, jam_table):
    bowl_pulled_away = person_moves("tipping", B, (0.25, 0.1, 0.0))
    failure, state, ledger, _, _ = _scoop(knowledge, jam_table, "0.03", disturb=bowl_pulled_away)
    assert failure == "0.015 L of a spoonful missed B"
    assert state.entity(B).value(KG.contentLevel) == 0
    assert ledger.total == Decimal("0.25")
    assert ledger.spilled_where == {TABLE: Decimal("0.015")}
    assert state.entity(J).value(KG.contentLevel) == Decimal("0.235")
    assert state.entity(S).value(KG.isDirty) is True


def test_scooping_from_a_closed_jar_is_refused(knowledge, jam_table):
    closed = jam_table.with_value(J, KG.isOpen, False)
    failure, state, _, _, _ = _scoop(knowledge, closed, "0.015")
    assert failure == "J is closed, so nothing can be scooped"
    assert state.entity(S).value(KG.isDirty) is False


def test_a_flat_spoon_cannot_scoop_spheres(knowledge, jam_table):
    failure, _, _, _, _ = _scoop(knowledge, jam_table, "0.015", particles=True)
    assert failure == "a spoon cannot scoop with the particles liquid model (only flow)"


def test_the_jam_example_runs_and_a_clean_spoon_goal_is_refused(tmp_path):
    jam = ROOT / "examples" / "jam"
    code, stdout, _ = run_cli("run", str(jam / "jam.ttl"), str(jam / "goals" / "jam_in_bowl.ttl"),
                              "-o", str(tmp_path / "run"))
    assert code == 0 and "SATISFIED" in stdout and "scoop" in stdout
    final = (tmp_path / "run" / "final.ttl").read_text()
    assert "isDirty true" in final
    code, stdout, _ = run_cli("plan", str(jam / "jam.ttl"), str(jam / "goals" / "jam_with_clean_spoon.ttl"))
    assert code == 1 and "isDirty" in stdout
