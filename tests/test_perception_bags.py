"""ROS 2 bags as recordings: written with rosbags' writer from a rendered demonstration (both
storage formats) and observed back to what the frame folder gives; encodings, camera_info,
/tf_static and bad bags on small synthetic bags."""

from __future__ import annotations

import csv
import json
from decimal import Decimal

import numpy as np
import pytest
from helpers import ROOT, run_cli
from PIL import Image

from kgoal.model.environment import Node
from kgoal.model.errors import InputFileError
from kgoal.model.terms import KG
from kgoal.perception.bag_export import BagLayout, Storage, write_bag
from kgoal.perception.bags import BagRecording
from kgoal.perception.camera import look_at, read_camera
from kgoal.perception.observe import observe
from kgoal.perception.synthetic import TagView, draw, facing
from kgoal.variations.values import location_parts

DEMO = ROOT / "examples" / "demonstrations" / "camera"
MAP, CAMERA = DEMO / "markers.ttl", DEMO / "camera.yaml"
FPS = 5.0
SMALL = look_at((0.2, -0.5, 1.1), (0.0, 0.0, 0.8), width=160, height=120)


@pytest.fixture(scope="module")
def poured(tmp_path_factory):
    """The rendered pour (0.20 L, carton into bowl), with depth, at 5 frames a second (the
    comparison is with the same frames observed from their folder)."""

    from kgoal.rdf.ontology import load_knowledge
    from kgoal.simulation.render import render_pour_demonstration

    knowledge = load_knowledge()
    shown = render_pour_demonstration(knowledge, tmp_path_factory.mktemp("pour"), fps=FPS)
    kitchen, folder = shown.kitchen, shown.recording
    return knowledge, kitchen, folder, observe(folder, read_camera(CAMERA), kitchen, knowledge, MAP)


def _plain(value):
    """A node's concepts and values, its blank-node ids left out (they differ per reading)."""
    if isinstance(value, Node):
        return value.types, {p: tuple(_plain(v) for v in vs) for p, vs in value.values.items()}
    return value


def _state(env):
    return {iri: _plain(node) for iri, node in env.entities.items()}


def _same_skills(a, b):
    assert [(s.skill, s.parameters, s.inferred) for s in a.skills] == \
        [(s.skill, s.parameters, s.inferred) for s in b.skills]


def test_an_mcap_bag_observes_as_its_frame_folder(poured, tmp_path):
    """rgb8 and 32FC1 depth hold the folder's pixels and metres exactly: the same states."""
    knowledge, kitchen, folder, expected = poured
    bag = write_bag(folder, read_camera(CAMERA), tmp_path / "pour", Storage.MCAP, BagLayout(depth="32FC1"))
    seen = observe(bag, None, kitchen, knowledge, MAP)  # intrinsics and pose from the bag alone
    _same_skills(seen, expected)
    assert seen.frames == expected.frames and seen.seen == expected.seen
    assert _state(seen.before) == _state(expected.before) and _state(seen.after) == _state(expected.after)
    assert _state(seen.after) != _state(kitchen)


def test_a_sqlite3_bag_with_bgr8_and_millimetre_depth_observes_the_same(poured, tmp_path):
    """`kgoal observe BAG` with no camera file; depth in whole millimetres moves the poses by
    a fraction of a millimetre and the skills not at all."""
    from kgoal.rdf.environment_file import read_environment

    knowledge, kitchen, folder, expected = poured
    bag = write_bag(folder, read_camera(CAMERA), tmp_path / "pour", Storage.SQLITE3,
                    BagLayout(colour="bgr8", depth="16UC1"))
    before, after, skills = tmp_path / "before.ttl", tmp_path / "after.ttl", tmp_path / "skills.json"
    code, out, err = run_cli("observe", bag, "--markers", MAP, "-o", before, after, "--skills", skills)
    assert code == 0, err
    assert "Pouring(source=M, target=B" in out and "[inferred]" in out
    assert json.loads(skills.read_text()) == json.loads(json.dumps(expected.to_json()))
    seen = read_environment(before, knowledge)
    for iri in expected.tracks:
        _, got = location_parts(seen.entity(iri).value(KG.location))
        _, want = location_parts(expected.before.entity(iri).value(KG.location))
        assert all(abs(got[a] - want[a]) <= Decimal("0.001") for a in want), iri


# --- small synthetic bags: encodings, camera_info, /tf_static, bad input ---------------------------

@pytest.fixture(scope="module")
def frames(tmp_path_factory):
    """Three 160 x 120 frames of one tag with a depth ramp, as a frame folder."""
    folder = tmp_path_factory.mktemp("frames")
    rows = []
    for i in range(3):
        rotation, position = facing(0.4, 20 + 5 * i)
        image = draw(SMALL, [TagView(1, 0.03, rotation, position)])
        image[:, :, 0] = np.clip(image[:, :, 0].astype(int) + 30, 0, 255)  # colour, to tell rgb from bgr
        Image.fromarray(image).save(folder / f"f{i}.png")
        np.save(folder / f"d{i}.npy", np.linspace(0.3, 1.2, 160 * 120, dtype=np.float32).reshape(120, 160))
        rows.append((f"{i / 10:.1f}", f"f{i}.png", f"d{i}.npy"))
    with open(folder / "frames.csv", "w", newline="") as out:
        csv.writer(out).writerows([("time", "image", "depth"), *rows])
    return folder


@pytest.mark.parametrize("storage", list(Storage), ids=lambda s: s.value)
@pytest.mark.parametrize("colour,depth", [("rgb8", "16UC1"), ("bgr8", "32FC1"), ("mono8", None),
                                          ("jpeg", "16UC1")])
def test_encodings_read_back(frames, tmp_path, storage, colour, depth):
    bag = write_bag(frames, SMALL, tmp_path / "bag", storage, BagLayout(colour=colour, depth=depth))
    with BagRecording(bag) as recording:
        camera = recording.camera  # intrinsics from camera_info, pose chained through /tf_static
        assert camera.matrix.tolist() == SMALL.matrix.tolist() and camera.distortion == SMALL.distortion
        assert np.allclose(camera.position, SMALL.position, atol=1e-9)
        assert np.allclose(camera.orientation, SMALL.orientation, atol=1e-9)
        got = list(recording.frames())
    assert [round(f.time, 3) for f in got] == [0.0, 0.1, 0.2]
    for i, frame in enumerate(got):
        original = np.asarray(Image.open(frames / f"f{i}.png").convert("RGB"))
        if colour in ("rgb8", "bgr8"):
            assert np.array_equal(frame.image, original)
        elif colour == "mono8":
            assert np.array_equal(frame.image[:, :, 0], frame.image[:, :, 2])
        else:  # JPEG
            assert np.abs(frame.image.astype(int) - original).mean() < 3
        truth = np.load(frames / f"d{i}.npy")
        if depth is None:
            assert frame.depth is None
        else:
            assert np.abs(frame.depth - truth).max() <= (0.00051 if depth == "16UC1" else 0.0)


def test_a_camera_file_gives_the_pose_of_a_bag_without_tf_static(frames, tmp_path):
    bag = write_bag(frames, SMALL, tmp_path / "bag", layout=BagLayout(tf=False))
    with pytest.raises(InputFileError, match="no transform to the camera's frame .* give the camera's pose"):
        BagRecording(bag)
    with BagRecording(bag, pose=(SMALL.position, SMALL.orientation)) as recording:
        assert recording.camera.position == SMALL.position


def test_the_single_storage_file_is_a_bag_too(frames, tmp_path):
    bag = write_bag(frames, SMALL, tmp_path / "bag", Storage.MCAP)
    with BagRecording(next(bag.glob("*.mcap"))) as recording:
        assert len(list(recording.frames())) == 3


def _observe(bag, tmp_path, *extra):
    return run_cli("observe", bag, "--markers", MAP, "-o", tmp_path / "b.ttl", tmp_path / "a.ttl", *extra)


def test_bad_bags_are_one_sentence_and_exit_2(frames, tmp_path):
    junk = tmp_path / "junk.mcap"
    junk.write_bytes(b"not a bag at all")
    code, _, err = _observe(junk, tmp_path)
    assert code == 2 and "junk.mcap: is not a ROS 2 bag that can be read" in err and err.count("\n") == 1

    bag = write_bag(frames, SMALL, tmp_path / "bag")
    code, _, err = _observe(bag, tmp_path, "--topics", "/camera/left/image_raw")
    assert code == 2 and "the bag has no topic /camera/left/image_raw" in err

    bare = write_bag(frames, SMALL, tmp_path / "bare", layout=BagLayout(info_topic="/elsewhere/camera_info"))
    code, _, err = _observe(bare, tmp_path)
    assert code == 2 and "no camera_info for /camera/color/image_raw" in err

    code, _, err = _observe(frames, tmp_path)  # a frame folder has no camera_info to go by
    assert code == 2 and "a folder of frames or a video needs a camera file (--camera)" in err
    code, _, err = _observe(frames, tmp_path, "--camera", CAMERA, "--topics", "/camera/color/image_raw")
    assert code == 2 and "--topics is for ROS 2 bags, and this is not one" in err

    code, _, err = _observe(bare, tmp_path, "--topics", "/camera/color/image_raw", "/elsewhere/camera_info",
                            "--camera", tmp_path / "missing.yaml")
    assert code == 2 and "missing.yaml: no such file" in err and err.count("\n") == 1


def test_a_bag_with_an_unreadable_encoding_or_the_wrong_size(frames, tmp_path, monkeypatch):
    from kgoal.perception import bag_export

    original = bag_export._Messages._image

    def yuv(self, pixels, encoding, ns):
        return original(self, pixels, "yuv422" if encoding == "rgb8" else encoding, ns)
    monkeypatch.setattr(bag_export._Messages, "_image", yuv)
    odd = write_bag(frames, SMALL, tmp_path / "yuv")
    monkeypatch.undo()
    code, _, err = _observe(odd, tmp_path)
    assert code == 2
    assert "the image on /camera/color/image_raw is encoded 'yuv422'; colour images must be" in err

    bigger = look_at(SMALL.position, (0.0, 0.0, 0.8), width=320, height=240)
    wrong = write_bag(frames, bigger, tmp_path / "size")  # camera_info says 320 x 240, images are 160 x 120
    code, _, err = _observe(wrong, tmp_path)
    assert code == 2
    assert "is 160x120 pixels but its camera_info (/camera/color/camera_info) says 320x240" in err


def _cameras(frames, path, names):
    """A bag as a driver with everything switched on records it: colour and its /compressed
    twin, infrared (mono8), raw and aligned depth, for each named camera."""
    from rosbags.rosbag2 import Writer
    from rosbags.typesys import Stores, get_typestore

    from kgoal.perception.bag_export import _Messages

    store = get_typestore(Stores.ROS2_HUMBLE)
    messages = _Messages(store)
    image = np.asarray(Image.open(frames / "f0.png").convert("RGB"))
    depth = np.load(frames / "d0.npy")
    with Writer(path, version=9) as writer:
        writer.write(writer.add_connection("/tf_static", "tf2_msgs/msg/TFMessage", typestore=store), 0,
                     messages.tf((SMALL.position, SMALL.orientation)))
        for name in names:
            def put(topic, kind, data, name=name):
                writer.write(writer.add_connection(f"/{name}/{topic}", kind, typestore=store), 1, data)
            put("color/image_raw", "sensor_msgs/msg/Image", messages.colour(image, 1, BagLayout()))
            put("color/image_raw/compressed", "sensor_msgs/msg/CompressedImage",
                messages.colour(image, 1, BagLayout(colour="jpeg")))
            put("color/camera_info", "sensor_msgs/msg/CameraInfo", messages.info(SMALL, 1))
            raw = "sensor_msgs/msg/Image"
            put("infra1/image_rect_raw", raw, messages.colour(image, 1, BagLayout("mono8")))
            put("depth/image_rect_raw", raw, messages.depth(depth[::2, ::2], 1, "16UC1"))
            put("aligned_depth_to_color/image_raw", raw, messages.depth(depth, 1, "16UC1"))
    return path


def test_a_drivers_extra_topics_are_passed_over(frames, tmp_path):
    with BagRecording(_cameras(frames, tmp_path / "one", ("front",))) as recording:
        assert recording.topics.colour == "/front/color/image_raw"
        assert recording.topics.depth == "/front/aligned_depth_to_color/image_raw"


def test_a_bag_of_two_cameras_needs_topics_and_then_finds_the_rest(frames, tmp_path):
    bag = _cameras(frames, tmp_path / "two", ("front", "side"))
    with pytest.raises(InputFileError, match=r"2 colour image topics \(/front/color/image_raw, "
                                             r"/side/color/image_raw\); choose one camera with --topics"):
        BagRecording(bag)
    with BagRecording(bag, ["/side/color/image_raw", "/side/aligned_depth_to_color/image_raw"]) as recording:
        assert recording.topics.info == "/side/color/camera_info"
        (frame,) = recording.frames()
        assert frame.depth is not None and frame.depth.shape == (120, 160)
