"""Rigid frames: a pose is (position, orientation) of one frame in another, and poses compose
as the transforms they are. Also the rounding a state read from the world records."""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from decimal import Decimal

from kgoal.world.rotations import IDENTITY, Quaternion, Vector, compose, inverse, rotate

Pose = tuple[Vector, Quaternion]
READ_BACK_PLACES = 4  # decimals a state read from the simulation or the camera records


def _add(a: Sequence[float], b: Sequence[float]) -> Vector:
    return tuple(float(x + y) for x, y in zip(a, b, strict=True))


def chain(outer: Pose, inner: Pose) -> Pose:
    """The pose `inner` (given in `outer`'s frame) in the frame `outer` is given in."""
    position, orientation = outer
    return _add(position, rotate(orientation, inner[0])), compose(orientation, inner[1])


def invert(pose: Pose) -> Pose:
    """The pose of the outer frame in the inner one."""
    turned_back = inverse(pose[1])
    return tuple(-c for c in rotate(turned_back, pose[0])), turned_back


def relative(reference: Pose, pose: Pose) -> Pose:
    """`pose` expressed in `reference`'s frame (both given in the same frame)."""
    return chain(invert(reference), pose)


def point_in(pose: Pose, point: Sequence[float]) -> Vector:
    """A point given in the pose's frame, in the frame the pose is given in."""
    return chain(pose, (tuple(point), IDENTITY))[0]


def decimals(values: Iterable[float], places: int = READ_BACK_PLACES) -> tuple[Decimal, ...]:
    """Floats as decimals rounded to `places` (what a state read from the world records)."""
    step = Decimal(1).scaleb(-places)
    return tuple(Decimal(repr(v)).quantize(step) + 0 for v in values)
