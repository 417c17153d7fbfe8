"""Every litre accounted for: in containers, spilled (where) or in the hand, at every trace step;
the run's JSON, Turtle and words say where the lost litres went; the summary tells the truth."""

from __future__ import annotations

import json
from decimal import Decimal

import pybullet as p
import pytest
from helpers import ENV_NS, GOALS, KITCHEN_ENV, person_moves, run_cli
from rdflib import Graph, URIRef

from kgoal.check.verdict import GoalDistance
from kgoal.cli.report import run_text
from kgoal.model.terms import KG
from kgoal.planning.skills import load_skills
from kgoal.planning.steps import Step, litres_held
from kgoal.rdf.goals import read_goal
from kgoal.simulation.execution import Execution, SkillFailure, execute
from kgoal.simulation.liquid.ledger import LiquidLedger, litres_text
from kgoal.simulation.robot import Panda
from kgoal.simulation.run import _Run, _summary, run
from kgoal.simulation.scene import build_scene
from kgoal.simulation.trace import DONE, FAILED, START, TraceEntry

B, M, C1, C2, FRONT = (URIRef(ENV_NS + n) for n in ("B", "M", "C1", "C2", "FrontTable"))


def _goal(name, knowledge):
    return read_goal(GOALS / f"{name}.ttl", knowledge)


def _assert_balanced(result, initial: Decimal) -> None:
    """The invariant: at every step the litres in containers, spilled and in hand add up to the
    litres the run started with, and the containers' figures are what was read back."""
    for entry in result.entries:
        ledger = entry.liquid
        assert ledger is not None, entry.index
        assert ledger.in_containers + ledger.spilled + ledger.held == initial, (entry.index, ledger)
    final = result.liquid
    for container, litres in final.containers.items():
        assert result.final.entity(container).value(KG.contentLevel) == litres, container


def test_a_run_that_pours_keeps_every_litre(knowledge, kitchen):
    result = run(kitchen, _goal("interval", knowledge), knowledge)
    assert result.satisfied
    _assert_balanced(result, litres_held(kitchen))
    assert result.liquid.spilled == 0 and result.liquid_events == []
    assert result.liquid.containers[B] == Decimal("0.28")
    assert "spilled" not in run_text(result).split("trace")[0]


def _tip_over_c1():
    """A person knocks cup C1 over (on its side, open) while the carton is being opened, once."""
    lying = p.getQuaternionFromEuler((1.5708, 0, 0))
    return person_moves("approached", C1, (0.0, 0.0, 0.02), orientation=lying)


def test_a_tipped_cup_spills_onto_the_table_and_is_reported(knowledge, kitchen):
    result = run(kitchen, _goal("interval", knowledge), knowledge, disturb=_tip_over_c1())
    _assert_balanced(result, litres_held(kitchen))
    knocked = result.entries[1]
    assert knocked.status == FAILED and "C1 was knocked" in knocked.reason
    # the cup's 0.1 L ran out onto the front table during the step it fell in
    assert knocked.liquid.spilled_where == {FRONT: Decimal("0.1")}
    assert result.liquid.containers[C1] == 0
    text = run_text(result)
    assert "0.1 L spilled onto FrontTable during step 1 (open M)" in text
    data = result.to_json()
    assert data["liquid"]["spilled"] == "0.1"
    assert data["liquid"]["spilled_where"] == {str(FRONT): "0.1"}
    assert data["liquid"]["initial"] == litres_text(litres_held(kitchen)) == data["liquid"]["total"]
    assert data["liquid"]["events"] == [{"step": 1, "description": "open M", "place": str(FRONT),
                                         "litres": "0.1", "kind": "onto"}]
    assert data["trace"][1]["liquid"]["spilled"] == "0.1"
    assert data["trace"][0]["liquid"]["spilled"] == "0"


def test_the_turtle_trace_says_how_much_spilled_and_where(knowledge, kitchen):
    result = run(kitchen, _goal("interval", knowledge), knowledge, disturb=_tip_over_c1())
    graph = result.trace_graph(URIRef("https://example.org/run"), None)
    rows = graph.query("""
        PREFIX kg: <https://w3id.org/kgoal#>
        SELECT ?index ?inside ?spilled ?hand WHERE { ?s kg:stepIndex ?index ; kg:litresInContainers ?inside ;
            kg:litresSpilled ?spilled ; kg:litresInHand ?hand } ORDER BY ?index""")
    figures = [(int(i), Decimal(str(a)), Decimal(str(s)), Decimal(str(h))) for i, a, s, h in rows]
    assert figures[0] == (0, Decimal("0.8"), Decimal(0), Decimal(0))
    assert all(a + s + h == Decimal("0.8") for _, a, s, h in figures)
    assert figures[1][2] == Decimal("0.1")
    spills = graph.query("""
        PREFIX kg: <https://w3id.org/kgoal#>
        SELECT ?onto ?litres WHERE { ?s kg:stepIndex ?i ; kg:hasSpill ?spill . FILTER(?i = 1)
            ?spill a kg:LiquidSpill ; kg:spilledOnto ?onto ; kg:spillLitres ?litres }""")
    assert [(o, Decimal(str(v))) for o, v in spills] == [(FRONT, Decimal("0.1"))]


def test_a_pour_that_misses_and_runs_dry_accounts_for_what_did_not_arrive(knowledge, kitchen):
    """The issue's "ran dry after 0.11625 L": what missed the target is spilled, and named."""
    pouring = load_skills(knowledge)[KG.Pouring]
    step = Step(pouring, (("source", C1), ("target", B), ("amount", Decimal("0.15"))))
    with build_scene(kitchen, knowledge) as scene:
        panda = Panda(scene, next(iter(scene.robots.values())))
        scene.observers.extend(scene.liquid.observers())
        scene.settle(0.5)
        initial = scene.liquid.ledger(scene).total
        with pytest.raises(SkillFailure, match=r"C1 ran dry after [0-9.]+ L") as failure:
            execute(Execution(scene, panda, knowledge, person_moves("tipped", B, (0.3, -0.1, 0.0))), step)
        arrived = Decimal(failure.value.detail.split("after ")[1].split(" L")[0])
        scene.settle(0.5)
        ledger = scene.liquid.ledger(scene)
        panda.close()
    assert ledger.total == initial == Decimal("0.8")
    # some ran into the bowl before it was pulled away; the rest is on the table, not nowhere
    assert 0 < arrived < Decimal("0.1")
    assert ledger.containers[C1] == 0 and ledger.containers[B] == Decimal("0.1") + arrived
    assert ledger.spilled_where == {FRONT: Decimal("0.1") - arrived}


def test_with_particles_every_sphere_is_somewhere(knowledge, kitchen):
    with build_scene(kitchen, knowledge, particles=True) as scene:
        scene.settle(0.5)
        ledger = scene.liquid.ledger(scene)
        held = scene.liquid.ledger(scene, frozenset({C1}))
    assert ledger.total == Decimal("0.8") and ledger.spilled == 0
    assert ledger.containers[M] == Decimal("0.6") and ledger.containers[C2] == 0
    assert held.in_hand == {C1: Decimal("0.1")} and held.total == ledger.total


def test_the_ledger_names_the_floor_and_the_gripper():
    ledger = LiquidLedger({B: Decimal("0.2")}, {C1: Decimal("0.05")},
                          {None: Decimal("0.01"), FRONT: Decimal("0.04")}, {C2: Decimal("0.02")})
    assert ledger.total == Decimal("0.3") and ledger.held == Decimal("0.05")
    assert ledger.spilled == Decimal("0.05")
    data = ledger.to_json()
    assert data["spilled_where"] == {"floor": "0.01", str(FRONT): "0.04"}
    assert data["in_hand"] == "0.05" and data["spilled_into"] == {str(C2): "0.02"}
    assert ledger.spilled_since(LiquidLedger({}, {}, {FRONT: Decimal("0.04")})) == {None: Decimal("0.01")}


def _entry(index, status, satisfied, step=None, reason=None):
    distance = GoalDistance(0 if satisfied else 1, 0 if satisfied else 1, Decimal(0 if satisfied else "0.08"))
    return TraceEntry(index, status, step, satisfied, distance, float(index), reason)


def test_a_step_after_which_the_goal_holds_counts_as_having_reached_it(knowledge):
    pouring = load_skills(knowledge)[KG.Pouring]
    pour = Step(pouring, (("source", C1), ("target", B), ("amount", Decimal("0.08"))))
    state = _Run(_goal("bowl_from_cup", knowledge), knowledge, "steps", None)
    away = "C1 did not arrive at the place it was taken from: it is 2.0 cm away"
    state.entries = [_entry(0, START, False), _entry(1, FAILED, True, pour, away)]
    message = _summary(state)
    assert "0 skills" not in message
    assert message == ("goal reached after 1 skill: step 1 (pour 0.08 L from C1 into B) reached it, "
                       f"though it reported: {away}")
    state.entries = [_entry(0, START, False), _entry(1, FAILED, False, pour, "C1 slipped out of the gripper"),
                     _entry(2, DONE, True, pour)]
    assert _summary(state) == ("goal reached after 1 skill, recovering from 1 failure "
                               "(C1 slipped out of the gripper)")


def test_the_bundled_pour_from_the_cup_never_says_zero_skills(knowledge, kitchen):
    result = run(kitchen, _goal("bowl_from_cup", knowledge), knowledge)
    assert result.satisfied
    assert "after 0 skills" not in result.message and "goal reached after 1 skill" in result.message
    _assert_balanced(result, litres_held(kitchen))


def test_a_run_that_gives_up_names_its_last_failure(knowledge, kitchen):
    def always_slip(moment, execution):
        if moment == "lifted":
            execution.panda.slip()

    result = run(kitchen, _goal("bowl_from_cup", knowledge), knowledge, max_replans=0, disturb=always_slip)
    assert not result.satisfied
    assert result.last_failure.reason == "C1 slipped out of the gripper"
    first = run_text(result).splitlines()[0]
    assert first == ("NOT SATISFIED: gave up after 0 replans: the goal is still not met; the last failure "
                     "was step 1 (pour 0.08 L from C1 into B): C1 slipped out of the gripper")
    assert result.to_json()["last_failure"] == {"step": 1, "description": "pour 0.08 L from C1 into B",
                                                "reason": "C1 slipped out of the gripper"}
    _assert_balanced(result, litres_held(kitchen))


def test_falling_liquid_lands_in_the_open_container_below_on_the_table_or_on_the_floor(knowledge, kitchen):
    with build_scene(kitchen, knowledge, robots=False) as scene:
        scene.settle(0.2)
        mouth = scene.top_centre(B)
        scene.contents[C1] -= Decimal("0.03")  # taken out of C1 by hand, to let it fall
        scene.liquid.fall(scene, Decimal("0.01"), (mouth[0], mouth[1], mouth[2] + 0.1), exclude=(C1,))
        scene.liquid.fall(scene, Decimal("0.01"), (mouth[0] - 0.15, mouth[1] - 0.3, mouth[2] + 0.1))
        scene.liquid.fall(scene, Decimal("0.01"), (5.0, 5.0, 1.0))
        ledger = scene.liquid.ledger(scene)
    assert ledger.containers[B] == Decimal("0.11") and ledger.astray == {B: Decimal("0.01")}
    assert ledger.spilled_where == {FRONT: Decimal("0.01"), None: Decimal("0.01")}
    assert ledger.total == Decimal("0.8")


def test_kgoal_run_writes_the_liquid_into_the_json_and_the_turtle(tmp_path):
    code, stdout, _ = run_cli("run", KITCHEN_ENV, GOALS / "open_carton.ttl", "-o", tmp_path, "--json")
    assert code == 0
    liquid = json.loads(stdout)["liquid"]
    assert liquid["total"] == liquid["initial"] == liquid["in_containers"] == "0.8"
    assert liquid["spilled"] == "0" and liquid["events"] == []
    assert json.loads((tmp_path / "trace.json").read_text())["liquid"] == liquid
    graph = Graph().parse(tmp_path / "trace.ttl")
    assert len(set(graph.objects(None, KG.litresSpilled))) == 1  # 0 at both steps
