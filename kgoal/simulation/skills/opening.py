"""The kg:OpeningContainer executor: the cap is unscrewed, lifted off and put down beside the
container, clear of everything else. It reads where things are from the simulation when it
starts (not from the plan) and checks that the container is open before it returns."""

from __future__ import annotations

import math
from dataclasses import dataclass

from rdflib import URIRef

from kgoal.model.knowledge import short
from kgoal.planning.steps import Step
from kgoal.simulation.robot import COARSE, EXACT, Panda, yaw_down
from kgoal.simulation.scene import Scene
from kgoal.simulation.skills.base import Execution, SkillFailure
from kgoal.simulation.skills.grasping import (
    SETTLE_STEPS,
    clear_path,
    free_spots,
    grip_yaw,
    safe_height,
)
from kgoal.simulation.transforms import compose
from kgoal.world.rotations import Vector, about_vertical

UNSCREW = math.pi / 2  # the turn of the wrist that loosens a cap
ABOVE_CAP = 0.02  # metres above the safe height the hand comes down from onto a cap
CAP_LIFT = 0.01  # metres the cap rises while it is unscrewed
CAP_SET_DOWN = 0.004  # metres above the support the cap is let go
SPOT_RADII = (0.10, 0.14, 0.18, 0.22, 0.26, 0.30)  # metres from the container where the cap may go down
APART = 0.03  # metres the cap keeps from every other object's footprint


@dataclass(frozen=True)
class Opening:
    """The tool poses of taking the cap off and putting it down, checked before anything moves."""

    orientation: tuple  # the hand over the cap
    twisted: tuple  # the hand once the cap is unscrewed
    cap: Vector  # where the cap is gripped
    spot: Vector  # where it is put down (on the support)


def open_container(run: Execution, step: Step) -> None:
    scene, panda = run.scene, run.panda
    iri = step.argument("container")
    if scene.is_open(iri):
        return
    cap = scene.caps[iri]
    way = opening_plan(scene, panda, iri, EXACT)
    cap_pos, orientation, twisted, spot = way.cap, way.orientation, way.twisted, way.spot
    what = f"the cap of {short(iri)}"
    panda.open_gripper()
    panda.move_to((cap_pos[0], cap_pos[1], safe_height(scene) + ABOVE_CAP), orientation, what)
    panda.move_to(cap_pos, orientation, what)
    run.moment("approached")
    if panda.close_on(cap.body) is None:
        raise SkillFailure(f"the gripper closed on nothing: the cap of {short(iri)} was not there",
                           lasting=False)
    scene.remove_cap(iri)
    panda.move_to((cap_pos[0], cap_pos[1], cap_pos[2] + CAP_LIFT), twisted, "the unscrewed cap")
    panda.move_to((cap_pos[0], cap_pos[1], safe_height(scene)), twisted, "the unscrewed cap")
    if not scene.is_open(iri):
        raise SkillFailure(f"the cap of {short(iri)} did not come off", lasting=False)
    panda.move_to((spot[0], spot[1], safe_height(scene)), twisted, "a free spot for the cap")
    down = (spot[0], spot[1], spot[2] + cap.height / 2 + CAP_SET_DOWN)
    panda.move_to(down, twisted, "a free spot for the cap")
    panda.release()
    scene.step(SETTLE_STEPS)
    panda.move_to((spot[0], spot[1], safe_height(scene)), twisted, "the retreat")
    panda.go_ready(safe_height(scene))
    if not scene.is_open(iri):
        raise SkillFailure(f"the cap fell back onto {short(iri)}", lasting=False)


def feasible(scene: Scene, panda: Panda, step: Step) -> str | None:
    """Why the container cannot be opened here, by inverse kinematics alone; None if it can."""
    iri = step.argument("container")
    if scene.is_open(iri):
        return None
    try:
        opening_plan(scene, panda, iri)
    except SkillFailure as failure:
        return failure.detail
    return None


def opening_plan(scene: Scene, panda: Panda, iri: URIRef, every: int = COARSE) -> Opening:
    """The way to the cap, the unscrewing turn, and the first free spot around the container
    (nearest first) the arm can carry the cap to, set it down on and back off from."""
    cap = scene.caps[iri]
    cap_pos, _ = scene.base_pose(cap.body)
    safe = safe_height(scene)
    candidates = [yaw_down(grip_yaw(scene, panda, iri))]
    candidates += [compose(about_vertical(UNSCREW), candidates[0]), compose(about_vertical(-UNSCREW),
                                                                            candidates[0])]
    reached = False
    for orientation in candidates:
        twisted = compose(about_vertical(UNSCREW), orientation)
        taking = [panda.tool_pose(), ((cap_pos[0], cap_pos[1], safe + ABOVE_CAP), orientation),
                  (cap_pos, orientation),
                  ((cap_pos[0], cap_pos[1], cap_pos[2] + CAP_LIFT), twisted),
                  ((cap_pos[0], cap_pos[1], safe), twisted)]
        if not clear_path(scene, panda, taking, every, iri):
            continue
        reached = True
        spots = free_spots(scene, iri, scene.world_frame(iri)[0], SPOT_RADII, APART, _radius(scene, cap.body))
        for spot in spots:
            down = (spot[0], spot[1], spot[2] + cap.height / 2 + CAP_SET_DOWN)
            putting = [taking[-1], ((spot[0], spot[1], safe), twisted), (down, twisted),
                       ((spot[0], spot[1], safe), twisted)]
            if clear_path(scene, panda, putting, every):
                return Opening(orientation, twisted, cap_pos, spot)
    if not reached:
        raise SkillFailure(f"the Panda cannot reach the cap of {short(iri)} to unscrew it")
    raise SkillFailure(f"there is no free place within reach to put the cap of {short(iri)} down")


def _radius(scene: Scene, body: int) -> float:
    import pybullet as p

    low, high = p.getAABB(body, physicsClientId=scene.client)
    return max(high[0] - low[0], high[1] - low[1]) / 2
