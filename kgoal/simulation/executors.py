"""The bundled skill executors besides pouring: pick-and-place, and opening a container (its
cap is unscrewed, lifted off and put down beside it).

Each reads where things are from the simulation when it starts (not from the plan) and checks
its outcome before it returns, raising SkillFailure with a sentence saying what went wrong.
"""

from __future__ import annotations

import math

from rdflib import URIRef

from kgoal.model.knowledge import short
from kgoal.model.terms import KG
from kgoal.planning.steps import Step
from kgoal.simulation.execution import Execution, SkillFailure, movable, register
from kgoal.simulation.grasping import arrived, grip_yaw, pick, place, safe_height, world_point
from kgoal.simulation.robot import Panda, yaw_down
from kgoal.simulation.scene import IDENTITY, Scene, Vector
from kgoal.variations.algebra import location_parts


@register(KG.PickAndPlace, carries=("object",))
def pick_and_place(run: Execution, step: Step) -> None:
    iri = step.argument("object")
    bottom = world_point(run.scene, step.argument("destination"))
    hold = pick(run, iri)
    place(run, iri, bottom, hold)
    run.panda.go_ready()
    arrived(run.scene, iri, bottom, "its destination")


@register(KG.OpeningContainer)
def open_container(run: Execution, step: Step) -> None:
    import pybullet as p

    scene, panda = run.scene, run.panda
    iri = step.argument("container")
    if scene.is_open(iri):
        return
    cap = scene.caps[iri]
    cap_pos, _ = p.getBasePositionAndOrientation(cap.body, physicsClientId=scene.client)
    orientation = yaw_down(grip_yaw(scene, panda, iri))
    what = f"the cap of {short(iri)}"
    panda.open_gripper()
    panda.move_to((cap_pos[0], cap_pos[1], safe_height(scene) + 0.02), orientation, what)
    panda.move_to(cap_pos, orientation, what)
    run.moment("approached")
    if panda.close_on(cap.body) is None:
        raise SkillFailure(f"the gripper closed on nothing: the cap of {short(iri)} was not there")
    scene.remove_cap(iri)
    twisted = p.multiplyTransforms((0, 0, 0), p.getQuaternionFromEuler((0, 0, math.pi / 2)),
                                   (0, 0, 0), orientation)[1]
    panda.move_to((cap_pos[0], cap_pos[1], cap_pos[2] + 0.01), twisted, "the unscrewed cap")
    panda.move_to((cap_pos[0], cap_pos[1], safe_height(scene)), twisted, "the unscrewed cap")
    if not scene.is_open(iri):
        raise SkillFailure(f"the cap of {short(iri)} did not come off")
    spot = _free_spot(scene, panda, iri, twisted)
    panda.move_to((spot[0], spot[1], safe_height(scene)), twisted, "a free spot for the cap")
    panda.move_to((spot[0], spot[1], spot[2] + cap.height / 2 + 0.004), twisted, "a free spot for the cap")
    panda.release()
    scene.step(60)
    panda.move_to((spot[0], spot[1], safe_height(scene)), twisted, "the retreat")
    panda.go_ready()
    if not scene.is_open(iri):
        raise SkillFailure(f"the cap fell back onto {short(iri)}")


def _free_spot(scene: Scene, panda: Panda, iri: URIRef, orientation) -> Vector:
    """A reachable place on the container's support, clear of every other object."""
    import pybullet as p

    node = scene.env.entities[iri]
    reference, _ = location_parts(node.value(KG.location))
    bottom, _ = scene.world_frame(iri)
    support = scene.bodies.get(reference)
    tops = [scene.world_frame(o)[0] for o in scene.bodies if o != iri and movable(scene, o)]
    for radius in (0.10, 0.14, 0.18):
        for k in range(12):
            angle = k * math.pi / 6
            spot = (bottom[0] + radius * math.cos(angle), bottom[1] + radius * math.sin(angle), bottom[2])
            if support is not None:
                centre, orn = scene.world_frame(reference)
                inv = p.invertTransform(centre, orn)
                local = p.multiplyTransforms(*inv, spot, IDENTITY)[0]
                if abs(local[0]) > support.size[0] / 2 - 0.03 or abs(local[1]) > support.size[1] / 2 - 0.03:
                    continue
            if any(math.dist(spot[:2], t[:2]) < 0.08 for t in tops):
                continue
            if panda.can_reach((spot[0], spot[1], spot[2] + 0.02), orientation):
                return spot
    raise SkillFailure(f"there is no free place within reach to put the cap of {short(iri)} down")
