"""Checking a goal whose parts are related: which pairs of entities meet each relation, the
assignment that meets them all (`variations.assignment`), and why none exists.

A matched reference holds for (a, b) when a's location refers to b; next to within d when both
have a pose and their frames in the world (`world.layout.WorldFrames`) are at most d apart.
Where the two poses are given in one frame (the same reference, or one entity's pose relative
to the other) the distance is computed exactly from the decimals, as the goal's SPARQL query
computes it, so a pose a hair beyond d is beyond d for every engine; through a chain of frames
it is computed in floating point.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from decimal import Context, Decimal, localcontext

from rdflib import URIRef

from kgoal.model.environment import Environment, Node
from kgoal.model.knowledge import Knowledge, short
from kgoal.model.terms import KG
from kgoal.variations.assignment import AssignmentProblem, Link, minimal_conflict, solve
from kgoal.variations.comparison import Comparison
from kgoal.variations.parts import Decision, GoalPart, decide, part_candidates
from kgoal.variations.relations import MatchedReference, PartRelation
from kgoal.variations.values import AXES, location_parts
from kgoal.world.layout import LayoutError, WorldFrames, no_pose

DISTANCE_PLACES = Decimal("0.001")  # metres shown in a next-to reason
EXACT = Context(prec=200)  # digits enough for the squares of any coordinates a file gives exactly


@dataclass(frozen=True)
class RelatedAssignment:
    """The entities matched to the parts (a part left out is unmet) and, per part that is the
    source of a relation, the Relation comparisons saying whether and why its relations hold."""

    matching: dict[int, URIRef]
    reasons: dict[int, tuple[Comparison, ...]]
    entities: dict[int, tuple[URIRef, ...]] = field(default_factory=dict)  # all of a part's, in order


class _Pairs:
    """Whether an entity stands in a relation to another, and the reason in words."""

    def __init__(self, env: Environment, knowledge: Knowledge):
        self.env = env
        self.knowledge = knowledge
        self.world = WorldFrames(env, knowledge)
        self._where: dict[URIRef, tuple | str] = {}

    def reference(self, entity: URIRef) -> URIRef | None:
        loc = self.env.entities[entity].value(KG.location)
        ref = loc.value(KG.reference) if isinstance(loc, Node) else None
        return ref if isinstance(ref, URIRef) else None

    def where(self, entity: URIRef) -> tuple | str:
        """The entity's position in the world, or why it has none."""
        if entity not in self._where:
            loc = self.env.entities[entity].value(KG.location)
            if not isinstance(loc, Node):
                self._where[entity] = f"{short(entity)} has no location, so no pose"
            elif not isinstance(loc.value(KG.pose), Node):
                self._where[entity] = no_pose(entity, loc, self.knowledge)
            elif missing := [short(a) for a in AXES if a not in location_parts(loc)[1]]:
                self._where[entity] = f"{short(entity)}'s pose gives no {', '.join(missing)}"
            else:
                try:
                    self._where[entity] = self.world.frame(entity)[0]
                except LayoutError as error:
                    self._where[entity] = str(error)
        return self._where[entity]

    def distance(self, a: URIRef, b: URIRef) -> Decimal | float | str:
        """Metres between a and b: exact where one frame holds both poses, else through the
        world frames; a sentence when either has no pose."""
        pa, pb = self.where(a), self.where(b)
        if isinstance(pa, str):
            return pa
        if isinstance(pb, str):
            return pb
        squared = self._exact_squared(a, b)
        if squared is None:
            return math.dist(pa, pb)
        with localcontext(EXACT):
            return squared.sqrt()

    def _exact_squared(self, a: URIRef, b: URIRef) -> Decimal | None:
        """The squared distance from the decimals when both poses are in one frame."""
        (ra, pa), (rb, pb) = (location_parts(self.env.entities[e].value(KG.location)) for e in (a, b))
        with localcontext(EXACT):
            if ra == rb:
                return sum((pa[axis] - pb[axis]) ** 2 for axis in AXES)
            if ra == b:
                return sum(pa[axis] ** 2 for axis in AXES)
            if rb == a:
                return sum(pb[axis] ** 2 for axis in AXES)
        return None

    def test(self, variation) -> Callable[[URIRef, URIRef], bool]:
        if isinstance(variation, MatchedReference):
            return lambda a, b: self.reference(a) == b
        limit = variation.within
        with localcontext(EXACT):
            squared_limit = limit * limit

        def near(a, b):
            if isinstance(self.where(a), str) or isinstance(self.where(b), str):
                return False
            squared = self._exact_squared(a, b)
            return squared <= squared_limit if squared is not None else self.distance(a, b) <= limit
        return near

    def shown(self, d: Decimal | float, within: Decimal) -> Decimal:
        """A distance as a reason prints it: to the millimetre, unless that would print the
        limit itself for a distance beyond it."""
        exact = d if isinstance(d, Decimal) else Decimal(repr(d))
        rounded = exact.quantize(DISTANCE_PLACES)
        return exact.normalize() if rounded <= within < exact else rounded

    def why_not(self, variation, a: URIRef, targets: Sequence[URIRef], target: str) -> str:
        """Why `a` meets the relation with none of `targets`, the candidates of part `target`."""
        whom = (f"the entity matched to {target} ({short(targets[0])})" if len(targets) == 1
                else f"one of {target}'s candidates ({', '.join(short(t) for t in targets)})")
        if isinstance(variation, MatchedReference):
            ref = self.reference(a)
            if ref is None:
                return f"{short(a)} has no location reference, so it does not stand on {whom}"
            return f"{short(a)}'s reference is {short(ref)}, not {whom}"
        if isinstance(self.where(a), str):
            return (f"{self.where(a)}; an entity without a pose cannot be within "
                    f"{variation.within} m of anything")
        if len(targets) != 1:
            return f"{short(a)} is not within {variation.within} m of {whom}"
        d = self.distance(a, targets[0])
        if isinstance(d, str):
            return f"{d}; so {short(a)} cannot be within {variation.within} m of it"
        return (f"{short(a)} is {self.shown(d, variation.within)} m from {whom}, farther than "
                f"{variation.within} m")

    def why(self, variation, a: URIRef, b: URIRef, target: str) -> str:
        """Why the relation holds for (a, b)."""
        if isinstance(variation, MatchedReference):
            return f"{short(a)}'s reference {short(b)} is the entity matched to {target}"
        shown = self.shown(self.distance(a, b), variation.within)
        return (f"{short(a)} is {shown} m from {short(b)}, the entity matched to {target} "
                f"(within {variation.within} m)")


def assign_related(env: Environment, knowledge: Knowledge, candidates: Mapping[int, Sequence[URIRef]],
                   relations: Sequence[PartRelation], names: Sequence[str], ids: Sequence[str],
                   shown: int | None = 3, capacity: Mapping[int, int] | None = None
                   ) -> RelatedAssignment | None:
    """The assignment meeting every relation, or (when none exists) the parts left unmet by a
    minimal set of relations that cannot hold together, each explained by every candidate that
    fails it (answers bound how many they show), or by the first `shown` pairs that meet it.
    None when the parts cannot be met by distinct entities even without relations: then the
    relations are not the reason, and the matching's explanation stands. `names` are the parts
    as messages name them, `ids` as the reasons tree does; `capacity` the parts that need
    several distinct entities (a relation's target needs one)."""
    pairs = _Pairs(env, knowledge)
    links = {r: Link(r.source, r.target, pairs.test(r.variation)) for r in relations}
    by_link = {link: r for r, link in links.items()}
    problem = AssignmentProblem(candidates, tuple(links.values()), capacity)
    if solve(problem.without(problem.links)) is None:
        return None
    removed: list[Link] = []
    current = problem
    conflicts: dict[Link, tuple[Link, ...]] = {}
    while (solution := solve(current)) is None:
        *others, dropped = minimal_conflict(current)  # one part gives way; the rest are met
        conflicts[dropped] = tuple(others)
        removed.append(dropped)
        current = current.without([dropped])
    unmet = {link.source for link in removed}
    chosen = {part: entities for part, entities in solution.items() if part not in unmet}
    matching = {part: entities[0] for part, entities in chosen.items()}
    reasons: dict[int, list[Comparison]] = {}
    for relation in relations:
        link = links[relation]
        target = names[relation.target]
        b = matching.get(relation.target)
        if link in removed:
            conflict = [by_link[lk] for lk in conflicts[link]]
            comparison = _failing(pairs, relation, candidates, names, ids, conflict, shown)
            reasons.setdefault(relation.source, []).append(comparison)
            continue
        for a in chosen.get(relation.source, ()):  # each entity of a part that needs several
            reasons.setdefault(relation.source, []).append(Comparison(
                "Relation", True, value=a, target=b, entity=a, variation=ids[relation.source],
                message=pairs.why(relation.variation, a, b, target)))
    return RelatedAssignment(matching, {k: tuple(v) for k, v in reasons.items()}, chosen)


def _failing(pairs: _Pairs, relation: PartRelation, candidates, names, ids, conflict,
             shown: int | None) -> Comparison:
    source, target, source_id = names[relation.source], names[relation.target], ids[relation.source]
    test = pairs.test(relation.variation)
    sources, targets = candidates[relation.source], candidates[relation.target]
    meeting = [(a, c) for a in sources for c in targets if a != c and test(a, c)]
    words = relation.describe(names)
    if not meeting:
        reasons = tuple(Comparison("Relation", False, value=a, entity=a, variation=source_id,
                                   message=pairs.why_not(relation.variation, a, targets, target))
                        for a in sources)
        message = f"no candidate of {source} meets the relation ({words})"
        return Comparison("Relation", False, variation=source_id, target=ids[relation.target],
                          reasons=reasons, message=message)
    listed = meeting if shown is None else meeting[:shown]
    shown_pairs = ", ".join(f"{short(a)} with {short(c)}" for a, c in listed)
    more = f" and {len(meeting) - len(listed)} more" if len(meeting) > len(listed) else ""
    with_others = ("; it cannot hold together with "
                   + "; ".join(r.describe(names) for r in conflict)) if conflict else ""
    message = (f"the relation ({words}) holds only for {shown_pairs}{more}, and "
               f"no choice among them leaves distinct entities for every part{with_others}")
    return Comparison("Relation", False, variation=source_id, target=ids[relation.target],
                      message=message)


def related_decision(env: Environment, knowledge: Knowledge, elements: int, parts: Sequence[GoalPart],
                     relations: Sequence[PartRelation], members: Sequence[Sequence[URIRef]],
                     shared: bool, names: Sequence[str], ids: Sequence[str], shown: int | None = 0
                     ) -> tuple[Decision, RelatedAssignment | None]:
    """A goal with counted or universal parts decided on its shapes' members, with the relations
    between its one-entity parts met by one assignment together with the counted parts'
    capacities; and that assignment (None without relations). The check and the planner's goal
    test both decide so."""
    if not relations:
        return decide(elements, parts, members, shared), None
    candidates, capacity = part_candidates(elements, parts, members)
    related = assign_related(env, knowledge, candidates, relations, names, ids, shown, capacity)
    matching = {i: list(e) for i, e in related.entities.items()} if related else None
    return decide(elements, parts, members, shared, matching), related
