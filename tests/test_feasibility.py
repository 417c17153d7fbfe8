"""Executors that check their poses before moving: alternatives instead of failing on the first
pose (a pour beside the target when the pose high above it is out of reach), `check_plan`'s
verdict on a plan before it runs, outcomes judged by the declared effects and the ontology's
tolerances, and nothing dropped when a skill fails while holding something."""

from __future__ import annotations

import math
from decimal import Decimal

import pytest
from helpers import ENV_NS, GOALS
from rdflib import URIRef

from kgoal.model.environment import location
from kgoal.model.terms import KG
from kgoal.planning.skills import load_skills
from kgoal.planning.steps import Step
from kgoal.rdf.goals import read_goal
from kgoal.simulation.execution import Execution, SkillFailure, execute
from kgoal.simulation.feasibility import check_plan
from kgoal.simulation.robot import Panda
from kgoal.simulation.run import run
from kgoal.simulation.scene import build_scene
from kgoal.simulation.skills.base import TIPPED, tolerance
from kgoal.simulation.skills.grasping import PREFERRED_HEADINGS
from kgoal.simulation.skills.pouring import pour_plan
from kgoal.simulation.transforms import chain, invert, point_in
from kgoal.sweep.spec import read_spec
from kgoal.sweep.variants import draw_variant
from kgoal.variations.algebra import location_parts
from kgoal.world.rotations import IDENTITY

B, M, C1, TABLE = (URIRef(ENV_NS + n) for n in ("B", "M", "C1", "FrontTable"))
# a kitchen of the baseline sweep (seed 0) where the way to the fixed pose high above the bowl
# left the arm's workspace ("cannot reach the place above B at (0.07, 0.22, 1.22) m")
OUT_OF_REACH_ABOVE = 140
NO_SPOT_FOR_THE_CAP = 114  # "cannot reach a free spot for the cap at (0.02, 0.03, 0.86) m"


def _variant(knowledge, kitchen, index):
    return draw_variant(kitchen, knowledge, read_spec(None, kitchen, knowledge), 0, index).environment


def _pour(knowledge, source, target, amount="0.05"):
    return Step(load_skills(knowledge)[KG.Pouring], (("source", source), ("target", target),
                                                     ("amount", Decimal(amount))))


def test_the_tolerances_come_from_the_ontology(knowledge):
    for skill in (KG.Pouring, KG.OpeningContainer, KG.PickAndPlace):
        assert tolerance(knowledge, skill, KG.disturbanceTolerance) == pytest.approx(0.02)
    assert tolerance(knowledge, KG.PickAndPlace, KG.placementTolerance) == pytest.approx(0.02)


def _fixed_pose(scene, panda, planned):
    """The pose the executor used to take: the first heading whose pose above the target it
    reaches, the way there from the lifted source unchecked."""
    from kgoal.simulation.skills.pouring import POUR_TILT, _pouring_mouth, _tipped, _upright_holds

    low = _pouring_mouth(scene, B)
    above = planned.pose.entry
    grip = invert((planned.way.grip, planned.way.hold.orientation))
    mouth = point_in(grip, scene.top_centre(M))
    for over, sign in _upright_holds(scene, panda, planned.way.hold, low, PREFERRED_HEADINGS):
        tipped = _tipped(over, sign, POUR_TILT)
        if panda.can_follow([(above, over.orientation), (above, tipped), (low, tipped)], mouth):
            return over, mouth
    raise AssertionError("no fixed pose")


def test_a_pour_whose_fixed_pose_is_out_of_reach_takes_an_alternative(knowledge, kitchen):
    env = _variant(knowledge, kitchen, OUT_OF_REACH_ABOVE)
    with build_scene(env, knowledge) as scene:
        panda = Panda(scene, next(iter(scene.robots.values())))
        planned = pour_plan(scene, panda, M, B)
        fixed, mouth = _fixed_pose(scene, panda, planned)
        lifted = chain((planned.way.lifted, planned.way.hold.orientation), (mouth, IDENTITY))
        # the way from the lifted carton to the old pose leaves the workspace; the new one does not
        assert not panda.can_follow([lifted, (planned.pose.entry, fixed.orientation)], mouth, every=1)
        assert panda.can_follow([lifted, (planned.pose.entry, planned.pose.over.orientation)], mouth,
                                every=1)
        panda.close()
    result = run(env, read_goal(GOALS / "interval.ttl", knowledge), knowledge)
    assert result.satisfied and result.replans == 0
    assert [e.status for e in result.entries[1:]] == ["done"]


def test_the_cap_goes_down_on_a_free_spot_the_arm_reaches(knowledge, kitchen):
    # the baseline's first spot beside the carton was out of reach on the way down
    env = _variant(knowledge, kitchen, NO_SPOT_FOR_THE_CAP)
    result = run(env, read_goal(GOALS / "interval.ttl", knowledge), knowledge)
    assert result.satisfied and result.replans == 0
    assert [e.description for e in result.entries[1:]][0] == "open M"
    assert [e.status for e in result.entries[1:]] == ["done", "done"]


def test_check_plan_passes_the_kitchens_plan(knowledge, kitchen):
    # how long it takes is measured by benchmarks/run_speed.py ("check s"), not timed here
    steps = [Step(load_skills(knowledge)[KG.OpeningContainer], (("container", M),)),
             _pour(knowledge, M, B, "0.18")]
    verdict = check_plan(kitchen, knowledge, steps)
    assert verdict.feasible and verdict.reason is None and verdict.unchecked == ()
    assert verdict.seconds > 0


def test_check_plan_names_the_first_infeasible_step_and_why(knowledge, kitchen):
    reference, _ = location_parts(kitchen.entity(C1).value(KG.location))
    far = kitchen.with_value(C1, KG.location, location(reference, Decimal("2.5"), Decimal("1.5")))
    steps = [Step(load_skills(knowledge)[KG.OpeningContainer], (("container", M),)),
             _pour(knowledge, C1, B)]
    verdict = check_plan(far, knowledge, steps)
    assert verdict.infeasible == 1
    assert verdict.reason == "the Panda cannot reach C1 to grasp it from the side"
    # the opening was checked in the state the plan starts from; the pour after it, opened
    assert check_plan(far, knowledge, steps[:1]).feasible


def test_a_pour_that_fails_while_holding_sets_the_source_down_upright(knowledge, kitchen):
    def fail_when_tipped(moment, execution):
        if moment == "tipped":
            raise SkillFailure("the person asked the robot to stop")

    with build_scene(kitchen, knowledge) as scene:
        panda = Panda(scene, next(iter(scene.robots.values())))
        scene.settle(0.5)
        home, _ = scene.world_frame(C1)
        with pytest.raises(SkillFailure, match="asked the robot to stop"):
            execute(Execution(scene, panda, knowledge, fail_when_tipped), _pour(knowledge, C1, B))
        scene.settle(0.5)
        now, _ = scene.world_frame(C1)
        assert panda.grasp is None
        assert scene.tilt(C1) < TIPPED  # upright, not dropped
        assert abs(now[2] - home[2]) < 0.005  # standing on the table it came from
        assert math.dist(now[:2], home[:2]) < 0.05  # where it was taken from (that spot is free)
        panda.close()


def test_bowl_from_cup_reports_no_failed_step(knowledge, kitchen):
    result = run(kitchen, read_goal(GOALS / "bowl_from_cup.ttl", knowledge), knowledge)
    assert result.satisfied and result.replans == 0
    assert [e.status for e in result.entries] == ["start", "done"]
    assert result.message == "goal reached after 1 skill"




def test_a_destination_another_object_stands_on_is_refused_by_name(knowledge, kitchen):
    reference, bowl = location_parts(kitchen.entity(B).value(KG.location))
    move = load_skills(knowledge)[KG.PickAndPlace]
    onto_the_bowl = location(reference, bowl[KG.x] + Decimal("0.02"), bowl[KG.y])
    verdict = check_plan(kitchen, knowledge, [Step(move, (("destination", onto_the_bowl), ("object", C1)))])
    assert verdict.infeasible == 0 and verdict.reason == "the place for C1 is taken: B stands there"
    beside = location(reference, bowl[KG.x] - Decimal("0.12"), bowl[KG.y] - Decimal("0.10"))
    assert check_plan(kitchen, knowledge, [Step(move, (("destination", beside), ("object", C1)))]).feasible


def test_a_closed_container_moved_by_the_plan_stays_closed_in_the_private_scene(knowledge, kitchen):
    # move the closed carton, then pour from it: the cap went with it, so the pour is refused
    reference, carton = location_parts(kitchen.entity(M).value(KG.location))
    moved = location(reference, carton[KG.x] + Decimal("0.10"), carton[KG.y] - Decimal("0.10"))
    steps = [Step(load_skills(knowledge)[KG.PickAndPlace], (("destination", moved), ("object", M))),
             _pour(knowledge, M, B)]
    verdict = check_plan(kitchen, knowledge, steps)
    assert verdict.infeasible == 1 and verdict.reason == "M is closed, so nothing can be poured"
