"""The kg:PickAndPlace executor: grasp the object, carry it to its destination, set it down."""

from __future__ import annotations

from kgoal.planning.steps import Step
from kgoal.simulation.skills.base import Execution
from kgoal.simulation.skills.grasping import arrived, pick, place, world_point


def pick_and_place(run: Execution, step: Step) -> None:
    iri = step.argument("object")
    bottom = world_point(run.scene, step.argument("destination"))
    hold = pick(run, iri)
    place(run, iri, bottom, hold)
    run.panda.go_ready()
    arrived(run.scene, iri, bottom, "its destination")
