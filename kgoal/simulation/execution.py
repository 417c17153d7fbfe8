"""Carrying out one plan step in the simulation: the executor is looked up by the step's skill
(`kgoal.simulation.skills.registry`), and afterwards nothing it does not carry may have moved."""

from __future__ import annotations

import math

from rdflib import URIRef

from kgoal.model.knowledge import short
from kgoal.planning.steps import Step
from kgoal.simulation.robot import MotionError
from kgoal.simulation.scene import Scene
from kgoal.simulation.skills.base import MOVED, TIPPED, Disturbance, Execution, SkillFailure, movable
from kgoal.simulation.skills.registry import executor_for, register

__all__ = ["Disturbance", "Execution", "SkillFailure", "execute", "register"]


def execute(run: Execution, step: Step) -> None:
    """Carry out one plan step in the simulation; SkillFailure if it did not work."""
    registration = executor_for(step.skill.iri)
    if registration is None:
        raise SkillFailure(f"no executor is registered for skill {short(step.skill.iri)}, so it "
                           "cannot run in the simulation")
    others = _poses_except(run.scene, {step.argument(name) for name in registration.carries})
    try:
        registration.executor(run, step)
    except MotionError as error:
        raise SkillFailure(str(error)) from None
    finally:
        if run.panda.grasp is not None:
            run.panda.release()
    _check_nothing_else_moved(run.scene, others)


def _poses_except(scene: Scene, moving: set[URIRef]) -> dict[URIRef, tuple]:
    return {iri: scene.world_frame(iri) for iri in scene.bodies
            if iri not in moving and movable(scene, iri)}


def _check_nothing_else_moved(scene: Scene, before: dict[URIRef, tuple]) -> None:
    for iri, (position, _) in before.items():
        now, _ = scene.world_frame(iri)
        if math.dist(now, position) > MOVED:
            raise SkillFailure(f"{short(iri)} was knocked: it moved {math.dist(now, position) * 100:.1f} cm")
        if scene.tilt(iri) > TIPPED:
            raise SkillFailure(f"{short(iri)} was knocked: it leans {math.degrees(scene.tilt(iri)):.0f}°")
