"""What a goal part beyond "one entity of its own" must say, and how a goal with such parts is
decided (the kinds themselves are in `quantifiers`).

A part names the instance variations the engines evaluate for it (`shapes`), how many entities
of its own it takes from the matching (`capacity`), and judges itself on what the matching gave
it and on the members of its shapes (`judge`). One b-matching serves the one-entity parts and
every part's capacity together, so no entity counts for two parts.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

from rdflib import URIRef

from kgoal.variations.matching import b_matching, shared_matching


class GoalPart(ABC):
    """A counted or universal part of a goal (`kgoal.variations.quantifiers`)."""

    anchored_shape: int | None = None
    """The index in `shapes` of the one shape that may name the entity matched to a one-entity
    part (a universal's requirement, `anchors.py`), or None: the part names no other part."""

    @property
    @abstractmethod
    def shapes(self) -> tuple:
        """The instance variations (`instances.InstanceVariation`) whose members decide the
        part, in a fixed order."""

    @property
    @abstractmethod
    def capacity(self) -> int:
        """How many distinct entities of its own the part takes (0: it matches none)."""

    @abstractmethod
    def judge(self, matched: Sequence[URIRef], members: Sequence[Sequence[URIRef]]) -> Any:
        """The part's verdict (with `.holds`): `matched` from the matching, `members` of each
        of `shapes`."""

    @abstractmethod
    def key(self) -> tuple:
        """A canonical order among a goal's parts (RDF has none), so equal goals are equal."""


@dataclass(frozen=True)
class Decision:
    """A goal decided on the members of its evaluated shapes.

    `matching` maps each evaluated index that takes entities (a one-entity part, or the first
    shape of a part with a capacity) to its matched entities, all distinct; `verdicts` has one
    verdict per part, in the goal's order; `candidates` are the members each matched index
    could take (where a Hall-condition reason starts)."""

    matching: dict[int, list[URIRef]]
    candidates: dict[int, list[URIRef]]
    verdicts: tuple[Any, ...]
    elements: int

    @property
    def holds(self) -> bool:
        return (all(self.matching.get(i) for i in range(self.elements))
                and all(v.holds for v in self.verdicts))


def part_indices(elements: int, parts: Sequence[GoalPart]) -> list[int]:
    """The evaluated index of each part's first shape (the goal's `evaluated` order)."""
    out, offset = [], elements
    for part in parts:
        out.append(offset)
        offset += len(part.shapes)
    return out


def part_candidates(elements: int, parts: Sequence[GoalPart], members: Sequence[Sequence[URIRef]]
                    ) -> tuple[dict[int, list[URIRef]], dict[int, int]]:
    """What the matching assigns: each one-entity part and each part with a capacity (by its
    first shape's index), with their candidates, and the capacities."""
    candidates = {i: list(members[i]) for i in range(elements)}
    capacities: dict[int, int] = {}
    for part, start in zip(parts, part_indices(elements, parts), strict=True):
        if part.capacity:
            candidates[start] = list(members[start])
            capacities[start] = part.capacity
    return candidates, capacities


def decide(elements: int, parts: Sequence[GoalPart], members: Sequence[Sequence[URIRef]],
           shared: bool = False, matching: dict[int, list[URIRef]] | None = None) -> Decision:
    """Decide a goal: `members[i]` are the entities in evaluated shape i, the first `elements`
    of them the one-entity parts. `shared`: the parts may share entities (kg:partsMayShare),
    so each takes members of its own shapes whatever the others take. `matching`: an
    assignment found elsewhere (one meeting relations between parts) instead of the b-matching."""
    candidates, capacities = part_candidates(elements, parts, members)
    starts = part_indices(elements, parts)
    if matching is None:
        matching = (shared_matching if shared else b_matching)(candidates, capacities)
    verdicts = tuple(part.judge(matching.get(start, ()), members[start:start + len(part.shapes)])
                     for part, start in zip(parts, starts, strict=True))
    return Decision(matching, candidates, verdicts, elements)
