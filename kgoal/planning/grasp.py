"""What the robot's gripper can close on, known without simulating.

A parallel gripper closes across the narrowest horizontal extent of what it holds: a
cylinder's diameter, a box's smaller horizontal side. Those extents come from the same solids
the simulator builds (`kgoal.world.layout.solid`), so the planner and the arm agree on what is
too wide. A skill parameter marked kg:grasped is held in the gripper; an entity bound to it that
is wider across than the robot's kg:gripperOpening makes the step impossible, which the planner
treats as it treats reach: the binding is pruned and, if nothing else is left, said in words.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from decimal import Decimal

from rdflib import URIRef

from kgoal.model.environment import Environment, Node
from kgoal.model.knowledge import Knowledge, short
from kgoal.model.terms import KG
from kgoal.planning.steps import Step

SHOWN_WIDTH = Decimal("0.1")  # centimetres: a width is reported to a millimetre
CENTIMETRES = Decimal(100)


def _centimetres(metres: Decimal, exact: bool = False) -> str:
    value = metres * CENTIMETRES
    value = value.normalize() if exact else value.quantize(SHOWN_WIDTH)
    return f"{value:f}"


@dataclass(frozen=True)
class GraspFailure:
    """The entity bound to a grasped parameter is wider across than the robot's gripper opens."""

    skill: URIRef
    parameter: str
    entity: URIRef
    across: Decimal  # metres
    opening: Decimal  # metres
    robot: URIRef

    def describe(self) -> str:
        return (f"no grasp of {short(self.entity)}: {_centimetres(self.across)} cm across is wider "
                f"than the {_centimetres(self.opening, exact=True)} cm gripper of {short(self.robot)}")


def robot_gripper(env: Environment) -> tuple[URIRef, Decimal] | None:
    """(robot, gripper opening) of the first entity that declares a kg:gripperOpening, or None."""
    for iri, node in env.entities.items():
        opening = node.value(KG.gripperOpening)
        if isinstance(opening, Decimal):
            return iri, opening
    return None


def width_across(node: Node, knowledge: Knowledge) -> Decimal | None:
    """Metres a parallel gripper closes over to hold the entity, or None if it has no solid.
    The solids' module (and the rotations under it, SciPy) is imported only when a plan needs
    a width: most plans never grasp anything a gripper bounds."""
    from kgoal.world.layout import grip_width, solid

    body = solid(node.id, node, knowledge)
    if body is None:
        return None
    return Decimal(repr(grip_width(body.size)))


def grasp_failures(env: Environment, step: Step, knowledge: Knowledge, gripper=...,
                   across: Callable[[Node], Decimal | None] | None = None) -> list[GraspFailure]:
    """The grasped parameters of the step (kg:grasped) whose entity is too wide for the gripper.
    Without a robot that declares its gripper opening, nothing is too wide. `gripper` is
    `robot_gripper(env)` when the caller already knows it; `across` a (cached) `width_across`."""
    if not any(p.grasped for p in step.skill.parameters):
        return []
    gripper = robot_gripper(env) if gripper is ... else gripper
    if gripper is None:
        return []
    robot, opening = gripper
    failures = []
    for parameter in step.skill.parameters:
        if not parameter.grasped:
            continue
        node = env.entities.get(step.argument(parameter.name))
        if node is None:
            continue
        width = across(node) if across is not None else width_across(node, knowledge)
        if width is not None and width > opening:
            failures.append(GraspFailure(step.skill.iri, parameter.name, node.id, width, opening, robot))
    return failures
