"""The difference of two environment states (before and after a demonstration).

Value-vs-value comparisons per entity and property, with the sub-data a person asks about: a
location change says whether the reference changed and how far the pose moved.
"""

from __future__ import annotations

from dataclasses import dataclass
from decimal import Decimal

from rdflib import URIRef

from kgoal.check.comparison import Comparison, compare_values
from kgoal.model.environment import Environment
from kgoal.model.errors import KGoalError
from kgoal.model.knowledge import Knowledge, local, short
from kgoal.model.terms import KG
from kgoal.variations.values import AXES, location_parts


@dataclass(frozen=True)
class PropertyChange:
    """One property of one entity that differs; `moved` and `reference_changed` for locations."""

    entity: URIRef
    prop: URIRef
    before: object
    after: object
    comparison: Comparison
    reference_changed: bool = False
    moved: Decimal | None = None  # metres, when the reference stayed

    def describe(self) -> str:
        name = local(self.prop)
        if self.prop == KG.location:
            if self.reference_changed:
                before, _ = location_parts(self.before)
                after, _ = location_parts(self.after)
                return f"moved from {short(before)} to {short(after)}" if before else \
                    f"placed on {short(after)}"
            return f"moved {self.moved} m"
        return f"{name} {_show(self.before)} → {_show(self.after)}"


@dataclass(frozen=True)
class EntityChange:
    entity: URIRef
    status: str  # changed | appeared | disappeared
    concepts: frozenset[URIRef]
    changes: tuple[PropertyChange, ...] = ()

    def change(self, prop: URIRef) -> PropertyChange | None:
        return next((c for c in self.changes if c.prop == prop), None)


@dataclass(frozen=True)
class Difference:
    before: Environment
    after: Environment
    entities: tuple[EntityChange, ...]
    unchanged: tuple[URIRef, ...]


def _show(value) -> str:
    if value is None:
        return "nothing"
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, URIRef):
        return short(value)
    return str(value)


def difference(before: Environment, after: Environment, knowledge: Knowledge) -> Difference:
    """What the demonstration changed; an error when the two states share no entity at all."""
    shared = set(before.entities) & set(after.entities)
    if not shared:
        raise KGoalError(f"{after.source or 'the after state'} and {before.source or 'the before state'} "
                         "share no entity; are they states of the same environment?",
                         file=after.source)
    changes = []
    unchanged = []
    for iri in dict.fromkeys([*before.entities, *after.entities]):
        if iri not in after.entities:
            changes.append(EntityChange(iri, "disappeared", before.entities[iri].types))
            continue
        node = after.entities[iri]
        if iri not in before.entities:
            changes.append(EntityChange(iri, "appeared", node.types))
            continue
        old = before.entities[iri]
        found = []
        for prop in dict.fromkeys([*old.values, *node.values]):
            a, b = old.value(prop), node.value(prop)
            comparison = compare_values(a, b, knowledge, (prop,))
            if comparison.holds:
                continue
            found.append(_property_change(iri, prop, a, b, comparison))
        if found:
            changes.append(EntityChange(iri, "changed", node.types, tuple(found)))
        else:
            unchanged.append(iri)
    return Difference(before, after, tuple(changes), tuple(unchanged))


def _property_change(iri, prop, a, b, comparison) -> PropertyChange:
    if prop != KG.location:
        return PropertyChange(iri, prop, a, b, comparison)
    ref_a, pos_a = location_parts(a)
    ref_b, pos_b = location_parts(b)
    if ref_a != ref_b:
        return PropertyChange(iri, prop, a, b, comparison, reference_changed=True)
    squared = sum(((pos_b.get(x, Decimal(0)) - pos_a.get(x, Decimal(0))) ** 2 for x in AXES), Decimal(0))
    return PropertyChange(iri, prop, a, b, comparison, moved=squared.sqrt().quantize(Decimal("0.001")))
