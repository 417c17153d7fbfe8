"""The person extra on real photographs shipped inside installed packages (scikit-image's
astronaut and cameraman; a cat and a coffee cup as photographs of no
one). Runs only where `kgoal[person]` is installed: CI's person stage, its own environment."""

from __future__ import annotations

import math

import numpy as np
import pytest

NOT_HERE = "the person extra is not installed (pip install kgoal[person])"
mediapipe = pytest.importorskip("mediapipe", reason=NOT_HERE)
skimage_data = pytest.importorskip("skimage.data", reason=NOT_HERE)

from kgoal.perception.camera import look_at  # noqa: E402
from kgoal.perception.demonstrator import person_tracker  # noqa: E402
from kgoal.perception.mediapipe_person import MediapipeTracker  # noqa: E402

pytestmark = pytest.mark.person
NOSE, LEFT_SHOULDER, RIGHT_SHOULDER = 0, 11, 12


def _photo(name: str) -> np.ndarray:
    image = getattr(skimage_data, name)()
    return np.stack([image] * 3, axis=-1) if image.ndim == 2 else image


def _tracked(image: np.ndarray, depth=None):
    camera = look_at((0, -1, 1), (0, 0, 1), image.shape[1], image.shape[0])
    tracker = MediapipeTracker(camera, video=False)
    try:
        return camera, tracker.track(image, depth, 0.0)
    finally:
        tracker.close()


def _pixel(camera, point):
    return camera.fx * point[0] / point[2] + camera.cx, camera.fy * point[1] / point[2] + camera.cy


def test_the_astronauts_nose_lies_in_the_face_an_independent_detector_finds():
    from skimage.feature import Cascade

    image = _photo("astronaut")
    faces = Cascade(skimage_data.lbp_frontal_face_cascade_filename()).detect_multi_scale(
        img=image, scale_factor=1.2, step_ratio=1, min_size=(60, 60), max_size=(300, 300))
    assert len(faces) == 1
    face = faces[0]
    camera, frame = _tracked(image)
    assert frame.body is not None and frame.body.visibility[NOSE] > 0.9
    u, v = _pixel(camera, frame.body.points[NOSE])
    assert face["c"] <= u <= face["c"] + face["width"] and face["r"] <= v <= face["r"] + face["height"]


@pytest.mark.parametrize("name", ["astronaut", "camera"])
def test_a_person_facing_the_camera_has_a_human_sized_skeleton_the_right_way_round(name):
    """Without depth the distance comes from the skeleton's size: shoulders 0.2-0.5 m apart, the
    person's left shoulder on the image's right (the camera is not a mirror)."""
    _, frame = _tracked(_photo(name))
    assert frame.body is not None
    left, right = frame.body.points[LEFT_SHOULDER], frame.body.points[RIGHT_SHOULDER]
    assert 0.2 <= math.dist(left, right) <= 0.5
    assert left[0] > right[0]
    assert all(0.2 < p[2] < 5 for p in frame.body.points)


def test_depth_sets_the_distance_of_the_skeleton():
    image = _photo("astronaut")
    _, frame = _tracked(image, np.full(image.shape[:2], 2.5))
    hips = frame.body.points[23], frame.body.points[24]
    assert abs((hips[0][2] + hips[1][2]) / 2 - 2.5) < 0.05


@pytest.mark.parametrize("name", ["chelsea", "coffee"])
def test_photographs_of_no_one_show_no_person_and_no_hand(name):
    _, frame = _tracked(_photo(name))
    assert frame.body is None and frame.hands == ()


def test_the_installed_extra_gives_a_tracker():
    camera = look_at((0, -1, 1), (0, 0, 1))
    tracker = person_tracker(camera)
    assert tracker is not None
    frame = tracker.track(np.zeros((camera.height, camera.width, 3), np.uint8), None, 1.5)
    tracker.close()
    assert frame.time == 1.5 and frame.body is None and frame.hands == ()
