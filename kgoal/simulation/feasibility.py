"""Is a plan geometrically feasible for the Panda? Each step is checked in a private headless
copy of the scene by its executor's feasibility check (poses computed and solved by inverse
kinematics within the joint limits, no physics stepped), and between steps the copy is brought
to the step's planned effect (`kgoal.planning.steps.apply_step`): the bodies whose planned
location changed are moved there, and caps of containers the plan opens are taken away.
Moving the bodies costs under a millisecond, building the scene again about 65 ms (measured on
the kitchen), so bodies are moved; the whole check of the kitchen's 2-step plan takes about 0.23 s.
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from dataclasses import dataclass

from rdflib import URIRef

from kgoal.model.environment import Environment
from kgoal.model.knowledge import Knowledge, short
from kgoal.model.terms import KG
from kgoal.planning.steps import InfeasibleStep, Step, apply_step
from kgoal.simulation.robot import ARM_JOINTS, Panda
from kgoal.simulation.scene import Scene, SimulationError, build_scene
from kgoal.simulation.skills.registry import executor_for
from kgoal.simulation.transforms import chain, point_in
from kgoal.world.layout import LayoutError, layout


@dataclass(frozen=True)
class PlanFeasibility:
    """The first step the arm cannot carry out (its index in the plan, and why), or None for
    both when every checked step can be; `unchecked` lists the steps whose executor declares no
    feasibility check (they are assumed feasible), `seconds` what the check cost."""

    infeasible: int | None
    reason: str | None
    unchecked: tuple[int, ...] = ()
    seconds: float = 0.0

    @property
    def feasible(self) -> bool:
        return self.infeasible is None


def check_plan(env: Environment, knowledge: Knowledge, steps: Sequence[Step]) -> PlanFeasibility:
    """Check the steps in turn from `env`, each in the state the ones before it plan to leave."""
    started = time.perf_counter()
    unchecked: list[int] = []
    with build_scene(env, knowledge) as scene:
        if not scene.robots:
            raise SimulationError("the environment has no kg:Robot to carry out the plan")
        panda = Panda(scene, next(iter(scene.robots.values())))
        try:
            for index, step in enumerate(steps):
                registration = executor_for(step.skill.iri)
                if registration is None:
                    return _result(index, f"no executor is registered for skill {short(step.skill.iri)}",
                                   unchecked, started)
                if not registration.checked:
                    unchecked.append(index)
                joints = panda.joints()
                reason = registration.feasible(scene, panda, step)
                _restore(panda, joints)
                if reason is not None:
                    return _result(index, reason, unchecked, started)
                try:
                    env = apply_step(env, step)
                except InfeasibleStep as error:
                    return _result(index, str(error), unchecked, started)
                _bring_to(scene, env, knowledge)
        finally:
            panda.close()
    return _result(None, None, unchecked, started)


def _result(index: int | None, reason: str | None, unchecked: list[int], started: float) -> PlanFeasibility:
    return PlanFeasibility(index, reason, tuple(unchecked), time.perf_counter() - started)


def _restore(panda: Panda, joints: tuple[float, ...]) -> None:
    import pybullet as p

    for joint, angle in zip(ARM_JOINTS, joints, strict=True):
        p.resetJointState(panda.body, joint, angle, physicsClientId=panda.client)


def _bring_to(scene: Scene, env: Environment, knowledge: Knowledge) -> None:
    """Move the scene's bodies to where `env` places them and take off the caps of the
    containers it has open: the planned effect of a step, without physics."""
    import pybullet as p

    try:
        frames = layout(env, knowledge, chain).frames
    except LayoutError as error:
        raise SimulationError(error.detail) from None
    for iri, body in scene.bodies.items():
        if iri in frames:
            frame = frames[iri]
            centre = point_in(frame, tuple(-c for c in body.offset))
            p.resetBasePositionAndOrientation(body.body, centre, frame[1], physicsClientId=scene.client)
    for iri, cap in scene.caps.items():  # a seated cap follows its container (no physics steps here)
        if cap.constraint is not None:
            top = scene.top_centre(iri)
            seated = (top[0], top[1], top[2] + cap.height / 2)
            p.resetBasePositionAndOrientation(cap.body, seated, (0, 0, 0, 1), physicsClientId=scene.client)
    for iri in list(scene.caps):
        if env.entities[iri].value(KG.isOpen) is True and not scene.is_open(iri):
            _take_off(scene, iri)
    scene.env = env



def _take_off(scene: Scene, iri: URIRef) -> None:
    import pybullet as p

    body = scene.remove_cap(iri)
    top = scene.top_centre(iri)
    p.resetBasePositionAndOrientation(body, (top[0], top[1], top[2] + AWAY), (0, 0, 0, 1),
                                      physicsClientId=scene.client)


AWAY = 10.0  # metres above its container a cap taken off in the plan is kept, out of every check

