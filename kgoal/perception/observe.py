"""`kgoal observe`: a recorded demonstration -> tracks -> skills -> the states before and after.

The marker map is the kitchen as it was before the demonstration (concepts, volumes, contents,
open or closed) with each entity's AprilTag. Where things stood before and after comes from the
camera (each entity's first and last rest, relative to the furniture under it); contents and
open or closed after come from the recognised skills' effects, as the ontology declares them.
With the person extra the demonstrator's hands and skeleton are tracked too: grasp and release
say which hand did each skill, and the states hold the demonstrator as a kg:Person
(kgoal.perception.demonstrator).
"""

from __future__ import annotations

from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path

from rdflib import URIRef

from kgoal.model.environment import Environment
from kgoal.model.errors import InputFileError, KGoalError
from kgoal.model.knowledge import Knowledge, short
from kgoal.model.terms import KG
from kgoal.perception.camera import Camera
from kgoal.perception.demonstrator import (
    Demonstrator,
    PersonStatus,
    agent_of,
    hand_tracks,
    person_tracker,
    with_agent,
)
from kgoal.perception.detectors import DEFAULT, detector
from kgoal.perception.grasps import attributed, grasps
from kgoal.perception.markers import entity_pose, marker_map
from kgoal.perception.person import PersonFrame
from kgoal.perception.recognition import Geometry, RecognisedSkill, recognise, rest_location
from kgoal.perception.recording import Frame, frames
from kgoal.perception.tracks import Rest, Sample, Track
from kgoal.planning.skills import load_skills
from kgoal.planning.steps import InfeasibleStep, Step, apply_step
from kgoal.world.layout import layout


@dataclass(frozen=True)
class Observation:
    before: Environment
    after: Environment
    skills: tuple[RecognisedSkill, ...]
    tracks: dict[URIRef, Track]
    frames: int
    seen: dict[int, int]  # marker id -> frames it was detected in
    unseen: tuple[URIRef, ...]  # tagged entities the camera never saw (kept where the map has them)
    person: Demonstrator = Demonstrator(PersonStatus.OFF)

    def to_json(self) -> dict:
        return {"frames": self.frames, "skills": [s.to_json() for s in self.skills],
                "detection_rate": {str(k): round(v / self.frames, 3) for k, v in sorted(self.seen.items())},
                "unseen": [str(u) for u in self.unseen], "person": self.person.to_json()}


def observe(recording: str | Path, camera: Camera | None, env: Environment, knowledge: Knowledge,
            map_file: str | Path, fps: float = 10.0, detector_name: str = DEFAULT,
            topics: list[str] | None = None, person: bool = True, hands: bool = True) -> Observation:
    """Observe a folder of frames, a video or a ROS 2 bag. `camera` is required for the first
    two; for a bag the intrinsics come from its camera_info, and `camera`, when given, supplies
    the pose (else /tf_static does). `topics` picks one camera's topics in a bag. `person` tracks
    the demonstrator when the extra is installed; `hands` False tracks the skeleton alone."""
    markers = marker_map(env, map_file)
    raw: dict[URIRef, Track] = {}
    seen = {m: 0 for m in markers}
    count = 0
    people: list[PersonFrame] = []
    with _opened(recording, camera, fps, topics) as (camera, stream):
        finder = detector(detector_name, camera, markers)
        tracker = person_tracker(camera, hands) if person else None
        status = PersonStatus.OFF if not person else \
            PersonStatus.TRACKED if tracker is not None else PersonStatus.NOT_INSTALLED
        try:
            for frame in stream:
                count += 1
                _check_size(frame, camera)
                if tracker is not None:
                    people.append(tracker.track(frame.image, frame.depth, frame.time))
                for detection in finder.detect(frame.image, frame.depth):
                    marker = markers.get(detection.id)
                    if marker is None:
                        raise InputFileError(f"marker id {detection.id} is seen but the marker map "
                                             f"({map_file}) has no entity with that kg:markerId",
                                             file=frame.source)
                    seen[detection.id] += 1
                    if not detection.posed:
                        continue
                    position, orientation = entity_pose(detection, marker)
                    raw.setdefault(marker.entity, Track(marker.entity)).samples.append(
                        Sample(frame.time, position, orientation))
        finally:
            if tracker is not None:
                tracker.close()
        held = hand_tracks(people, camera)
    if not raw:
        raise InputFileError("no marker of the map is ever seen in the recording", file=recording)
    tracks = {iri: track.smoothed() for iri, track in raw.items()}
    skills = load_skills(knowledge)
    geometry = Geometry(layout(env, knowledge))
    recognised = recognise(tracks, geometry, env, knowledge, skills)
    demonstrator = Demonstrator(status)
    if status is PersonStatus.TRACKED:
        agent = agent_of(env, knowledge)
        found = grasps(held, tracks, geometry)
        recognised = attributed(recognised, found, agent)
        demonstrator = Demonstrator(status, agent, sum(f.body is not None for f in people),
                                    sum(bool(f.hands) for f in people), tuple(found))
    before, after = env, env
    for iri, track in tracks.items():
        rests = track.rests() or [_as_rest(track.samples[0]), _as_rest(track.samples[-1])]
        first = rest_location(rests[0], geometry, knowledge, env)
        last = rest_location(rests[-1], geometry, knowledge, env)
        if first is not None:
            before = before.with_value(iri, KG.location, first)
        if last is not None:
            after = after.with_value(iri, KG.location, last)
    after = _with_effects(after, recognised, skills)
    if demonstrator.seen:
        before, after = with_agent(before, demonstrator.agent), with_agent(after, demonstrator.agent)
    unseen = tuple(m.entity for m in markers.values() if m.entity not in tracks)
    return Observation(before, after, tuple(recognised), tracks, count, seen, unseen, demonstrator)


def _check_size(frame: Frame, camera: Camera) -> None:
    if frame.image.shape[:2] != (camera.height, camera.width):
        raise InputFileError(f"frame is {frame.image.shape[1]}x{frame.image.shape[0]} pixels but the "
                             f"camera file says {camera.width}x{camera.height}", file=frame.source)


@contextmanager
def _opened(recording: str | Path, camera: Camera | None, fps: float,
            topics: list[str] | None) -> Iterator[tuple[Camera, Iterator[Frame]]]:
    """The recording's camera and frames, whatever kind of recording it is."""
    from kgoal.perception.bags import BagRecording, is_bag

    path = Path(recording)
    if is_bag(path):
        pose = (camera.position, camera.orientation) if camera is not None else None
        with BagRecording(path, topics, pose) as bag:
            yield bag.camera, bag.frames()
        return
    if topics:
        raise InputFileError("--topics is for ROS 2 bags, and this is not one", file=path)
    if camera is None:
        raise InputFileError("a folder of frames or a video needs a camera file (--camera)", file=path)
    yield camera, frames(path, fps)


def _as_rest(sample: Sample) -> Rest:
    return Rest(sample.time, sample.time, sample.position, sample.orientation)


def _with_effects(env: Environment, recognised, skills) -> Environment:
    """The contents and open or closed after the recognised skills, by their declared effects
    (locations come from the camera, so moves are not applied twice)."""
    for skill in recognised:
        definition = skills[skill.skill]
        if any(e.prop == KG.location for e in definition.effects):
            continue
        try:
            env = apply_step(env, Step(definition, skill.parameters))
        except InfeasibleStep as exc:
            raise KGoalError(f"the recognised {short(skill.skill)} at {skill.start:.1f} s is impossible "
                             f"for the marker map's state: {exc}") from None
    return env
