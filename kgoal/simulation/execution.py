"""Carrying out one plan step in the simulation: the executor is looked up by the step's skill
(`kgoal.simulation.skills.registry`). Afterwards nothing the step does not act on may have moved
further than the skill's kg:disturbanceTolerance, and nothing may lie tipped over. A skill that
fails while holding something sets it down upright on a free spot before it gives up."""

from __future__ import annotations

import math

from rdflib import URIRef

from kgoal.model.knowledge import short
from kgoal.planning.steps import Step
from kgoal.simulation.robot import MotionError
from kgoal.simulation.scene import Scene
from kgoal.simulation.skills.base import (
    TIPPED,
    Disturbance,
    Execution,
    SkillFailure,
    disturbance_tolerance,
    movable,
)
from kgoal.simulation.skills.grasping import set_down_safely
from kgoal.simulation.skills.registry import executor_for, register

__all__ = ["Disturbance", "Execution", "SkillFailure", "execute", "register"]


def execute(run: Execution, step: Step) -> None:
    """Carry out one plan step in the simulation; SkillFailure if it did not work."""
    registration = executor_for(step.skill.iri)
    if registration is None:
        raise SkillFailure(f"no executor is registered for skill {short(step.skill.iri)}, so it "
                           "cannot run in the simulation")
    acted_on = {value for _, value in step.arguments if isinstance(value, URIRef)}
    others = _poses_except(run.scene, acted_on | set(registration.carries))
    upright = [iri for iri in run.scene.bodies if movable(run.scene, iri) and run.scene.tilt(iri) <= TIPPED]
    failed = True
    try:
        registration.executor(run, step)
        failed = False
    except MotionError as error:
        raise SkillFailure(str(error)) from None
    finally:
        if failed and run.panda.grasp is not None and run.panda.holding():
            set_down_safely(run)
        if run.panda.grasp is not None:
            run.panda.release()
    _check_nothing_else_moved(run.scene, others, upright, disturbance_tolerance(run, step.skill.iri))


def _poses_except(scene: Scene, moving: set[URIRef]) -> dict[URIRef, tuple]:
    return {iri: scene.world_frame(iri) for iri in scene.bodies
            if iri not in moving and movable(scene, iri)}


def _check_nothing_else_moved(scene: Scene, before: dict[URIRef, tuple], upright: list[URIRef],
                              tolerance: float) -> None:
    for iri, (position, _) in before.items():
        now, _ = scene.world_frame(iri)
        if math.dist(now, position) > tolerance:
            raise SkillFailure(f"{short(iri)} was knocked: it moved {math.dist(now, position) * 100:.1f} cm",
                               lasting=False)
    for iri in upright:
        if scene.tilt(iri) > TIPPED:
            leans = math.degrees(scene.tilt(iri))
            raise SkillFailure(f"{short(iri)} was knocked over: it leans {leans:.0f}°", lasting=False)
