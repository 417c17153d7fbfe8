"""The demonstrator: hands and skeleton per frame, in 3D, behind one tracker interface.

The tracker is optional (the `kgoal[person]` extra, mediapipe 0.10.21, which ships its models in
the wheel but pins numpy < 2): without it `kgoal.perception.demonstrator.person_tracker` gives
None, and observe goes on with the tags alone. Points are in the camera frame (OpenCV's: x
right, y down, z along the view) in metres. The model gives each point's pixel and its offset
from the hand's (or hips') centre in metres; the distance of that centre comes from the depth
image when there is one, else from the points' spread in pixels against their spread in metres
(a hand is as far as its size says).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from enum import Enum
from typing import Protocol

import numpy as np

from kgoal.perception.camera import Camera

NOT_INSTALLED = "the person was not tracked (install kgoal[person])"
WRIST, MIDDLE_BASE = 0, 9  # hand landmarks: the palm runs from the wrist to the middle finger's base
PALM = (0, 5, 9, 13, 17)  # wrist and the four finger bases: where the depth image is read
FINGERTIPS = (8, 12, 16, 20)
# a closed hand's fingertips lie nearer the wrist than this many palm lengths (about 1.9 when open)
CLOSED_REACH = 1.4
HIPS = (23, 24)  # pose landmarks whose midpoint is the body's centre
DEPTH_RANGE = (0.1, 10.0)  # metres a depth reading must lie within to be believed


class Side(Enum):
    LEFT = "left"
    RIGHT = "right"


@dataclass(frozen=True)
class HandObservation:
    """One hand in one frame: 21 points in the camera frame, and whether it is closed."""

    side: Side
    points: tuple[tuple[float, float, float], ...]
    closed: bool
    score: float

    @property
    def palm(self) -> tuple[float, float, float]:
        """The palm's centre: what comes near a grasped object."""
        return tuple(float(c) for c in np.mean([self.points[i] for i in PALM], axis=0))


@dataclass(frozen=True)
class BodyObservation:
    """The skeleton in one frame: 33 points in the camera frame and how visible each is."""

    points: tuple[tuple[float, float, float], ...]
    visibility: tuple[float, ...]


@dataclass(frozen=True)
class PersonFrame:
    time: float
    hands: tuple[HandObservation, ...]
    body: BodyObservation | None


class PersonTracker(Protocol):
    """Hands and skeleton of the person in an RGB image (and its depth in metres, if any)."""

    def track(self, image: np.ndarray, depth: np.ndarray | None, time: float) -> PersonFrame: ...

    def close(self) -> None: ...


def closed(metric: Sequence[Sequence[float]]) -> bool:
    """Whether a hand (its 21 points in metres, any frame) is closed: fingertips near the wrist."""
    palm = math.dist(metric[WRIST], metric[MIDDLE_BASE])
    if palm <= 0:
        return False
    reach = float(np.mean([math.dist(metric[WRIST], metric[i]) for i in FINGERTIPS]))
    return reach < CLOSED_REACH * palm


def lifted(pixels: np.ndarray, metric: np.ndarray, centre: Sequence[int], camera: Camera,
           depth: np.ndarray | None) -> tuple[tuple[float, float, float], ...]:
    """Points in the camera frame from their pixels (N x 2) and their metric offsets (N x 3, the
    model's frame, z along the view): the centre's distance from depth, else from the scale."""
    distance = _depth_at(pixels[list(centre)], depth) if depth is not None else None
    if distance is None:
        spread_px = float(np.mean(np.linalg.norm(pixels - pixels.mean(axis=0), axis=1)))
        spread_m = float(np.mean(np.linalg.norm(metric[:, :2] - metric[:, :2].mean(axis=0), axis=1)))
        focal = (camera.fx + camera.fy) / 2
        distance = focal * spread_m / spread_px if spread_px > 0 else None
    if distance is None:
        return ()
    offset = metric[:, 2] - metric[list(centre), 2].mean()
    out = []
    for (u, v), dz in zip(pixels, offset, strict=True):
        z = distance + float(dz)
        out.append(((u - camera.cx) / camera.fx * z, (v - camera.cy) / camera.fy * z, z))
    return tuple(out)


def _depth_at(pixels: np.ndarray, depth: np.ndarray) -> float | None:
    """The median believable depth under the given pixels, or None."""
    height, width = depth.shape
    readings = []
    for u, v in pixels:
        col, row = int(round(u)), int(round(v))
        if 0 <= row < height and 0 <= col < width:
            d = float(depth[row, col])
            if DEPTH_RANGE[0] <= d <= DEPTH_RANGE[1]:
                readings.append(d)
    return float(np.median(readings)) if readings else None
