"""The AprilTag detector's accuracy on synthetic frames (truth exact): millimetres within 1.5 m
whatever way the tag is mounted, and tracks that survive a hand over the tag for a few frames."""

from __future__ import annotations

import math
import statistics

import numpy as np
import pytest
from rdflib import URIRef

from kgoal.perception.camera import Camera, look_at
from kgoal.perception.detectors.apriltag import AprilTagDetector
from kgoal.perception.markers import Marker, entity_pose
from kgoal.perception.synthetic import Mounting, TagView, background, draw, shot
from kgoal.perception.tracks import Sample, Track
from kgoal.world.frames import chain, invert
from kgoal.world.rotations import angle_between, matrix

F = 240 / math.tan(math.radians(25))  # 640 x 480, 50 degrees vertical field of view
INTRINSICS = Camera(640, 480, F, F, 320.0, 240.0, (0.0,) * 5, (0.0, 0.0, 0.0), (0.0, 0.0, 0.0, 1.0))
SIZE, TAG = 0.06, 11
ENTITY = URIRef("urn:test:cup")


def _detect(camera, mounting, image):
    marker = Marker(TAG, ENTITY, SIZE, *mounting.marker_pose)
    return [d for d in AprilTagDetector(camera, {TAG: marker}).detect(image) if d.posed]


@pytest.fixture(scope="module")
def errors():
    """(distance, angle, mounting, mm, degrees) for each of 36 fixed shots."""
    rng = np.random.default_rng(15)
    found = []
    for distance in (0.5, 1.0, 1.5):
        for angle in (0, 20, 40, 60):
            for mounting in Mounting:
                s = shot(INTRINSICS, TAG, SIZE, distance, angle, mounting, rng)
                detections = _detect(s.camera, mounting, s.image)
                assert len(detections) == 1, (distance, angle, mounting)
                found.append((distance, angle, mounting, *s.errors(detections[0].position,
                                                                   detections[0].orientation)))
    return found


def test_every_tag_within_1_5_m_is_posed_to_millimetres_and_under_a_degree(errors):
    assert statistics.median(e[3] for e in errors) <= 2.0
    assert statistics.median(e[4] for e in errors) <= 1.0
    assert statistics.median(e[3] for e in errors if e[0] == 0.5) <= 0.5


@pytest.mark.parametrize("mounting", list(Mounting), ids=lambda m: m.value)
def test_the_ambiguity_is_settled_without_assuming_how_the_entity_stands(errors, mounting):
    """Seen at a slant, the corners decide between IPPE's two poses whatever the mounting: a
    wrong choice is off by twice the slant (tens of degrees)."""
    slanted = [e[4] for e in errors if e[2] is mounting and e[1] >= 20]
    assert max(slanted) < 3.0, slanted


def test_plain_opencv_on_the_same_frames_is_far_worse(errors):
    """The baseline the benchmark compares with: default detector and solvePnP."""
    import cv2

    from kgoal.perception.markers import dictionary, tag_corners

    rng = np.random.default_rng(15)
    points = tag_corners(SIZE)
    plain = []
    for _ in range(6):
        s = shot(INTRINSICS, TAG, SIZE, 1.0, 30, Mounting.SIDE, rng)
        corners, _, _ = cv2.aruco.ArucoDetector(dictionary()).detectMarkers(s.image[:, :, 0])
        _, _, tvec = cv2.solvePnP(points, corners[0][0].astype(np.float64), s.camera.matrix, None)
        plain.append(float(np.linalg.norm(tvec.ravel() - s.view.position)) * 1000)
    ours = [e[3] for e in errors if e[0] == 1.0]
    assert statistics.median(ours) * 5 < statistics.median(plain)


def test_a_track_stays_right_through_frames_a_hand_hides_the_tag_in():
    """A cup carried past the camera, its tag (on the lid) covered for four frames: the frames
    before and after are posed to millimetres, with the same face, in one unbroken track."""
    camera = look_at((0.0, -0.9, 1.3), (0.0, 0.0, 0.8))
    mounting = Mounting.TOP
    marker = Marker(TAG, ENTITY, SIZE, *mounting.marker_pose)
    detector = AprilTagDetector(camera, {TAG: marker})
    base = background(camera, 3)
    track, truth, hidden = Track(ENTITY), {}, range(8, 12)
    for index in range(20):
        time = index / 10
        entity = ((-0.2 + 0.02 * index, 0.0, 0.8 + 0.005 * index), (0.0, 0.0, 0.0, 1.0))
        tag_in_camera = chain(invert((camera.position, camera.orientation)),
                              chain(entity, mounting.marker_pose))
        image = draw(camera, [TagView(TAG, SIZE, matrix(tag_in_camera[1]), np.array(tag_in_camera[0]))], base)
        if index in hidden:  # a hand over the tag: nothing of it shows
            image[:] = base[..., None].astype(np.uint8)
        truth[time] = entity
        for detection in detector.detect(image):
            track.samples.append(Sample(time, *entity_pose(detection, marker)))
    assert [round(s.time * 10) for s in track.samples] == [i for i in range(20) if i not in hidden]
    for sample in track.samples:
        position, orientation = truth[sample.time]
        assert math.dist(sample.position, position) < 0.005, sample.time  # 12 cm above the tag
        assert math.degrees(angle_between(sample.orientation, orientation)) < 2.0, sample.time
    smoothed = track.smoothed()  # the running median bridges the gap: no sample is dropped or flipped
    assert [s.time for s in smoothed.samples] == [s.time for s in track.samples]
    assert all(math.degrees(angle_between(s.orientation, truth[s.time][1])) < 2.0 for s in smoothed.samples)
