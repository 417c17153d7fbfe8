"""The kg:OpeningContainer executor: the cap is unscrewed, lifted off and put down beside the
container, clear of everything else. It reads where things are from the simulation when it
starts (not from the plan) and checks that the container is open before it returns."""

from __future__ import annotations

import math

from rdflib import URIRef

from kgoal.model.knowledge import short
from kgoal.model.terms import KG
from kgoal.planning.steps import Step
from kgoal.simulation.robot import Panda, yaw_down
from kgoal.simulation.scene import Scene
from kgoal.simulation.skills.base import Execution, SkillFailure, movable
from kgoal.simulation.skills.grasping import SETTLE_STEPS, grip_yaw, safe_height
from kgoal.simulation.transforms import compose, invert, point_in
from kgoal.variations.algebra import location_parts
from kgoal.world.rotations import Vector, about_vertical

UNSCREW = math.pi / 2  # the turn of the wrist that loosens a cap
ABOVE_CAP = 0.02  # metres above the safe height the hand comes down from onto a cap
CAP_LIFT = 0.01  # metres the cap rises while it is unscrewed
CAP_SET_DOWN = 0.004  # metres above the support the cap is let go
SPOT_RADII = (0.10, 0.14, 0.18)  # metres from the container where the cap may go down
SPOT_DIRECTIONS = 12
EDGE = 0.03  # metres kept from the support's edge
APART = 0.08  # metres kept from every other object


def open_container(run: Execution, step: Step) -> None:
    scene, panda = run.scene, run.panda
    iri = step.argument("container")
    if scene.is_open(iri):
        return
    cap = scene.caps[iri]
    cap_pos, _ = scene.base_pose(cap.body)
    orientation = yaw_down(grip_yaw(scene, panda, iri))
    what = f"the cap of {short(iri)}"
    panda.open_gripper()
    panda.move_to((cap_pos[0], cap_pos[1], safe_height(scene) + ABOVE_CAP), orientation, what)
    panda.move_to(cap_pos, orientation, what)
    run.moment("approached")
    if panda.close_on(cap.body) is None:
        raise SkillFailure(f"the gripper closed on nothing: the cap of {short(iri)} was not there")
    scene.remove_cap(iri)
    twisted = compose(about_vertical(UNSCREW), orientation)
    panda.move_to((cap_pos[0], cap_pos[1], cap_pos[2] + CAP_LIFT), twisted, "the unscrewed cap")
    panda.move_to((cap_pos[0], cap_pos[1], safe_height(scene)), twisted, "the unscrewed cap")
    if not scene.is_open(iri):
        raise SkillFailure(f"the cap of {short(iri)} did not come off")
    spot = _free_spot(scene, panda, iri, twisted)
    panda.move_to((spot[0], spot[1], safe_height(scene)), twisted, "a free spot for the cap")
    down = (spot[0], spot[1], spot[2] + cap.height / 2 + CAP_SET_DOWN)
    panda.move_to(down, twisted, "a free spot for the cap")
    panda.release()
    scene.step(SETTLE_STEPS)
    panda.move_to((spot[0], spot[1], safe_height(scene)), twisted, "the retreat")
    panda.go_ready()
    if not scene.is_open(iri):
        raise SkillFailure(f"the cap fell back onto {short(iri)}")


def _free_spot(scene: Scene, panda: Panda, iri: URIRef, orientation) -> Vector:
    """A reachable place on the container's support, clear of every other object."""
    node = scene.env.entities[iri]
    reference, _ = location_parts(node.value(KG.location))
    bottom, _ = scene.world_frame(iri)
    support = scene.bodies.get(reference)
    tops = [scene.world_frame(o)[0] for o in scene.bodies if o != iri and movable(scene, o)]
    for radius in SPOT_RADII:
        for k in range(SPOT_DIRECTIONS):
            angle = k * 2 * math.pi / SPOT_DIRECTIONS
            spot = (bottom[0] + radius * math.cos(angle), bottom[1] + radius * math.sin(angle), bottom[2])
            if support is not None:
                local = point_in(invert(scene.world_frame(reference)), spot)
                if abs(local[0]) > support.size[0] / 2 - EDGE or abs(local[1]) > support.size[1] / 2 - EDGE:
                    continue
            if any(math.dist(spot[:2], t[:2]) < APART for t in tops):
                continue
            if panda.can_reach((spot[0], spot[1], spot[2] + ABOVE_CAP), orientation):
                return spot
    raise SkillFailure(f"there is no free place within reach to put the cap of {short(iri)} down")
