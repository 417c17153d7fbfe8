"""Grasp and release from synthetic hand tracks over tag tracks: which hand held what, when, and
which skills it did (no model needed; kgoal.perception.person's geometry is tested here too)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from helpers import ENV_NS, ROOT
from rdflib import URIRef

from kgoal.model.terms import KG
from kgoal.perception.camera import look_at
from kgoal.perception.demonstrator import Demonstrator, PersonStatus, agent_of, hand_tracks, with_agent
from kgoal.perception.grasps import Grasp, HandSample, attributed, grasps
from kgoal.perception.person import NOT_INSTALLED, HandObservation, PersonFrame, Side, closed, lifted
from kgoal.perception.recognition import Geometry, RecognisedSkill
from kgoal.perception.tracks import Sample, Track
from kgoal.rdf.environment_file import read_environment
from kgoal.rdf.ontology import load_knowledge
from kgoal.world.frames import point_in
from kgoal.world.layout import layout
from kgoal.world.rotations import about_axis

MAP = ROOT / "examples" / "demonstrations" / "camera" / "markers.ttl"
M, B = URIRef(ENV_NS + "M"), URIRef(ENV_NS + "B")
STEP = 0.1  # seconds between frames (10 frames a second)


@pytest.fixture(scope="module")
def setting():
    knowledge = load_knowledge()
    env = read_environment(MAP, knowledge)
    return knowledge, env, Geometry(layout(env, knowledge))


def _times(end: float):
    return [round(i * STEP, 2) for i in range(int(round(end / STEP)) + 1)]


def _carry(geometry, start=1.0, end=2.0, distance=0.3, tip=0.0):
    """The carton rests until `start`, is carried `distance` along x (tipping by `tip` radians)
    until `end`, then rests; a palm holding it 3 cm off its side at mid-height."""
    home = geometry.frame(M)
    height, radius = geometry.height(M), geometry.radius(M)
    grip = (0.0, -(radius + 0.03), height / 2)
    carton, palm = [], []
    for t in _times(3.0):
        share = min(max((t - start) / (end - start), 0.0), 1.0)
        position = (home[0][0] + distance * share, home[0][1], home[0][2] + 0.1 * math.sin(math.pi * share))
        orientation = about_axis((0, 1, 0), tip * math.sin(math.pi * share)) if tip else home[1]
        carton.append(Sample(t, position, orientation))
        palm.append((t, point_in((position, orientation), grip)))
    return Track(M, carton), palm


def _hand(palm, closed_from=1.0, closed_until=2.0, away_after=None):
    """Hand samples along the palm positions: closed in [closed_from, closed_until]; after
    `away_after` the hand withdraws 0.3 m upward."""
    out = []
    for t, position in palm:
        if away_after is not None and t > away_after:
            position = (position[0], position[1], position[2] + 0.3)
        out.append(HandSample(t, position, closed_from <= t <= closed_until))
    return out


def _far(palm):
    return [HandSample(t, (p[0], p[1] - 0.6, p[2]), True) for t, p in palm]


def test_a_hand_that_closes_on_the_carton_and_carries_it_is_one_grasp_with_its_release(setting):
    _, _, geometry = setting
    carton, palm = _carry(geometry)
    found = grasps({Side.RIGHT: _hand(palm), Side.LEFT: _far(palm)}, {M: carton}, geometry)
    assert [(g.hand, g.entity) for g in found] == [(Side.RIGHT, M)]
    assert found[0].start == pytest.approx(1.0) and found[0].end == pytest.approx(2.0)
    assert found[0].carried == pytest.approx(0.3, abs=0.01)


def test_holding_a_carton_while_tipping_it_to_pour_is_still_a_grasp(setting):
    _, _, geometry = setting
    carton, palm = _carry(geometry, distance=0.1, tip=math.radians(110))
    found = grasps({Side.LEFT: _hand(palm)}, {M: carton}, geometry)
    assert [(g.hand, g.entity) for g in found] == [(Side.LEFT, M)]


@pytest.mark.parametrize("case", ["open hand", "entity does not move", "hand passes by", "hand far away"])
def test_what_is_not_a_grasp(setting, case):
    _, _, geometry = setting
    carton, palm = _carry(geometry)
    if case == "open hand":  # the carton moves (pushed by something else) while the hand stays open
        hand = _hand(palm, closed_from=9, closed_until=9)
    elif case == "entity does not move":
        carton = Track(M, [Sample(s.time, carton.samples[0].position, s.orientation) for s in carton.samples])
        hand = _hand(palm)
    elif case == "hand passes by":  # closed, near at first, but moves on without the carton
        resting = carton.samples[0]
        carton = Track(M, [Sample(s.time, resting.position, resting.orientation) for s in carton.samples])
        hand = _hand(palm)
    else:
        hand = _far(palm)
    assert grasps({Side.RIGHT: hand}, {M: carton}, geometry) == []


def test_the_hand_letting_go_ends_the_grasp_even_while_still_closed(setting):
    """Released by moving apart: the palm leaves the carton at 1.5 s (further than the hold allows)."""
    _, _, geometry = setting
    carton, palm = _carry(geometry)
    found = grasps({Side.RIGHT: _hand(palm, away_after=1.5)}, {M: carton}, geometry)
    assert len(found) == 1 and found[0].end == pytest.approx(1.5)


def test_skills_are_attributed_to_the_hand_whose_grasp_overlaps_them(setting):
    knowledge, env, _ = setting
    agent = agent_of(env, knowledge)
    assert agent == URIRef(ENV_NS + "Person")  # the marker map names its demonstrator
    held = [Grasp(Side.LEFT, M, 1.0, 4.0, 0.2), Grasp(Side.RIGHT, B, 6.0, 7.0, 0.3)]
    pour = RecognisedSkill(KG.Pouring, 2.0, 4.0, (("source", M), ("target", B)), "tipped")
    move = RecognisedSkill(KG.PickAndPlace, 6.1, 6.9, (("object", B),), "moved")
    alone = RecognisedSkill(KG.PickAndPlace, 9.0, 9.5, (("object", B),), "moved")
    out = attributed([pour, move, alone], held, agent)
    assert [(s.hand, s.agent) for s in out] == [(Side.LEFT, agent), (Side.RIGHT, agent), (None, None)]
    assert out[0].to_json()["hand"] == "left" and out[0].to_json()["agent"] == str(agent)


def test_a_map_without_a_person_gets_a_demonstrator_in_the_states(setting):
    knowledge, env, _ = setting
    without = type(env)(env.iri, {i: n for i, n in env.entities.items() if KG.Person not in n.types})
    agent = agent_of(without, knowledge)
    assert agent == URIRef(ENV_NS + "Demonstrator")
    assert KG.Person in with_agent(without, agent).entity(agent).types


def test_without_the_extra_the_note_says_the_person_was_not_tracked():
    note = Demonstrator(PersonStatus.NOT_INSTALLED).note
    assert note == NOT_INSTALLED and "install kgoal[person]" in note
    assert not Demonstrator(PersonStatus.NOT_INSTALLED).seen


def _hand_points(curl: float) -> np.ndarray:
    """A flat synthetic hand in metres, mediapipe's 21 points (the wrist, then each finger's base
    to its tip): `curl` 0 is open, 1 a fist whose fingertips fold back past their bases."""
    points = [(0.0, 0.0, 0.0)]
    for finger in range(5):
        angle = math.radians(-30 + 15 * finger)
        direction = np.array((math.sin(angle), -math.cos(angle), 0.0))
        for joint in range(4):
            points.append(tuple(direction * (0.09 + 0.03 * joint * (1 - curl) - 0.025 * joint * curl)))
    return np.array(points)


def test_a_hand_is_closed_when_its_fingertips_come_near_the_wrist():
    assert not closed(_hand_points(0.0)) and closed(_hand_points(1.0))


def test_points_are_lifted_to_3d_from_depth_or_from_their_size():
    camera = look_at((0, -1, 1), (0, 0, 1))
    metric = _hand_points(0.0)
    truth = metric + (0.05, 0.02, 0.8)  # the hand 0.8 m in front of the camera
    pixels = np.column_stack((camera.fx * truth[:, 0] / truth[:, 2] + camera.cx,
                              camera.fy * truth[:, 1] / truth[:, 2] + camera.cy))
    depth = np.full((camera.height, camera.width), 0.8)
    for given in (depth, None):
        points = np.array(lifted(pixels, metric, (0, 5, 9), camera, given))
        assert np.abs(points - truth).max() < 0.02


def test_hand_tracks_are_in_the_world_one_per_side():
    camera = look_at((0, -1, 1), (0, 0, 1))
    hand = HandObservation(Side.RIGHT, tuple((0.0, 0.0, 1.0) for _ in range(21)), True, 0.9)
    worse = HandObservation(Side.RIGHT, tuple((0.5, 0.0, 1.0) for _ in range(21)), True, 0.4)
    tracks = hand_tracks([PersonFrame(0.0, (worse, hand), None)], camera)
    assert list(tracks) == [Side.RIGHT] and len(tracks[Side.RIGHT]) == 1
    assert np.allclose(tracks[Side.RIGHT][0].palm, (0, 0, 1), atol=1e-9)  # 1 m along the view
