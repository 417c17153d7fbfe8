"""Grasp and release: which hand held which tagged entity, and when; which skills it did so.

A grasp is a stretch in which a hand that is not open stays within GRASP_REACH of a tagged
entity's solid while the entity moves more than MOVED and the hand keeps its place on the entity
(within HOLD_DRIFT, in the entity's own frame, so tipping a carton while holding it still counts).
It ends (the release) when the hand opens or leaves. A recognised skill is the work of the hand
whose grasp of one of the skill's entities overlaps it longest.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

from rdflib import URIRef

from kgoal.perception.person import Side
from kgoal.perception.recognition import MOVED, Geometry, RecognisedSkill
from kgoal.perception.tracks import MAX_GAP, Track
from kgoal.world.frames import relative
from kgoal.world.rotations import IDENTITY, Vector

GRASP_REACH = 0.05  # metres from an entity's surface a holding palm may be
HOLD_DRIFT = 0.05  # metres a holding palm may shift on the entity while carrying it


@dataclass(frozen=True)
class HandSample:
    """A hand's palm in the world at one time, and whether the hand was seen closed."""

    time: float
    palm: Vector
    closed: bool


@dataclass(frozen=True)
class Grasp:
    hand: Side
    entity: URIRef
    start: float  # the hand closed on the entity
    end: float  # the release
    carried: float  # metres the entity moved while held

    def to_json(self) -> dict:
        return {"hand": self.hand.value, "entity": str(self.entity), "start": round(self.start, 2),
                "end": round(self.end, 2), "carried": round(self.carried, 3)}


def grasps(hands: dict[Side, list[HandSample]], tracks: dict[URIRef, Track],
           geometry: Geometry) -> list[Grasp]:
    """Every grasp of a tracked entity by either hand, in time order."""
    found = []
    for side, samples in hands.items():
        for entity, track in tracks.items():
            if geometry.has(entity):
                found += [g for g in _holds(side, samples, entity, track, geometry)]
    return sorted(found, key=lambda g: (g.start, g.hand.value, str(g.entity)))


def attributed(skills: list[RecognisedSkill], held: list[Grasp], agent: URIRef) -> list[RecognisedSkill]:
    """The skills with the hand (and the person) whose grasp of one of their entities overlaps
    them longest; a skill no grasp overlaps keeps no hand."""
    out = []
    for skill in skills:
        entities = {v for _, v in skill.parameters if isinstance(v, URIRef)}
        best, best_overlap = None, -1.0
        for grasp in held:
            overlap = min(grasp.end, skill.end) - max(grasp.start, skill.start)
            if grasp.entity in entities and overlap >= -MAX_GAP and overlap > best_overlap:
                best, best_overlap = grasp, overlap
        out.append(replace(skill, hand=best.hand, agent=agent) if best is not None else skill)
    return out


def _holds(side: Side, samples: list[HandSample], entity: URIRef, track: Track,
           geometry: Geometry) -> list[Grasp]:
    """The runs of samples in which the hand holds `entity`, kept when the entity is carried."""
    runs, run = [], []  # run: [(sample, grip offset in the entity's frame, entity position)]
    for sample in samples:
        pose = track.at(sample.time)
        if pose is None:
            continue  # the entity unseen here (the hand may cover its tag): neither near nor far
        grip = relative(pose, (sample.palm, IDENTITY))[0]
        near = sample.closed and _gap(grip, geometry.radius(entity), geometry.height(entity)) <= GRASP_REACH
        if near and run and sample.time - run[-1][0].time <= MAX_GAP \
                and math.dist(grip, run[0][1]) <= HOLD_DRIFT:
            run.append((sample, grip, pose[0]))
            continue
        if run:
            runs.append(run)
        run = [(sample, grip, pose[0])] if near else []
    if run:
        runs.append(run)
    out = []
    for held in runs:
        carried = max(math.dist(held[0][2], position) for _, _, position in held)
        if carried > MOVED:
            out.append(Grasp(side, entity, held[0][0].time, held[-1][0].time, carried))
    return out


def _gap(point: Vector, radius: float, height: float) -> float:
    """Metres from a point (in an entity's frame: origin at its bottom's centre) to its solid,
    taken as an upright cylinder of the entity's radius and height."""
    across = max(math.hypot(point[0], point[1]) - radius, 0.0)
    along = max(-point[2], point[2] - height, 0.0)
    return math.hypot(across, along)
