"""Demonstrations rendered in PyBullet with AprilTags, observed back: poses, skills, states."""

from __future__ import annotations

import importlib.util
import json
import math
import statistics
from decimal import Decimal

import numpy as np
import pybullet as p
import pytest
from helpers import ENV_NS, ROOT, run_cli
from PIL import Image
from rdflib import URIRef

from kgoal.model.terms import KG
from kgoal.perception.camera import look_at, read_camera
from kgoal.perception.demonstrator import PersonStatus
from kgoal.perception.markers import marker_map, tag_image
from kgoal.perception.observe import observe
from kgoal.perception.person import HandObservation, PersonFrame, Side
from kgoal.perception.recognition import Geometry
from kgoal.rdf.environment_file import read_environment
from kgoal.rdf.ontology import load_knowledge
from kgoal.simulation.render import move_script, pose_errors, render, render_pour_demonstration
from kgoal.simulation.scene import build_scene
from kgoal.variations.algebra import location_parts
from kgoal.world.frames import point_in, relative
from kgoal.world.layout import layout

DEMO = ROOT / "examples" / "demonstrations" / "camera"
MAP, CAMERA = DEMO / "markers.ttl", DEMO / "camera.yaml"
B, M, C1 = (URIRef(ENV_NS + n) for n in ("B", "M", "C1"))


@pytest.fixture(scope="module")
def setting():
    knowledge = load_knowledge()
    kitchen = read_environment(MAP, knowledge)
    return knowledge, kitchen, marker_map(kitchen, MAP)


@pytest.fixture(scope="module")
def poured(setting, tmp_path_factory):
    """Someone pours 0.20 L from the carton into the bowl, seen by the 640 x 480 RGB-D camera."""
    return render_pour_demonstration(setting[0], tmp_path_factory.mktemp("pour")).recording


@pytest.fixture(scope="module")
def moved(setting, tmp_path_factory):
    """Someone carries cup C1 from the front table onto the back table; a camera near the cup."""
    knowledge, kitchen, markers = setting
    camera = look_at((0.3, -0.45, 1.05), (0.3, 0.25, 0.85))
    folder = tmp_path_factory.mktemp("move")
    camera.write(folder / "camera.yaml")
    with build_scene(kitchen, knowledge, robots=False) as scene:
        back = scene.world_frame(URIRef(ENV_NS + "BackTable"))
        destination = p.multiplyTransforms(*back, (0.3, -0.17, 0), (0, 0, 0, 1))[0]
        script = move_script(scene, C1, destination)
    return render(kitchen, knowledge, markers, script, camera, folder / "recording"), folder / "camera.yaml"


def test_tags_are_found_and_posed_within_5_mm_at_1_m(setting, poured):
    knowledge, kitchen, _ = setting
    observation = observe(poured, read_camera(CAMERA), kitchen, knowledge, MAP)
    rates = {i: n / observation.frames for i, n in observation.seen.items()}
    assert rates[1] == rates[2] == rates[3] == 1.0  # bowl, carton and cup C1 in every frame
    assert rates[4] == 1.0  # C2 too, 1.6 m away on the back table (15 px): found by a second, enlarged look
    assert observation.unseen == ()
    positions, angles = pose_errors(observation.tracks, poured)
    assert statistics.median(positions) < 5.0
    assert statistics.median(angles) < 2.0


def test_the_pour_is_recognised_with_its_amount_and_the_opening_it_needed(setting, poured):
    knowledge, kitchen, _ = setting
    observation = observe(poured, read_camera(CAMERA), kitchen, knowledge, MAP)
    skills = [(s.skill, dict(s.parameters), s.inferred) for s in observation.skills]
    assert skills == [
        (KG.OpeningContainer, {"container": M}, True),
        (KG.Pouring, {"source": M, "target": B, "amount": Decimal("0.20")}, False),
    ]  # the carton went back to its place: no pick-and-place
    after = observation.after
    assert after.entity(B).value(KG.contentLevel) == Decimal("0.30")
    assert after.entity(M).value(KG.contentLevel) == Decimal("0.40")
    assert after.entity(M).value(KG.isOpen) is True
    for iri in (B, M):  # where things stood, relative to the table, to the millimetre or so
        _, before = location_parts(kitchen.entity(iri).value(KG.location))
        _, seen = location_parts(observation.before.entity(iri).value(KG.location))
        assert all(abs(seen[a] - before[a]) <= Decimal("0.005") for a in (KG.x, KG.y)), iri


def test_a_cup_carried_to_the_back_table_is_a_pick_and_place(setting, moved):
    knowledge, kitchen, _ = setting
    recording, camera = moved
    observation = observe(recording, read_camera(camera), kitchen, knowledge, MAP)
    (skill,) = observation.skills
    assert skill.skill == KG.PickAndPlace
    parameters = dict(skill.parameters)
    assert parameters["object"] == C1
    reference, position = location_parts(parameters["destination"])
    assert reference == URIRef(ENV_NS + "BackTable")
    assert abs(position[KG.x] - Decimal("0.30")) <= Decimal("0.01")
    assert abs(position[KG.y] + Decimal("0.17")) <= Decimal("0.01")
    assert location_parts(observation.after.entity(C1).value(KG.location))[0] == reference


def test_kgoal_observe_writes_states_that_kgoal_learn_takes(poured, tmp_path):
    before, after, skills = tmp_path / "before.ttl", tmp_path / "after.ttl", tmp_path / "skills.json"
    code, out, err = run_cli("observe", poured, "--camera", CAMERA, "--markers", MAP,
                             "-o", before, after, "--skills", skills)
    assert code == 0, err
    assert "Pouring(source=M, target=B, amount=0.20)" in out and "[inferred]" in out
    assert json.loads(skills.read_text())["skills"][1]["parameters"]["amount"] == "0.20"
    goal = tmp_path / "goal.ttl"
    code, out, err = run_cli("learn", before, after, "--answers", DEMO / "answers.yaml", "-o", goal)
    assert code == 0, err
    assert "asked 5 questions" in out


def test_without_the_person_extra_observe_says_once_the_person_was_not_tracked(poured, tmp_path):
    if importlib.util.find_spec("mediapipe") is not None:
        pytest.skip("the person extra is installed here")
    before, after, skills = tmp_path / "before.ttl", tmp_path / "after.ttl", tmp_path / "skills.json"
    code, out, err = run_cli("observe", poured, "--camera", CAMERA, "--markers", MAP,
                             "-o", before, after, "--skills", skills)
    assert code == 0, err
    assert out.count("the person was not tracked (install kgoal[person])") == 1
    found = json.loads(skills.read_text())
    assert found["person"]["status"] == "not installed" and found["person"]["grasps"] == []
    assert [s["hand"] for s in found["skills"]] == [None, None]
    assert "Pouring(source=M, target=B, amount=0.20)" in out


class _RenderedHand:
    """A person tracker replayed from the render's truth: a right hand holds the carton at its
    side (closed) whenever the carton is off its rest, and waits 25 cm away (open) otherwise."""

    def __init__(self, recording, camera, geometry):
        frames = json.loads((recording / "truth.json").read_text())["frames"]
        self.poses = {f["time"]: f["poses"][str(M)] for f in frames}
        self.home = frames[0]["poses"][str(M)][0]
        self.camera, self.grip = camera, (0.0, -(geometry.radius(M) + 0.02), geometry.height(M) / 2)

    def track(self, image, depth, time):
        position, orientation = self.poses[round(time, 3)]
        held = math.dist(position, self.home) > 0.01
        palm = point_in((position, orientation), self.grip if held else (0.0, -0.25, 0.1))
        in_camera = relative((self.camera.position, self.camera.orientation), (palm, (0, 0, 0, 1)))[0]
        return PersonFrame(time, (HandObservation(Side.RIGHT, (in_camera,) * 21, held, 0.9),), None)

    def close(self):
        pass


def test_a_rendered_hand_track_says_which_hand_poured_and_the_person_is_in_the_states(
        setting, poured, monkeypatch, tmp_path):
    knowledge, kitchen, _ = setting
    camera = read_camera(CAMERA)
    geometry = Geometry(layout(kitchen, knowledge))
    monkeypatch.setattr("kgoal.perception.observe.person_tracker",
                        lambda camera, hands=True: _RenderedHand(poured, camera, geometry))
    observation = observe(poured, camera, kitchen, knowledge, MAP)
    person = URIRef(ENV_NS + "Person")
    assert observation.person.status is PersonStatus.TRACKED and observation.person.agent == person
    assert [(g.hand, g.entity) for g in observation.person.grasps] == [(Side.RIGHT, M)]
    assert [(s.skill, s.hand, s.agent) for s in observation.skills] == \
        [(KG.OpeningContainer, Side.RIGHT, person), (KG.Pouring, Side.RIGHT, person)]
    assert KG.Person in observation.after.entity(person).types
    assert observation.to_json()["person"]["grasps"][0]["hand"] == "right"
    code, out, err = run_cli("observe", poured, "--camera", CAMERA, "--markers", MAP,
                             "-o", tmp_path / "before.ttl", tmp_path / "after.ttl")
    assert code == 0, err
    assert "the person was tracked: skeleton in 0 frames, hands in 99, 1 grasp" in out
    assert "kg:Pouring(source=M, target=B, amount=0.20)  by the right hand of Person" in out


def test_kgoal_demo_runs_the_whole_loop(tmp_path):
    code, out, err = run_cli("demo", "-o", tmp_path, "--no-video")
    assert code == 0, err
    assert "recognised: kg:OpeningContainer(container=M) inferred; kg:Pouring(source=M, target=B, " \
           "amount=0.20)" in out
    assert "contentLevel ∈ [0.28, 0.32]" in out
    assert "SATISFIED: the demonstrated goal, run on another kitchen" in out
    for name in ("before.ttl", "after.ttl", "skills.json", "goal.ttl", "final.ttl", "trace.json"):
        assert (tmp_path / name).is_file(), name


# --- bad input: one sentence, exit 2 -----------------------------------------------------------

def _blank_frames(folder, count=2, picture=None):
    folder.mkdir()
    for i in range(count):
        image = picture if picture is not None else np.full((480, 640, 3), 255, np.uint8)
        Image.fromarray(image).save(folder / f"frame_{i:03d}.png")
    return folder


def test_a_recording_in_which_no_marker_is_seen(tmp_path):
    frames = _blank_frames(tmp_path / "white")
    code, _, err = run_cli("observe", frames, "--camera", CAMERA, "--markers", MAP,
                           "-o", tmp_path / "b.ttl", tmp_path / "a.ttl")
    assert code == 2 and "no marker of the map is ever seen in the recording" in err
    assert not (tmp_path / "b.ttl").exists()


def test_a_marker_absent_from_the_map(tmp_path):
    canvas = np.full((480, 640, 3), 255, np.uint8)
    canvas[140:340, 220:420] = np.stack([tag_image(9, 200)] * 3, axis=-1)
    frames = _blank_frames(tmp_path / "stranger", picture=canvas)
    code, _, err = run_cli("observe", frames, "--camera", CAMERA, "--markers", MAP,
                           "-o", tmp_path / "b.ttl", tmp_path / "a.ttl")
    assert code == 2 and "marker id 9 is seen but the marker map" in err and "frame_000.png" in err


def test_an_unreadable_frame(tmp_path):
    folder = tmp_path / "broken"
    folder.mkdir()
    (folder / "frame_000.png").write_bytes(b"not a picture")
    code, _, err = run_cli("observe", folder, "--camera", CAMERA, "--markers", MAP,
                           "-o", tmp_path / "b.ttl", tmp_path / "a.ttl")
    assert code == 2 and "frame_000.png: frame cannot be read as an image" in err


def test_a_camera_file_with_missing_fields(tmp_path):
    camera = tmp_path / "camera.yaml"
    camera.write_text("width: 640\nheight: 480\nfx: 500\n")
    code, _, err = run_cli("observe", tmp_path, "--camera", camera, "--markers", MAP,
                           "-o", tmp_path / "b.ttl", tmp_path / "a.ttl")
    assert code == 2
    assert "camera.yaml: the camera file lacks fy, cx, cy, distortion, position, orientation" in err


def test_a_marker_map_with_a_tag_of_no_size(tmp_path):
    broken = tmp_path / "markers.ttl"
    broken.write_text(MAP.read_text().replace("kg:markerSize 0.036 ;", ""))
    code, _, err = run_cli("observe", tmp_path, "--camera", CAMERA, "--markers", broken,
                           "-o", tmp_path / "b.ttl", tmp_path / "a.ttl")
    assert code == 2 and "B has kg:markerId 1 but no positive kg:markerSize" in err


def test_a_video_file_is_observed_too(setting, poured, tmp_path):
    """The same demonstration as an MP4 (no depth): the pour is still recognised."""
    import imageio.v2 as imageio

    knowledge, kitchen, _ = setting
    video = tmp_path / "pour.mp4"
    with imageio.get_writer(video, fps=10, codec="libx264", quality=9, macro_block_size=8,
                            ffmpeg_log_level="error") as writer:
        for frame in sorted(poured.glob("frame_*.png")):
            writer.append_data(np.asarray(Image.open(frame)))
    observation = observe(video, read_camera(CAMERA), kitchen, knowledge, MAP)
    pours = [dict(s.parameters) for s in observation.skills if s.skill == KG.Pouring]
    assert len(pours) == 1 and pours[0]["source"] == M and pours[0]["target"] == B
    assert abs(pours[0]["amount"] - Decimal("0.20")) <= Decimal("0.02")


def test_a_demo_that_fails_half_way_leaves_its_folder_as_it_was(tmp_path, monkeypatch):
    from kgoal.cli import demo as demo_command
    from kgoal.model.errors import KGoalError
    from kgoal.rdf.ontology import load_knowledge

    def watch_then_fail(setting):
        (setting.folder / "before.ttl").write_text("half of a demo")
        raise KGoalError("the camera fell off")

    out = tmp_path / "out"
    out.mkdir()
    (out / "notes.txt").write_text("mine")
    monkeypatch.setattr(demo_command, "_watch", watch_then_fail)
    with pytest.raises(KGoalError, match="camera fell off"):
        demo_command.demo(out, load_knowledge(), say=lambda _: None)
    assert sorted(p.name for p in out.iterdir()) == ["notes.txt"]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out"]  # no staging folder left behind
