"""What the joint planner aims at for counted and universal parts and relative bounds (issue 18).

The goal test stays the check itself (`parts.decide` on the members of every evaluated shape),
so no plan is accepted that breaks an entity that was fine. This module only says where moves
should aim, as rows (`Aim`) the move generator walks like the goal's one-entity parts:

* a one-entity part, or a counted part's minimum: make an admitted entity meet the shape;
* a counted part's maximum (at most, none): make an entity now in the shape leave it (fail one
  of its properties);
* a universal: make an entity in the scope that fails the requirement meet it, or leave the scope.

A relative bound (contentLevel >= 0.3 x contentVolume) becomes, per entity, an interval on the
bounded property computed from the entity's own value of the other property (`bound_properties`),
which the moves then aim at like any numeric variation; that holds while no skill changes the
other property (else the moves leave it out and say so, so no proof of unreachability rests on it).
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from decimal import Decimal

from kgoal.model.environment import Node
from kgoal.model.knowledge import short
from kgoal.model.terms import KG
from kgoal.variations.instances import InstanceVariation, PropertyVariation
from kgoal.variations.logic import Intersection, Negation
from kgoal.variations.quantifiers import CountedPart, Universal
from kgoal.variations.ranges import Interval
from kgoal.variations.shares import Comparator, RelativeBound


@dataclass(frozen=True)
class Aim:
    """One row the moves aim at: make an entity admitted by `shape` meet it (`leave` False) or
    fail it (`leave` True); only entities in `guard` (None: any) and not in `spare` are aimed at.
    `copies` is how many distinct entities the row needs in the heuristic's assignment (0: none,
    the row only guides moves)."""

    shape: InstanceVariation
    guard: InstanceVariation | None = None
    spare: InstanceVariation | None = None
    leave: bool = False
    copies: int = 0
    part: int | None = None  # the goal part the row serves (None: a one-entity part)


def aims(elements: tuple[InstanceVariation, ...], parts: tuple) -> list[Aim]:
    """The rows for a goal: its one-entity parts first (row i is element i), then its parts'."""
    rows = [Aim(v, copies=1) for v in elements]
    for j, part in enumerate(parts):
        if isinstance(part, CountedPart):
            if part.least:
                rows.append(Aim(part.variation, copies=part.least, part=j))
            if part.most is not None:
                rows.append(Aim(part.variation, guard=part.variation, leave=True, part=j))
        elif isinstance(part, Universal):
            rows.append(Aim(part.requirement, guard=part.scope, part=j))
            if changeable(part.scope):
                rows.append(Aim(part.scope, guard=part.scope, spare=part.requirement, leave=True,
                                part=j))
    return rows


def changeable(shape: InstanceVariation) -> bool:
    """Whether an entity could leave the shape by a step (only its properties can change)."""
    return bool(shape.properties or shape.bounds)


def _merged(properties: list[PropertyVariation]) -> tuple[PropertyVariation, ...]:
    """One property variation per path: a bound's interval joins the shape's own variation of
    that property (their intersection), so one step that fixes the property is counted once."""
    by_path: dict[tuple, list[PropertyVariation]] = {}
    for prop in properties:
        by_path.setdefault(prop.path, []).append(prop)
    return tuple(group[0] if len(group) == 1 else PropertyVariation(
        path, Intersection([p.variation for p in group]), any(p.required for p in group))
        for path, group in by_path.items())


def bound_interval(bound: RelativeBound, node: Node) -> PropertyVariation | None:
    """The entity's bound as an interval on the bounded property (None: it has no number for the
    other property, so the bound holds whatever the value)."""
    other = node.value(bound.other)
    if not isinstance(other, Decimal):
        return None
    limit = bound.share * other
    interval = {Comparator.AT_LEAST: Interval(limit, None, True, False),
                Comparator.MORE_THAN: Interval(limit, None, False, False),
                Comparator.AT_MOST: Interval(None, limit, False, True),
                Comparator.LESS_THAN: Interval(None, limit, False, False)}[bound.comparator]
    return PropertyVariation(bound.path, interval, required=False)


def row_properties(aim: Aim, node: Node, changed: tuple, incomplete: set[str]) -> tuple:
    """The property variations the moves aim at for this entity on this row: the shape's own
    and its bounds as intervals, each negated on a row that leaves the shape. What no move can
    aim at is noted in `incomplete` (a leave by relocation, a bound on a changing property)."""
    properties = list(aim.shape.properties)
    for bound in aim.shape.bounds:
        if bound.other in changed:
            incomplete.add(f"no moves aim at {bound.describe()}: a skill changes "
                           f"{short(bound.other)}")
            continue
        derived = bound_interval(bound, node)
        if derived is not None:
            properties.append(derived)
    properties = _merged(properties)
    if not aim.leave:
        return properties
    out = []
    for prop in properties:
        if prop.path[0] == KG.location:
            incomplete.add(f"no moves take {short(node.id)} out of a place a goal part counts")
            continue
        out.append(replace(prop, variation=Negation(prop.variation), required=False))
    return tuple(out)
