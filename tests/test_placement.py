"""Where things are set down: one footprint rule for planner and simulator, a zone's free part
chosen over its taken middle, what stands in the way set aside first (or the place named as
taken when it cannot be moved), and arm paths that keep off the furniture."""

from __future__ import annotations

import math
from decimal import Decimal

import pytest
from helpers import ENV_NS, GOALS
from rdflib import URIRef

from kgoal.model.environment import location
from kgoal.model.terms import KG
from kgoal.planning.planner import PlanStatus, plan
from kgoal.planning.targets import Footprints
from kgoal.rdf.goals import read_goal
from kgoal.simulation.robot import DOWN, MotionError, Panda
from kgoal.simulation.run import run
from kgoal.simulation.scene import build_scene
from kgoal.variations.algebra import location_parts
from kgoal.world.layout import ROOM, crowds, footprint_radius, solid

B, M, C1, TABLE = (URIRef(ENV_NS + n) for n in ("B", "M", "C1", "FrontTable"))
ZONE = {KG.x: (Decimal("-0.05"), Decimal("0")), KG.y: (Decimal("0"), Decimal("0.05"))}  # cup_in_small_zone


@pytest.fixture(scope="module")
def zone_goal(knowledge):
    return read_goal(GOALS / "cup_in_small_zone.ttl", knowledge)


def _standing(kitchen, entity, x: str, y: str):
    return kitchen.with_value(entity, KG.location, location(TABLE, Decimal(x), Decimal(y)))


def _destination(step):
    return location_parts(dict(step.arguments)["destination"])[1]


def _radius(env, knowledge, iri):
    body = solid(iri, env.entity(iri), knowledge)
    return footprint_radius(body.shape, body.size)


def test_a_free_corner_of_a_covered_zone_is_found_exactly(knowledge, kitchen):
    # the bowl covers all of the 5 cm zone but a sliver at its corner farthest away
    bowl = _standing(kitchen, B, "0.06", "-0.01")
    ranges = {axis: bounds for axis, bounds in ZONE.items()}
    cup = bowl.entity(C1)
    spot = Footprints.around(bowl, knowledge, cup, TABLE).uncovered({}, ranges)
    reach = _radius(bowl, knowledge, C1) + _radius(bowl, knowledge, B)
    assert spot is not None and all(lo <= spot[a] <= hi for a, (lo, hi) in ZONE.items())
    assert math.dist((float(spot[KG.x]), float(spot[KG.y])), (0.06, -0.01)) >= reach
    covered = _standing(kitchen, B, "-0.025", "0.025")
    assert Footprints.around(covered, knowledge, covered.entity(C1), TABLE).uncovered({}, ranges) is None


def test_footprints_may_touch_but_not_overlap():
    assert not crowds((0.0, 0.0), 0.03, (0.08, 0.0), 0.05)  # touching
    assert crowds((0.0, 0.0), 0.03, (0.079, 0.0), 0.05)  # a millimetre of overlap
    assert crowds((0.0, 0.0), 0.03, (0.09, 0.0), 0.05, room=ROOM)  # touching, but no room for fingers
    assert not crowds((0.0, 0.0, 5.0), 0.03, (0.10, 0.0, -5.0), 0.05, room=ROOM)  # heights do not matter


def test_a_zone_whose_middle_is_crowded_gets_its_free_part(knowledge, kitchen, zone_goal):
    env = _standing(kitchen, M, "0.05", "-0.02")  # beside the zone's middle, clear of its far corner
    result = plan(env, zone_goal, knowledge)
    assert result.status is PlanStatus.PLANNED and len(result.steps) == 1
    spot = _destination(result.steps[0])
    assert all(lo <= spot[axis] <= hi for axis, (lo, hi) in ZONE.items())
    assert (spot[KG.x], spot[KG.y]) != (Decimal("-0.025"), Decimal("0.025"))
    _, there = location_parts(env.entity(M).value(KG.location))
    apart = math.dist((float(spot[KG.x]), float(spot[KG.y])), (float(there[KG.x]), float(there[KG.y])))
    assert apart >= _radius(env, knowledge, C1) + _radius(env, knowledge, M) + ROOM


def test_what_stands_in_the_zone_is_set_aside_first(knowledge, kitchen, zone_goal):
    env = _standing(kitchen, M, "-0.025", "0.025")  # the carton on the zone's middle
    result = plan(env, zone_goal, knowledge)
    assert result.status is PlanStatus.PLANNED and result.verified
    assert [dict(s.arguments)["object"] for s in result.steps] == [M, C1]
    after = env
    for step in result.steps:
        obj = dict(step.arguments)["object"]
        after = after.with_value(obj, KG.location, dict(step.arguments)["destination"])
    _, cup_at = location_parts(after.entity(C1).value(KG.location))
    assert Footprints.around(after, knowledge, after.entity(C1), TABLE).occupants(cup_at) == []


def test_a_zone_covered_by_what_cannot_be_moved_is_unreachable_with_both_reasons(knowledge, kitchen,
                                                                                 zone_goal):
    env = _standing(kitchen, B, "-0.025", "0.025")  # the bowl, too wide to grasp, on the zone
    result = plan(env, zone_goal, knowledge)
    assert result.status is PlanStatus.UNREACHABLE
    assert "the place for C1 is taken: B stands there and cannot be set aside" in result.explanation
    assert "no grasp of B" in result.explanation
    assert result.proven  # every place in the zone is under B (checked exactly), and B cannot be held


def test_the_cup_goes_to_the_zone_after_the_carton_is_set_aside(knowledge, kitchen, zone_goal):
    env = _standing(kitchen, M, "-0.025", "0.025")
    result = run(env, zone_goal, knowledge)
    assert result.satisfied, result.message
    assert [e.status for e in result.entries[1:]] == ["done", "done"]  # nothing knocked on the way
    assert result.replans == 0


def test_a_path_into_the_table_is_no_path_though_inverse_kinematics_reaches_it(knowledge, kitchen):
    with build_scene(kitchen, knowledge) as scene:
        panda = Panda(scene, next(iter(scene.robots.values())))
        try:
            top = scene.world_frame(TABLE)[0][2]
            inside = ((0.0, 0.0, top - 0.05), DOWN)  # the hand 5 cm into the table top
            above = ((0.0, 0.0, top + 0.15), DOWN)
            assert panda.solve(*inside) is not None
            assert panda.follow([above, inside]) is None
            assert panda.follow([above, ((0.0, 0.0, top + 0.10), DOWN)]) is not None
        finally:
            panda.close()


def test_a_motion_whose_inverse_kinematics_jumps_branch_is_refused(knowledge, kitchen, monkeypatch):
    with build_scene(kitchen, knowledge) as scene:
        panda = Panda(scene, next(iter(scene.robots.values())))
        try:
            start, orientation = panda.tool_pose()
            goal = (start[0], start[1], start[2] - 0.10)
            assert len(panda.trajectory(goal, orientation)) > 3  # a plain 10 cm line down
            solve = panda.solve
            calls = []

            def flipping(position, orientation, seed=None):
                found = solve(position, orientation, seed)
                calls.append(found)
                if len(calls) == 3 and found is not None:  # the wrist turned over half way
                    found = (*found[:6], found[6] - 2.5)
                return found

            monkeypatch.setattr(panda, "solve", flipping)
            with pytest.raises(MotionError, match="turn over"):
                panda.trajectory(goal, orientation)
        finally:
            panda.close()
