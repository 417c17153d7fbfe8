"""Skill calls and what they do to an environment: effects applied, preconditions checked.

Effects come from the skill definitions in the ontology, so this code knows no skill by name:
an increase of `contentLevel` by `amount` on the `target` is applied the same way whichever skill
declares it. After the effects, the changed entities must still be valid (no level below 0 or
above the volume), which is how "the source holds enough, the target has room" is enforced.
"""

from __future__ import annotations

from dataclasses import dataclass
from decimal import Decimal
from typing import Any

from rdflib import URIRef

from kgoal.model.environment import Environment, Node
from kgoal.model.knowledge import Knowledge, local, short
from kgoal.model.terms import KG
from kgoal.planning.skills import SkillDefinition
from kgoal.variations.algebra import AXES, location_parts, same_value

POSITION_RESOLUTION = Decimal("0.001")  # metres: places and distances are kept to a millimetre
SHOWN_DISTANCE = Decimal("0.01")  # metres: a distance out of reach is reported to a centimetre


class InfeasibleStep(Exception):
    """Applying a step would leave an impossible state (an overfull or negative container)."""


@dataclass(frozen=True)
class Step:
    """One skill call with its arguments (entity IRIs, decimals or location nodes)."""

    skill: SkillDefinition
    arguments: tuple[tuple[str, Any], ...]

    def argument(self, name: str):
        for key, value in self.arguments:
            if key == name:
                return value
        raise KeyError(name)

    def to_json(self) -> dict:
        return {"skill": str(self.skill.iri),
                "parameters": {k: json_value(v) for k, v in self.arguments}}

    def duration(self, env: Environment) -> Decimal:
        """Nominal seconds: base + per litre transferred + per metre carried."""
        seconds = self.skill.duration_base
        for key, value in self.arguments:
            if self.skill.parameter(key).is_amount:
                seconds += self.skill.duration_per_litre * value
            elif isinstance(value, Node) and self.skill.duration_per_metre:
                carried = next((v for k, v in self.arguments if isinstance(v, URIRef)), None)
                start = world_position(env, env.entities[carried].value(KG.location)) \
                    if carried in env.entities else None
                end = world_position(env, value)
                if start is not None and end is not None:
                    metres = sum(((a - b) ** 2 for a, b in zip(start, end, strict=True)),
                                 Decimal(0)).sqrt()
                    seconds += self.skill.duration_per_metre * metres.quantize(POSITION_RESOLUTION)
        return seconds

    def describe(self) -> str:
        """As a person would say it: "pour 0.10 L from milk carton M into bowl B"."""
        args = dict(self.arguments)
        name = self.skill.name
        if self.skill.iri == KG.Pouring:
            return f"pour {args['amount']} L from {short(args['source'])} into {short(args['target'])}"
        if self.skill.iri == KG.OpeningContainer:
            return f"open {short(args['container'])}"
        if self.skill.iri == KG.PickAndPlace:
            reference, position = location_parts(args["destination"])
            where = ", ".join(f"{local(a)}={c}" for a, c in position.items())
            return f"move {short(args['object'])} onto {short(reference)} at ({where})"
        if self.skill.iri == KG.Scooping:
            return (f"scoop {args['amount']} L with {short(args['utensil'])} from "
                    f"{short(args['source'])} into {short(args['target'])}")
        shown = ", ".join(f"{k}={_show(v)}" for k, v in self.arguments)
        return f"{name}({shown})"


def json_value(value) -> Any:
    """A step argument in JSON: an IRI or decimal as a string, a destination as its reference
    and coordinates."""
    if isinstance(value, Decimal):
        return str(value)
    if isinstance(value, URIRef):
        return str(value)
    if isinstance(value, Node):  # a destination: reference and position
        reference, position = location_parts(value)
        return {"reference": str(reference), **{local(a): str(c) for a, c in position.items()}}
    return value


def _show(value) -> str:
    return short(value) if isinstance(value, URIRef) else str(value)


def world_position(env: Environment, loc, depth: int = 0) -> tuple[Decimal, ...] | None:
    """A location's position in the frame of its outermost reference (rotations ignored: the
    nominal duration only needs a distance)."""
    reference, position = location_parts(loc)
    if depth > 16 or not position:
        return None
    own = tuple(position.get(a, Decimal(0)) for a in AXES)
    parent = env.entities.get(reference)
    above = parent.value(KG.location) if parent is not None else None
    if above is None:
        return own
    base = world_position(env, above, depth + 1)
    return own if base is None else tuple(a + b for a, b in zip(own, base, strict=True))


def litres_held(env: Environment) -> Decimal:
    """Litres in all the environment's containers together."""
    return sum((n.value(KG.contentLevel) for n in env.entities.values()
                if isinstance(n.value(KG.contentLevel), Decimal)), start=Decimal(0))


def free_room(node: Node) -> Decimal:
    """Litres a container can still take (0 for anything without a level and a volume)."""
    volume, level = node.value(KG.contentVolume), node.value(KG.contentLevel)
    if isinstance(volume, Decimal) and isinstance(level, Decimal):
        return volume - level
    return Decimal(0)


def apply_step(env: Environment, step: Step) -> Environment:
    """The environment after the step's effects; InfeasibleStep if that state is impossible."""
    args = dict(step.arguments)
    changed: dict[URIRef, Node] = {}
    for effect in step.skill.effects:
        if effect.parameter is None:
            continue
        iri = args[effect.parameter]
        node = changed.get(iri) or env.entities.get(iri)
        if node is None:
            raise InfeasibleStep(f"{short(iri)} is not in the environment")
        current = node.value(effect.prop)
        if effect.direction in (KG.Increase, KG.Decrease):
            amount = args[effect.by]
            if not isinstance(current, Decimal):
                raise InfeasibleStep(f"{short(iri)} has no {short(effect.prop)}")
            new = current + amount if effect.direction == KG.Increase else current - amount
        else:
            new = args[effect.to] if effect.to is not None else effect.value
        changed[iri] = node.with_value(effect.prop, new)
    for iri, node in changed.items():
        level, volume = node.value(KG.contentLevel), node.value(KG.contentVolume)
        if isinstance(level, Decimal):
            if level < 0:
                raise InfeasibleStep(f"{short(iri)} would hold {level} L")
            if isinstance(volume, Decimal) and level > volume:
                raise InfeasibleStep(f"{short(iri)} would hold {level} L, more than its {volume} L")
    entities = dict(env.entities)
    entities.update(changed)
    return Environment(env.iri, entities, source=env.source, prefixes=env.prefixes)


def failed_preconditions(env: Environment, step: Step, knowledge: Knowledge,
                         conforms=None) -> list[tuple[str, URIRef]]:
    """(parameter, entity) pairs whose precondition shape the entity does not conform to;
    `conforms(shape, node)` answers for a caller that caches the verdicts."""
    args = dict(step.arguments)
    failed = []
    for parameter, shape in step.skill.preconditions:
        entity = env.entities.get(args.get(parameter))
        if entity is None or not (shape.contains(entity, knowledge) if conforms is None
                                  else conforms(shape, entity)):
            failed.append((parameter, args.get(parameter)))
    return failed


@dataclass(frozen=True)
class ReachFailure:
    """A parameter's entity or place lies further from the robot than the skill allows."""

    skill: URIRef
    parameter: str
    value: Any  # an entity IRI or a location node
    distance: Decimal
    limit: Decimal
    robot: URIRef

    def describe(self) -> str:
        what = short(self.value) if isinstance(self.value, URIRef) else f"the {self.parameter}"
        return (f"{what} is {self.distance} m from {short(self.robot)}, further than the {self.limit} m "
                f"{local(self.skill)} allows for its {self.parameter}")


def robot_base(env: Environment) -> tuple[URIRef, tuple[Decimal, ...], Decimal] | None:
    """(robot, base position, reach) of the first robot that declares a kg:reach, or None."""
    for iri, node in env.entities.items():
        reach = node.value(KG.reach)
        if isinstance(reach, Decimal):
            base = world_position(env, node.value(KG.location))
            if base is not None:
                return iri, base, reach
    return None


def reach_failures(env: Environment, step: Step, robot=...) -> list[ReachFailure]:
    """The parameters of the step (kg:withinReach) whose entity or place the robot cannot reach.
    Without a robot that declares its reach, nothing is out of reach. `robot` is
    `robot_base(env)` when the caller already knows it (no skill moves the robot)."""
    if not any(p.reach is not None for p in step.skill.parameters):
        return []
    robot = robot_base(env) if robot is ... else robot
    if robot is None:
        return []
    iri, base, reach = robot
    failures = []
    for parameter in step.skill.parameters:
        if parameter.reach is None:
            continue
        value = step.argument(parameter.name)
        if isinstance(value, Node):
            where = world_position(env, value)
        elif value in env.entities:
            where = world_position(env, env.entities[value].value(KG.location))
        else:
            where = None
        if where is None:
            continue
        distance = sum(((a - b) ** 2 for a, b in zip(where, base, strict=True)), Decimal(0)).sqrt()
        limit = reach * parameter.reach
        if distance > limit:
            failures.append(ReachFailure(step.skill.iri, parameter.name, value,
                                         distance.quantize(SHOWN_DISTANCE), limit.normalize(), iri))
    return failures


def assignment_steps(skills, entity: URIRef, prop: URIRef, value):
    """Calls of one-parameter skills whose effect assigns `value` to the entity's `prop`
    (opening a container sets isOpen to true)."""
    for skill in skills:
        if len(skill.parameters) != 1:
            continue
        for effect in skill.changes(prop):
            if effect.direction == KG.Assign and effect.parameter and same_value(effect.value, value):
                yield Step(skill, ((effect.parameter, entity),))


def apply_plan(env: Environment, steps) -> Environment:
    for step in steps:
        env = apply_step(env, step)
    return env
