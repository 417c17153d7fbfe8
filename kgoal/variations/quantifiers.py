"""Counting and universal parts of a goal (issue 18): at least n, at most m, exactly, between,
none, and every.

A plain goal part asks for one entity of its own (`sh:qualifiedMinCount 1`); the parts here ask
for more than that, each in plain SHACL on the goal's `kg:hasEntity` path:

* `CountedPart` - `sh:qualifiedMinCount n` and/or `sh:qualifiedMaxCount m` on an instance
  variation V. The minimum is met by n *distinct* entities, distinct also from the entities
  matched to the goal's other parts (V gets capacity n in a b-matching); the maximum is SHACL's
  count of the environment's entities in V, with no matching involved. `none` is a maximum of 0.
* `Universal` - `sh:qualifiedValueShape [ sh:and ( S [ sh:not R ] ) ] ; sh:qualifiedMaxCount 0`:
  no entity of scope S fails requirement R, i.e. every entity in S satisfies R (an empty scope
  satisfies it).

They are structure, not values: membership needs the whole environment, so the engines evaluate
the instance variations they hold (`shapes`) and `parts.decide` judges each part on the members
found (`CountVerdict`, `UniversalVerdict`).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from enum import Enum

from rdflib import BNode, Literal, URIRef
from rdflib.namespace import SH

from kgoal.model.errors import VariationError
from kgoal.model.knowledge import short
from kgoal.model.terms import KG
from kgoal.variations.base import ShapeSink
from kgoal.variations.instances import InstanceVariation
from kgoal.variations.parts import GoalPart


class Quantifier(Enum):
    """How many entities a goal part asks for."""

    SOME = "some"
    AT_LEAST = "at least"
    AT_MOST = "at most"
    EXACTLY = "exactly"
    BETWEEN = "between"
    NONE = "none"
    EVERY = "every"


def _count(value, name: str) -> int:
    if isinstance(value, bool) or not isinstance(value, int):
        raise VariationError(f"{name} must be a whole number, not {value!r}")
    if value < 0:
        raise VariationError(f"{name} {value} is negative")
    return value


def _node(sink: ShapeSink, variation: InstanceVariation):
    return sink.variation(variation, variation.iri if variation.iri is not None else BNode())


def _entity_shape(sink: ShapeSink, goal_node) -> BNode:
    shape = BNode()
    sink.add(goal_node, SH.property, shape)
    sink.add(shape, SH.path, KG.hasEntity)
    return shape


@dataclass(frozen=True)
class CountedPart(GoalPart):
    """A goal part with a count: at least `least` distinct entities in `variation` (matched, as
    every part's entities are, to no other part), and at most `most` entities of the environment
    in it (None: no maximum).

    `least` 1 with no maximum is a plain part; the goal reader keeps those as the type-A
    collection's elements, so a CountedPart always says more than "some".
    """

    variation: InstanceVariation
    least: int = 0
    most: int | None = None

    def __post_init__(self):
        if not isinstance(self.variation, InstanceVariation):
            raise VariationError("a counted part counts the entities of an instance variation")
        least = _count(self.least, "the least count")
        most = None if self.most is None else _count(self.most, "the most count")
        if most is None and least == 0:
            raise VariationError("a counted part needs a least count of 1 or more, or a most count")
        if most is not None and most < least:
            raise VariationError(f"a counted part asking for at least {least} and at most {most} "
                                 "entities can never be met")
        if most is None and least == 1:
            raise VariationError("at least 1 entity is a plain goal part (an InstanceVariation "
                                 "element), not a counted part")

    @property
    def quantifier(self) -> Quantifier:
        if self.most is None:
            return Quantifier.AT_LEAST
        if self.most == 0:
            return Quantifier.NONE
        if self.least == 0:
            return Quantifier.AT_MOST
        return Quantifier.EXACTLY if self.least == self.most else Quantifier.BETWEEN

    @property
    def shapes(self) -> tuple[InstanceVariation, ...]:
        return (self.variation,)

    @property
    def capacity(self) -> int:
        return self.least

    def judge(self, matched, members) -> CountVerdict:
        chosen = set(matched)  # in the environment's order, not the matching's
        return CountVerdict(self, tuple(e for e in members[0] if e in chosen), tuple(members[0]))

    def key(self) -> tuple:
        return part_key(self)

    @property
    def iri(self) -> URIRef | None:
        return self.variation.iri

    def count_text(self) -> str:
        q = self.quantifier
        if q is Quantifier.NONE:
            return "no"
        if q is Quantifier.BETWEEN:
            return f"between {self.least} and {self.most}"
        return f"{q.value} {self.least if q is not Quantifier.AT_MOST else self.most}"

    def noun(self) -> str:
        one = self.most == 1 and self.least in (0, 1)
        return "entity" if one else "entities"

    def describe(self) -> str:
        return f"{self.count_text()} {self.noun()} in [{self.variation.describe()}]"

    def write_shacl(self, sink: ShapeSink, goal_node) -> None:
        shape = _entity_shape(sink, goal_node)
        sink.add(shape, SH.qualifiedValueShape, _node(sink, self.variation))
        if self.least:
            sink.add(shape, SH.qualifiedMinCount, Literal(self.least))
        if self.most is not None:
            sink.add(shape, SH.qualifiedMaxCount, Literal(self.most))


@dataclass(frozen=True)
class Universal(GoalPart):
    """Every entity in `scope` satisfies `requirement`: written as "no entity is in scope and
    fails the requirement", `[ sh:and ( S [ sh:not R ] ) ] ; sh:qualifiedMaxCount 0`."""

    scope: InstanceVariation
    requirement: InstanceVariation
    iri: URIRef | None = None  # the sh:and node's IRI when the file names it

    def __post_init__(self):
        for role in ("scope", "requirement"):
            if not isinstance(getattr(self, role), InstanceVariation):
                raise VariationError(f"a universal's {role} is an instance variation")

    quantifier = Quantifier.EVERY

    @property
    def shapes(self) -> tuple[InstanceVariation, ...]:
        return (self.scope, self.requirement)

    capacity = 0
    anchored_shape = 1  # the requirement: "every plate is inside the cabinet matched to Part1"

    def judge(self, matched, members) -> UniversalVerdict:
        return universal_verdict(self, members[0], members[1])

    def key(self) -> tuple:
        return part_key(self)

    def describe(self) -> str:
        return f"every entity in [{self.scope.describe()}] satisfies [{self.requirement.describe()}]"

    def write_shacl(self, sink: ShapeSink, goal_node) -> None:
        shape = _entity_shape(sink, goal_node)
        pattern = self.iri if self.iri is not None else BNode()
        negation = BNode()
        sink.add(negation, SH["not"], _node(sink, self.requirement))
        sink.add(pattern, SH["and"], sink.list([_node(sink, self.scope), negation]))
        sink.add(shape, SH.qualifiedValueShape, pattern)
        sink.add(shape, SH.qualifiedMaxCount, Literal(0))


QuantifiedPart = CountedPart | Universal


def part_key(part: QuantifiedPart) -> tuple:
    """A canonical order for a goal's quantified parts (RDF has none), so equal goals are equal."""
    first = part.shapes[0]
    return (part.quantifier.value, first.iri is None, str(first.iri or ""), repr(part))


# --- verdicts: decided on the members an engine found ------------------------------------------


@dataclass(frozen=True)
class CountVerdict:
    """A counted part on one environment: the entities matched to its minimum (distinct from
    every other part's), every entity in its variation, and how far each count is off.

    `short` > 0: that many more matched entities are needed; `over` > 0: that many entities
    must leave the variation for the maximum to hold."""

    part: CountedPart
    matched: tuple[URIRef, ...]
    members: tuple[URIRef, ...]

    @property
    def short(self) -> int:
        return max(0, self.part.least - len(self.matched))

    @property
    def over(self) -> int:
        most = self.part.most
        return 0 if most is None else max(0, len(self.members) - most)

    @property
    def holds(self) -> bool:
        return self.short == 0 and self.over == 0


@dataclass(frozen=True)
class UniversalVerdict:
    """A universal on one environment: the entities in its scope, and those failing its
    requirement (each one a reason it does not hold; none in scope: it holds vacuously)."""

    part: Universal
    scope: tuple[URIRef, ...]
    failing: tuple[URIRef, ...]

    @property
    def holds(self) -> bool:
        return not self.failing

    @property
    def vacuous(self) -> bool:
        return not self.scope


def universal_verdict(part: Universal, scope: Sequence[URIRef], satisfying: Sequence[URIRef]
                      ) -> UniversalVerdict:
    meets = set(satisfying)
    return UniversalVerdict(part, tuple(scope), tuple(e for e in scope if e not in meets))


def names(entities: Sequence[URIRef], shown: int = 5) -> str:
    """`C1, C2 and 3 more`: the entities a reason is about, not all of thousands."""
    head = ", ".join(short(e) for e in entities[:shown])
    return head + (f" and {len(entities) - shown} more" if len(entities) > shown else "")

