"""Grasping, carrying and setting down with the Panda: how to take an object (from above or
from the side, from whichever direction the arm reaches with its hand clear of everything
else), lifting it above everything, and putting it down where it belongs.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass
from decimal import Decimal

from rdflib import URIRef

from kgoal.model.environment import Node
from kgoal.model.knowledge import short
from kgoal.model.terms import KG
from kgoal.simulation.robot import (
    APPROACH_SPEED,
    COARSE,
    EXACT,
    FINGER_GAP_MARGIN,
    MotionError,
    Panda,
    yaw_down,
)
from kgoal.simulation.scene import Scene
from kgoal.simulation.skills.base import TIPPED, Execution, SkillFailure, movable, tolerance
from kgoal.simulation.transforms import compose, invert, point_in, rotate, up_axis
from kgoal.variations.algebra import location_parts
from kgoal.world import rotations
from kgoal.world.layout import Shape, crowds, footprint_radius, grip_width
from kgoal.world.rotations import Vector, about_vertical, from_euler

GRIP_DEPTH = 0.025  # the fingertips close this far below an object's top
APPROACH = 0.10  # metres travelled along the tool's axis onto and off an object
BACK_OFFS = (APPROACH, APPROACH / 2)  # every grasp tried with each: a shorter way in passes closer neighbours
CLEARANCE = 0.06  # above everything while carrying
SIDE_GRIP = 0.62  # a grasp from the side holds this share of the object's height up
LIFT_OFF = 0.03  # metres lifted off the support before the grasp is checked
SET_DOWN = 0.002  # metres above the support an object is let go
SETTLE_STEPS = 60  # physics steps to let a released object come to rest
HAND_MARGIN = 0.005  # metres the hand keeps from everything it does not take
SPOT_RADII = (0.0, 0.06, 0.10, 0.14, 0.18, 0.24, 0.30)  # metres from a preferred spot tried for a free one
SPOT_DIRECTIONS = 12
EDGE = 0.03  # metres a set-down object keeps from its support's edge
APART = 0.02  # metres a set-down object keeps from every other object's footprint
# degrees from the line out of the robot's base: a Panda reaches across better than straight out
PREFERRED_HEADINGS = (60, -60, 90, -90, 30, -30, 0, 120, -120)


def grip_yaw(scene: Scene, panda: Panda, iri: URIRef) -> float:
    """The hand points radially from the robot's base, turned to the nearest face for boxes,
    so the fingers close across the object."""
    position, orientation = scene.world_frame(iri)
    radial = heading(scene, panda, position)
    if scene.bodies[iri].shape is not Shape.BOX:
        return radial
    own = rotations.yaw(orientation)
    quarter = math.pi / 2
    return own + round((radial - own) / quarter) * quarter


def width_across(scene: Scene, iri: URIRef) -> float:
    return grip_width(scene.bodies[iri].size)


def safe_height(scene: Scene, carried: float = 0.0, held: URIRef | None = None) -> float:
    """A height above every object (but the one held) plus what hangs below the fingers."""
    tops = [scene.top_centre(iri)[2] for iri in scene.bodies if iri != held and movable(scene, iri)]
    return max(tops, default=1.0) + carried + CLEARANCE


@dataclass(frozen=True)
class Hold:
    """How an object is held: the tool's orientation, and the grip's height above its bottom."""

    orientation: tuple
    grip_height: float

    def approach(self) -> Vector:
        """The tool's pointing direction (its z axis) in the world."""
        return up_axis(self.orientation)

    def back_off(self, point: Vector, distance: float = APPROACH) -> Vector:
        return tuple(c - distance * a for c, a in zip(point, self.approach(), strict=True))


@dataclass(frozen=True)
class Approach:
    """A reachable way to take an object: over it, onto it, closed on it, lifted off."""

    route: Vector  # where the tool comes down from, clear of everything
    before: Vector
    grip: Vector
    lifted: Vector
    hold: Hold


def approaches(scene: Scene, panda: Panda, iri: URIRef, side_only: bool, every: int = COARSE):
    """The reachable grasps, most natural first: from above just below the object's top (unless
    `side_only`), else from the side (tool horizontal, fingers closing horizontally) at about
    two thirds of its height, from whichever direction the arm reaches (a Panda reaches across
    better than straight out). The whole way in and out is checked before the arm moves."""
    bottom, _ = scene.world_frame(iri)
    height = scene.bodies[iri].size[2]
    candidates = []
    if not side_only:
        top = height - min(GRIP_DEPTH, height / 2)
        candidates.append(Hold(yaw_down(grip_yaw(scene, panda, iri)), top))
    side = height * SIDE_GRIP
    candidates += [Hold(tool, side) for tool in
                   side_orientations(heading(scene, panda, bottom), face_yaws(scene, iri))]
    for distance, hold in itertools.product(BACK_OFFS, candidates):
        grip = (bottom[0], bottom[1], bottom[2] + hold.grip_height)
        before = hold.back_off(grip, distance)
        route = (before[0], before[1], max(safe_height(scene, 0.0, iri), before[2]))
        lifted = (grip[0], grip[1], safe_height(scene, hold.grip_height, iri))
        poses = [panda.tool_pose(), (route, hold.orientation), (before, hold.orientation),
                 (grip, hold.orientation), (lifted, hold.orientation)]
        if clear_path(scene, panda, poses, every, iri):
            yield Approach(route, before, grip, lifted, hold)


def approach(scene: Scene, panda: Panda, iri: URIRef, side_only: bool, every: int = EXACT) -> Approach:
    """The first of `approaches`; SkillFailure when there is none."""
    for way in approaches(scene, panda, iri, side_only, every):
        return way
    raise SkillFailure(f"the Panda cannot reach {short(iri)} to grasp it"
                       + (" from the side" if side_only else ""))


def side(yaw: float, roll: float = 0.0):
    """Tool horizontal, pointing along `yaw`, fingers closing horizontally (rolled by 0 or pi)."""
    pointing = from_euler(0.0, math.pi / 2, 0.0)
    return compose(compose(about_vertical(yaw), pointing), about_vertical(roll))


def heading(scene: Scene, panda: Panda, point: Vector) -> float:
    """The direction of a point seen from the robot's base, about the vertical."""
    base, _ = scene.base_pose(panda.body)
    return math.atan2(point[1] - base[1], point[0] - base[0])


def face_yaws(scene: Scene, iri: URIRef) -> tuple[float, ...] | None:
    """The directions from which fingers close across a box's faces (None: any, a cylinder)."""
    if scene.bodies[iri].shape is not Shape.BOX:
        return None
    own = rotations.yaw(scene.world_frame(iri)[1])
    return tuple(own + k * math.pi / 2 for k in range(4))


def side_orientations(radial: float, faces: tuple[float, ...] | None):
    """Horizontal tool orientations, most reachable first: across the line from the robot's
    base rather than along it, fingers closing horizontally."""
    preferred = [radial + math.radians(d) for d in PREFERRED_HEADINGS]
    if faces is not None:
        def off(yaw: float, target: float) -> float:
            return abs((yaw - target + math.pi) % (2 * math.pi) - math.pi)
        preferred = sorted(faces, key=lambda y: min(off(y, t) for t in preferred[:4]))
    for yaw in preferred:
        for roll in (0.0, math.pi):
            yield side(yaw, roll)


def graspable(scene: Scene, panda: Panda, iri: URIRef) -> None:
    """SkillFailure unless the open gripper fits around the object and it stands upright."""
    width = width_across(scene, iri)
    if width > panda.opening - FINGER_GAP_MARGIN:
        raise SkillFailure(f"{short(iri)} is {width * 100:.1f} cm wide, too wide for the gripper "
                           f"({panda.opening * 100:.0f} cm)")
    if scene.tilt(iri) > TIPPED:
        raise SkillFailure(f"{short(iri)} is lying tipped over and cannot be grasped")


def pick(run: Execution, iri: URIRef, side: bool = False, way: Approach | None = None) -> Hold:
    """Grasp an object (from the side only, if `side`; along `way` when one was found
    beforehand) and lift it above everything else."""
    scene, panda = run.scene, run.panda
    graspable(scene, panda, iri)
    way = way or approach(scene, panda, iri, side_only=side)
    orientation = way.hold.orientation
    run.taken[iri] = (scene.world_frame(iri)[0], way.hold)
    panda.open_gripper()
    panda.move_to(way.route, orientation, short(iri))
    panda.move_to(way.before, orientation, short(iri))
    panda.move_to(way.grip, orientation, short(iri), speed=APPROACH_SPEED)
    run.moment("approached")
    if panda.close_on(scene.bodies[iri].body) is None:
        raise SkillFailure(f"the gripper closed on nothing: {short(iri)} was not where it was seen",
                           lasting=False)
    panda.move_to((way.grip[0], way.grip[1], way.grip[2] + LIFT_OFF), orientation, short(iri))
    run.moment("lifted")  # just off its support: where a poor grasp slips
    check_holding(run, iri)
    panda.move_to(way.lifted, orientation, short(iri))
    check_holding(run, iri)
    return way.hold


def check_holding(run: Execution, iri: URIRef) -> None:
    if not run.panda.holding():
        raise SkillFailure(f"{short(iri)} slipped out of the gripper", lasting=False)


def place_poses(scene: Scene, iri: URIRef, bottom: Vector, hold: Hold,
                held: Vector | None = None) -> list[tuple[Vector, tuple]]:
    """The tool poses of setting the held object down at `bottom`: over it at the carrying
    height, down, backed off, up again. `held` is where the object's bottom is in the tool's
    frame once grasped (a grasp that pushed it a little holds it off centre); by default
    the hold's grip height straight below the tool."""
    carry = safe_height(scene, hold.grip_height, iri)
    if held is None:
        grip = (bottom[0], bottom[1], bottom[2] + hold.grip_height + SET_DOWN)
    else:
        below = rotate(hold.orientation, held)
        grip = (bottom[0] - below[0], bottom[1] - below[1], bottom[2] + SET_DOWN - below[2])
    away = hold.back_off(grip)
    return [((p[0], p[1], p[2]), hold.orientation) for p in
            ((bottom[0], bottom[1], carry), grip, away, (away[0], away[1], carry))]


def can_place(scene: Scene, panda: Panda, iri: URIRef, bottom: Vector, hold: Hold,
              every: int = COARSE, start: tuple | None = None) -> bool:
    """Whether the arm can set the held object down at `bottom` and back off, by inverse
    kinematics alone, with the arm clear of everything else all the way (from `start`, the
    tool pose it is carried from, when given)."""
    poses = place_poses(scene, iri, bottom, hold)
    return clear_path(scene, panda, [start, *poses] if start else poses, every, iri)


def place(run: Execution, iri: URIRef, bottom: Vector, hold: Hold) -> None:
    """Carry the held object above `bottom`, set it down there, let go and back off."""
    panda, scene = run.panda, run.scene
    held = point_in(invert(panda.tool_pose()), scene.world_frame(iri)[0])
    poses = place_poses(scene, iri, bottom, hold, held)
    if panda.follow([panda.tool_pose(), *poses], every=EXACT) is None:
        poses = place_poses(scene, iri, bottom, hold)  # as checked before the grasp
    over, grip, away, up = poses
    what = f"the place for {short(iri)}"
    panda.move_to(*over, what)
    check_holding(run, iri)
    panda.move_to(*grip, what)
    check_holding(run, iri)
    panda.release()
    run.taken.pop(iri, None)
    run.scene.step(SETTLE_STEPS)
    panda.move_to(*away, "the retreat")
    panda.move_to(*up, "the retreat")


def free_spots(scene: Scene, iri: URIRef, near: Vector, radii=SPOT_RADII, apart: float = APART,
               own: float | None = None):
    """Places on the support `iri` stands on (by its location's reference), nearest `near`
    first, where a footprint of radius `own` (by default `iri`'s) keeps `apart` from every
    other object's and from the support's edge."""
    reference, _ = location_parts(scene.env.entities[iri].value(KG.location))
    support = scene.bodies.get(reference)
    own = footprint(scene, iri) if own is None else own
    others = [(scene.world_frame(o)[0], footprint(scene, o)) for o in scene.bodies
              if o != iri and movable(scene, o)]
    for radius in radii:
        for k in range(SPOT_DIRECTIONS if radius else 1):
            angle = k * 2 * math.pi / SPOT_DIRECTIONS
            spot = (near[0] + radius * math.cos(angle), near[1] + radius * math.sin(angle), near[2])
            if support is not None:
                local = point_in(invert(scene.world_frame(reference)), spot)
                if any(abs(local[i]) > support.size[i] / 2 - EDGE - own for i in (0, 1)):
                    continue
            if not any(crowds(spot, own, at, size, apart) for at, size in others):
                yield spot


def occupants(scene: Scene, iri: URIRef, bottom: Vector) -> list[URIRef]:
    """The other objects whose footprints `iri`'s would overlap if it stood at `bottom`: what
    stands where it should go (a destination inside the bowl cannot be had)."""
    own = footprint(scene, iri)
    return [o for o in scene.bodies if o != iri and movable(scene, o)
            and crowds(bottom, own, scene.world_frame(o)[0], footprint(scene, o))]


def footprint(scene: Scene, iri: URIRef) -> float:
    """The radius of the circle around an object's footprint."""
    body = scene.bodies[iri]
    return footprint_radius(body.shape, body.size)


def set_down_safely(run: Execution) -> bool:
    """Set the object in the hand down upright where it was taken from if that is free, else
    on the nearest free spot of the same support the arm reaches: what a failing skill does
    before it gives up instead of dropping what it holds. False if no such spot was found."""
    scene, panda = run.scene, run.panda
    held = [(iri, home, hold) for iri, (home, hold) in run.taken.items()
            if panda.grasp is not None and scene.bodies[iri].body == panda.grasp.body]
    for iri, home, hold in held:
        for spot in free_spots(scene, iri, home):
            if can_place(scene, panda, iri, spot, hold, EXACT):
                try:
                    place(run, iri, spot, hold)
                except (SkillFailure, MotionError):
                    return False
                return True
    return False


def clear_path(scene: Scene, panda: Panda, poses, every: int, *ignored: URIRef) -> bool:
    """Whether the tool can go through `poses` with the arm's links keeping HAND_MARGIN from
    every object but `ignored` in every configuration on the way, not only where it stops: a
    hand rising from beside a cup sweeps past the carton next to it. With `every` finer than
    COARSE, checked coarsely first (most candidates fail there, cheaply)."""
    if every < COARSE and not clear_path(scene, panda, poses, COARSE, *ignored):
        return False
    solutions = panda.follow(poses, every=every)
    bodies = [scene.bodies[o].body for o in scene.bodies if o not in ignored and movable(scene, o)]
    return solutions is not None and panda.arm_clear(solutions, bodies, HAND_MARGIN)


def clear(scene: Scene, panda: Panda, iri: URIRef | None, poses, also: URIRef | None = None) -> bool:
    """Whether the arm with the tool at each pose keeps clear of every object but `iri` and
    `also` (None: of every object), by the objects' collision shapes."""
    bodies = [scene.bodies[o].body for o in scene.bodies if o not in (iri, also) and movable(scene, o)]
    for position, orientation in poses:
        solution = panda.solve(position, orientation)
        if solution is None or not panda.arm_clear([solution], bodies, HAND_MARGIN):
            return False
    return True


def overlap(a, b, margin: float) -> bool:
    return all(a[0][i] - margin < b[1][i] and b[0][i] - margin < a[1][i] for i in range(3))


def world_point(scene: Scene, destination: Node) -> Vector:
    reference, position = location_parts(destination)
    if reference not in scene.bodies:
        raise SkillFailure(f"the destination's reference {short(reference)} is not in the simulation")
    frame = scene.world_frame(reference)
    local = tuple(float(position.get(a, Decimal(0))) for a in (KG.x, KG.y, KG.z))
    return point_in(frame, local)


def arrived(run: Execution, skill: URIRef, iri: URIRef, bottom: Vector, what: str) -> None:
    """SkillFailure unless the object stands upright within the skill's kg:placementTolerance
    of `bottom`."""
    scene = run.scene
    now, _ = scene.world_frame(iri)
    error = math.dist(now, bottom)
    if error > tolerance(run.knowledge, skill, KG.placementTolerance) or scene.tilt(iri) > TIPPED:
        raise SkillFailure(f"{short(iri)} did not arrive at {what}: it is {error * 100:.1f} cm away",
                           lasting=False)
