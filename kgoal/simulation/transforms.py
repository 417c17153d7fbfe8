"""Composing frames the way the simulator does: PyBullet's own transform functions.

Poses that go back into PyBullet (bodies placed, inverse-kinematics targets, constraints,
rendered frames) are composed here, not with kgoal.world's scipy functions. The two agree to
about 1e-16, but PyBullet's contact solver and inverse kinematics grow that last bit into a
different run (measured on the kitchen: other final poses, other simulated times, and a
particle pour that measures 0.24 L instead of 0.21 L), and a run must come out as it did.
Angles, yaw, tilt and the orientations a state records are kgoal.world.rotations'.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

from kgoal.world.frames import Pose
from kgoal.world.rotations import IDENTITY, Quaternion, Vector

ORIGIN: Vector = (0.0, 0.0, 0.0)


def chain(outer: Pose, inner: Pose) -> Pose:
    """The pose `inner` (given in `outer`'s frame) in the frame `outer` is given in."""
    import pybullet as p

    return p.multiplyTransforms(*outer, *inner)


def invert(pose: Pose) -> Pose:
    import pybullet as p

    return p.invertTransform(*pose)


def relative(reference: Pose, pose: Pose) -> Pose:
    """`pose` expressed in `reference`'s frame (both given in the same frame)."""
    return chain(invert(reference), pose)


def point_in(pose: Pose, point: Sequence[float]) -> Vector:
    return chain(pose, (point, IDENTITY))[0]


def compose(outer: Quaternion, inner: Quaternion) -> Quaternion:
    """`inner` applied first, then `outer`."""
    return chain((ORIGIN, outer), (ORIGIN, inner))[1]


def rotate(q: Quaternion, vector: Sequence[float]) -> Vector:
    return chain((ORIGIN, q), (vector, IDENTITY))[0]


def about_axis(axis: Sequence[float], angle: float) -> Quaternion:
    import pybullet as p

    return p.getQuaternionFromAxisAngle(axis, angle)


def up_axis(q: Quaternion) -> Vector:
    """Where the rotated frame's z axis points."""
    import pybullet as p

    matrix = p.getMatrixFromQuaternion(q)
    return (matrix[2], matrix[5], matrix[8])


def tilt(q: Quaternion) -> float:
    """Radians between the rotated frame's up axis and the world's (asked every physics step,
    so without scipy's per-call cost)."""
    return math.acos(max(-1.0, min(1.0, up_axis(q)[2])))


def slerp(a: Quaternion, b: Quaternion, t: float) -> Quaternion:
    import pybullet as p

    return p.getQuaternionSlerp(a, b, t)
