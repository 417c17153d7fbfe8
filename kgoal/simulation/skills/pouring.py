"""Pouring with the Panda: the source grasped from the side, held upright over the target,
tipped by a roll of the wrist about its mouth (or lip), held while the liquid runs, put back.

How the liquid leaves depends on the scene's liquid model, so each model has its pour phase
here (`PHASES`, by model name): with the flow model (`kgoal.simulation.liquid.flow`: 10 s per
litre tipped) the source is tipped fully and held; with particles it is tipped a little further
at a time until enough spheres have left it, and what lands in the target is counted.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass, replace
from fractions import Fraction

from rdflib import URIRef

from kgoal.model.knowledge import short
from kgoal.planning.steps import Step
from kgoal.simulation.liquid.flow import Flow, FlowModel
from kgoal.simulation.liquid.particles import PARTICLE_LITRES, ParticleModel, count_inside, count_left
from kgoal.simulation.robot import COARSE, EXACT, Panda
from kgoal.simulation.scene import Scene
from kgoal.simulation.skills.base import Execution, SkillFailure, movable
from kgoal.simulation.skills.grasping import (
    PREFERRED_HEADINGS,
    Approach,
    Hold,
    approaches,
    check_holding,
    clear,
    graspable,
    heading,
    overlap,
    pick,
    place,
    safe_height,
)
from kgoal.simulation.transforms import about_axis, chain, compose, invert, point_in, rotate, slerp
from kgoal.world.rotations import IDENTITY, Vector, about_vertical

POUR_TILT = math.radians(110.0)
POUR_HEIGHT = 0.05  # the mouth above the target's rim while pouring
PARTICLE_START_TILT = 50.0  # degrees: tipped this far, nothing runs out yet
PARTICLE_TILT_STEP = math.radians(3.0)
PARTICLE_MAX_TILT = math.radians(150.0)
ABOVE_TARGET = 0.04  # metres the held source's bottom clears the target's rim on its way over
FLOW_GRACE = 2.0  # seconds a pour may take beyond its planned duration
FLOW_STEPS = 4  # physics steps between checks while the liquid flows
LANDED_BELOW = 0.05  # metres under the carrying height a sphere counts as poured out
LIP_RISES, LIP_RISE = 20, 0.01  # steps (metres each) tried upwards for a lip pose the hand can take
LIP_OUT_OF_THE_WAY = 0.2  # metres above the lowest lip pose when no step suits the hand
HAND_MARGIN = 0.01  # metres the hand keeps from the target while tipping
BOTTOM_CLEARANCE = 0.03  # metres a tipped source's bottom keeps above the target's rim
SIDE_GAP = 0.02  # metres between the target's rim and the upright source held beside it
SIDE_RISES = (0.0, 0.05, 0.10)  # metres above the pouring mouth the source waits beside the target
SIDE_HEADINGS = (*PREFERRED_HEADINGS, 150, -150, 180)  # degrees from the radial, for poses beside
START_EVERY = 2  # control updates between the points checked on the way to a pouring pose
GRASPS_TRIED = 3  # side grasps of the source tried for a pouring pose before giving up
PATH_SAMPLES = 6  # points along a held container's axis checked for clearance
SWEEP_SAMPLES = 4  # poses between two checked for clearance as a held container moves
COARSE_STEPS, FINE_STEPS = 12, 48  # physics steps after each tilt, before and after the first sphere
LANDING_STEPS = 120  # physics steps to let poured spheres land


@dataclass(frozen=True)
class PourPose:
    """How the source is brought to the target: held upright (`over`) with its mouth at `entry`
    (reached through `via` above it, if any), tipped by rolling the wrist one way (`sign`).
    High above the target it is tipped there and lowered (`tip_at_entry`); waiting beside the
    target with its mouth just over the rim, it is tipped on its way over the opening."""

    over: Hold
    sign: int
    entry: Vector
    tip_at_entry: bool
    via: Vector | None = None

    def poses(self, start: tuple, low: Vector) -> list:
        """The mouth's poses from `start` (where it is now) through the pour at `low` and back
        up upright, as the pour moves (the way back is solved from where the way there ends,
        so it is checked too)."""
        upright, tipped = self.over.orientation, _tipped(self.over, self.sign, POUR_TILT)
        if self.tip_at_entry:
            return [start, (self.entry, upright), (self.entry, tipped), (low, tipped),
                    (self.entry, tipped), (self.entry, upright)]
        return [start, (self.via, upright), (self.entry, upright), (low, tipped),
                (self.entry, upright), (self.via, upright)]


@dataclass(frozen=True)
class PourPlan:
    """A grasp of the source and a pouring pose the arm reaches with it, found by inverse
    kinematics before anything moves."""

    way: Approach
    pose: PourPose


def pour(run: Execution, step: Step) -> None:
    scene, panda = run.scene, run.panda
    source, target = step.argument("source"), step.argument("target")
    planned = pour_plan(scene, panda, source, target, EXACT)
    home, _ = scene.world_frame(source)
    pour_phase = PHASES[scene.liquid.name]
    hold = pick(run, source, way=planned.way)
    mouth = point_in(invert(panda.tool_pose()), scene.top_centre(source))
    pose = _as_grasped(scene, panda, source, target, planned.pose, hold)
    what = f"the place above {short(target)}"
    if pose.via is not None:
        panda.move_to(pose.via, pose.over.orientation, what, point=mouth)
    panda.move_to(pose.entry, pose.over.orientation, what, point=mouth)
    check_holding(run, source)
    pour_phase(run, step, pose, mouth)  # ends upright at the pose's entry
    if pose.via is not None:
        panda.move_to(pose.via, pose.over.orientation, what, point=mouth)
    place(run, source, home, hold)
    panda.go_ready(safe_height(scene))


def _as_grasped(scene: Scene, panda: Panda, source: URIRef, target: URIRef, pose: PourPose,
                hold: Hold) -> PourPose:
    """The planned pose checked again, exactly, with the source as it is now held (high above
    the target measured again): a grasp shifts the source by millimetres, and at the edge of
    the workspace that decides. When the planned pose no longer fits, another is found the
    same way; SkillFailure when none is."""
    if pose.tip_at_entry:
        pose = replace(pose, entry=_above(scene, source, target))
    grip = invert(panda.tool_pose())
    held = (point_in(grip, scene.top_centre(source)), point_in(grip, scene.world_frame(source)[0]))
    start = panda.point_pose(held[0])
    poses = pose.poses(start, _pouring_mouth(scene, target))
    if _follows(scene, panda, source, target, poses, held[0], EXACT):
        return pose
    found = pouring_pose(scene, panda, source, target, hold, held, start, EXACT)
    if found is None:
        raise SkillFailure(f"no pose above {short(target)} the arm reaches holding {short(source)} "
                           "as it is now held")
    return found


def _above(scene: Scene, source: URIRef, target: URIRef) -> Vector:
    """Where the mouth of the upright source clears everything over the target's opening."""
    opening = scene.top_centre(target)
    return (opening[0], opening[1],
            max(safe_height(scene, 0.0, source), opening[2] + scene.bodies[source].size[2] + ABOVE_TARGET))


def feasible(scene: Scene, panda: Panda, step: Step) -> str | None:
    """Why the pour cannot be carried out here, by inverse kinematics alone; None if it can."""
    try:
        pour_plan(scene, panda, step.argument("source"), step.argument("target"))
    except SkillFailure as failure:
        return failure.detail
    return None


def pour_plan(scene: Scene, panda: Panda, source: URIRef, target: URIRef, every: int = COARSE) -> PourPlan:
    """The first side grasp of the source with a pouring pose over the target the arm reaches;
    SkillFailure with the reason when there is none (returning the source is the grasp
    reversed, so it needs no check of its own)."""
    for iri in (source, target):
        if not scene.is_open(iri):
            raise SkillFailure(f"{short(iri)} is closed, so nothing can be poured")
    graspable(scene, panda, source)
    found = False
    for way in itertools.islice(approaches(scene, panda, source, True, every), GRASPS_TRIED):
        found = True
        grip = invert((way.grip, way.hold.orientation))
        held = (point_in(grip, scene.top_centre(source)), point_in(grip, scene.world_frame(source)[0]))
        start = chain((way.lifted, way.hold.orientation), (held[0], IDENTITY))
        pose = pouring_pose(scene, panda, source, target, way.hold, held, start)
        if pose is not None:
            return PourPlan(way, pose)
    if not found:
        raise SkillFailure(f"the Panda cannot reach {short(source)} to grasp it from the side")
    raise SkillFailure(f"no pose above {short(target)} the arm reaches holding {short(source)}")


def _pour_flow(run: Execution, step: Step, pose: PourPose, mouth: Vector) -> None:
    """Tip the held source fully over the target and hold it while the liquid flows at the
    skill's rate (10 s/L): the flow model decides what arrives."""
    scene, panda = run.scene, run.panda
    source, target, amount = (step.argument(n) for n in ("source", "target", "amount"))
    if not step.skill.duration_per_litre:
        raise SkillFailure(f"{short(step.skill.iri)} declares no kg:durationPerLitre, so how fast it "
                           "pours is unknown")
    rate = 1 / Fraction(step.skill.duration_per_litre)
    flow = Flow(source, target, Fraction(amount), rate)
    over, above = pose.over, pose.entry
    tipped = _tipped(over, pose.sign, POUR_TILT)
    low = _pouring_mouth(scene, target)
    what = f"the pouring pose over {short(target)}"
    scene.observers.append(flow)
    try:
        # tip about the mouth high above the target, then lower it: nothing sweeps into the
        # target; from beside it, tip on the way over the opening
        if pose.tip_at_entry:
            panda.move_to(above, tipped, what, point=mouth)
        panda.move_to(low, tipped, what, point=mouth)
        run.moment("tipped")
        deadline = scene.time + float(Fraction(amount) / rate) + FLOW_GRACE
        while flow.poured < flow.limit and scene.time < deadline:
            scene.step(FLOW_STEPS)
            check_holding(run, source)
            if scene.contents[source] <= 0 and flow.poured < flow.limit:
                raise SkillFailure(f"{short(source)} ran dry after {flow.arrived} L", lasting=False)
        if pose.tip_at_entry:
            panda.move_to(above, tipped, what, point=mouth)
        panda.move_to(above, over.orientation, what, point=mouth)
    finally:
        scene.observers.remove(flow)
    if flow.spilled:
        raise SkillFailure(f"{flow.missed} L missed {short(target)} and spilled", lasting=False)
    if flow.arrived != amount:
        raise SkillFailure(f"only {flow.arrived} L of {amount} L arrived in {short(target)}", lasting=False)
    run.measured[run.step_index] = flow.arrived


def _pour_particles(run: Execution, step: Step, pose: PourPose, mouth: Vector) -> None:
    """Tip the source a little further at a time until the planned number of spheres has left
    it, turn it upright, and count what landed in the target."""
    import pybullet as p

    scene, panda = run.scene, run.panda
    source, target, amount = (step.argument(n) for n in ("source", "target", "amount"))
    over, sign, above = pose.over, pose.sign, pose.entry
    wanted = int((amount / PARTICLE_LITRES).to_integral_value())
    in_target = count_inside(scene, target)
    left_before = count_left(scene, source, above[2] - LANDED_BELOW)
    what = f"the pouring pose over {short(target)}"
    lip = _lip(scene, panda, source, over, sign, mouth)
    height = scene.bodies[source].size[2]
    opening = scene.top_centre(target)

    target_box = p.getAABB(scene.bodies[target].body, physicsClientId=scene.client)

    def lip_at(angle: float) -> Vector:
        """Over the target's middle, as low as the tipped container's bottom and the hand allow."""
        orientation = _tipped(over, sign, angle)
        lowest = opening[2] + max(POUR_HEIGHT, height * math.cos(angle) + BOTTOM_CLEARANCE)
        for rise in range(0, LIP_RISES):
            point = (opening[0], opening[1], lowest + LIP_RISE * rise)
            tool = chain((point, orientation), invert((lip, IDENTITY)))[0]
            hand = panda.hand_box(tool, orientation)
            if hand is not None and not overlap(hand, target_box, HAND_MARGIN):
                return point
        return (opening[0], opening[1], lowest + LIP_OUT_OF_THE_WAY)

    angle = math.radians(PARTICLE_START_TILT)
    panda.move_to(above, _tipped(over, sign, angle), what, point=mouth)
    panda.move_to(lip_at(angle), _tipped(over, sign, angle), what, point=lip)
    run.moment("tipped")
    left = 0
    while left < wanted and angle < PARTICLE_MAX_TILT:
        # coarse steps until the first sphere runs out, then fine ones: they come in a rush
        angle = min(angle + (PARTICLE_TILT_STEP if left == 0 else PARTICLE_TILT_STEP / 3), PARTICLE_MAX_TILT)
        panda.move_to(lip_at(angle), _tipped(over, sign, angle), what, point=lip)
        scene.step(COARSE_STEPS if left == 0 else FINE_STEPS)
        check_holding(run, source)
        left = count_left(scene, source, above[2] - LANDED_BELOW) - left_before
    start = math.radians(PARTICLE_START_TILT)
    panda.move_to(lip_at(start), _tipped(over, sign, start), what, point=lip)
    panda.move_to(above, over.orientation, what, point=mouth)
    scene.step(LANDING_STEPS)
    arrived = (count_inside(scene, target) - in_target) * PARTICLE_LITRES
    run.measured[run.step_index] = arrived
    if arrived <= 0:
        raise SkillFailure(f"nothing arrived in {short(target)}: {short(source)} would not pour",
                           lasting=False)


def _lip(scene: Scene, panda: Panda, source: URIRef, over: Hold, sign: int, mouth: Vector) -> Vector:
    """The point of the held container's rim that is lowest once tipped (where it pours from),
    in the tool's frame."""
    up = rotate(invert(panda.tool_pose())[1], (0, 0, 1))
    side = (-up[1], up[0], 0.0)  # across the roll axis (the tool's z) and the container's axis
    norm = math.hypot(*side) or 1.0
    half = scene.bodies[source].size[0] / 2
    candidates = [tuple(m + k * half * c / norm for m, c in zip(mouth, side, strict=True)) for k in (1, -1)]
    tipped = _tipped(over, sign, math.pi / 2)
    return min(candidates, key=lambda c: rotate(tipped, c)[2])


def _pouring_mouth(scene: Scene, target: URIRef) -> Vector:
    opening = scene.top_centre(target)
    return (opening[0], opening[1], opening[2] + POUR_HEIGHT)


def _tipped(over: Hold, sign: int, angle: float):
    """The tool orientation that rolls the upright hold by `angle` one way (sign) or the other."""
    return compose(about_axis(over.approach(), sign * angle), over.orientation)


def pouring_pose(scene: Scene, panda: Panda, source: URIRef, target: URIRef, hold: Hold,
                 held: tuple[Vector, Vector], start: tuple, every: int = COARSE) -> PourPose | None:
    """How to bring the source (held by `hold`; `held` is its mouth and bottom in the tool's
    frame) to the target and tip it by POUR_TILT with its mouth over the opening, as a person
    would: high over the target from whichever side the arm reaches, else waiting beside the
    target with the mouth just over the rim, lower first, when the workspace ends above.
    `start` is the mouth's pose now; the motions are checked at every `every`-th update."""
    low = _pouring_mouth(scene, target)
    above = _above(scene, source, target)
    for over, sign in _upright_holds(scene, panda, hold, low, PREFERRED_HEADINGS):
        pose = PourPose(over, sign, above, True)
        poses = pose.poses(start, low)
        if _swept_clear(scene, source, target, held, poses[1:]) and _follows(
                scene, panda, source, target, poses, held[0], every):
            return pose
    return _beside(scene, panda, source, target, hold, held, start, every)


def _follows(scene: Scene, panda: Panda, source: URIRef, target: URIRef, poses, point: Vector,
             every: int) -> bool:
    """Whether the arm reaches through the poses (the first is where the mouth is now) with its
    links clear of everything but the source and the target. The way from the first pose is
    checked finely (a coarse check of a long move misses configurations the arm tracks); the
    rest coarsely first (most candidates fail there, cheaply), then at `every`."""
    solutions = panda.follow(poses[1:], point)
    if solutions is None or not panda.follow(poses[:2], point, START_EVERY):
        return False
    obstacles = [scene.bodies[o].body for o in scene.bodies
                 if o not in (source, target) and movable(scene, o)]
    if not panda.arm_clear(solutions, obstacles, HAND_MARGIN):
        return False
    return every == COARSE or panda.follow(poses[1:], point, every) is not None


def _beside(scene: Scene, panda: Panda, source: URIRef, target: URIRef, hold: Hold,
            held: tuple[Vector, Vector], start: tuple, every: int) -> PourPose | None:
    """A pose with the upright source beside the target on the side its body swings to when
    tipped, its mouth just over the rim, come down to from above and clear of everything."""
    low = _pouring_mouth(scene, target)
    mouth, bottom = held
    apart = (scene.bodies[source].size[0] + scene.bodies[target].size[0]) / 2 + SIDE_GAP
    floor = scene.world_frame(target)[0][2]
    carry = safe_height(scene, 0.0, source) + scene.bodies[source].size[2]
    for over, sign in _upright_holds(scene, panda, hold, low, SIDE_HEADINGS):
        tipped = _tipped(over, sign, POUR_TILT)
        if not panda.can_reach(chain((low, tipped), invert((mouth, IDENTITY)))[0], tipped):
            continue
        body = rotate(tipped, tuple(b - m for b, m in zip(bottom, mouth, strict=True)))
        norm = math.hypot(body[0], body[1]) or 1.0
        for rise in SIDE_RISES:
            entry = (low[0] + apart * body[0] / norm, low[1] + apart * body[1] / norm, low[2] + rise)
            via = (entry[0], entry[1], max(carry, entry[2]))
            height = scene.bodies[source].size[2]
            if entry[2] - height < floor or not _column_clear(scene, source, entry, via, height):
                continue
            pose = PourPose(over, sign, entry, False, via)
            poses = pose.poses(start, low)
            tools = [chain(pose, invert((mouth, IDENTITY))) for pose in poses[2:4]]
            if not clear(scene, panda, source, tools[:1]) or not clear(scene, panda, source, tools[1:],
                                                                       target):
                continue
            if not _swept_clear(scene, source, target, held, poses[2:4]):
                continue
            if _follows(scene, panda, source, target, poses, mouth, every):
                return pose
    return None


def _swept_clear(scene: Scene, source: URIRef, target: URIRef, held: tuple[Vector, Vector],
                 poses: list) -> bool:
    """Whether the held source (`held`: its mouth and bottom in the tool's frame), its mouth
    moving through `poses` (interpolated as the arm moves), keeps clear of every object but
    the target: a tipped container's body swings out wide over the neighbours."""
    import pybullet as p

    mouth, bottom = held
    radius = scene.bodies[source].size[0] / 2
    others = [p.getAABB(scene.bodies[o].body, physicsClientId=scene.client)
              for o in scene.bodies if o not in (source, target) and movable(scene, o)]
    for (a, qa), (b, qb) in itertools.pairwise(poses):
        for t in (i / SWEEP_SAMPLES for i in range(SWEEP_SAMPLES + 1)):
            orientation = slerp(qa, qb, t)
            point = tuple(x + (y - x) * t for x, y in zip(a, b, strict=True))
            tool = chain((point, orientation), invert((mouth, IDENTITY)))
            end = point_in(tool, bottom)
            for k in range(PATH_SAMPLES + 1):
                c = tuple(m + (e - m) * k / PATH_SAMPLES for m, e in zip(point, end, strict=True))
                box = (tuple(v - radius for v in c), tuple(v + radius for v in c))
                if any(overlap(box, other, HAND_MARGIN) for other in others):
                    return False
    return True


def _column_clear(scene: Scene, source: URIRef, entry: Vector, via: Vector, height: float) -> bool:
    """Whether the upright source, its mouth coming down from `via` to `entry`, keeps clear of
    every other object."""
    import pybullet as p

    radius = scene.bodies[source].size[0] / 2
    column = ((entry[0] - radius, entry[1] - radius, entry[2] - height),
              (entry[0] + radius, entry[1] + radius, via[2]))
    others = [p.getAABB(scene.bodies[o].body, physicsClientId=scene.client)
              for o in scene.bodies if o != source and movable(scene, o)]
    return not any(overlap(column, box, HAND_MARGIN) for box in others)


def _upright_holds(scene: Scene, panda: Panda, hold: Hold, low: Vector, headings):
    """The source upright in the same grasp, turned about the vertical to each heading from the
    robot's base (degrees off the radial line to `low`), with each way of rolling the wrist."""
    pointing = hold.approach()
    now = math.atan2(pointing[1], pointing[0])
    radial = heading(scene, panda, low)
    for delta in headings:
        upright = compose(about_vertical(radial + math.radians(delta) - now), hold.orientation)
        for sign in (1, -1):
            yield Hold(upright, hold.grip_height), sign


# liquid model name -> how the held source is tipped and what decides the amount
PHASES = {FlowModel.name: _pour_flow, ParticleModel.name: _pour_particles}
