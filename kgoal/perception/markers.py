"""Markers: the marker map, what a detection is, and the printed AprilTag (tag36h11).

The marker map is an environment in Turtle whose tagged entities carry `kg:markerId`,
`kg:markerSize` (the black square's side) and `kg:markerPose` (the tag in the entity's frame).
A tag's frame follows OpenCV's marker convention: origin at its centre, x to the right and y up
across the printed tag, z out of its face. Finding tags in images is a detector's job
(`kgoal.perception.detectors`).
"""

from __future__ import annotations

from dataclasses import dataclass
from decimal import Decimal
from pathlib import Path

import numpy as np
from rdflib import URIRef

from kgoal.model.environment import Environment, Node
from kgoal.model.errors import InputFileError
from kgoal.model.knowledge import short
from kgoal.model.terms import KG
from kgoal.world.frames import Pose, chain, invert
from kgoal.world.rotations import IDENTITY, Quaternion, Vector

QUIET_ZONE = 0.125  # white margin around the black square, as a share of the plate's side


@dataclass(frozen=True)
class Marker:
    id: int
    entity: URIRef
    size: float  # metres, the black square's side
    position: Vector  # the tag's centre in the entity's frame
    orientation: Quaternion


@dataclass(frozen=True)
class Detection:
    id: int
    corners: np.ndarray  # 4 x 2 pixels: top left, top right, bottom right, bottom left
    position: Vector | None  # the tag's centre in the world (None: the corners give no pose)
    orientation: Quaternion | None  # the tag's frame in the world
    reprojection: float  # pixels, mean corner error of the pose

    @property
    def posed(self) -> bool:
        return self.position is not None


def marker_map(env: Environment, source: str | Path) -> dict[int, Marker]:
    """Every tagged entity's marker, by id; InputFileError for an incomplete description."""
    markers: dict[int, Marker] = {}
    for iri, node in env.entities.items():
        marker_id = node.value(KG.markerId)
        if marker_id is None:
            continue
        size, pose = node.value(KG.markerSize), node.value(KG.markerPose)
        if not isinstance(size, Decimal) or size <= 0:
            raise InputFileError(f"{short(iri)} has kg:markerId {marker_id} but no positive kg:markerSize",
                                 file=source)
        position, orientation = (0.0, 0.0, 0.0), IDENTITY
        if isinstance(pose, Node):
            position = tuple(float(pose.value(a) or 0) for a in (KG.x, KG.y, KG.z))
            orientation = tuple(float(pose.value(a) if pose.value(a) is not None else d)
                                for a, d in ((KG.qx, 0), (KG.qy, 0), (KG.qz, 0), (KG.qw, 1)))
        if int(marker_id) in markers:
            raise InputFileError(f"marker id {marker_id} is on both {short(markers[int(marker_id)].entity)} "
                                 f"and {short(iri)}", file=source)
        markers[int(marker_id)] = Marker(int(marker_id), iri, float(size), position, orientation)
    if not markers:
        raise InputFileError("the marker map tags no entity (kg:markerId with kg:markerSize)", file=source)
    return markers


def tag_corners(size: float) -> np.ndarray:
    """The black square's corners in the tag's frame (4 x 3 metres), in the order detectors
    give them in images: top left, top right, bottom right, bottom left."""
    half = size / 2
    return np.array([[-half, half, 0], [half, half, 0], [half, -half, 0], [-half, -half, 0]], np.float64)


def dictionary():
    """OpenCV's AprilTag 36h11 family, the tags kgoal prints and detects."""
    import cv2

    return cv2.aruco.getPredefinedDictionary(cv2.aruco.DICT_APRILTAG_36h11)


def tag_image(marker_id: int, pixels: int = 400) -> np.ndarray:
    """The printed tag: the black square with a white quiet zone, as a grey image."""
    import cv2

    inner = int(round(pixels * (1 - 2 * QUIET_ZONE)))
    plate = np.full((pixels, pixels), 255, np.uint8)
    offset = (pixels - inner) // 2
    plate[offset:offset + inner, offset:offset + inner] = cv2.aruco.generateImageMarker(dictionary(),
                                                                                       marker_id, inner)
    return plate


def entity_pose(detection: Detection, marker: Marker) -> Pose:
    """The tagged entity's frame in the world, from its tag's pose."""
    return chain((detection.position, detection.orientation), invert((marker.position, marker.orientation)))
