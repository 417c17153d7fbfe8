"""The kg:PickAndPlace executor: grasp the object, carry it to its destination, set it down.
The grasp is chosen (before anything moves) among those with which the arm can also set the
object down at its destination, turning it about the vertical on the way if the wrist needs
to (as a person turns a cup while carrying it: a grasp that suits where the cup stands may not
suit where it goes)."""

from __future__ import annotations

import math

from rdflib import URIRef

from kgoal.model.knowledge import short
from kgoal.planning.steps import Step
from kgoal.simulation.robot import COARSE, EXACT, Panda
from kgoal.simulation.scene import Scene
from kgoal.simulation.skills.base import Execution, SkillFailure
from kgoal.simulation.skills.grasping import (
    Approach,
    Hold,
    approaches,
    arrived,
    can_place,
    graspable,
    occupants,
    pick,
    place,
    safe_height,
    world_point,
)
from kgoal.simulation.transforms import compose
from kgoal.world.rotations import Vector, about_vertical

TURNS = (0, 45, -45, 90, -90, 135, -135, 180)  # degrees the object may turn while carried


def pick_and_place(run: Execution, step: Step) -> None:
    iri = step.argument("object")
    bottom = world_point(run.scene, step.argument("destination"))
    way, carried = _way(run.scene, run.panda, iri, bottom, EXACT)
    pick(run, iri, way=way)
    place(run, iri, bottom, carried)
    run.panda.go_ready(safe_height(run.scene))
    arrived(run, step.skill.iri, iri, bottom, "its destination")


def feasible(scene: Scene, panda: Panda, step: Step) -> str | None:
    """Why the object cannot be taken to its destination here, by inverse kinematics alone."""
    try:
        _way(scene, panda, step.argument("object"), world_point(scene, step.argument("destination")))
    except SkillFailure as failure:
        return failure.detail
    return None


def _way(scene: Scene, panda: Panda, iri: URIRef, bottom: Vector,
         every: int = COARSE) -> tuple[Approach, Hold]:
    """The first grasp with which the object can also be set down at `bottom`, and how it is
    held there (the grasp turned about the vertical by the first of TURNS that the arm reaches)."""
    graspable(scene, panda, iri)
    taken = occupants(scene, iri, bottom)
    if taken:
        raise SkillFailure(f"the place for {short(iri)} is taken: "
                           f"{' and '.join(short(o) for o in taken)} stands there")
    found = False
    for way in approaches(scene, panda, iri, False, every):
        found = True
        for turn in TURNS:
            turned = compose(about_vertical(math.radians(turn)), way.hold.orientation)
            carried = Hold(turned, way.hold.grip_height)
            if can_place(scene, panda, iri, bottom, carried, every, (way.lifted, way.hold.orientation)):
                return way, carried
    if not found:
        raise SkillFailure(f"the Panda cannot reach {short(iri)} to grasp it")
    raise SkillFailure(f"the Panda cannot reach the place for {short(iri)} holding it")
