"""AprilTag (tag36h11) detection with OpenCV, each tag's 6-DoF pose from its four corners.

OpenCV's detector finds each tag's outline; its corners are then refined by aligning the tag's
known pattern (`refine`), and the pose comes from them by `solvePnP` with
`SOLVEPNP_IPPE_SQUARE`. With a depth image, the tag's distance is taken from the depth under it
instead, as an RGB-D camera allows, and its face from the surface there.
"""

from __future__ import annotations

import numpy as np

from kgoal.perception.camera import Camera
from kgoal.perception.detectors.base import Detector
from kgoal.perception.detectors.refine import refine_corners
from kgoal.perception.markers import Detection, Marker, dictionary, tag_corners
from kgoal.world.frames import chain
from kgoal.world.rotations import from_matrix

MIN_DEPTH_POINTS = 12  # depth pixels under a tag needed to fit its surface
# IPPE's two poses are told apart by their reprojection errors when the worse is at least this
# many times the better (and worse by at least CLEAR_PIXELS); closer than that, the corners
# cannot say, and the depth or the track decides
AMBIGUITY_RATIO = 1.5
CLEAR_PIXELS = 0.002
# a quad OpenCV finds but cannot decode, if no larger than this (pixels of perimeter), is looked at
# again enlarged UPSCALE times: the bits of a small tag seen at a slant are a pixel or two wide
SMALL_QUAD = 160
UPSCALE = 3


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
        found = []
        for quad, marker_id in self._quads(grey):
            marker = self.markers.get(int(marker_id))
            if marker is None:
                found.append(Detection(int(marker_id), quad[0], None, None, float("inf")))
                continue
            corners = refine_corners(grey, marker.id, quad[0].astype(np.float64))
            found.append(self._pose(marker, corners, depth))
        return found

    def _quads(self, grey: np.ndarray) -> list[tuple[np.ndarray, int]]:
        """(corners as 1 x 4 x 2, id) of every tag found, small undecoded ones again enlarged."""
        import cv2

        corners, ids, rejected = self._detector.detectMarkers(grey)
        quads = list(zip(corners, ids.ravel() if ids is not None else (), strict=False))
        known = {int(i) for _, i in quads}
        for candidate in rejected:
            points = candidate.reshape(4, 2)
            if cv2.arcLength(points.astype(np.float32), True) > SMALL_QUAD:
                continue
            middle, reach = points.mean(axis=0), np.ptp(points, axis=0).max()
            low = np.maximum(np.floor(middle - reach), 0).astype(int)
            high = np.minimum(np.ceil(middle + reach), (grey.shape[1], grey.shape[0])).astype(int)
            crop = cv2.resize(grey[low[1]:high[1], low[0]:high[0]], None, fx=UPSCALE, fy=UPSCALE,
                              interpolation=cv2.INTER_CUBIC)
            more, more_ids, _ = self._detector.detectMarkers(crop)
            for quad, marker_id in zip(more, more_ids.ravel() if more_ids is not None else (), strict=False):
                if int(marker_id) not in known:  # back to the image's pixels (centres at integers)
                    known.add(int(marker_id))
                    quads.append(((quad + 0.5) / UPSCALE - 0.5 + low, marker_id))
        return quads

    def _pose(self, marker: Marker, corners: np.ndarray, depth) -> Detection:
        """The tag's pose from its corners (and the depth under it, when known)."""
        import cv2

        marker_id = marker.id
        points = tag_corners(marker.size)
        distortion = np.array(self.camera.distortion, dtype=np.float64)
        _, rvecs, tvecs, errors = cv2.solvePnPGeneric(points, corners, self.camera.matrix, distortion,
                                                      flags=cv2.SOLVEPNP_IPPE_SQUARE)
        if not rvecs:
            return Detection(marker_id, corners, None, None, float("inf"))
        normal = self._surface_normal(corners, depth) if depth is not None else None
        rotations = [cv2.Rodrigues(r)[0] for r in rvecs]
        choice = self._settle(marker_id, rotations, np.ravel(errors), normal)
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

    def _settle(self, marker_id: int, rotations: list[np.ndarray], errors: np.ndarray,
                normal: np.ndarray | None) -> int:
        """Which of IPPE's poses (a square tilted one way or the other looks alike) is the tag's:
        the one that fits the corners clearly better; when neither does, the one whose face
        matches the measured surface, else the one nearer the tag's last pose, else the better
        fit. How the entity stands is never assumed (tags sit on sides, lids and slopes)."""
        if len(rotations) == 1:
            return 0
        best = int(np.argmin(errors))
        worse = float(np.max(errors))
        if worse >= AMBIGUITY_RATIO * float(errors[best]) and worse - float(errors[best]) >= CLEAR_PIXELS:
            return best
        if normal is not None:
            return int(np.argmax([float(np.dot(r[:, 2], normal)) for r in rotations]))
        if marker_id in self._last:
            return int(np.argmax([np.trace(self._last[marker_id].T @ r) for r in rotations]))
        return best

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
