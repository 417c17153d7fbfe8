"""Skills recognised from tracks, by the recognition checks the ontology gives each skill.

* Pouring (`kg:recognitionTilt`, 90 degrees): a container tipped past the tilt with its mouth over
  another container's opening; the amount is the time spent so divided by the skill's
  `kg:durationPerLitre` (the paper's convention: 10 s per litre).
* PickAndPlace: an entity that comes to rest more than 3 cm from where it rested before (a
  pour's source that goes back to its place is not one); the destination is the new rest,
  relative to the furniture it stands on.
* OpeningContainer: a cap is not tagged here, so opening is not seen; it is inferred when a
  container the marker map says is closed is poured from (Pouring needs an open source).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from decimal import ROUND_HALF_EVEN, Decimal

from rdflib import URIRef

from kgoal.model.environment import Environment, Node, location
from kgoal.model.errors import KGoalError
from kgoal.model.knowledge import Knowledge, short
from kgoal.model.terms import KG
from kgoal.perception.person import Side
from kgoal.perception.tracks import MAX_GAP, Rest, Track
from kgoal.planning.skills import SkillDefinition
from kgoal.planning.steps import json_value
from kgoal.variations.algebra import location_parts
from kgoal.world.frames import Pose, decimals, point_in, relative
from kgoal.world.layout import Layout
from kgoal.world.rotations import IDENTITY, about_vertical, canonical, up_axis, yaw

MOVED = 0.03  # metres: a rest further than this from the previous one is a new place
ON_TOP = 0.03  # metres: how far above a table top a resting object's bottom may be measured
OVER_OPENING = 0.02  # metres beyond a target's rim a pouring mouth may be and still count
UPRIGHT = math.radians(5)  # an entity leaning less than this stands upright
LOCATION_PLACES = 3  # a recognised location is given in millimetres
AMOUNT_STEP = Decimal("0.01")  # litres a recognised pour's amount is rounded to


@dataclass(frozen=True)
class RecognisedSkill:
    skill: URIRef
    start: float
    end: float
    parameters: tuple[tuple[str, object], ...]
    evidence: str
    inferred: bool = False
    hand: Side | None = None  # which of the demonstrator's hands did it, when the person was tracked
    agent: URIRef | None = None  # the kg:Person who did it

    def call(self) -> str:
        """As a call: `kg:Pouring(source=M, target=B, amount=0.20)`."""
        def shown(value) -> str:
            if isinstance(value, Node):  # a destination
                reference, position = location_parts(value)
                return f"{short(reference)} at ({', '.join(str(c) for c in position.values())})"
            return short(value) if isinstance(value, URIRef) else str(value)
        return f"{short(self.skill)}({', '.join(f'{k}={shown(v)}' for k, v in self.parameters)})"

    def to_json(self) -> dict:
        return {"skill": str(self.skill), "start": round(self.start, 2), "end": round(self.end, 2),
                "parameters": {k: json_value(v) for k, v in self.parameters}, "evidence": self.evidence,
                "inferred": self.inferred, "hand": self.hand.value if self.hand is not None else None,
                "agent": str(self.agent) if self.agent is not None else None}


@dataclass(frozen=True)
class Geometry:
    """What recognition needs of the world: the entities' sizes, where the furniture is
    (from the marker map's layout, before anything moved)."""

    layout: Layout

    def has(self, iri: URIRef) -> bool:
        return iri in self.layout.solids

    def height(self, iri: URIRef) -> float:
        return self.layout.solids[iri].size[2]

    def radius(self, iri: URIRef) -> float:
        return self.layout.solids[iri].size[0] / 2

    def frame(self, iri: URIRef) -> Pose:
        return self.layout.frames[iri]


def mouth(pose: Pose, height: float):
    return point_in(pose, (0, 0, height))


def recognise(tracks: dict[URIRef, Track], geometry: Geometry, env: Environment, knowledge: Knowledge,
              skills: dict[URIRef, SkillDefinition]) -> list[RecognisedSkill]:
    found = []
    pouring = skills.get(KG.Pouring)
    containers = [i for i, n in env.entities.items() if geometry.has(i)
                  and KG.Container in knowledge.ancestors_of_all(n.types)]
    if pouring is not None and pouring.recognition_tilt is not None:
        for source in containers:
            if source in tracks:
                found += _pours(tracks, source, containers, geometry, env, pouring)
    sources = {dict(s.parameters)["source"] for s in found}
    for iri, track in tracks.items():
        found += _moves(track, geometry, env, knowledge, returns_home=iri in sources)
    for pour in [s for s in found if s.skill == KG.Pouring]:
        source = dict(pour.parameters)["source"]
        if env.entities[source].value(KG.isOpen) is False:
            found.append(RecognisedSkill(KG.OpeningContainer, pour.start, pour.start,
                                         (("container", source),),
                                         f"{short(source)} was closed and then poured from, so it was "
                                         "opened first (Pouring needs an open source)", inferred=True))
    return sorted(found, key=lambda s: (s.start, str(s.skill)))


def _pours(tracks, source: URIRef, containers, geometry: Geometry, env: Environment,
           pouring: SkillDefinition) -> list[RecognisedSkill]:
    """Stretches of the source's track tipped past the tilt over some target, each a pour."""
    track = tracks[source]
    threshold = float(pouring.recognition_tilt)
    pours, current = [], None  # current: [target, start, end, seconds]
    samples = track.samples
    for previous, sample in zip(samples, samples[1:], strict=False):
        dt = sample.time - previous.time
        target = None
        if dt <= MAX_GAP and track.tilt(sample) >= threshold:
            target = _under(mouth((sample.position, sample.orientation), geometry.height(source)),
                            source, containers, tracks, geometry, env, sample.time)
        if target is not None and current is not None and current[0] == target:
            current[2], current[3] = sample.time, current[3] + dt
        elif target is not None:
            if current is not None:
                pours.append(current)
            current = [target, previous.time, sample.time, dt]
        elif current is not None:
            pours.append(current)
            current = None
    if current is not None:
        pours.append(current)
    if not pouring.duration_per_litre:
        raise KGoalError(f"{short(pouring.iri)} declares no kg:durationPerLitre, so a pour's amount "
                         "cannot be read from its duration")
    per_litre = float(pouring.duration_per_litre)
    out = []
    for target, start, end, seconds in pours:
        amount = Decimal(repr(seconds / per_litre)).quantize(AMOUNT_STEP, ROUND_HALF_EVEN)
        if amount <= 0:
            continue
        out.append(RecognisedSkill(
            KG.Pouring, start, end, (("source", source), ("target", target), ("amount", amount)),
            f"{short(source)} tipped past {threshold:g} degrees over {short(target)} for {seconds:.1f} s "
            f"({per_litre:g} s per litre)"))
    return out


def _under(point, source: URIRef, containers, tracks, geometry: Geometry, env: Environment, time: float):
    """The open container whose opening lies under `point` at `time`, if any."""
    best, best_distance = None, None
    for other in containers:
        if other == source or env.entities[other].value(KG.isOpen) is False:
            continue
        track = tracks.get(other)
        pose = (track.at(time) if track is not None else None) or geometry.frame(other)
        opening = mouth(pose, geometry.height(other))
        across = math.dist(point[:2], opening[:2])
        if across < geometry.radius(other) + OVER_OPENING and point[2] > opening[2] \
                and (best_distance is None or across < best_distance):
            best, best_distance = other, across
    return best


def _moves(track: Track, geometry: Geometry, env: Environment, knowledge: Knowledge,
           returns_home: bool) -> list[RecognisedSkill]:
    # only rests on furniture are places: a pour held still in the air is not one
    rests = [r for r in track.rests() if support_of(r.position, geometry, knowledge, env) is not None]
    if returns_home and len(rests) >= 2 and math.dist(rests[0].position, rests[-1].position) <= MOVED:
        return []  # a pour's source lifted and put back
    out = []
    for before, after in zip(rests, rests[1:], strict=False):
        if math.dist(before.position, after.position) <= MOVED:
            continue
        destination = rest_location(after, geometry, knowledge, env)
        if destination is None:
            continue
        parameters = (("object", track.entity), ("destination", destination))
        out.append(RecognisedSkill(
            KG.PickAndPlace, before.end, after.start, parameters,
            f"{short(track.entity)} rested at one place until {before.end:.1f} s and at another, "
            f"{math.dist(before.position, after.position):.2f} m away, from {after.start:.1f} s"))
    return out


def support_of(position, geometry: Geometry, knowledge: Knowledge, env: Environment) -> URIRef | None:
    """The furniture whose top lies just under a resting position (its bottom)."""
    best, gap = None, None
    for iri, body in geometry.layout.solids.items():
        if KG.Furniture not in knowledge.ancestors_of_all(env.entities[iri].types):
            continue
        local = relative(geometry.frame(iri), (position, IDENTITY))[0]
        if abs(local[0]) > body.size[0] / 2 or abs(local[1]) > body.size[1] / 2:
            continue
        if -ON_TOP <= local[2] <= ON_TOP and (gap is None or abs(local[2]) < gap):
            best, gap = iri, abs(local[2])
    return best


def rest_location(rest: Rest, geometry: Geometry, knowledge: Knowledge, env: Environment) -> Node | None:
    """Where a rest is, as a location relative to the furniture under it: millimetres, and an
    upright entity's orientation reduced to its turn about the vertical, in whole degrees."""
    support = support_of(rest.position, geometry, knowledge, env)
    if support is None:
        return None
    local, turn = relative(geometry.frame(support), (rest.position, rest.orientation))
    if up_axis(turn)[2] > math.cos(UPRIGHT):
        turn = about_vertical(math.radians(round(math.degrees(yaw(turn)))))
    xyz = list(decimals(local, LOCATION_PLACES))
    xyz[2] = Decimal(0) if abs(xyz[2]) <= Decimal(ON_TOP) else xyz[2]  # standing on it
    return location(support, *xyz, *decimals(canonical(turn)))
