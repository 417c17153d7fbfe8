"""AprilTag (tag36h11) detection with OpenCV, each tag's 6-DoF pose from its four corners.

A detection's pose comes from the corners by `solvePnP` with `SOLVEPNP_IPPE_SQUARE`; with a
depth image, the tag's distance is taken from the depth under it instead, as an RGB-D camera
allows (far more precise than the tag's size), and its face from the surface there.
"""

from __future__ import annotations

import numpy as np

from kgoal.perception.camera import Camera
from kgoal.perception.detectors.base import Detector
from kgoal.perception.markers import Detection, Marker, dictionary
from kgoal.world.frames import chain
from kgoal.world.rotations import compose, from_matrix, inverse, up_axis

MIN_DEPTH_POINTS = 12  # depth pixels under a tag needed to fit its surface


class AprilTagDetector(Detector):
    """Finds AprilTags in images and gives each one's pose in the world."""

    name = "apriltag"

    def __init__(self, camera: Camera, markers: dict[int, Marker]):
        import cv2

        super().__init__(camera, markers)

        parameters = cv2.aruco.DetectorParameters()
        parameters.cornerRefinementMethod = cv2.aruco.CORNER_REFINE_SUBPIX
        self._detector = cv2.aruco.ArucoDetector(dictionary(), parameters)
        self._last: dict[int, np.ndarray] = {}  # each tag's last rotation, to settle ambiguity

    def detect(self, image: np.ndarray, depth: np.ndarray | None = None) -> list[Detection]:
        import cv2

        grey = image if image.ndim == 2 else cv2.cvtColor(image, cv2.COLOR_RGB2GRAY)
        corners, ids, _ = self._detector.detectMarkers(grey)
        found = []
        for quad, marker_id in zip(corners, ids.ravel() if ids is not None else (), strict=False):
            marker = self.markers.get(int(marker_id))
            if marker is None:
                found.append(Detection(int(marker_id), quad[0], None, None, float("inf")))
                continue
            found.append(self._pose(marker, quad[0].astype(np.float64), depth))
        return found

    def _pose(self, marker: Marker, corners: np.ndarray, depth) -> Detection:
        """IPPE gives two poses for a small square (a tilt one way or the other looks alike):
        with depth the one whose face matches the measured surface is kept; without it the one
        nearer the tag's last pose or, the first time, the one that stands its entity upright
        (things are first seen standing on something)."""
        import cv2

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
        if not np.isfinite(rotation).all():  # a degenerate quad: seen, but where is unknown
            return Detection(marker_id, corners, None, None, float("inf"))
        position, orientation = chain((self.camera.position, self.camera.orientation),
                                      (tuple(float(c) for c in np.ravel(tvec)), from_matrix(rotation)))
        return Detection(marker_id, corners, position, orientation, error)

    def _uprightness(self, marker: Marker, rotation: np.ndarray) -> float:
        """How vertical the entity's up axis is if the tag has this rotation in the camera."""
        in_world = compose(self.camera.orientation, from_matrix(rotation))
        return up_axis(compose(in_world, inverse(marker.orientation)))[2]

    def _surface_normal(self, corners: np.ndarray, depth: np.ndarray) -> np.ndarray | None:
        """The unit normal (towards the camera) of the surface under the tag, fitted to the depth
        image's points inside its corners, in the camera's frame."""
        import cv2

        mask = np.zeros(depth.shape, np.uint8)
        cv2.fillConvexPoly(mask, np.round(corners).astype(np.int32), 1)
        v, u = np.nonzero(mask)
        if len(u) < MIN_DEPTH_POINTS:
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
