"""Rotations as (x, y, z, w) quaternions, computed by `scipy.spatial.transform.Rotation`: the one
place quaternion maths is done (composing, inverting, angles, yaw, tilt, averaging)."""

from __future__ import annotations

import math
from collections.abc import Sequence
from functools import cache
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    import numpy as np
    from scipy.spatial.transform import Rotation

Vector = tuple[float, float, float]
Quaternion = tuple[float, float, float, float]
IDENTITY: Quaternion = (0.0, 0.0, 0.0, 1.0)
UP: Vector = (0.0, 0.0, 1.0)


@cache
def _scipy():
    """SciPy's rotations, imported on the first rotation computed: a plan that turns nothing
    (and the command line's start) does not pay the 0.5 s SciPy takes to import."""
    from scipy.spatial import transform

    return transform


def _np():
    import numpy

    return numpy


def _quaternion(rotation: Rotation, canonical: bool = False) -> Quaternion:
    return tuple(float(c) for c in rotation.as_quat(canonical=canonical))


def canonical(q: Sequence[float]) -> Quaternion:
    """The same rotation normalised, with qw >= 0 (how read-back states write orientations)."""
    return _quaternion(_scipy().Rotation.from_quat(q), canonical=True)


def compose(outer: Sequence[float], inner: Sequence[float]) -> Quaternion:
    """`inner` applied first, then `outer` (as matrices: outer @ inner)."""
    return _quaternion(_scipy().Rotation.from_quat(outer) * _scipy().Rotation.from_quat(inner))


def inverse(q: Sequence[float]) -> Quaternion:
    return _quaternion(_scipy().Rotation.from_quat(q).inv())


def rotate(q: Sequence[float], vector: Sequence[float]) -> Vector:
    return tuple(float(c) for c in _scipy().Rotation.from_quat(q).apply(vector))


def about_axis(axis: Sequence[float], angle: float) -> Quaternion:
    """A turn by `angle` radians about `axis` (any length)."""
    unit = _np().asarray(axis, dtype=_np().float64)
    return _quaternion(_scipy().Rotation.from_rotvec(unit / _np().linalg.norm(unit) * angle))


def about_vertical(yaw: float) -> Quaternion:
    return _quaternion(_scipy().Rotation.from_euler("z", yaw))


def from_euler(roll: float, pitch: float, yaw: float) -> Quaternion:
    """Extrinsic x, y, z angles (roll about x first, yaw about z last)."""
    return _quaternion(_scipy().Rotation.from_euler("xyz", (roll, pitch, yaw)))


def from_matrix(matrix) -> Quaternion:
    return _quaternion(_scipy().Rotation.from_matrix(_np().asarray(matrix, dtype=_np().float64)))


def matrix(q: Sequence[float]) -> np.ndarray:
    return _scipy().Rotation.from_quat(q).as_matrix()


def yaw(q: Sequence[float]) -> float:
    """The turn about the vertical, in radians (extrinsic x, y, z angles' last)."""
    return float(_scipy().Rotation.from_quat(q).as_euler("xyz")[2])


def up_axis(q: Sequence[float]) -> Vector:
    """Where the rotated frame's z axis points."""
    return rotate(q, UP)


def tilt(q: Sequence[float]) -> float:
    """Radians between the rotated frame's up axis and the world's."""
    return math.acos(max(-1.0, min(1.0, up_axis(q)[2])))


def angle_between(a: Sequence[float], b: Sequence[float]) -> float:
    """Radians of the smallest turn from one orientation to the other: 2 acos |a.b| of the
    normalised quaternions (what scipy's magnitude of a^-1 b gives, without building two
    Rotations: the arm's solver asks this a thousand times a skill)."""
    dot = sum(x * y for x, y in zip(a, b, strict=True))
    norms = math.sqrt(sum(x * x for x in a) * sum(y * y for y in b))
    return 2.0 * math.acos(min(1.0, abs(dot) / norms))


def slerp(a: Sequence[float], b: Sequence[float], t: float) -> Quaternion:
    """The orientation a share `t` of the way from `a` to `b`, along the shorter arc."""
    ends = _scipy().Rotation.from_quat([a, b])
    return _quaternion(_scipy().Slerp([0.0, 1.0], ends)([t])[0])


def mean(quaternions: Sequence[Sequence[float]]) -> Quaternion:
    """The average orientation (qw >= 0)."""
    return _quaternion(_scipy().Rotation.from_quat(quaternions).mean(), canonical=True)
