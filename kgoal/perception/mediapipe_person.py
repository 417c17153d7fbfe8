"""The person tracker of the `kgoal[person]` extra: mediapipe 0.10.21's legacy solutions.

`mp.solutions.pose.Pose` with model complexity 1 (the only one whose model the wheel bundles) and
`mp.solutions.hands.Hands`, both offline. Importing this module without mediapipe raises
ImportError, which `kgoal.perception.demonstrator.person_tracker` turns into "not tracked".
Mediapipe labels handedness as if the image were mirrored (a selfie); a camera watching a
demonstration is not mirrored, so its labels are swapped here.
"""

from __future__ import annotations

import numpy as np
from mediapipe.python.solutions import hands as mp_hands
from mediapipe.python.solutions import pose as mp_pose

from kgoal.perception.camera import Camera
from kgoal.perception.person import (
    HIPS,
    PALM,
    BodyObservation,
    HandObservation,
    PersonFrame,
    Side,
    closed,
    lifted,
)

UNMIRRORED = {"Left": Side.RIGHT, "Right": Side.LEFT}
MIN_CONFIDENCE = 0.5


class MediapipeTracker:
    def __init__(self, camera: Camera, hands: bool = True, video: bool = True):
        self.camera = camera
        self._pose = mp_pose.Pose(static_image_mode=not video, model_complexity=1,
                                  min_detection_confidence=MIN_CONFIDENCE)
        self._hands = mp_hands.Hands(static_image_mode=not video, max_num_hands=2, model_complexity=1,
                                     min_detection_confidence=MIN_CONFIDENCE) if hands else None

    def track(self, image: np.ndarray, depth: np.ndarray | None, time: float) -> PersonFrame:
        image = np.ascontiguousarray(image[:, :, :3], dtype=np.uint8)
        height, width = image.shape[:2]
        body = None
        found = self._pose.process(image)
        if found.pose_landmarks is not None and found.pose_world_landmarks is not None:
            pixels = _pixels(found.pose_landmarks.landmark, width, height)
            metric = _metric(found.pose_world_landmarks.landmark)
            points = lifted(pixels, metric, HIPS, self.camera, depth)
            if points:
                body = BodyObservation(points, tuple(float(m.visibility) for m in
                                                     found.pose_landmarks.landmark))
        hands = []
        if self._hands is not None:
            seen = self._hands.process(image)
            for landmarks, world, label in zip(seen.multi_hand_landmarks or (),
                                               seen.multi_hand_world_landmarks or (),
                                               seen.multi_handedness or (), strict=False):
                metric = _metric(world.landmark)
                points = lifted(_pixels(landmarks.landmark, width, height), metric, PALM, self.camera, depth)
                if points:
                    best = label.classification[0]
                    hands.append(HandObservation(UNMIRRORED[best.label], points, closed(metric),
                                                 float(best.score)))
        return PersonFrame(time, tuple(hands), body)

    def close(self) -> None:
        self._pose.close()
        if self._hands is not None:
            self._hands.close()


def _pixels(landmarks, width: int, height: int) -> np.ndarray:
    return np.array([(m.x * width, m.y * height) for m in landmarks], dtype=np.float64)


def _metric(landmarks) -> np.ndarray:
    return np.array([(m.x, m.y, m.z) for m in landmarks], dtype=np.float64)
