"""What every executor is given (`Execution`) and how it says it failed (`SkillFailure`)."""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from decimal import Decimal

from rdflib import URIRef

from kgoal.model.errors import KGoalError
from kgoal.model.knowledge import Knowledge
from kgoal.model.terms import KG
from kgoal.simulation.robot import Panda
from kgoal.simulation.scene import Scene

UNDECLARED_TOLERANCE = 0.01  # metres, for a skill whose ontology entry declares no tolerance
TIPPED = math.radians(8.0)  # an object leaning further than this was knocked over


class SkillFailure(KGoalError):
    """A skill did not achieve what it should have; the message says what happened.

    `lasting` says whether the reason outlives this attempt (an object too wide to hold, a pose
    out of the arm's workspace: the run's later plans avoid the step) or was a mishap of this
    attempt (a slip, a knock, liquid that missed: the same step may be tried again)."""

    def __init__(self, message: str, *, lasting: bool = True):
        super().__init__(message)
        self.lasting = lasting


# called at named moments of a skill ("approached", "lifted", "tipped") so a test (or a
# demonstration of recovery) can interfere with the world the way a person would
Disturbance = Callable[[str, "Execution"], None]


@dataclass
class Execution:
    """What every executor needs: the world, the arm, and who may interfere."""

    scene: Scene
    panda: Panda
    knowledge: Knowledge
    disturb: Disturbance | None = None
    step_index: int = 0
    measured: dict[int, Decimal] = field(default_factory=dict)  # step index -> litres that arrived
    # what was picked up during the step: entity -> (where it stood, grasping.Hold it is held by),
    # so a failing skill can set it down where it came from instead of dropping it
    taken: dict = field(default_factory=dict)

    def moment(self, name: str) -> None:
        if self.disturb is not None:
            self.disturb(name, self)


def movable(scene: Scene, iri: URIRef) -> bool:
    import pybullet as p

    return p.getDynamicsInfo(scene.bodies[iri].body, -1, physicsClientId=scene.client)[0] > 0


def tolerance(knowledge: Knowledge, skill: URIRef, term: URIRef) -> float:
    """A skill's tolerance in metres as the ontology declares it (kg:disturbanceTolerance,
    kg:placementTolerance); UNDECLARED_TOLERANCE for a skill that declares none."""
    value = knowledge.graph.value(skill, term)
    return UNDECLARED_TOLERANCE if value is None else float(value.toPython())


def disturbance_tolerance(run: Execution, skill: URIRef) -> float:
    return tolerance(run.knowledge, skill, KG.disturbanceTolerance)
