"""Pouring with the Panda: the source grasped from the side, held upright over the target,
tipped by a roll of the wrist about its mouth (or lip), held while the liquid runs, put back.

Without particles the flow model decides what arrives (`kgoal.simulation.flow`: 10 s per
litre tipped); with particles the source is tipped a little further at a time until enough
spheres have left it, and what lands in the target is counted.
"""

from __future__ import annotations

import math
from fractions import Fraction

from rdflib import URIRef

from kgoal.model.knowledge import short
from kgoal.model.terms import KG
from kgoal.planning.steps import Step
from kgoal.simulation.execution import Execution, SkillFailure, register
from kgoal.simulation.flow import Flow
from kgoal.simulation.grasping import (
    PREFERRED_HEADINGS,
    Hold,
    arrived,
    check_holding,
    heading,
    overlap,
    pick,
    place,
    safe_height,
)
from kgoal.simulation.robot import Panda
from kgoal.simulation.scene import IDENTITY, Scene, Vector

POUR_TILT = math.radians(110.0)
POUR_HEIGHT = 0.05  # the mouth above the target's rim while pouring
PARTICLE_START_TILT = 50.0  # degrees: tipped this far, nothing runs out yet
PARTICLE_TILT_STEP = math.radians(3.0)
PARTICLE_MAX_TILT = math.radians(150.0)


@register(KG.Pouring, carries=("source",))
def pour(run: Execution, step: Step) -> None:
    import pybullet as p

    scene, panda = run.scene, run.panda
    source, target = step.argument("source"), step.argument("target")
    for iri in (source, target):
        if not scene.is_open(iri):
            raise SkillFailure(f"{short(iri)} is closed, so nothing can be poured")
    home, _ = scene.world_frame(source)
    pour_phase = _pour_particles if scene.particles is not None else _pour_flow
    hold = pick(run, source, side=True)
    tool_pos, tool_orn = panda.tool_pose()
    inv_pos, inv_orn = p.invertTransform(tool_pos, tool_orn)
    mouth = p.multiplyTransforms(inv_pos, inv_orn, scene.top_centre(source), IDENTITY)[0]
    opening = scene.top_centre(target)
    height = scene.bodies[source].size[2]
    above = (opening[0], opening[1], max(safe_height(scene, 0.0, source), opening[2] + height + 0.04))
    over, sign = _pouring_pose(scene, panda, source, target, hold, mouth, above)
    panda.move_to(above, over.orientation, f"the place above {short(target)}", point=mouth)
    check_holding(run, source)
    pour_phase(run, step, over, sign, mouth, above)  # ends upright above the target
    place(run, source, home, hold)
    arrived(scene, source, home, "the place it was taken from")
    panda.go_ready()


def _pour_flow(run: Execution, step: Step, over: Hold, sign: int, mouth: Vector, above: Vector) -> None:
    """Tip the held source fully over the target and hold it while the liquid flows at the
    skill's rate (10 s/L): the flow model decides what arrives."""
    scene, panda = run.scene, run.panda
    source, target, amount = (step.argument(n) for n in ("source", "target", "amount"))
    rate = 1 / Fraction(step.skill.duration_per_litre or 10)
    flow = Flow(source, target, Fraction(amount), rate)
    tipped = _tipped(over, sign, POUR_TILT)
    low = _pouring_mouth(scene, target)
    what = f"the pouring pose over {short(target)}"
    scene.observers.append(flow)
    try:
        # tip about the mouth high above the target, then lower it: nothing sweeps into the target
        panda.move_to(above, tipped, what, point=mouth)
        panda.move_to(low, tipped, what, point=mouth)
        run.moment("tipped")
        deadline = scene.time + float(Fraction(amount) / rate) + 2.0
        while flow.poured < flow.limit and scene.time < deadline:
            scene.step(4)
            check_holding(run, source)
            if scene.contents[source] <= 0 and flow.poured < flow.limit:
                raise SkillFailure(f"{short(source)} ran dry after {flow.arrived} L")
        panda.move_to(above, tipped, what, point=mouth)
        panda.move_to(above, over.orientation, what, point=mouth)
    finally:
        scene.observers.remove(flow)
    if flow.spilled:
        raise SkillFailure(f"{flow.missed} L missed {short(target)} and spilled")
    if flow.arrived != amount:
        raise SkillFailure(f"only {flow.arrived} L of {amount} L arrived in {short(target)}")
    run.measured[run.step_index] = flow.arrived


def _pour_particles(run: Execution, step: Step, over: Hold, sign: int, mouth: Vector,
                    above: Vector) -> None:
    """Tip the source a little further at a time until the planned number of spheres has left
    it, turn it upright, and count what landed in the target."""
    import pybullet as p

    from kgoal.simulation.particles import PARTICLE_LITRES, count_inside, count_left

    scene, panda = run.scene, run.panda
    source, target, amount = (step.argument(n) for n in ("source", "target", "amount"))
    wanted = int((amount / PARTICLE_LITRES).to_integral_value())
    in_target = count_inside(scene, target)
    left_before = count_left(scene, source, above[2] - 0.05)
    what = f"the pouring pose over {short(target)}"
    lip = _lip(scene, panda, source, over, sign, mouth)
    height = scene.bodies[source].size[2]
    opening = scene.top_centre(target)

    target_box = p.getAABB(scene.bodies[target].body, physicsClientId=scene.client)

    def lip_at(angle: float) -> Vector:
        """Over the target's middle, as low as the tipped container's bottom and the hand allow."""
        orientation = _tipped(over, sign, angle)
        lowest = opening[2] + max(POUR_HEIGHT, height * math.cos(angle) + 0.03)
        for rise in range(0, 20):
            point = (opening[0], opening[1], lowest + 0.01 * rise)
            tool = p.multiplyTransforms(point, orientation, *p.invertTransform(lip, IDENTITY))[0]
            hand = panda.hand_box(tool, orientation)
            if hand is not None and not overlap(hand, target_box, 0.01):
                return point
        return (opening[0], opening[1], lowest + 0.2)

    angle = math.radians(PARTICLE_START_TILT)
    panda.move_to(above, _tipped(over, sign, angle), what, point=mouth)
    panda.move_to(lip_at(angle), _tipped(over, sign, angle), what, point=lip)
    run.moment("tipped")
    left = 0
    while left < wanted and angle < PARTICLE_MAX_TILT:
        # coarse steps until the first sphere runs out, then fine ones: they come in a rush
        angle = min(angle + (PARTICLE_TILT_STEP if left == 0 else PARTICLE_TILT_STEP / 3), PARTICLE_MAX_TILT)
        panda.move_to(lip_at(angle), _tipped(over, sign, angle), what, point=lip)
        scene.step(12 if left == 0 else 48)
        check_holding(run, source)
        left = count_left(scene, source, above[2] - 0.05) - left_before
    start = math.radians(PARTICLE_START_TILT)
    panda.move_to(lip_at(start), _tipped(over, sign, start), what, point=lip)
    panda.move_to(above, over.orientation, what, point=mouth)
    scene.step(120)  # let what is in the air land
    arrived = (count_inside(scene, target) - in_target) * PARTICLE_LITRES
    run.measured[run.step_index] = arrived
    if arrived <= 0:
        raise SkillFailure(f"nothing arrived in {short(target)}: {short(source)} would not pour")


def _lip(scene: Scene, panda: Panda, source: URIRef, over: Hold, sign: int, mouth: Vector) -> Vector:
    """The point of the held container's rim that is lowest once tipped (where it pours from),
    in the tool's frame."""
    import pybullet as p

    tool_pos, tool_orn = panda.tool_pose()
    up = p.multiplyTransforms((0, 0, 0), p.invertTransform(tool_pos, tool_orn)[1], (0, 0, 1), IDENTITY)[0]
    side = (-up[1], up[0], 0.0)  # across the roll axis (the tool's z) and the container's axis
    norm = math.hypot(*side) or 1.0
    half = scene.bodies[source].size[0] / 2
    candidates = [tuple(m + k * half * c / norm for m, c in zip(mouth, side, strict=True)) for k in (1, -1)]
    tipped = _tipped(over, sign, math.pi / 2)
    return min(candidates, key=lambda c: p.multiplyTransforms((0, 0, 0), tipped, c, IDENTITY)[0][2])


def _pouring_mouth(scene: Scene, target: URIRef) -> Vector:
    opening = scene.top_centre(target)
    return (opening[0], opening[1], opening[2] + POUR_HEIGHT)


def _tipped(over: Hold, sign: int, angle: float):
    """The tool orientation that rolls the upright hold by `angle` one way (sign) or the other."""
    import pybullet as p

    turn = p.getQuaternionFromAxisAngle(over.approach(), sign * angle)
    return p.multiplyTransforms((0, 0, 0), turn, (0, 0, 0), over.orientation)[1]


def _pouring_pose(scene: Scene, panda: Panda, source: URIRef, target: URIRef, hold: Hold,
                  mouth_in_tool: Vector, above: Vector) -> tuple[Hold, int]:
    """How to hold the container upright over the target, and which way to roll the wrist
    (+1 or -1) to tip it by POUR_TILT with its mouth over the target's opening, from
    whichever side the arm reaches."""
    import pybullet as p

    low = _pouring_mouth(scene, target)
    pointing = hold.approach()
    now = math.atan2(pointing[1], pointing[0])
    radial = heading(scene, panda, low)
    for delta in PREFERRED_HEADINGS:
        # turned about the vertical only: the container stays upright in the same grasp
        turn = p.getQuaternionFromEuler((0.0, 0.0, radial + math.radians(delta) - now))
        upright = p.multiplyTransforms((0, 0, 0), turn, (0, 0, 0), hold.orientation)[1]
        over = Hold(upright, hold.grip_height)
        for sign in (1, -1):
            tipped = _tipped(over, sign, POUR_TILT)
            if panda.can_follow([(above, upright), (above, tipped), (low, tipped)], mouth_in_tool):
                return over, sign
    raise SkillFailure(f"the Panda cannot hold {short(source)} tipped over {short(target)} within its "
                       "joint limits")
