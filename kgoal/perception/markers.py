"""AprilTags (tag36h11): the marker map, rendering a tag, detecting tags and their 6-DoF poses.

The marker map is an environment in Turtle whose tagged entities carry `kg:markerId`,
`kg:markerSize` (the black square's side) and `kg:markerPose` (the tag in the entity's frame).
A tag's frame follows OpenCV's marker convention: origin at its centre, x to the right and y up
across the printed tag, z out of its face. A detection's pose comes from the four corners by
`solvePnP` with `SOLVEPNP_IPPE_SQUARE`; with a depth image, the tag's distance is taken from
the depth under it instead, as an RGB-D camera allows (far more precise than the tag's size).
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
from kgoal.perception.camera import Camera, quaternion_from_matrix

Vector = tuple[float, float, float]
Quaternion = tuple[float, float, float, float]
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
    position: Vector  # the tag's centre in the world
    orientation: Quaternion  # the tag's frame in the world
    reprojection: float  # pixels, mean corner error of the pose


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
        position, orientation = (0.0, 0.0, 0.0), (0.0, 0.0, 0.0, 1.0)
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


def _dictionary():
    import cv2

    return cv2.aruco.getPredefinedDictionary(cv2.aruco.DICT_APRILTAG_36h11)


def tag_image(marker_id: int, pixels: int = 400) -> np.ndarray:
    """The printed tag: the black square with a white quiet zone, as a grey image."""
    import cv2

    inner = int(round(pixels * (1 - 2 * QUIET_ZONE)))
    plate = np.full((pixels, pixels), 255, np.uint8)
    offset = (pixels - inner) // 2
    plate[offset:offset + inner, offset:offset + inner] = cv2.aruco.generateImageMarker(_dictionary(),
                                                                                       marker_id, inner)
    return plate


class Detector:
    """Finds tags in images and gives each one's pose in the world."""

    def __init__(self, camera: Camera, markers: dict[int, Marker]):
        import cv2

        parameters = cv2.aruco.DetectorParameters()
        parameters.cornerRefinementMethod = cv2.aruco.CORNER_REFINE_SUBPIX
        self._detector = cv2.aruco.ArucoDetector(_dictionary(), parameters)
        self.camera, self.markers = camera, markers
        self._last: dict[int, np.ndarray] = {}  # each tag's last rotation, to settle ambiguity

    def detect(self, image: np.ndarray, depth: np.ndarray | None = None) -> list[Detection]:
        """Tags in an RGB (or grey) image; `depth` in metres along the view axis, if known.
        Ids absent from the marker map are returned with no pose check (the caller decides)."""
        import cv2

        grey = image if image.ndim == 2 else cv2.cvtColor(image, cv2.COLOR_RGB2GRAY)
        corners, ids, _ = self._detector.detectMarkers(grey)
        found = []
        for quad, marker_id in zip(corners, ids.ravel() if ids is not None else (), strict=False):
            marker = self.markers.get(int(marker_id))
            if marker is None:
                found.append(Detection(int(marker_id), quad[0], (0, 0, 0), (0, 0, 0, 1), float("inf")))
                continue
            found.append(self._pose(marker, quad[0].astype(np.float64), depth))
        return found

    def _pose(self, marker: Marker, corners: np.ndarray, depth) -> Detection:
        """IPPE gives two poses for a small square (a tilt one way or the other looks alike):
        with depth the one whose face matches the measured surface is kept; without it the one
        nearer the tag's last pose or, the first time, the one that stands its entity upright
        (things are first seen standing on something)."""
        import cv2
        import pybullet as p

        marker_id = marker.id
        half = marker.size / 2
        points = np.array([[-half, half, 0], [half, half, 0], [half, -half, 0], [-half, -half, 0]])
        distortion = np.array(self.camera.distortion, dtype=np.float64)
        _, rvecs, tvecs, errors = cv2.solvePnPGeneric(points, corners, self.camera.matrix, distortion,
                                                      flags=cv2.SOLVEPNP_IPPE_SQUARE)
        choice = 0
        normal = self._surface_normal(corners, depth) if depth is not None else None
        rotations = [cv2.Rodrigues(r)[0] for r in rvecs]
        if normal is not None and len(rvecs) > 1:
            choice = int(np.argmax([float(np.dot(r[:, 2], normal)) for r in rotations]))
        elif marker_id in self._last and len(rvecs) > 1:  # no depth: the one nearer the last pose
            choice = int(np.argmax([np.trace(self._last[marker_id].T @ r) for r in rotations]))
        elif len(rvecs) > 1:
            choice = int(np.argmax([self._uprightness(marker, r) for r in rotations]))
        self._last[marker_id] = rotations[choice]
        rvec, tvec = rvecs[choice], tvecs[choice]
        error = float(np.ravel(errors)[choice])
        rotation, _ = cv2.Rodrigues(rvec)
        if depth is not None:
            tvec = self._from_depth(corners, depth, tvec)
        if normal is not None:  # the measured face, turned about it as the corners say
            across = rotation[:, 0] - np.dot(rotation[:, 0], normal) * normal
            across /= np.linalg.norm(across)
            rotation = np.column_stack((across, np.cross(normal, across), normal))
        position, orientation = p.multiplyTransforms(self.camera.position, self.camera.orientation,
                                                     tuple(np.ravel(tvec)), quaternion_from_matrix(rotation))
        return Detection(marker_id, corners, position, orientation, error)

    def _uprightness(self, marker: Marker, rotation: np.ndarray) -> float:
        """How vertical the entity's up axis is if the tag has this rotation in the camera."""
        import pybullet as p

        in_world = p.multiplyTransforms((0, 0, 0), self.camera.orientation, (0, 0, 0),
                                        quaternion_from_matrix(rotation))[1]
        tag_to_entity = p.invertTransform((0, 0, 0), marker.orientation)
        entity = p.multiplyTransforms((0, 0, 0), in_world, *tag_to_entity)[1]
        return p.getMatrixFromQuaternion(entity)[8]

    def _surface_normal(self, corners: np.ndarray, depth: np.ndarray) -> np.ndarray | None:
        """The unit normal (towards the camera) of the surface under the tag, fitted to the depth
        image's points inside its corners, in the camera's frame."""
        import cv2

        mask = np.zeros(depth.shape, np.uint8)
        cv2.fillConvexPoly(mask, np.round(corners).astype(np.int32), 1)
        v, u = np.nonzero(mask)
        if len(u) < 12:
            return None
        z = depth[v, u].astype(np.float64)
        keep = np.isfinite(z) & (z > 0)
        u, v, z = u[keep], v[keep], z[keep]
        cloud = np.column_stack(((u - self.camera.cx) / self.camera.fx * z,
                                 (v - self.camera.cy) / self.camera.fy * z, z))
        centred = cloud - cloud.mean(axis=0)
        _, _, axes = np.linalg.svd(centred, full_matrices=False)
        normal = axes[-1]
        return -normal if normal[2] > 0 else normal  # facing the camera: pointing to -z

    def _from_depth(self, corners: np.ndarray, depth: np.ndarray, tvec: np.ndarray) -> np.ndarray:
        """The tag's centre back-projected from the pixel under it at the measured depth."""
        centre = corners.mean(axis=0)
        u, v = int(round(centre[0])), int(round(centre[1]))
        if not (0 <= v < depth.shape[0] and 0 <= u < depth.shape[1]):
            return tvec
        patch = depth[max(0, v - 1):v + 2, max(0, u - 1):u + 2]
        z = float(np.median(patch))
        if not np.isfinite(z) or z <= 0:
            return tvec
        x = (centre[0] - self.camera.cx) / self.camera.fx * z
        y = (centre[1] - self.camera.cy) / self.camera.fy * z
        return np.array([[x], [y], [z]])



def entity_pose(detection: Detection, marker: Marker) -> tuple[Vector, Quaternion]:
    """The tagged entity's frame in the world, from its tag's pose."""
    import pybullet as p

    inverse = p.invertTransform(marker.position, marker.orientation)
    return p.multiplyTransforms(detection.position, detection.orientation, *inverse)
