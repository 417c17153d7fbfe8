"""Skill executors: the motions that carry out one plan step with the simulated Panda.

Each executor reads where things are from the simulation when it starts (not from the plan),
moves at a safe height between places, and checks its outcome before it returns: the grasp
held, the object arrived, the liquid arrived, nothing else moved. Anything else raises
SkillFailure with a sentence saying what went wrong, so the caller can read the state back and
replan instead of carrying on blindly.

Executors are registered per skill IRI; a skill a user adds to the ontology plans without code,
but executes only once an executor is registered for it (`register`).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from decimal import Decimal
from fractions import Fraction

from rdflib import URIRef

from kgoal.environment import Node
from kgoal.errors import KGoalError
from kgoal.knowledge import Knowledge, short
from kgoal.planning.steps import Step
from kgoal.simulation.flow import Flow
from kgoal.simulation.robot import FINGER_TRAVEL, MotionError, Panda, yaw_down
from kgoal.simulation.scene import IDENTITY, Scene, Vector
from kgoal.terms import KG
from kgoal.variation import location_parts

GRIP_DEPTH = 0.025  # the fingertips close this far below an object's top
APPROACH = 0.10  # metres travelled along the tool's axis onto and off an object
CLEARANCE = 0.06  # above everything while carrying
POUR_TILT = math.radians(110.0)
POUR_HEIGHT = 0.05  # the mouth above the target's rim while pouring
PARTICLE_START_TILT = 50.0  # degrees: tipped this far, nothing runs out yet
PARTICLE_TILT_STEP = math.radians(3.0)
PARTICLE_MAX_TILT = math.radians(150.0)
MOVED = 0.01  # metres: an object displaced further than this was knocked
# degrees from the line out of the robot's base: a Panda reaches across better than straight out
PREFERRED_HEADINGS = (60, -60, 90, -90, 30, -30, 0, 120, -120)
TIPPED = math.radians(8.0)


class SkillFailure(KGoalError):
    """A skill did not achieve what it should have; the message says what happened."""


# called at named moments of a skill ("approached", "lifted", "tipped") so a test (or a
# demonstration of recovery) can interfere with the world the way a person would
Disturbance = Callable[[str, "Execution"], None]


@dataclass
class Execution:
    """What every executor needs: the world, the arm, and who may interfere."""

    scene: Scene
    panda: Panda
    knowledge: Knowledge
    disturb: Disturbance | None = None
    step_index: int = 0
    measured: dict[int, Decimal] = field(default_factory=dict)  # step index -> litres that arrived

    def moment(self, name: str) -> None:
        if self.disturb is not None:
            self.disturb(name, self)


Executor = Callable[[Execution, Step], None]
# skill IRI -> (executor, the parameters naming the entities it carries)
EXECUTORS: dict[URIRef, tuple[Executor, tuple[str, ...]]] = {}


def register(skill: URIRef, carries: tuple[str, ...] = ()) -> Callable[[Executor], Executor]:
    """Make `executor` carry out `skill`; `carries` names the parameters whose entities it may
    move (every other object must stay where it is)."""
    def decorate(executor: Executor) -> Executor:
        EXECUTORS[skill] = (executor, carries)
        return executor
    return decorate


def execute(run: Execution, step: Step) -> None:
    """Carry out one plan step in the simulation; SkillFailure if it did not work."""
    if step.skill.iri not in EXECUTORS:
        raise SkillFailure(f"no executor is registered for skill {short(step.skill.iri)}, so it "
                           "cannot run in the simulation")
    executor, carries = EXECUTORS[step.skill.iri]
    others = _poses_except(run.scene, {step.argument(name) for name in carries})
    try:
        executor(run, step)
    except MotionError as error:
        raise SkillFailure(str(error)) from None
    finally:
        if run.panda.grasp is not None:
            run.panda.release()
    _check_nothing_else_moved(run.scene, others)


# --- helpers shared by the executors -------------------------------------------------------

def _poses_except(scene: Scene, moving: set[URIRef]) -> dict[URIRef, tuple]:
    return {iri: scene.world_frame(iri) for iri, body in scene.bodies.items()
            if iri not in moving and _movable(scene, iri)}


def _movable(scene: Scene, iri: URIRef) -> bool:
    import pybullet as p

    return p.getDynamicsInfo(scene.bodies[iri].body, -1, physicsClientId=scene.client)[0] > 0


def _check_nothing_else_moved(scene: Scene, before: dict[URIRef, tuple]) -> None:
    for iri, (position, _) in before.items():
        now, _ = scene.world_frame(iri)
        if math.dist(now, position) > MOVED:
            raise SkillFailure(f"{short(iri)} was knocked: it moved {math.dist(now, position) * 100:.1f} cm")
        if scene.tilt(iri) > TIPPED:
            raise SkillFailure(f"{short(iri)} was knocked: it leans {math.degrees(scene.tilt(iri)):.0f}°")


def _grip_yaw(scene: Scene, panda: Panda, iri: URIRef) -> float:
    """The hand points radially from the robot's base, turned to the nearest face for boxes,
    so the fingers close across the object."""
    import pybullet as p

    position, orientation = scene.world_frame(iri)
    radial = _heading(scene, panda, position)
    if scene.bodies[iri].shape != "box":
        return radial
    own = p.getEulerFromQuaternion(orientation)[2]
    quarter = math.pi / 2
    return own + round((radial - own) / quarter) * quarter


def _width_across(scene: Scene, iri: URIRef) -> float:
    size = scene.bodies[iri].size
    return min(size[0], size[1])


def _safe_height(scene: Scene, carried: float = 0.0, held: URIRef | None = None) -> float:
    """A height above every object (but the one held) plus what hangs below the fingers."""
    tops = [scene.top_centre(iri)[2] for iri in scene.bodies if iri != held and _movable(scene, iri)]
    return max(tops, default=1.0) + carried + CLEARANCE


@dataclass(frozen=True)
class Hold:
    """How an object is held: the tool's orientation, and the grip's height above its bottom."""

    orientation: tuple
    grip_height: float

    def approach(self) -> Vector:
        """The tool's pointing direction (its z axis) in the world."""
        import pybullet as p

        matrix = p.getMatrixFromQuaternion(self.orientation)
        return (matrix[2], matrix[5], matrix[8])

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


def _approach(scene: Scene, panda: Panda, iri: URIRef, side_only: bool) -> Approach:
    """The first reachable grasp: from above just below the object's top (unless `side_only`),
    else from the side (tool horizontal, fingers closing horizontally) at about two thirds of
    its height, from whichever direction the arm reaches (a Panda reaches across better than
    straight out). The whole way in and out is checked before the arm moves."""
    bottom, _ = scene.world_frame(iri)
    height = scene.bodies[iri].size[2]
    candidates = []
    if not side_only:
        top = height - min(GRIP_DEPTH, height / 2)
        candidates.append(Hold(yaw_down(_grip_yaw(scene, panda, iri)), top))
    side = height * 0.62
    candidates += [Hold(tool, side) for tool in
                   _side_orientations(_heading(scene, panda, bottom), _face_yaws(scene, iri))]
    for hold in candidates:
        grip = (bottom[0], bottom[1], bottom[2] + hold.grip_height)
        before = hold.back_off(grip)
        route = (before[0], before[1], max(_safe_height(scene, 0.0, iri), before[2]))
        lifted = (grip[0], grip[1], _safe_height(scene, hold.grip_height, iri))
        poses = [(route, hold.orientation), (before, hold.orientation), (grip, hold.orientation),
                 (lifted, hold.orientation)]
        if _clear(scene, panda, iri, poses[1:3]) and panda.can_follow(poses):
            return Approach(route, before, grip, lifted, hold)
    raise SkillFailure(f"the Panda cannot reach {short(iri)} to grasp it"
                       + (" from the side" if side_only else ""))


def _side(yaw: float, roll: float = 0.0):
    """Tool horizontal, pointing along `yaw`, fingers closing horizontally (rolled by 0 or pi)."""
    import pybullet as p

    pointing = p.getQuaternionFromEuler((0.0, math.pi / 2, 0.0))
    turned = p.multiplyTransforms((0, 0, 0), p.getQuaternionFromEuler((0, 0, yaw)), (0, 0, 0), pointing)[1]
    return p.multiplyTransforms((0, 0, 0), turned, (0, 0, 0), p.getQuaternionFromEuler((0, 0, roll)))[1]


def _heading(scene: Scene, panda: Panda, point: Vector) -> float:
    """The direction of a point seen from the robot's base, about the vertical."""
    import pybullet as p

    base, _ = p.getBasePositionAndOrientation(panda.body, physicsClientId=scene.client)
    return math.atan2(point[1] - base[1], point[0] - base[0])


def _face_yaws(scene: Scene, iri: URIRef) -> tuple[float, ...] | None:
    """The directions from which fingers close across a box's faces (None: any, a cylinder)."""
    import pybullet as p

    if scene.bodies[iri].shape != "box":
        return None
    own = p.getEulerFromQuaternion(scene.world_frame(iri)[1])[2]
    return tuple(own + k * math.pi / 2 for k in range(4))


def _side_orientations(radial: float, faces: tuple[float, ...] | None):
    """Horizontal tool orientations, most reachable first: across the line from the robot's
    base rather than along it, fingers closing horizontally."""
    preferred = [radial + math.radians(d) for d in PREFERRED_HEADINGS]
    if faces is not None:
        def off(yaw: float, target: float) -> float:
            return abs((yaw - target + math.pi) % (2 * math.pi) - math.pi)
        preferred = sorted(faces, key=lambda y: min(off(y, t) for t in preferred[:4]))
    for yaw in preferred:
        for roll in (0.0, math.pi):
            yield _side(yaw, roll)


def _pick(run: Execution, iri: URIRef, side: bool = False) -> Hold:
    """Grasp an object (from the side only, if `side`) and lift it above everything else."""
    scene, panda = run.scene, run.panda
    width = _width_across(scene, iri)
    if width > 2 * FINGER_TRAVEL - 0.008:
        raise SkillFailure(f"{short(iri)} is {width * 100:.1f} cm wide, too wide for the gripper "
                           f"({2 * FINGER_TRAVEL * 100:.0f} cm)")
    if scene.tilt(iri) > TIPPED:
        raise SkillFailure(f"{short(iri)} is lying tipped over and cannot be grasped")
    way = _approach(scene, panda, iri, side_only=side)
    orientation = way.hold.orientation
    panda.open_gripper()
    panda.move_to(way.route, orientation, short(iri))
    panda.move_to(way.before, orientation, short(iri))
    panda.move_to(way.grip, orientation, short(iri))
    run.moment("approached")
    if panda.close_on(scene.bodies[iri].body) is None:
        raise SkillFailure(f"the gripper closed on nothing: {short(iri)} was not where it was seen")
    panda.move_to((way.grip[0], way.grip[1], way.grip[2] + 0.03), orientation, short(iri))
    run.moment("lifted")  # just off its support: where a poor grasp slips
    _check_holding(run, iri)
    panda.move_to(way.lifted, orientation, short(iri))
    _check_holding(run, iri)
    return way.hold


def _check_holding(run: Execution, iri: URIRef) -> None:
    if not run.panda.holding():
        raise SkillFailure(f"{short(iri)} slipped out of the gripper")


def _place(run: Execution, iri: URIRef, bottom: Vector, hold: Hold) -> None:
    """Carry the held object above `bottom`, set it down there, let go and back off."""
    panda = run.panda
    carry = _safe_height(run.scene, hold.grip_height, iri)
    what = f"the place for {short(iri)}"
    panda.move_to((bottom[0], bottom[1], carry), hold.orientation, what)
    _check_holding(run, iri)
    grip = (bottom[0], bottom[1], bottom[2] + hold.grip_height + 0.002)
    panda.move_to(grip, hold.orientation, what)
    _check_holding(run, iri)
    panda.release()
    run.scene.step(60)
    away = hold.back_off(grip)
    panda.move_to(away, hold.orientation, "the retreat")
    panda.move_to((away[0], away[1], carry), hold.orientation, "the retreat")


def _world_point(scene: Scene, destination: Node) -> Vector:
    import pybullet as p

    reference, position = location_parts(destination)
    if reference not in scene.bodies:
        raise SkillFailure(f"the destination's reference {short(reference)} is not in the simulation")
    frame = scene.world_frame(reference)
    local = tuple(float(position.get(a, Decimal(0))) for a in (KG.x, KG.y, KG.z))
    return p.multiplyTransforms(*frame, local, IDENTITY)[0]


def _arrived(scene: Scene, iri: URIRef, bottom: Vector, what: str) -> None:
    now, _ = scene.world_frame(iri)
    error = math.dist(now, bottom)
    if error > 0.015 or scene.tilt(iri) > TIPPED:
        raise SkillFailure(f"{short(iri)} did not arrive at {what}: it is {error * 100:.1f} cm away")


# --- the executors -----------------------------------------------------------------------

@register(KG.PickAndPlace, carries=("object",))
def pick_and_place(run: Execution, step: Step) -> None:
    iri = step.argument("object")
    bottom = _world_point(run.scene, step.argument("destination"))
    hold = _pick(run, iri)
    _place(run, iri, bottom, hold)
    run.panda.go_ready()
    _arrived(run.scene, iri, bottom, "its destination")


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
    hold = _pick(run, source, side=True)
    tool_pos, tool_orn = panda.tool_pose()
    inv_pos, inv_orn = p.invertTransform(tool_pos, tool_orn)
    mouth = p.multiplyTransforms(inv_pos, inv_orn, scene.top_centre(source), IDENTITY)[0]
    opening = scene.top_centre(target)
    height = scene.bodies[source].size[2]
    above = (opening[0], opening[1], max(_safe_height(scene, 0.0, source), opening[2] + height + 0.04))
    over, sign = _pouring_pose(scene, panda, source, target, hold, mouth, above)
    panda.move_to(above, over.orientation, f"the place above {short(target)}", point=mouth)
    _check_holding(run, source)
    pour_phase(run, step, over, sign, mouth, above)  # ends upright above the target
    _place(run, source, home, hold)
    _arrived(scene, source, home, "the place it was taken from")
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
            _check_holding(run, source)
            if scene.contents[source] <= 0 and flow.poured < flow.limit:
                raise SkillFailure(f"{short(source)} ran dry after {flow.arrived} L")
        panda.move_to(above, tipped, what, point=mouth)
        panda.move_to(above, over.orientation, what, point=mouth)
    finally:
        scene.observers.remove(flow)
    if flow.spilled:
        raise SkillFailure(f"{_decimal_text(flow.spilled)} L missed {short(target)} and spilled")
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
            if hand is not None and not _overlap(hand, target_box, 0.01):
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
        _check_holding(run, source)
        left = count_left(scene, source, above[2] - 0.05) - left_before
    start = math.radians(PARTICLE_START_TILT)
    panda.move_to(lip_at(start), _tipped(over, sign, start), what, point=lip)
    panda.move_to(above, over.orientation, what, point=mouth)
    scene.step(120)  # let what is in the air land
    arrived = (count_inside(scene, target) - in_target) * PARTICLE_LITRES
    run.measured[run.step_index] = arrived
    if arrived <= 0:
        raise SkillFailure(f"nothing arrived in {short(target)}: {short(source)} would not pour")


def _clear(scene: Scene, panda: Panda, iri: URIRef, poses) -> bool:
    """Whether the hand at each tool pose keeps clear of every object but `iri`."""
    import pybullet as p

    others = [p.getAABB(scene.bodies[o].body, physicsClientId=scene.client)
              for o in scene.bodies if o != iri and _movable(scene, o)]
    for position, orientation in poses:
        hand = panda.hand_box(position, orientation)
        if hand is None or any(_overlap(hand, box, 0.005) for box in others):
            return False
    return True


def _overlap(a, b, margin: float) -> bool:
    return all(a[0][i] - margin < b[1][i] and b[0][i] - margin < a[1][i] for i in range(3))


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


def _decimal_text(value: Fraction) -> str:
    return f"{float(value):.3f}"


def _pouring_pose(scene: Scene, panda: Panda, source: URIRef, target: URIRef, hold: Hold,
                  mouth_in_tool: Vector, above: Vector) -> tuple[Hold, int]:
    """How to hold the container upright over the target, and which way to roll the wrist
    (+1 or -1) to tip it by POUR_TILT with its mouth over the target's opening, from
    whichever side the arm reaches."""
    import pybullet as p

    low = _pouring_mouth(scene, target)
    pointing = hold.approach()
    now = math.atan2(pointing[1], pointing[0])
    radial = _heading(scene, panda, low)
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


@register(KG.OpeningContainer)
def open_container(run: Execution, step: Step) -> None:
    import pybullet as p

    scene, panda = run.scene, run.panda
    iri = step.argument("container")
    if scene.is_open(iri):
        return
    cap = scene.caps[iri]
    cap_pos, _ = p.getBasePositionAndOrientation(cap.body, physicsClientId=scene.client)
    orientation = yaw_down(_grip_yaw(scene, panda, iri))
    what = f"the cap of {short(iri)}"
    panda.open_gripper()
    panda.move_to((cap_pos[0], cap_pos[1], _safe_height(scene) + 0.02), orientation, what)
    panda.move_to(cap_pos, orientation, what)
    run.moment("approached")
    if panda.close_on(cap.body) is None:
        raise SkillFailure(f"the gripper closed on nothing: the cap of {short(iri)} was not there")
    scene.remove_cap(iri)
    twisted = p.multiplyTransforms((0, 0, 0), p.getQuaternionFromEuler((0, 0, math.pi / 2)),
                                   (0, 0, 0), orientation)[1]
    panda.move_to((cap_pos[0], cap_pos[1], cap_pos[2] + 0.01), twisted, "the unscrewed cap")
    panda.move_to((cap_pos[0], cap_pos[1], _safe_height(scene)), twisted, "the unscrewed cap")
    if not scene.is_open(iri):
        raise SkillFailure(f"the cap of {short(iri)} did not come off")
    spot = _free_spot(scene, panda, iri, twisted)
    panda.move_to((spot[0], spot[1], _safe_height(scene)), twisted, "a free spot for the cap")
    panda.move_to((spot[0], spot[1], spot[2] + cap.height / 2 + 0.004), twisted, "a free spot for the cap")
    panda.release()
    scene.step(60)
    panda.move_to((spot[0], spot[1], _safe_height(scene)), twisted, "the retreat")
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
    tops = [scene.world_frame(o)[0] for o in scene.bodies if o != iri and _movable(scene, o)]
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
