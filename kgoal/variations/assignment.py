"""Assigning goal parts to distinct entities when relations tie parts together.

Without relations, which entity meets which part is a bipartite matching (`matching.py`), solved
in polynomial time. A relation ("the cup's reference is the entity matched to the saucer part")
makes the choice for one part depend on the choice for another, so the assignment becomes a
constraint satisfaction problem. It is solved exactly here:

* A part that needs n distinct entities (capacity n) becomes n unit *slots*; slots of one part
  take their entities in candidate order (symmetry breaking, so each set is tried once).
* The slots that take part in a relation ("linked") are chosen by backtracking, the slot with
  the fewest candidates left first. After each choice, forward checking removes the chosen
  entity from every other linked slot's candidates and keeps only the entities a relation with
  the chosen one allows; a slot left with none undoes the choice.
* Every choice is then tested with a maximum bipartite matching of all slots still open (linked
  ones with their filtered candidates, unlinked ones with theirs, the entities already chosen
  removed): when no matching covers them, no completion exists and the choice is undone. The
  unlinked slots are never enumerated; the final matching assigns them.

Worst case: the linked slots' candidate lists multiplied together (exponential in the number of
linked slots), each node costing one matching, O(slots x edges). Goals link a handful of parts,
and forward checking leaves one or two candidates per slot in practice. `minimal_conflict`
explains an infeasible problem by a minimal set of relations that cannot all hold (removing any
one of them makes it solvable), found by deleting relations one at a time.
"""

from __future__ import annotations

from collections.abc import Callable, Hashable, Mapping, Sequence
from dataclasses import dataclass

from kgoal.model.errors import VariationError
from kgoal.variations.matching import maximum_matching

Part = Hashable
Entity = Hashable


@dataclass(frozen=True)
class Link:
    """A relation between two parts: every entity of `source` needs `allows(its entity, the
    target's entity)`. The target must be a part of capacity 1 (one matched entity)."""

    source: Part
    target: Part
    allows: Callable[[Entity, Entity], bool]


@dataclass(frozen=True)
class AssignmentProblem:
    """Parts with their candidate entities (in a fixed order), capacities and links."""

    candidates: Mapping[Part, Sequence[Entity]]
    links: tuple[Link, ...] = ()
    capacity: Mapping[Part, int] | None = None

    def __post_init__(self):
        for link in self.links:
            for end in (link.source, link.target):
                if end not in self.candidates:
                    raise VariationError(f"a relation names part {end!r}, which has no candidates list")
            if link.source == link.target:
                raise VariationError(f"part {link.source!r} is related to itself")
            if self.needs(link.target) != 1:
                raise VariationError(f"part {link.target!r} needs {self.needs(link.target)} entities; "
                                     "a relation must name a part matched to one entity")

    def needs(self, part: Part) -> int:
        return 1 if self.capacity is None else self.capacity.get(part, 1)

    def without(self, links: Sequence[Link]) -> AssignmentProblem:
        return AssignmentProblem(self.candidates, tuple(lk for lk in self.links if lk not in links),
                                 self.capacity)


def solve(problem: AssignmentProblem) -> dict[Part, tuple[Entity, ...]] | None:
    """Distinct entities for every part ({part: its entities, in candidate order}) meeting every
    link, or None when none exist."""
    slots = [(part, i) for part in problem.candidates for i in range(problem.needs(part))]
    if not problem.links:
        found = maximum_matching({slot: problem.candidates[slot[0]] for slot in slots})
        return _by_part(problem, found) if len(found) == len(slots) else None
    return _Search(problem, slots).run()


def minimal_conflict(problem: AssignmentProblem) -> tuple[Link, ...]:
    """A minimal set of links that cannot all hold together with distinct entities: dropping any
    one of them makes the problem solvable. Empty when the problem is solvable, or when it is
    not even without links (then the parts compete for entities, as `matching` explains)."""
    if solve(problem) is not None or solve(problem.without(problem.links)) is None:
        return ()
    kept = list(problem.links)
    for link in list(kept):
        trial = [lk for lk in kept if lk is not link]
        if solve(AssignmentProblem(problem.candidates, tuple(trial), problem.capacity)) is None:
            kept = trial
    return tuple(kept)


def _by_part(problem: AssignmentProblem, found: Mapping) -> dict[Part, tuple[Entity, ...]]:
    order = {part: {e: i for i, e in enumerate(c)} for part, c in problem.candidates.items()}
    out: dict[Part, list] = {part: [] for part in problem.candidates}
    for (part, _), entity in found.items():
        out[part].append(entity)
    return {part: tuple(sorted(es, key=order[part].__getitem__)) for part, es in out.items()}


class _Search:
    """The backtracking search of one problem (see the module docstring)."""

    def __init__(self, problem: AssignmentProblem, slots: list):
        self.problem = problem
        self.slots = slots
        self.linked = [s for s in slots if any(s[0] in (lk.source, lk.target) for lk in problem.links)]
        # per linked slot: (other slot, test(own entity, other's entity)) for every link touching it
        self.tests: dict = {s: [] for s in self.linked}
        for link in problem.links:
            target = (link.target, 0)
            for source in [s for s in self.linked if s[0] == link.source]:
                self.tests[source].append((target, lambda a, b, f=link.allows: f(a, b)))
                self.tests[target].append((source, lambda a, b, f=link.allows: f(b, a)))
        self.position = {part: {e: i for i, e in enumerate(c)} for part, c in problem.candidates.items()}

    def run(self) -> dict | None:
        domains = {s: list(self.problem.candidates[s[0]]) for s in self.linked}
        found = self._extend({}, domains)
        return None if found is None else _by_part(self.problem, found)

    def _extend(self, chosen: dict, domains: dict) -> dict | None:
        if not domains:
            return self._complete(chosen, domains)
        slot = min(domains, key=lambda s: (len(domains[s]), self.linked.index(s)))
        rest = {s: d for s, d in domains.items() if s != slot}
        for entity in domains[slot]:
            narrowed = self._forward(slot, entity, rest)
            if narrowed is None:
                continue
            taken = {**chosen, slot: entity}
            if self._complete(taken, narrowed, only_test=True) is None:
                continue
            result = self._extend(taken, narrowed)
            if result is not None:
                return result
        return None

    def _forward(self, slot, entity, domains: dict) -> dict | None:
        """The other linked slots' candidates once `slot` takes `entity`, or None if one has none."""
        part, index = slot
        tests = [(other, test) for other, test in self.tests[slot] if other in domains]
        rank = self.position[part][entity]
        narrowed = {}
        for other, values in domains.items():
            kept = [e for e in values if e != entity]
            if other[0] == part:  # slots of one part take entities in candidate order
                order = self.position[part]
                kept = [e for e in kept if (order[e] > rank) == (other[1] > index)]
            for tested, test in tests:
                if tested == other:
                    kept = [e for e in kept if test(entity, e)]
            if not kept:
                return None
            narrowed[other] = kept
        return narrowed

    def _complete(self, chosen: dict, domains: dict, only_test: bool = False) -> dict | None:
        """The chosen slots plus a matching of every open slot to unused entities, or None."""
        used = set(chosen.values())
        open_slots = {s: [e for e in (domains[s] if s in domains else self.problem.candidates[s[0]])
                          if e not in used]
                      for s in self.slots if s not in chosen}
        found = maximum_matching(open_slots)
        if len(found) < len(open_slots):
            return None
        return chosen if only_test else {**chosen, **found}
