"""Carrying out one plan step in the simulation: the executor registry and the outcome checks
every skill shares (nothing it does not carry may move).

Executors are registered per skill IRI (`register`); a skill a user adds to the ontology plans
without code, but executes only once an executor is registered for it. The bundled ones are in
`kgoal.simulation.executors` and `kgoal.simulation.pouring`.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from decimal import Decimal

from rdflib import URIRef

from kgoal.model.errors import KGoalError
from kgoal.model.knowledge import Knowledge, short
from kgoal.planning.steps import Step
from kgoal.simulation.robot import MotionError, Panda
from kgoal.simulation.scene import Scene

MOVED = 0.01  # metres: an object displaced further than this was knocked
TIPPED = math.radians(8.0)


class SkillFailure(KGoalError):
    """A skill did not achieve what it should have; the message says what happened."""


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

    def moment(self, name: str) -> None:
        if self.disturb is not None:
            self.disturb(name, self)


Executor = Callable[[Execution, Step], None]
# skill IRI -> (executor, the parameters naming the entities it carries)
EXECUTORS: dict[URIRef, tuple[Executor, tuple[str, ...]]] = {}


def register(skill: URIRef, carries: tuple[str, ...] = ()) -> Callable[[Executor], Executor]:
    """Make `executor` carry out `skill`; `carries` names the parameters whose entities it may
    move (every other object must stay where it is)."""
    def decorate(executor: Executor) -> Executor:
        EXECUTORS[skill] = (executor, carries)
        return executor
    return decorate


def execute(run: Execution, step: Step) -> None:
    """Carry out one plan step in the simulation; SkillFailure if it did not work."""
    from kgoal.simulation import executors, pouring  # noqa: F401  (they register the bundled skills)

    if step.skill.iri not in EXECUTORS:
        raise SkillFailure(f"no executor is registered for skill {short(step.skill.iri)}, so it "
                           "cannot run in the simulation")
    executor, carries = EXECUTORS[step.skill.iri]
    others = _poses_except(run.scene, {step.argument(name) for name in carries})
    try:
        executor(run, step)
    except MotionError as error:
        raise SkillFailure(str(error)) from None
    finally:
        if run.panda.grasp is not None:
            run.panda.release()
    _check_nothing_else_moved(run.scene, others)


def _poses_except(scene: Scene, moving: set[URIRef]) -> dict[URIRef, tuple]:
    return {iri: scene.world_frame(iri) for iri, body in scene.bodies.items()
            if iri not in moving and movable(scene, iri)}


def movable(scene: Scene, iri: URIRef) -> bool:
    import pybullet as p

    return p.getDynamicsInfo(scene.bodies[iri].body, -1, physicsClientId=scene.client)[0] > 0


def _check_nothing_else_moved(scene: Scene, before: dict[URIRef, tuple]) -> None:
    for iri, (position, _) in before.items():
        now, _ = scene.world_frame(iri)
        if math.dist(now, position) > MOVED:
            raise SkillFailure(f"{short(iri)} was knocked: it moved {math.dist(now, position) * 100:.1f} cm")
        if scene.tilt(iri) > TIPPED:
            raise SkillFailure(f"{short(iri)} was knocked: it leans {math.degrees(scene.tilt(iri)):.0f}°")
