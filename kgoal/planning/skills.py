"""Skill definitions read from the knowledge graph: parameters, effects, preconditions, durations.

Nothing here names a particular skill: a skill a user declares in their own ontology module
(with its precondition shapes in their own shapes file) is found by the same SPARQL queries and
planned with like the built-in ones.
"""

from __future__ import annotations

from dataclasses import dataclass
from decimal import Decimal
from functools import cache
from pathlib import Path

from rdflib import Literal, URIRef

from kgoal.model.errors import SkillDefinitionError
from kgoal.model.knowledge import Knowledge, local, short
from kgoal.model.resources import data_dir, ontology_path
from kgoal.model.terms import KG
from kgoal.rdf.goals import GoalFormatError
from kgoal.rdf.queries import run_fast, run_query
from kgoal.rdf.shacl import ShapeReader
from kgoal.rdf.turtle import read_graph
from kgoal.variations.algebra import InstanceVariation


@dataclass(frozen=True)
class Parameter:
    iri: URIRef
    name: str
    type: URIRef | None
    order: int
    reach: Decimal | None = None  # the bound entity or place must lie within this share of a robot's reach
    grasped: bool = False  # the bound entity is held in the robot's gripper (kg:grasped)

    @property
    def is_amount(self) -> bool:
        return self.type in (KG.NonNegativeNumber, KG.Number)


@dataclass(frozen=True)
class Effect:
    """Property `prop` of the entity bound to `parameter` goes up/down by `by`, or is assigned
    `value` (a constant) or the value bound to `to` (another parameter)."""

    iri: URIRef
    parameter: str | None
    prop: URIRef
    direction: URIRef
    by: str | None = None
    value: object = None
    to: str | None = None


@dataclass(frozen=True)
class SkillDefinition:
    iri: URIRef
    action: URIRef | None
    parameters: tuple[Parameter, ...]
    effects: tuple[Effect, ...]
    preconditions: tuple[tuple[str, InstanceVariation], ...]
    duration_base: Decimal = Decimal(0)
    duration_per_litre: Decimal = Decimal(0)
    duration_per_metre: Decimal = Decimal(0)
    recognition: str | None = None
    recognition_tilt: Decimal | None = None  # degrees past which an observed container pours

    @property
    def name(self) -> str:
        return local(self.iri)

    def parameter(self, name: str) -> Parameter:
        for p in self.parameters:
            if p.name == name:
                return p
        known = ", ".join(p.name for p in self.parameters)
        raise SkillDefinitionError(f"skill {short(self.iri)} has no parameter {name!r} (it has {known})")

    def changes(self, prop: URIRef) -> list[Effect]:
        return [e for e in self.effects if e.prop == prop]

    def side_effects(self, action_effects: set[URIRef]) -> list[Effect]:
        """Effects beyond those of the action (scooping also dirties the spoon)."""
        return [e for e in self.effects if e.prop not in action_effects]


@dataclass(frozen=True)
class Transfer:
    """How a skill moves a quantity: `increase` and `decrease` change the same property of two
    parameters' entities by the amount parameter `amount`; `extra` are its other effects."""

    increase: Effect
    decrease: Effect
    amount: str
    extra: tuple[Effect, ...]


def transfer_effects(skill: SkillDefinition) -> Transfer | None:
    """The skill as a transfer of a quantity (pouring, scooping), or None if it is not one."""
    ups = [e for e in skill.effects if e.direction == KG.Increase and e.by and e.parameter]
    downs = [e for e in skill.effects if e.direction == KG.Decrease and e.by and e.parameter]
    if len(ups) != 1 or len(downs) != 1 or ups[0].by != downs[0].by or ups[0].prop != downs[0].prop:
        return None
    extra = tuple(e for e in skill.effects if e not in (ups[0], downs[0]))
    return Transfer(ups[0], downs[0], ups[0].by, extra)


def _number(term) -> Decimal:
    return Decimal(str(term)) if term is not None else Decimal(0)


def _value(term):
    if isinstance(term, Literal):
        python = term.toPython()
        return Decimal(str(term)) if isinstance(python, int | float) and not isinstance(python, bool) \
            else python
    return term


def _parameter_name(by_iri: dict, skill: URIRef, effect: URIRef, term) -> str | None:
    """The name of the parameter an effect refers to; an error if the skill has no such one."""
    if term is None:
        return None
    if term not in by_iri:
        raise SkillDefinitionError(
            f"effect {short(effect)} of skill {short(skill)} names parameter {short(term)}, which is "
            f"not one of the skill's parameters ({', '.join(by_iri.values()) or 'none'})")
    return by_iri[term]


def _check_effect(skill: URIRef, effect: Effect) -> None:
    """An effect says by how much (an increase or decrease) or to what (an assignment)."""
    if effect.direction in (KG.Increase, KG.Decrease) and effect.by is None:
        raise SkillDefinitionError(f"effect {short(effect.iri)} of skill {short(skill)} is "
                                   f"{'an increase' if effect.direction == KG.Increase else 'a decrease'} "
                                   "with no kg:byParameter naming the amount parameter")
    if effect.direction == KG.Assign and effect.to is None and effect.value is None:
        raise SkillDefinitionError(f"effect {short(effect.iri)} of skill {short(skill)} assigns "
                                   "neither a kg:toValue nor a kg:toParameter")


def load_skills(knowledge: Knowledge, shapes: tuple[str | Path, ...] = ()) -> dict[URIRef, SkillDefinition]:
    """Every skill of the ontology, keyed by IRI (cached per knowledge and shapes files)."""
    return _load_skills(knowledge, tuple(Path(s).resolve() for s in shapes))


@cache
def _load_skills(knowledge: Knowledge, shapes: tuple[Path, ...]) -> dict[URIRef, SkillDefinition]:
    # A user's own ontology modules may carry their skills' precondition shapes too.
    own = tuple(p for p in knowledge.sources if p.parent != ontology_path().parent)
    shape_files = (data_dir("shapes") / "skills.ttl", *own, *shapes)
    shape_graph = read_graph(*shape_files)
    reader = ShapeReader(shape_graph, ", ".join(str(f) for f in shape_files))
    skills = {}
    for row in run_fast(knowledge.graph, "skills"):
        iri = row["skill"]
        parameters = tuple(
            Parameter(r["parameter"], str(r["name"]), r["type"],
                      int(r["order"]) if r["order"] is not None else 0,
                      _number(r["reach"]) if r["reach"] is not None else None,
                      _value(knowledge.graph.value(r["parameter"], KG.grasped)) is True)
            for r in run_fast(knowledge.graph, "skill_parameters", skill=iri))
        by_iri = {p.iri: p.name for p in parameters}
        effects = tuple(
            Effect(r["effect"], _parameter_name(by_iri, iri, r["effect"], r["parameter"]),
                   r["property"], r["direction"],
                   by=_parameter_name(by_iri, iri, r["effect"], r["by"]), value=_value(r["value"]),
                   to=_parameter_name(by_iri, iri, r["effect"], r["to"]))
            for r in run_fast(knowledge.graph, "skill_effects", skill=iri))
        for effect in effects:
            _check_effect(iri, effect)
        preconditions = []
        # GROUP_CONCAT's order is the engine's: sorted, the preconditions are checked (and
        # fixed) in one order whatever engine answers
        for shape in sorted(str(row["preconditions"] or "").split()):
            node = URIRef(shape)
            if (node, None, None) not in shape_graph:
                raise SkillDefinitionError(f"skill {short(iri)} names precondition {shape}, which no "
                                           f"shapes file defines ({reader.source})")
            try:
                variation = reader.instance_variation(node)
            except GoalFormatError as exc:
                raise SkillDefinitionError(f"precondition {short(node)} of skill {short(iri)} is "
                                           f"malformed: {exc.detail}") from None
            target = shape_graph.value(node, KG.forParameter)
            if target not in by_iri:
                raise SkillDefinitionError(f"precondition {short(node)} of skill {short(iri)} has "
                                           "no kg:forParameter naming one of its parameters")
            preconditions.append((by_iri[target], variation))
        skills[iri] = SkillDefinition(
            iri, row["action"], parameters, effects, tuple(preconditions),
            _number(row["base"]), _number(row["perLitre"]), _number(row["perMetre"]),
            str(row["recognition"]) if row["recognition"] is not None else None,
            _number(row["tilt"]) if row["tilt"] is not None else None)
    return skills


def actions_for_property(knowledge: Knowledge, prop: URIRef) -> list[URIRef]:
    return [r["action"] for r in run_query(knowledge.graph, "actions_for_property", property=prop)]


def skills_for_action(knowledge: Knowledge, action: URIRef) -> list[URIRef]:
    return [r["skill"] for r in run_query(knowledge.graph, "skills_for_action", action=action)]


def skills_for_property(knowledge: Knowledge, prop: URIRef) -> list[URIRef]:
    """Skills whose action changes `prop`, then skills that change it as a side effect."""
    found = [s for a in actions_for_property(knowledge, prop) for s in skills_for_action(knowledge, a)]
    extra = [s.iri for s in load_skills(knowledge).values() if s.changes(prop) and s.iri not in found]
    return list(dict.fromkeys(found + extra))
