"""The Panda arm: inverse kinematics within joint limits, Cartesian motions, the gripper, grasps.

Inverse kinematics runs on a shadow copy of the arm in a second, private physics client, so a
candidate joint configuration can be checked by forward kinematics (is the tool where we asked,
within a millimetre and a degree?) without disturbing the world. Motions are straight lines in
Cartesian space, interpolated at the control rate and tracked by the joint position controllers
under physics: what the arm hits, it pushes.

A grasp closes the fingers with a bounded force; it holds only if both fingers touch the object.
The object is then fixed to the hand with a constraint, as if by friction that does not slip, so
transport is not at the mercy of contact tuning; a slip is the constraint going away.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass
from decimal import Decimal

from kgoal.model.errors import KGoalError
from kgoal.model.terms import KG
from kgoal.simulation.scene import PHYSICS_RATE, Scene
from kgoal.simulation.transforms import chain, compose, invert, relative, slerp
from kgoal.world.rotations import IDENTITY, Quaternion, Vector, about_vertical, angle_between

ARM_JOINTS = tuple(range(7))
FINGER_JOINTS = (9, 10)
TOOL_LINK = 11  # panda_grasptarget: between the fingertips
HAND_LINKS = (7, 8, 9, 10)  # flange, hand, fingers
SWEPT_LINKS = (3, 4, 5, 6, *HAND_LINKS)  # the links that swing out over the table
ABOVE_FINGERS = (3, 4, 5, 6, 7, 8)  # what must keep off the furniture: fingertips may graze it
FINGER_TRAVEL = 0.04  # each finger opens 4 cm in the URDF: 8 cm between the fingers
# kg:gripperOpening (metres between the open fingers, on the robot entity) is declared by the
# planning layer's terms; named here by IRI until then so the simulator reads it when present

FINGER_GAP_MARGIN = 0.008  # an object must be this much narrower than the open fingers
FIXTURE_MARGIN = 0.005  # metres the swinging links keep from the furniture along every path
FINGER_FORCE = 40.0  # newtons each finger closes with
ARM_GAIN = 0.3  # position gain of the arm's joint controllers
GRASP_FORCE = 300  # newtons the grasp constraint holds with before it slips
IK_ITERATIONS, IK_RESIDUAL, IK_RESTARTS = 40, 1e-4, 4
COARSE, EXACT = 6, 1  # control updates between points checked: planning ahead, and before moving
SETTLED = 0.002  # radians: joints nearer their targets than this have arrived
GRIPPER_SECONDS = 0.4  # opening the gripper
CLOSING_SECONDS = 0.8  # at most, closing it
STILL = 1e-5  # metres the fingers move in a control update once they are closed on something
HELD_WITHIN = 0.5  # metres: a grasped body further from the tool than this is lost
READY = (0.0, -0.6, 0.0, -2.3, 0.0, 1.7, 0.785)
CONTROL_STEPS = 8  # physics steps per control update (30 Hz control)
LINEAR_SPEED = 0.4  # m/s
# m/s onto an object: the joint controllers lag the line in proportion to speed, and a lag of a
# few millimetres across the fingers' gap pushes a box nearly as wide as the gripper over
APPROACH_SPEED = 0.1
ANGULAR_SPEED = 1.5  # rad/s
# radians a joint may turn between two control updates of a straight-line motion (and at most
# between two checked points): more is inverse kinematics jumping to another branch, a swing
# of the whole arm that the joint controllers cannot follow along the line
JOINT_STEP, JOINT_JUMP = 0.3, 1.0
POSITION_TOLERANCE = 0.004  # m, for the inverse kinematics check
ANGLE_TOLERANCE = math.radians(2.0)
DOWN: Quaternion = (1.0, 0.0, 0.0, 0.0)  # tool pointing straight down


class MotionError(KGoalError):
    """The arm cannot get where a skill needs it: out of reach or outside its joint limits."""


@dataclass(frozen=True)
class Grasp:
    body: int
    constraint: int


def yaw_down(yaw: float) -> Quaternion:
    """Tool pointing down, turned by `yaw` about the vertical (the fingers close across it)."""
    return compose(about_vertical(yaw), DOWN)


class Panda:
    """One simulated Panda; every motion steps the scene, so observers see it happen."""

    def __init__(self, scene: Scene, body: int, urdf: str = "franka_panda/panda.urdf"):
        import pybullet as p
        import pybullet_data

        self.scene, self.body, self.client = scene, body, scene.client
        info = [p.getJointInfo(body, j, physicsClientId=self.client) for j in ARM_JOINTS]
        self.lower = [i[8] for i in info]
        self.upper = [i[9] for i in info]
        self.forces = [i[10] for i in info]
        self.grasp: Grasp | None = None
        self.opening = self._opening()
        # what never moves (tables, shelves): a path through it is no path, whatever IK says
        self.fixtures = [b.body for b in scene.bodies.values()
                         if p.getDynamicsInfo(b.body, -1, physicsClientId=self.client)[0] == 0]
        self._shadow = p.connect(p.DIRECT)
        p.setAdditionalSearchPath(pybullet_data.getDataPath(), physicsClientId=self._shadow)
        com = p.getBasePositionAndOrientation(body, physicsClientId=self.client)
        inertial = p.getDynamicsInfo(body, -1, physicsClientId=self.client)[3:5]
        base = chain(com, invert(inertial))  # the URDF frame
        self._shadow_body = p.loadURDF(urdf, *base, useFixedBase=True, physicsClientId=self._shadow)
        self.ready_pose = self._ready()  # the tool's pose in the ready configuration
        for joint, angle in zip(ARM_JOINTS, READY, strict=True):
            p.resetJointState(body, joint, angle, physicsClientId=self.client)
        for joint in FINGER_JOINTS:
            p.resetJointState(body, joint, FINGER_TRAVEL, physicsClientId=self.client)
        self._command(READY, FINGER_TRAVEL)

    def _opening(self) -> float:
        """Metres between the open fingers: the robot entity's kg:gripperOpening when the
        environment gives one (at most what the URDF's fingers travel), else the URDF's."""
        robot = next((iri for iri, body in self.scene.robots.items() if body == self.body), None)
        node = self.scene.env.entities.get(robot) if robot is not None else None
        declared = node.value(KG.gripperOpening) if node is not None else None
        if isinstance(declared, Decimal | float | int):
            return min(float(declared), 2 * FINGER_TRAVEL)
        return 2 * FINGER_TRAVEL

    def close(self) -> None:
        import pybullet as p

        if p.isConnected(self._shadow):
            p.disconnect(self._shadow)

    # --- kinematics -------------------------------------------------------------------------

    def joints(self) -> tuple[float, ...]:
        import pybullet as p

        states = p.getJointStates(self.body, ARM_JOINTS, physicsClientId=self.client)
        return tuple(s[0] for s in states)

    def tool_pose(self) -> tuple[Vector, Quaternion]:
        import pybullet as p

        state = p.getLinkState(self.body, TOOL_LINK, computeForwardKinematics=True,
                               physicsClientId=self.client)
        return state[4], state[5]

    def point_pose(self, point: Vector) -> tuple[Vector, Quaternion]:
        """Where a point fixed to the tool (given in the tool's frame) is in the world."""
        return chain(self.tool_pose(), (point, IDENTITY))

    def solve(self, position: Vector, orientation: Quaternion,
              seed: tuple[float, ...] | None = None) -> tuple[float, ...] | None:
        """Joint angles within the limits that put the tool at the pose, or None if none found."""
        import pybullet as p

        shadow, body = self._shadow, self._shadow_body
        seed = seed or self.joints()
        for start in (seed, READY):
            for joint, angle in zip(ARM_JOINTS, start, strict=True):
                p.resetJointState(body, joint, angle, physicsClientId=shadow)
            for _ in range(IK_RESTARTS):
                fingers = [FINGER_TRAVEL] * len(FINGER_JOINTS)
                solution = p.calculateInverseKinematics(
                    body, TOOL_LINK, position, orientation,
                    lowerLimits=[*self.lower, 0, 0], upperLimits=[*self.upper, *fingers],
                    jointRanges=[u - lo for lo, u in zip(self.lower, self.upper, strict=True)] + fingers,
                    restPoses=[*READY, *fingers], maxNumIterations=IK_ITERATIONS,
                    residualThreshold=IK_RESIDUAL, physicsClientId=shadow)[:7]
                solution = tuple(min(max(a, lo), u) for a, lo, u in
                                 zip(solution, self.lower, self.upper, strict=True))
                for joint, angle in zip(ARM_JOINTS, solution, strict=True):
                    p.resetJointState(body, joint, angle, physicsClientId=shadow)
                state = p.getLinkState(body, TOOL_LINK, computeForwardKinematics=True,
                                       physicsClientId=shadow)
                error = math.dist(state[4], position)
                if error < POSITION_TOLERANCE and angle_between(state[5], orientation) < ANGLE_TOLERANCE:
                    return solution
        return None

    def hand_box(self, position: Vector, orientation: Quaternion) -> tuple[Vector, Vector] | None:
        """The axis-aligned box around the hand and fingers with the tool at the pose (None if
        out of reach): what a motion there could hit."""
        import pybullet as p

        if self.solve(position, orientation) is None:
            return None  # solve leaves the shadow arm in the solution's configuration
        boxes = [p.getAABB(self._shadow_body, link, physicsClientId=self._shadow) for link in HAND_LINKS]
        return (tuple(min(b[0][i] for b in boxes) for i in range(3)),
                tuple(max(b[1][i] for b in boxes) for i in range(3)))

    def can_reach(self, position: Vector, orientation: Quaternion) -> bool:
        return self.solve(position, orientation) is not None

    # --- motion -----------------------------------------------------------------------------

    def _command(self, arm: tuple[float, ...], fingers: float | None = None) -> None:
        import pybullet as p

        p.setJointMotorControlArray(self.body, ARM_JOINTS, p.POSITION_CONTROL, targetPositions=arm,
                                    forces=self.forces, positionGains=[ARM_GAIN] * len(ARM_JOINTS),
                                    physicsClientId=self.client)
        if fingers is not None:
            p.setJointMotorControlArray(self.body, FINGER_JOINTS, p.POSITION_CONTROL,
                                        targetPositions=[fingers] * len(FINGER_JOINTS),
                                        forces=[FINGER_FORCE] * len(FINGER_JOINTS),
                                        physicsClientId=self.client)

    def trajectory(self, position: Vector, orientation: Quaternion, point: Vector = (0.0, 0.0, 0.0),
                   start: tuple[Vector, Quaternion] | None = None, seed: tuple[float, ...] | None = None,
                   what: str = "the target", every: int = 1,
                   speed: float = LINEAR_SPEED) -> list[tuple[float, ...]]:
        """Joint targets, one per control update, that move `point` (fixed to the tool, in the
        tool's frame; by default the tool centre) along a straight line to `position` while
        the tool turns to `orientation`. Turning about a held container's mouth keeps the
        mouth on its line. MotionError, before anything moves, if any point is out of reach;
        `every` > 1 checks only every n-th point (a quick feasibility test)."""

        start_pos, start_orn = start or self.point_pose(point)
        turn = angle_between(start_orn, orientation)
        seconds = max(math.dist(start_pos, position) / speed, turn / ANGULAR_SPEED, 0.1)
        updates = max(1, math.ceil(seconds * PHYSICS_RATE / CONTROL_STEPS))
        back = invert((point, IDENTITY))
        seed = seed or self.joints()
        jump = min(JOINT_STEP * every, JOINT_JUMP)
        solutions = []
        for i in [*range(every, updates, every), updates]:
            t = i / updates
            t = t * t * (3 - 2 * t)  # ease in and out
            waypoint = tuple(a + (b - a) * t for a, b in zip(start_pos, position, strict=True))
            orn = slerp(start_orn, orientation, t)
            solution = self.solve(chain((waypoint, orn), back)[0], orn, seed)
            where = ", ".join(f"{c:.2f}" for c in waypoint)
            if solution is None:
                raise MotionError(f"the Panda cannot reach {what} at ({where}) m within its joint limits")
            if max(abs(a - b) for a, b in zip(solution, seed, strict=True)) > jump:
                raise MotionError(f"the Panda cannot move to {what} in a straight line: its arm would "
                                  f"have to turn over near ({where}) m")
            solutions.append(seed := solution)
        return solutions

    def follow(self, poses: list[tuple[Vector, Quaternion]], point: Vector = (0.0, 0.0, 0.0),
               every: int = COARSE) -> list[tuple[float, ...]] | None:
        """Joint configurations that take the tool through `poses` (of `point`) one after
        another, starting from the first, at every `every`-th control update (1: exactly as
        it moves); None when some point is out of reach or puts an arm link into the
        furniture (an elbow dipping into the table stops the arm short of its target)."""
        first = self.solve(chain(poses[0], invert((point, IDENTITY)))[0], poses[0][1])
        if first is None:
            return None
        solutions = [first]
        try:
            for start, end in itertools.pairwise(poses):
                solutions += self.trajectory(*end, point, start=start, seed=solutions[-1], every=every)
        except MotionError:
            return None
        return solutions if self.arm_clear(solutions, self.fixtures, FIXTURE_MARGIN, ABOVE_FINGERS) else None

    def can_follow(self, poses: list[tuple[Vector, Quaternion]], point: Vector = (0.0, 0.0, 0.0),
                   every: int = COARSE) -> bool:
        """Whether the tool can go through `poses` (see `follow`); with `every` finer than
        COARSE, checked coarsely first (most candidates fail there, cheaply)."""
        if every < COARSE and self.follow(poses, point, COARSE) is None:
            return False
        return self.follow(poses, point, every) is not None

    def arm_clear(self, solutions: list[tuple[float, ...]], bodies: list[int], margin: float,
                  links: tuple[int, ...] = SWEPT_LINKS) -> bool:
        """Whether the arm's `links` (by default from the elbow on) keep `margin` from each of
        `bodies` in each configuration: what a motion through them would sweep. The arm is put
        in each configuration and back without a physics step, so nothing moves."""
        import pybullet as p

        client = self.client
        saved = p.getJointStates(self.body, ARM_JOINTS, physicsClientId=client)
        try:
            for solution in solutions:
                for joint, angle in zip(ARM_JOINTS, solution, strict=True):
                    p.resetJointState(self.body, joint, angle, physicsClientId=client)
                for body in bodies:
                    near = p.getClosestPoints(self.body, body, margin, physicsClientId=client)
                    if any(point[3] in links for point in near):
                        return False
        finally:
            for joint, (angle, velocity, *_) in zip(ARM_JOINTS, saved, strict=True):
                p.resetJointState(self.body, joint, angle, velocity, physicsClientId=client)
        return True

    def move_to(self, position: Vector, orientation: Quaternion, what: str = "the target",
                point: Vector = (0.0, 0.0, 0.0), speed: float = LINEAR_SPEED) -> None:
        """Follow `trajectory` under physics at `speed`, then let the joints settle."""
        solutions = self.trajectory(position, orientation, point, what=what, speed=speed)
        for solution in solutions:
            self._command(solution)
            self.scene.step(CONTROL_STEPS)
        self._settle(solutions[-1])

    def _settle(self, target: tuple[float, ...], seconds: float = 0.5) -> None:
        for _ in range(int(seconds * PHYSICS_RATE / CONTROL_STEPS)):
            if max(abs(a - b) for a, b in zip(self.joints(), target, strict=True)) < SETTLED:
                return
            self.scene.step(CONTROL_STEPS)

    def go_ready(self, clear_height: float = 0.0) -> None:
        """Back to the ready configuration, first up to `clear_height`, across above the ready
        pose and down to it in straight lines: a swing in joint space from a low pose sweeps
        the hand through whatever stands beside it. Where no straight way exists (an arm
        folded oddly after a failure), the joints are driven there directly."""
        ready = self.ready_pose
        position, orientation = self.tool_pose()
        height = max(clear_height, position[2], ready[0][2])
        try:
            self.move_to((position[0], position[1], height), orientation, "the way back")
            self.move_to((ready[0][0], ready[0][1], height), ready[1], "the way back")
            self.move_to(*ready, "the way back")
        except MotionError:
            pass
        self._command(READY)
        self._settle(READY, 2.0)

    def _ready(self) -> tuple[Vector, Quaternion]:
        """The tool's pose in the ready configuration (forward kinematics on the shadow arm)."""
        import pybullet as p

        for joint, angle in zip(ARM_JOINTS, READY, strict=True):
            p.resetJointState(self._shadow_body, joint, angle, physicsClientId=self._shadow)
        state = p.getLinkState(self._shadow_body, TOOL_LINK, computeForwardKinematics=True,
                               physicsClientId=self._shadow)
        return state[4], state[5]

    # --- gripper ----------------------------------------------------------------------------

    def finger_width(self) -> float:
        import pybullet as p

        return sum(s[0] for s in p.getJointStates(self.body, FINGER_JOINTS, physicsClientId=self.client))

    def open_gripper(self) -> None:
        self._command(self.joints(), self.opening / 2)
        self.scene.step(int(GRIPPER_SECONDS * PHYSICS_RATE))

    def close_on(self, body: int) -> Grasp | None:
        """Close the fingers; attach and return the grasp if both fingers touch `body`."""
        import pybullet as p

        self._command(self.joints(), 0.0)
        last = self.finger_width()
        for _ in range(int(CLOSING_SECONDS * PHYSICS_RATE / CONTROL_STEPS)):
            self.scene.step(CONTROL_STEPS)
            width = self.finger_width()
            if abs(width - last) < STILL:
                break
            last = width
        touching = all(p.getContactPoints(self.body, body, linkIndexA=f, physicsClientId=self.client)
                       for f in FINGER_JOINTS)
        if not touching:
            return None
        tool = p.getLinkState(self.body, TOOL_LINK, computeForwardKinematics=True,
                              physicsClientId=self.client)
        held = p.getBasePositionAndOrientation(body, physicsClientId=self.client)
        rel_pos, rel_orn = relative((tool[0], tool[1]), held)
        constraint = p.createConstraint(self.body, TOOL_LINK, body, -1, p.JOINT_FIXED, (0, 0, 0),
                                        rel_pos, (0, 0, 0), rel_orn, IDENTITY,
                                        physicsClientId=self.client)
        p.changeConstraint(constraint, maxForce=GRASP_FORCE, physicsClientId=self.client)
        self.grasp = Grasp(body, constraint)
        return self.grasp

    def holding(self) -> bool:
        """The grasped object is still between the fingers (it has not slipped or been taken)."""
        import pybullet as p

        if self.grasp is None:
            return False
        tool_pos, _ = self.tool_pose()
        held, _ = p.getBasePositionAndOrientation(self.grasp.body, physicsClientId=self.client)
        attached = any(p.getConstraintUniqueId(i, physicsClientId=self.client) == self.grasp.constraint
                       for i in range(p.getNumConstraints(physicsClientId=self.client)))
        return attached and math.dist(tool_pos, held) < HELD_WITHIN

    def slip(self) -> None:
        """The grasp lets go, as a slipping object would (used to test recovery)."""
        import pybullet as p

        if self.grasp is not None:
            p.removeConstraint(self.grasp.constraint, physicsClientId=self.client)
            self._command(self.joints(), FINGER_TRAVEL)

    def release(self) -> None:
        """Open the fingers, then let go: fingers that still squeeze an object when the grasp
        lets go push it aside as they spring apart."""
        import pybullet as p

        self.open_gripper()
        if self.grasp is not None and self.holding():
            p.removeConstraint(self.grasp.constraint, physicsClientId=self.client)
        self.grasp = None
