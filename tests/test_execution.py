"""Plans executed by the simulated Panda, headless: read back after every skill, recovery, `kgoal run`."""

from __future__ import annotations

import dataclasses
import json
from decimal import Decimal

import pytest
from helpers import ENV_NS, GOALS, KITCHEN_ENV, person_moves, run_cli
from rdflib import Graph, URIRef

from kgoal.check.verdict import check
from kgoal.model.terms import KG
from kgoal.planning.planner import PlanStatus
from kgoal.planning.skills import load_skills
from kgoal.planning.steps import Step
from kgoal.rdf.environment_file import read_environment
from kgoal.rdf.goals import read_goal
from kgoal.simulation.execution import Execution, SkillFailure, execute
from kgoal.simulation.robot import Panda
from kgoal.simulation.run import run
from kgoal.simulation.scene import build_scene
from kgoal.variations.algebra import location_parts

B, M, C1 = (URIRef(ENV_NS + n) for n in ("B", "M", "C1"))


def _goal(name, knowledge):
    return read_goal(GOALS / f"{name}.ttl", knowledge)


def test_the_papers_scenario_opens_the_carton_pours_and_verifies(knowledge, kitchen):
    doc = _goal("interval", knowledge)
    result = run(kitchen, doc, knowledge)
    assert result.satisfied and result.replans == 0
    assert [e.description for e in result.entries] == [
        "initial state", "open M", "pour 0.18 L from M into B"]
    # read back from the simulation: the cap is off, the liquid that flowed has moved
    final = result.final
    assert final.entity(M).value(KG.isOpen) is True
    assert final.entity(B).value(KG.contentLevel) == Decimal("0.28")
    assert final.entity(M).value(KG.contentLevel) == Decimal("0.42")
    assert check(final, doc, knowledge).satisfied
    # the distance to the goal shrinks to nothing, and only after the pour
    gaps = [e.distance.gap for e in result.entries]
    assert gaps == [Decimal("0.18"), Decimal("0.18"), Decimal(0)]
    assert [e.satisfied for e in result.entries] == [False, False, True]
    # the pour held the carton tipped for 10 s/L x 0.18 L: the run lasts at least that long
    assert result.entries[2].simulated - result.entries[1].simulated > 1.8
    # the carton is back where it was, upright; nothing else moved
    for iri in (M, C1):
        _, before = location_parts(kitchen.entity(iri).value(KG.location))
        _, after = location_parts(final.entity(iri).value(KG.location))
        assert all(abs(after[a] - before[a]) < Decimal("0.015") for a in before), iri


def test_a_pour_from_an_open_cup_and_a_pick_and_place_execute(knowledge, kitchen):
    poured = run(kitchen, _goal("bowl_from_cup", knowledge), knowledge)
    assert poured.satisfied
    assert [e.description for e in poured.entries[1:]] == ["pour 0.08 L from C1 into B"]
    assert poured.final.entity(C1).value(KG.contentLevel) == Decimal("0.02")
    moved = run(kitchen, _goal("cup_by_the_bowl", knowledge), knowledge)
    assert moved.satisfied and len(moved.entries) == 2
    _, position = location_parts(moved.final.entity(C1).value(KG.location))
    assert Decimal("-0.10") <= position[KG.x] <= 0 and 0 <= position[KG.y] <= Decimal("0.10")


def test_a_moved_object_is_found_again_by_replanning(knowledge, kitchen):
    cup_taken_away = person_moves("approached", C1, to=(0.32, 0.20))
    result = run(kitchen, _goal("bowl_from_cup", knowledge), knowledge, disturb=cup_taken_away)
    assert result.satisfied and result.replans == 1
    failed = result.entries[1]
    assert failed.status == "failed" and failed.replanned
    assert "closed on nothing: C1 was not where it was seen" in failed.reason
    assert result.entries[2].status == "done"
    _, position = location_parts(result.final.entity(C1).value(KG.location))
    # the cup stayed where the person put it, and was poured from there
    assert abs(position[KG.x] - Decimal("0.32")) + abs(position[KG.y] - Decimal("0.20")) < Decimal("0.02")
    assert "recovering from 1 failure" in result.message


def test_a_slipping_grasp_is_reported_and_recovered(knowledge, kitchen):
    def slip_once(moment, execution):
        if moment == "lifted" and not getattr(execution, "_slipped", False):
            execution._slipped = True
            execution.panda.slip()

    result = run(kitchen, _goal("bowl_from_cup", knowledge), knowledge, disturb=slip_once)
    assert result.satisfied
    assert result.entries[1].reason == "C1 slipped out of the gripper"


BOWL_LEFT = """
@prefix sh: <http://www.w3.org/ns/shacl#> . @prefix kg: <https://w3id.org/kgoal#> .
@prefix env: <https://w3id.org/kgoal/examples/kitchen#> . @prefix ex: <https://example.org/goal#> .
ex:Goal a sh:NodeShape, kg:Goal ; sh:targetClass kg:Environment ;
    sh:property [ sh:path kg:hasEntity ; sh:qualifiedValueShape ex:BowlLeft ; sh:qualifiedMinCount 1 ] .
ex:BowlLeft a sh:NodeShape, kg:InstanceVariation ; sh:hasValue env:B ;
    sh:property [ sh:path ( kg:location kg:pose kg:x ) ; sh:minCount 1 ; sh:maxInclusive -0.05 ] .
"""


def test_replanning_stops_at_the_limit_and_the_run_fails(knowledge, kitchen):
    # every grasp slips: a passing mishap, so the same pour is tried again, up to the limit
    # (a bowl too wide to hold, the old way to fail here, is now known to the planner)
    def always_slip(moment, execution):
        if moment == "lifted":
            execution.panda.slip()

    result = run(kitchen, _goal("bowl_from_cup", knowledge), knowledge, max_replans=2, disturb=always_slip)
    assert not result.satisfied and result.replans == 2
    assert len(result.entries) == 4
    assert all("slipped out of the gripper" in e.reason for e in result.entries[1:])
    assert result.message == "gave up after 2 replans: the goal is still not met"


def test_a_step_the_arm_cannot_carry_out_is_found_before_it_runs(knowledge, kitchen, tmp_path):
    # a robot that does not say how wide its gripper opens: the planner cannot know the bowl is
    # too wide, the check in a private scene finds out, and no plan that carries it is executed
    panda = URIRef(ENV_NS + "Panda")
    unknowing = kitchen.with_value(panda, KG.gripperOpening, None)
    goal = tmp_path / "bowl_left.ttl"
    goal.write_text(BOWL_LEFT)
    result = run(unknowing, read_goal(goal, knowledge), knowledge, max_replans=3)
    assert not result.satisfied and [e.status for e in result.entries] == ["start"]
    assert result.plans[-1].status is PlanStatus.UNREACHABLE
    assert result.message == ("the goal is unreachable: no sequence of skills reaches the goal; every plan "
                              "left needs a move of B, which failed: B is 12.3 cm wide, too wide for the "
                              "gripper (8 cm)")


def test_a_container_out_of_reach_for_pouring_is_carried_closer_first(knowledge):
    far = read_environment(KITCHEN_ENV.parent / "kitchen_far_carton.ttl", knowledge)
    result = run(far, _goal("interval", knowledge), knowledge)
    assert result.satisfied and result.replans == 0
    assert [e.description.split(" onto")[0] for e in result.entries[1:]] == [
        "move M", "open M", "pour 0.18 L from M into B"]


def test_a_skill_without_an_executor_fails_with_a_reason(knowledge, kitchen):
    # a skill declared in the ontology that no executor carries out (scooping now has one)
    whisking = dataclasses.replace(load_skills(knowledge)[KG.Scooping], iri=URIRef(str(KG) + "Whisking"))
    step = Step(whisking, (("utensil", B), ("source", M), ("target", B), ("amount", Decimal("0.01"))))
    with build_scene(kitchen, knowledge) as scene:
        panda = Panda(scene, next(iter(scene.robots.values())))
        with pytest.raises(SkillFailure, match="no executor is registered for skill kg:Whisking"):
            execute(Execution(scene, panda, knowledge), step)
        panda.close()


def test_pouring_into_a_closed_container_is_refused_in_the_simulation(knowledge, kitchen):
    pouring = load_skills(knowledge)[KG.Pouring]
    step = Step(pouring, (("source", C1), ("target", M), ("amount", Decimal("0.05"))))
    with build_scene(kitchen, knowledge) as scene:
        panda = Panda(scene, next(iter(scene.robots.values())))
        with pytest.raises(SkillFailure, match="M is closed, so nothing can be poured"):
            execute(Execution(scene, panda, knowledge), step)
        assert scene.contents[C1] == Decimal("0.10")
        panda.close()


def test_kgoal_run_writes_final_state_and_trace_and_exits_0(tmp_path):
    out = tmp_path / "run"
    video = tmp_path / "open.gif"
    code, stdout, stderr = run_cli("run", KITCHEN_ENV, GOALS / "open_carton.ttl", "-o", out,
                                   "--record", video)
    assert code == 0, stderr
    assert "SATISFIED: goal reached after 1 skill" in stdout
    assert "1/1 open M" in stderr and "done" in stderr  # the progress bar
    assert video.stat().st_size > 10_000
    from PIL import Image

    with Image.open(video) as gif:
        assert gif.n_frames > 40 and gif.size == (400, 300)
    final = read_environment(out / "final.ttl", _knowledge())
    assert final.entity(M).value(KG.isOpen) is True
    trace = json.loads((out / "trace.json").read_text())
    assert [e["status"] for e in trace["trace"]] == ["start", "done"]
    assert trace["trace"][1]["skill"] == str(KG.OpeningContainer)
    graph = Graph().parse(out / "trace.ttl")
    rows = graph.query("""
        PREFIX kg: <https://w3id.org/kgoal#>
        SELECT ?index ?satisfied WHERE { ?trace a kg:ExecutionTrace ; kg:hasTraceStep ?s .
            ?s kg:stepIndex ?index ; kg:satisfiesGoal ?satisfied } ORDER BY ?index""")
    assert [(int(i), bool(s)) for i, s in rows] == [(0, False), (1, True)]


def test_kgoal_run_json_and_exit_1_when_the_goal_is_out_of_reach(tmp_path):
    code, stdout, _ = run_cli("run", KITCHEN_ENV, GOALS / "zone_back_table.ttl", "-o", tmp_path, "--json")
    assert code == 1
    result = json.loads(stdout)
    assert result["satisfied"] is False and result["replans"] == 0
    assert [e["status"] for e in result["trace"]] == ["start"]  # nothing was tried
    assert "the destination is 1.99 m from Panda, further than the 0.855 m" in result["message"]


@pytest.mark.parametrize("extra, words", [
    (("--record", "video.avi"), "cannot record a .avi file; use .mp4 or .gif"),
    (("--metric", "fastest"), "unknown metric 'fastest'"),
    (("--max-replans", "-1"), "--max-replans must be 0 or more"),
])
def test_kgoal_run_bad_options(tmp_path, extra, words):
    code, stdout, stderr = run_cli("run", KITCHEN_ENV, GOALS / "interval.ttl", "-o", tmp_path / "o", *extra)
    assert code == 2 and words in stderr and stdout == ""
    assert not (tmp_path / "o").exists()


def test_kgoal_run_needs_a_robot(tmp_path):
    text = KITCHEN_ENV.read_text()
    no_robot = tmp_path / "kitchen.ttl"
    no_robot.write_text(text.replace(", env:Person, env:Panda .", ", env:Person ."))
    code, _, stderr = run_cli("run", no_robot, GOALS / "interval.ttl", "-o", tmp_path / "o")
    assert code == 2 and "no kg:Robot to carry out the plan" in stderr


def _knowledge():
    from kgoal.rdf.ontology import load_knowledge

    return load_knowledge(())


def test_with_particles_the_amount_is_measured_and_the_loop_closes_on_it(knowledge, kitchen):
    """Liquid as spheres: what arrives is counted, not assumed; the run replans on the counts."""
    result = run(kitchen, _goal("bowl_from_cup", knowledge), knowledge, particles=True)
    assert result.satisfied
    pours = [e for e in result.entries if e.step is not None and e.step.skill.iri == KG.Pouring]
    assert pours and all(e.measured is not None and e.measured > 0 for e in pours)
    # every amount read back is a count of 10 mL spheres
    for node in result.final.entities.values():
        level = node.value(KG.contentLevel)
        if level is not None:
            assert level % Decimal("0.01") == 0
    # spheres are conserved: what is not in a container lies on the table
    before = sum(n.value(KG.contentLevel) or 0 for n in kitchen.entities.values())
    after = sum(n.value(KG.contentLevel) or 0 for n in result.final.entities.values())
    assert after <= before
