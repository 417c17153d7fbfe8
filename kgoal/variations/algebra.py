"""The variation algebra (paper II-B): subsets of a ValueDomain as small immutable objects.

A variation is a set of values. Numbers are `Decimal` and compared exactly, so 0.1 + 0.2 is 0.3
and a bound written 0.28 means 0.28. Structure is kept as written (a union of two intervals
stays a union of two intervals) so that a goal file round-trips exactly; `normalize` gives the
canonical form (disjoint, merged intervals) that membership proofs, distances and planning use.

Each class names the ontology term it implements in `kind`. Membership of concepts and
instances needs the concept hierarchy, so `contains` takes an optional `Knowledge`.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Iterable
from dataclasses import dataclass, field
from decimal import Decimal
from typing import TYPE_CHECKING, Any

from rdflib import URIRef

from kgoal.model.errors import VariationError
from kgoal.model.terms import KG

if TYPE_CHECKING:
    from kgoal.model.environment import Node
    from kgoal.model.knowledge import Knowledge

Scalar = Decimal | bool | URIRef | str


def as_decimal(value: Any, what: str = "value") -> Decimal:
    """An exact Decimal from an int, str, Decimal or float (floats read by their repr)."""
    if isinstance(value, bool):
        raise VariationError(f"{what} {value!r} is a Boolean, not a number")
    if isinstance(value, Decimal):
        number = value
    elif isinstance(value, int | str):
        number = Decimal(value)
    elif isinstance(value, float):
        number = Decimal(repr(value))
    else:
        raise VariationError(f"{what} {value!r} is not a number")
    if not number.is_finite():
        raise VariationError(f"{what} {value!r} is not a finite number")
    return number


def same_value(a: Any, b: Any) -> bool:
    """Equality that never mixes kinds: True is not 1, and the IRI "x" is not the text "x"."""
    if isinstance(a, bool) or isinstance(b, bool):
        return type(a) is type(b) and a == b
    if isinstance(a, Decimal) or isinstance(b, Decimal):
        return isinstance(a, Decimal) and isinstance(b, Decimal) and a == b
    return type(a) is type(b) and a == b


def _is_number(value: Any) -> bool:
    return isinstance(value, Decimal) and not isinstance(value, bool)


class Variation(ABC):
    """A subset of a ValueDomain."""

    kind: URIRef = KG.Variation

    @abstractmethod
    def contains(self, value: Any, knowledge: Knowledge | None = None) -> bool:
        """Whether `value` is a member."""

    def __contains__(self, value: Any) -> bool:
        return self.contains(value)


# --- the generic kinds, valid for every ValueDomain ----------------------------------------


@dataclass(frozen=True)
class Empty(Variation):
    """kg:EmptyVariation — nothing is a member (a legal goal nothing satisfies)."""

    kind = KG.EmptyVariation

    def contains(self, value, knowledge=None) -> bool:
        return False


@dataclass(frozen=True)
class WholeDomain(Variation):
    """kg:WholeDomainVariation — every value is a member (the property is unconstrained)."""

    kind = KG.WholeDomainVariation

    def contains(self, value, knowledge=None) -> bool:
        return True


def _tagged(value: Any) -> tuple[str, Any]:
    """A value with its kind, for equality and hashing: in Python True == 1 == Decimal(1), and
    the IRI "x" equals the text "x"; as values of a ValueDomain they differ."""
    if isinstance(value, bool):
        return ("boolean", value)
    if isinstance(value, Decimal):
        return ("number", value)
    if isinstance(value, URIRef):
        return ("iri", str(value))
    return (type(value).__name__, value)


@dataclass(frozen=True, eq=False)
class Fixed(Variation):
    """kg:FixedVariation — exactly one value: a number, a Boolean, an IRI or a text."""

    value: Scalar
    kind = KG.FixedVariation

    def __eq__(self, other) -> bool:
        return isinstance(other, Fixed) and _tagged(self.value) == _tagged(other.value)

    def __hash__(self) -> int:
        return hash(("Fixed", _tagged(self.value)))

    def __post_init__(self):
        if isinstance(self.value, int | float) and not isinstance(self.value, bool):
            object.__setattr__(self, "value", as_decimal(self.value, "fixed value"))
        elif isinstance(self.value, Decimal):
            as_decimal(self.value, "fixed value")

    def contains(self, value, knowledge=None) -> bool:
        return same_value(self.value, value)


@dataclass(frozen=True)
class Interval(Variation):
    """kg:IntervalVariation — numbers between two bounds; `None` is an unbounded side.

    The subclass term in `kind` says which of closed, open, half-open or unbounded it is. An
    interval whose lower bound exceeds its upper bound is legal and empty.
    """

    lower: Decimal | None
    upper: Decimal | None
    lower_closed: bool = True
    upper_closed: bool = True

    def __post_init__(self):
        if self.lower is None and self.upper is None:
            raise VariationError(
                "an interval unbounded on both sides is the whole domain; use WholeDomain"
            )
        if self.lower is not None:
            object.__setattr__(self, "lower", as_decimal(self.lower, "lower bound"))
        else:
            object.__setattr__(self, "lower_closed", False)
        if self.upper is not None:
            object.__setattr__(self, "upper", as_decimal(self.upper, "upper bound"))
        else:
            object.__setattr__(self, "upper_closed", False)

    @property
    def kind(self) -> URIRef:  # type: ignore[override]
        if self.lower is None or self.upper is None:
            return KG.UnboundedIntervalVariation
        if self.lower_closed and self.upper_closed:
            return KG.ClosedIntervalVariation
        if not self.lower_closed and not self.upper_closed:
            return KG.OpenIntervalVariation
        return KG.LeftOpenIntervalVariation if not self.lower_closed else KG.RightOpenIntervalVariation

    def contains(self, value, knowledge=None) -> bool:
        if not _is_number(value):
            return False
        if self.lower is not None:
            if value < self.lower or (value == self.lower and not self.lower_closed):
                return False
        if self.upper is not None:
            if value > self.upper or (value == self.upper and not self.upper_closed):
                return False
        return True


def closed(lower: Any, upper: Any) -> Interval:
    return Interval(lower, upper, True, True)


def open_interval(lower: Any, upper: Any) -> Interval:
    return Interval(lower, upper, False, False)


def at_least(lower: Any) -> Interval:
    return Interval(lower, None, True, False)


def at_most(upper: Any) -> Interval:
    return Interval(None, upper, False, True)


@dataclass(frozen=True, eq=False)
class FiniteSet(Variation):
    """kg:FiniteSetVariation — one of finitely many values."""

    values: frozenset
    kind = KG.FiniteSetVariation

    def __eq__(self, other) -> bool:
        return isinstance(other, FiniteSet) and self._members() == other._members()

    def __hash__(self) -> int:
        return hash(("FiniteSet", self._members()))

    def _members(self) -> frozenset:
        return frozenset(_tagged(v) for v in self.values)

    def __init__(self, values: Iterable[Any]):
        normalised = frozenset(
            as_decimal(v) if isinstance(v, int | float) and not isinstance(v, bool) else v
            for v in values
        )
        object.__setattr__(self, "values", normalised)

    def contains(self, value, knowledge=None) -> bool:
        return any(same_value(member, value) for member in self.values)


@dataclass(frozen=True)
class Union(Variation):
    """kg:UnionVariation — a member of any part (SHACL `sh:or`)."""

    parts: tuple[Variation, ...]
    kind = KG.UnionVariation

    def __init__(self, parts: Iterable[Variation]):
        object.__setattr__(self, "parts", tuple(parts))

    def contains(self, value, knowledge=None) -> bool:
        return any(part.contains(value, knowledge) for part in self.parts)


@dataclass(frozen=True)
class Intersection(Variation):
    """kg:IntersectionVariation — a member of every part (SHACL `sh:and`)."""

    parts: tuple[Variation, ...]
    kind = KG.IntersectionVariation

    def __init__(self, parts: Iterable[Variation]):
        object.__setattr__(self, "parts", tuple(parts))

    def contains(self, value, knowledge=None) -> bool:
        return all(part.contains(value, knowledge) for part in self.parts)


@dataclass(frozen=True)
class Negation(Variation):
    """kg:NegationVariation — everything but the part (SHACL `sh:not`); beyond the paper."""

    part: Variation
    kind = KG.NegationVariation

    def contains(self, value, knowledge=None) -> bool:
        return not self.part.contains(value, knowledge)


# --- ConceptValue ----------------------------------------------------------------------------


@dataclass(frozen=True)
class ConceptVariation(Variation):
    """A variation of an entity's ConceptValue.

    One concept without subconcepts is kg:ExactConceptVariation (the entity is typed with the
    concept itself), one concept with subconcepts is kg:SubconceptVariation (SHACL `sh:class`),
    several concepts are kg:ConceptSetVariation. The value is the set of the entity's asserted
    concepts; "exactly" means every asserted concept is one of those listed, as `sh:in` does.
    """

    concepts: frozenset[URIRef]
    include_subconcepts: bool = True

    def __init__(self, concepts: Iterable[URIRef] | URIRef, include_subconcepts: bool = True):
        if isinstance(concepts, URIRef):
            concepts = (concepts,)
        object.__setattr__(self, "concepts", frozenset(concepts))
        object.__setattr__(self, "include_subconcepts", include_subconcepts)
        if not self.concepts:
            raise VariationError("a concept variation needs at least one concept; use Empty")

    @property
    def kind(self) -> URIRef:  # type: ignore[override]
        if len(self.concepts) > 1:
            return KG.ConceptSetVariation
        return KG.SubconceptVariation if self.include_subconcepts else KG.ExactConceptVariation

    def contains(self, value, knowledge=None) -> bool:
        types = frozenset(value) if not isinstance(value, URIRef) else frozenset((value,))
        if not self.include_subconcepts:
            return bool(types) and types <= self.concepts
        if knowledge is None:
            raise VariationError("subconcept membership needs the concept hierarchy")
        return bool(knowledge.ancestors_of_all(types) & self.concepts)


# --- Location ----------------------------------------------------------------------------------

AXES = (KG.x, KG.y, KG.z)


@dataclass(frozen=True)
class BoxZone(Variation):
    """kg:BoxZoneVariation — a location on `reference` whose position lies in a box.

    The box is given per axis as a numeric variation of the pose relative to the reference; an
    axis left out is unconstrained. `reference=None` accepts any reference.
    """

    reference: URIRef | None
    x: Variation | None = None
    y: Variation | None = None
    z: Variation | None = None
    kind = KG.BoxZoneVariation

    def axes(self) -> list[tuple[URIRef, Variation]]:
        return [(a, v) for a, v in zip(AXES, (self.x, self.y, self.z), strict=True) if v is not None]

    def contains(self, value, knowledge=None) -> bool:
        reference, position = location_parts(value)
        if self.reference is not None and reference != self.reference:
            return False
        for axis, variation in self.axes():
            coordinate = position.get(axis)
            if coordinate is None or not variation.contains(coordinate, knowledge):
                return False
        return True


@dataclass(frozen=True)
class BallZone(Variation):
    """kg:BallZoneVariation — a location on `reference` within `radius` metres of `center`."""

    reference: URIRef | None
    center: tuple[Decimal, Decimal, Decimal]
    radius: Decimal
    kind = KG.BallZoneVariation

    def __post_init__(self):
        object.__setattr__(
            self, "center", tuple(as_decimal(c, "zone centre coordinate") for c in self.center)
        )
        radius = as_decimal(self.radius, "zone radius")
        if radius < 0:
            raise VariationError(f"zone radius {radius} is negative")
        object.__setattr__(self, "radius", radius)
        if len(self.center) != 3:
            raise VariationError("a zone centre has three coordinates")

    def squared_distance(self, position: dict[URIRef, Decimal]) -> Decimal | None:
        if any(position.get(a) is None for a in AXES):
            return None
        return sum(((position[a] - c) ** 2 for a, c in zip(AXES, self.center, strict=True)),
                   Decimal(0))

    def contains(self, value, knowledge=None) -> bool:
        reference, position = location_parts(value)
        if self.reference is not None and reference != self.reference:
            return False
        squared = self.squared_distance(position)
        return squared is not None and squared <= self.radius**2


def location_parts(value: Any) -> tuple[URIRef | None, dict[URIRef, Decimal]]:
    """(reference, {axis: coordinate}) of a location node; empty for anything else."""
    values = getattr(value, "values", None)
    if values is None:
        return None, {}
    references = values.get(KG.reference, ())
    reference = references[0] if references and isinstance(references[0], URIRef) else None
    poses = values.get(KG.pose, ())
    position: dict[URIRef, Decimal] = {}
    if poses and hasattr(poses[0], "values"):
        for axis in AXES:
            coords = poses[0].values.get(axis, ())
            if coords and _is_number(coords[0]):
                position[axis] = coords[0]
    return reference, position


# --- Instance, Collection, Environment --------------------------------------------------------


@dataclass(frozen=True)
class PropertyVariation:
    """A variation of the values reached from an instance by `path` (a property sequence).

    Every value on the path must be a member, as in SHACL; `required` also demands at least one
    value (`sh:minCount 1`), so an entity without the property is not silently accepted.
    """

    path: tuple[URIRef, ...]
    variation: Variation
    required: bool = True
    comment: str | None = field(default=None, compare=False)

    def __post_init__(self):
        if isinstance(self.path, URIRef):
            object.__setattr__(self, "path", (self.path,))
        if not self.path:
            raise VariationError("a property variation needs a property path")

    def contains(self, node: Node, knowledge: Knowledge | None = None) -> bool:
        values = node.values_at(self.path)
        if not values:
            return not (self.required or demands_a_value(self.variation))
        return all(self.variation.contains(v, knowledge) for v in values)


def demands_a_value(variation: Variation) -> bool:
    """A fixed IRI, Boolean or text is `sh:hasValue`, which fails when there is no value."""
    return isinstance(variation, Fixed) and not isinstance(variation.value, Decimal)


@dataclass(frozen=True)
class InstanceVariation(Variation):
    """kg:InstanceVariation — a concept variation plus variations of the concept's properties.

    `entity` pins one specific entity (`sh:hasValue` in the goal file); `iri` names the
    variation so that comparisons and assignments can refer to it.
    """

    iri: URIRef | None = None
    concept: Variation | None = None
    properties: tuple[PropertyVariation, ...] = ()
    entity: URIRef | None = None
    comment: str | None = field(default=None, compare=False)
    kind = KG.InstanceVariation

    def __post_init__(self):
        # Shapes have no order in RDF: keep properties sorted so equal goals compare equal.
        ordered = sorted(self.properties, key=lambda p: tuple(map(str, p.path)))
        object.__setattr__(self, "properties", tuple(ordered))

    def contains(self, value: Node, knowledge=None) -> bool:
        if self.entity is not None and value.id != self.entity:
            return False
        if self.concept is not None and not self.concept.contains(value.types, knowledge):
            return False
        return all(p.contains(value, knowledge) for p in self.properties)


def _element_key(element: InstanceVariation) -> tuple[bool, str]:
    return (element.iri is None, str(element.iri) if element.iri is not None else repr(element))


@dataclass(frozen=True)
class CollectionTypeA(Variation):
    """kg:CollectionVariationTypeA — every element variation met by a *different* element."""

    elements: tuple[InstanceVariation, ...]
    kind = KG.CollectionVariationTypeA

    def __init__(self, elements: Iterable[InstanceVariation]):
        # A type-A variation is a set: a canonical order makes equal goals equal.
        object.__setattr__(self, "elements", tuple(sorted(elements, key=_element_key)))

    def contains(self, value: Iterable[Node], knowledge=None) -> bool:
        from kgoal.variations.matching import maximum_matching

        nodes = list(value)
        edges = {
            i: [n.id for n in nodes if element.contains(n, knowledge)]
            for i, element in enumerate(self.elements)
        }
        return len(maximum_matching(edges)) == len(self.elements)


@dataclass(frozen=True)
class EnvironmentVariation(Variation):
    """kg:EnvironmentVariation / kg:Goal — a type-A variation of the environment's entities."""

    iri: URIRef | None
    entities: CollectionTypeA
    comment: str | None = field(default=None, compare=False)
    kind = KG.Goal

    @property
    def instance_variations(self) -> tuple[InstanceVariation, ...]:
        return self.entities.elements

    def contains(self, value, knowledge=None) -> bool:
        return self.entities.contains(value.entities.values(), knowledge)


Goal = EnvironmentVariation
