"""What observe learns of the demonstrator: whether the person was tracked, their hands in the
world, their grasps, and the kg:Person the states and the skills name as the agent.

The agent is the marker map's kg:Person when it has one (a user may name the demonstrator);
otherwise a `Demonstrator` entity next to the environment's IRI is added to both states.
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import Enum

from rdflib import URIRef

from kgoal.model.environment import Environment, entity
from kgoal.model.knowledge import Knowledge
from kgoal.model.terms import KG
from kgoal.perception.camera import Camera
from kgoal.perception.grasps import Grasp, HandSample
from kgoal.perception.person import NOT_INSTALLED, PersonFrame, PersonTracker, Side
from kgoal.world.frames import point_in


class PersonStatus(Enum):
    TRACKED = "tracked"
    NOT_INSTALLED = "not installed"
    OFF = "off"


@dataclass(frozen=True)
class Demonstrator:
    status: PersonStatus
    agent: URIRef | None = None
    frames_with_body: int = 0
    frames_with_hands: int = 0
    grasps: tuple[Grasp, ...] = ()

    @property
    def seen(self) -> bool:
        """Whether the person was tracked and seen (then the states hold them as a kg:Person)."""
        return self.agent is not None and (self.frames_with_body > 0 or self.frames_with_hands > 0)

    @property
    def note(self) -> str:
        """One sentence for the user."""
        if self.status is PersonStatus.NOT_INSTALLED:
            return NOT_INSTALLED
        if self.status is PersonStatus.OFF:
            return "the person was not tracked (--no-person)"
        return (f"the person was tracked: skeleton in {self.frames_with_body} frames, hands in "
                f"{self.frames_with_hands}, {len(self.grasps)} grasp{'s' * (len(self.grasps) != 1)}")

    def to_json(self) -> dict:
        return {"status": self.status.value, "note": self.note,
                "agent": str(self.agent) if self.agent is not None else None,
                "frames_with_body": self.frames_with_body, "frames_with_hands": self.frames_with_hands,
                "grasps": [g.to_json() for g in self.grasps]}


def person_tracker(camera: Camera, hands: bool = True) -> PersonTracker | None:
    """The installed tracker, or None when the extra is not installed (then say NOT_INSTALLED)."""
    try:
        from kgoal.perception.mediapipe_person import MediapipeTracker
    except ImportError:
        return None
    return MediapipeTracker(camera, hands=hands)


def hand_tracks(frames: list[PersonFrame], camera: Camera) -> dict[Side, list[HandSample]]:
    """Each hand's palm in the world over time (the camera's pose carries it out of the camera
    frame); one person, so one track a side, the likelier hand when a side is seen twice."""
    tracks: dict[Side, list[HandSample]] = {}
    pose = (camera.position, camera.orientation)
    for frame in frames:
        best = {}
        for hand in frame.hands:
            if hand.side not in best or hand.score > best[hand.side].score:
                best[hand.side] = hand
        for side, hand in best.items():
            tracks.setdefault(side, []).append(HandSample(frame.time, point_in(pose, hand.palm), hand.closed))
    return tracks


def agent_of(env: Environment, knowledge: Knowledge) -> URIRef:
    """The map's kg:Person, else a new `Demonstrator` IRI beside the environment's."""
    for iri, node in env.entities.items():
        if KG.Person in knowledge.ancestors_of_all(node.types):
            return iri
    base = str(env.iri)
    cut = max(base.rfind("#"), base.rfind("/"))
    return URIRef(base[:cut + 1] + "Demonstrator")


def with_agent(env: Environment, agent: URIRef) -> Environment:
    """The state with the demonstrator in it (as a kg:Person entity) if it is not yet."""
    return env if agent in env.entities else env.with_entity(entity(agent, KG.Person))
