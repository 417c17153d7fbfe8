"""Synthetic camera frames of printed AprilTags with the ground truth known exactly.

Each tag is drawn by mapping its printed plate (black square and white quiet zone) onto the
image through the homography its pose gives, on a supersampled canvas averaged down to the
camera's pixels, so edges are anti-aliased as a real sensor integrates them. No simulator is
involved: the benchmark and tests that measure pose accuracy need truth to a hundredth of a
pixel, which a textured mesh in a rasteriser does not give.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from enum import Enum

import numpy as np

from kgoal.perception.camera import Camera
from kgoal.perception.markers import QUIET_ZONE, tag_image
from kgoal.world.frames import Pose, chain, invert
from kgoal.world.rotations import IDENTITY, about_axis, about_vertical, angle_between, from_matrix

SUPERSAMPLE = 4  # canvas pixels per image pixel along each side
PLATE_PIXELS = 800  # resolution of the printed plate the homography samples
INK, PAPER = 25, 225  # grey levels of the printed black and white


@dataclass(frozen=True)
class TagView:
    """A tag as a camera sees it: its centre and frame (x right, y up, z out of the face)
    in the camera's frame (x right, y down, z along the view)."""

    marker_id: int
    size: float  # metres, the black square's side
    rotation: np.ndarray  # 3 x 3, the tag's axes in the camera's frame
    position: np.ndarray  # 3, metres

    @property
    def view_angle(self) -> float:
        """Degrees between the tag's face normal and its line of sight to the camera."""
        to_camera = -self.position / np.linalg.norm(self.position)
        return math.degrees(math.acos(float(np.clip(self.rotation[:, 2] @ to_camera, -1, 1))))


def facing(distance: float, angle: float, azimuth: float = 0.0, roll: float = 0.0,
           offset: tuple[float, float] = (0.0, 0.0)) -> tuple[np.ndarray, np.ndarray]:
    """(rotation, position) of a tag `distance` metres away whose face is turned `angle` degrees
    from its line of sight, about the in-plane axis at `azimuth` degrees, turned `roll` degrees
    about its normal; `offset` shifts it off the optical axis (a share of the distance)."""
    sight = np.array([offset[0], offset[1], 1.0])
    sight /= np.linalg.norm(sight)
    normal_to_camera = -sight
    # a frame facing the camera along the sight line: x right, y up as the image shows them
    y = np.cross(normal_to_camera, (1.0, 0.0, 0.0))
    y /= np.linalg.norm(y)
    x = np.cross(y, normal_to_camera)
    base = np.column_stack((x, y, normal_to_camera))
    a, r = math.radians(azimuth), math.radians(roll)
    axis = np.array([math.cos(a), math.sin(a), 0.0])
    tilt = _rodrigues(axis * math.radians(angle))
    spin = _rodrigues(np.array([0.0, 0.0, r]))
    return base @ tilt @ spin, sight * distance


def _rodrigues(vector: np.ndarray) -> np.ndarray:
    import cv2

    return cv2.Rodrigues(np.asarray(vector, dtype=np.float64))[0]


def background(camera: Camera, seed: int = 0) -> np.ndarray:
    """A smooth grey clutter (table, wall) for tags to be drawn on, as a grey image."""
    import cv2

    rng = np.random.default_rng(seed)
    coarse = rng.uniform(70, 170, (camera.height // 16 + 1, camera.width // 16 + 1)).astype(np.float32)
    return cv2.resize(coarse, (camera.width, camera.height), interpolation=cv2.INTER_CUBIC)


def draw(camera: Camera, views: list[TagView], base: np.ndarray | None = None) -> np.ndarray:
    """An RGB frame showing the tags; `base` (grey, the camera's size) under them."""
    import cv2

    s = SUPERSAMPLE
    canvas = cv2.resize(base if base is not None else background(camera),
                        (camera.width * s, camera.height * s), interpolation=cv2.INTER_LINEAR)
    canvas = canvas.astype(np.float32)
    # a canvas pixel's centre at u_c is the image coordinate (u_c - (s - 1) / 2) / s
    k = np.array([[camera.fx * s, 0, camera.cx * s + (s - 1) / 2],
                  [0, camera.fy * s, camera.cy * s + (s - 1) / 2], [0, 0, 1]])
    for view in views:
        plate = tag_image(view.marker_id, PLATE_PIXELS).astype(np.float32)
        plate = INK + (PAPER - INK) * plate / 255.0
        side = view.size / (1 - 2 * QUIET_ZONE)
        step = side / PLATE_PIXELS
        # plate pixel (column, row) -> the tag's plane in metres (y up)
        to_metres = np.array([[step, 0, step / 2 - side / 2], [0, -step, side / 2 - step / 2], [0, 0, 1]])
        plane = np.column_stack((view.rotation[:, 0], view.rotation[:, 1], view.position))
        homography = k @ plane @ to_metres
        cv2.warpPerspective(plate, homography, (canvas.shape[1], canvas.shape[0]), dst=canvas,
                            flags=cv2.INTER_LINEAR, borderMode=cv2.BORDER_TRANSPARENT)
    grey = cv2.resize(canvas, (camera.width, camera.height), interpolation=cv2.INTER_AREA)
    grey = np.clip(np.round(grey), 0, 255).astype(np.uint8)
    return np.stack([grey] * 3, axis=-1)


class Mounting(Enum):
    """Where a tag sits on an upright entity (its `kg:markerPose`): the cases a detector that
    assumes how the entity stands gets wrong."""

    SIDE = "side"  # on a vertical face, its y axis up
    TOP = "top"  # on a lid, facing up
    TILTED = "tilted"  # on a face sloping at 45 degrees

    @property
    def marker_pose(self) -> Pose:
        """The tag's frame in the entity's (z up, origin at its bottom centre)."""
        return {Mounting.SIDE: ((0.0, -0.04, 0.06), about_axis((1, 0, 0), math.pi / 2)),
                Mounting.TOP: ((0.0, 0.0, 0.12), IDENTITY),
                Mounting.TILTED: ((0.0, -0.03, 0.1), about_axis((1, 0, 0), math.pi / 4))}[self]


@dataclass(frozen=True)
class Shot:
    """One frame of one tag with its truth: the camera (placed in the world), the image and
    where the tag and its entity really are."""

    camera: Camera
    view: TagView
    image: np.ndarray
    tag: Pose  # the tag's frame in the world
    entity: Pose  # the entity's frame in the world
    mounting: Mounting

    def errors(self, position, orientation) -> tuple[float, float]:
        """(millimetres, degrees) between a tag pose found in the world and the true one."""
        return (math.dist(position, self.tag[0]) * 1000,
                math.degrees(angle_between(orientation, self.tag[1])))


ENTITY_AT = (0.3, 0.1, 0.8)  # where the entity stands (on a table)


def shot(intrinsics: Camera, marker_id: int, size: float, distance: float, angle: float,
         mounting: Mounting, rng: np.random.Generator) -> Shot:
    """A tag on an upright entity seen from `distance` metres at `angle` degrees off its face,
    from a random side, turned a random way in the image and a little off its centre."""
    rotation, position = facing(distance, angle, rng.uniform(0, 360), rng.uniform(0, 360),
                                tuple(rng.uniform(-0.15, 0.15, 2)))
    view = TagView(marker_id, size, rotation, position)
    entity = (ENTITY_AT, about_vertical(rng.uniform(-math.pi, math.pi)))
    tag = chain(entity, mounting.marker_pose)
    in_camera = (tuple(float(c) for c in position), from_matrix(rotation))
    world_camera = chain(tag, invert(in_camera))
    camera = Camera(intrinsics.width, intrinsics.height, intrinsics.fx, intrinsics.fy, intrinsics.cx,
                    intrinsics.cy, intrinsics.distortion, *world_camera)
    return Shot(camera, view, draw(camera, [view], background(camera, int(rng.integers(1 << 30)))),
                tag, entity, mounting)
