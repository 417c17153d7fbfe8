"""Universals anchored to a part: "every plate is inside the cabinet matched to Part1" (form 6
inside form 5, BDDL's `(exists ?c (forall ?p (inside ?p ?c)))`).

The universal's requirement names a one-entity part by `sh:node` on ( kg:location kg:reference );
as everywhere in kgoal that means the very entity matched to it (SHACL reads "some entity
satisfying the part", which the exact reading implies). Such a universal is a condition on which
entity the part takes: `e` may be taken when every entity of the scope that meets the rest of the
requirement refers to `e` (the others fail the universal whatever the part takes). So the goal is
decided twice at most: with each anchored part's candidates narrowed so, and, when that fails,
without, for the explanation; then each anchored universal is judged against the entity its
part took. `reference` (entity -> the entity its location refers to, or None) comes from the
caller, which has the environment.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass

from rdflib import URIRef

from kgoal.model.environment import Node
from kgoal.model.errors import GoalFormatError
from kgoal.model.knowledge import short
from kgoal.variations.parts import Decision, GoalPart, decide, part_indices
from kgoal.variations.relations import REFERENCE_PATH, MatchedReference

Reference = Callable[[URIRef], URIRef | None]


@dataclass(frozen=True)
class UniversalAnchor:
    """Part `universal` (an index into the goal's counted and universal parts) names, in its
    anchored shape (evaluated index `shape`, the scope just before it), the entity matched to
    the one-entity part `target` (an index into the goal's instance variations)."""

    universal: int
    shape: int
    target: int
    variation: MatchedReference


def relates(variation) -> bool:
    """Whether an instance variation ties its entity to the entity matched to another part."""
    return bool(variation.relations) or any(isinstance(p.variation, MatchedReference)
                                            for p in variation.properties)


def universal_anchors(elements: Sequence, parts: Sequence[GoalPart],
                      source: str | None = None) -> tuple[UniversalAnchor, ...]:
    """The anchors of a goal's parts (`elements`: its one-entity parts' instance variations),
    refusing the relations kgoal does not read: from a counted part or a universal's scope,
    next to another part, or to a shape that is not a one-entity part."""
    index = {e.iri: i for i, e in enumerate(elements) if e.iri is not None}
    found: list[UniversalAnchor] = []
    for j, (part, start) in enumerate(zip(parts, part_indices(len(elements), parts), strict=True)):
        iri = getattr(part, "iri", None)
        named = short(iri) if iri is not None else f"the goal's counted or universal part {j + 1}"
        for k, shape in enumerate(part.shapes):
            if not relates(shape):
                continue
            if k != part.anchored_shape:
                raise GoalFormatError(f"{named} relates a counted part, or a universal's scope, to "
                                      "another part; kgoal reads a relation from a one-entity part "
                                      "or from a universal's requirement", file=source)
            if shape.relations:
                raise GoalFormatError(f"{named}'s requirement is next to another part; a universal's "
                                      "requirement may name a part only as its location's "
                                      "reference", file=source)
            for p in shape.properties:
                if not isinstance(p.variation, MatchedReference):
                    continue
                target = index.get(p.variation.part)
                if target is None:
                    raise GoalFormatError(
                        f"{named}'s requirement relates to {short(p.variation.part)}, which is not "
                        "a one-entity part of the goal (a universal names one matched entity)",
                        file=source, term=str(p.variation.part))
                found.append(UniversalAnchor(j, start + k, target, p.variation))
    return tuple(found)


def narrowed(members: Sequence[Sequence[URIRef]], anchors: Sequence[UniversalAnchor],
             reference: Reference) -> list[list[URIRef]]:
    """`members` with each anchored part's candidates kept to the entities every entity of the
    universal's scope that meets the rest of its requirement refers to."""
    out = [list(m) for m in members]
    for anchor in anchors:
        meeting = set(members[anchor.shape])
        refs = {reference(x) for x in members[anchor.shape - 1] if x in meeting}
        if refs:
            out[anchor.target] = [e for e in out[anchor.target] if refs == {e}]
    return out


def anchored(members: Sequence[Sequence[URIRef]], anchors: Sequence[UniversalAnchor],
             matching: Mapping[int, Sequence[URIRef]], reference: Reference) -> list[list[URIRef]]:
    """`members` with each anchored requirement kept to the entities that refer to the entity
    matched to its part (all of them while the part is unmet: that is the goal's reason)."""
    out = [list(m) for m in members]
    for anchor in anchors:
        taken = matching.get(anchor.target)
        if taken:
            out[anchor.shape] = [x for x in out[anchor.shape] if reference(x) == taken[0]]
    return out


def decide_anchored(elements: int, parts: Sequence[GoalPart], members: Sequence[Sequence[URIRef]],
                    shared: bool, anchors: Sequence[UniversalAnchor], reference: Reference,
                    assign: Callable[[list[list[URIRef]]], tuple[Decision, object]]
                    ) -> tuple[Decision, object, list[list[URIRef]]]:
    """The decision with the anchors met, what `assign` (members -> decision without anchors,
    and whatever came with it) gave with it, and the members it was taken on."""
    members = [list(m) for m in members]
    if not anchors:
        return (*assign(members), members)
    trial = narrowed(members, anchors, reference)
    decision, extra = assign(trial)
    if decision.holds:
        members = trial
    else:  # unmet either way: the universals then say which entities refer elsewhere
        decision, extra = assign(members)
    final = decide(elements, parts, anchored(members, anchors, decision.matching, reference),
                   shared, decision.matching)
    return final, extra, members


def reference_in(nodes: Mapping[URIRef, Node]) -> Reference:
    """`reference` over the environment's entity nodes (by IRI): the one entity an entity's
    location refers to, or None."""
    def reference(entity: URIRef) -> URIRef | None:
        refs = nodes[entity].values_at(REFERENCE_PATH)
        return refs[0] if len(refs) == 1 and isinstance(refs[0], URIRef) else None
    return reference
