"""Is an environment in a goal? The type-A comparison with its reasons (paper II-C, III-D step 1).

One engine run gives, for every instance variation, the entities that satisfy it; a maximum
matching then assigns variations to distinct entities. The reasons tree says, per variation,
which entity was assigned, or why each candidate fails, or that the qualifying entities are all
needed by competing variations.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from decimal import Decimal
from enum import Enum
from functools import cached_property

from rdflib import URIRef

from kgoal.check.comparison import Comparison, describe, domain_set, explain_instance, path_text
from kgoal.check.engines import CONCEPT, IDENTITY, MembershipReport, NativeEngine, ValidationEngine, Violation
from kgoal.model.collection import paused_collection
from kgoal.model.environment import Environment
from kgoal.model.knowledge import Knowledge, short
from kgoal.rdf.goals import GoalDocument
from kgoal.variations.anchors import decide_anchored, reference_in, universal_anchors
from kgoal.variations.extremes import Empty
from kgoal.variations.instances import InstanceVariation
from kgoal.variations.matching import b_competing_group, competing_group, maximum_matching
from kgoal.variations.parts import decide, part_indices
from kgoal.variations.quantifiers import CountedPart, CountVerdict, Universal, UniversalVerdict, names
from kgoal.variations.relations import part_relations
from kgoal.variations.spans import interval_set, is_numeric

BECAUSE = ", because "  # where a part's message turns from the verdict to its first reason

SHOWN_CANDIDATES = 3
"""How many of an unmet variation's closest candidates an answer explains by default (the text
and `--json` alike); the rest are counted by kind of failure."""


class CheckStatus(Enum):
    SATISFIED = "satisfied"
    UNSATISFIED = "unsatisfied"


@dataclass(frozen=True)
class VariationOutcome:
    """What happened to one instance variation."""

    index: int
    id: str
    variation: InstanceVariation
    entity: URIRef | None
    members: tuple[URIRef, ...]
    competitors: tuple[str, ...] = ()
    relations: tuple[Comparison, ...] = ()  # its relations to other parts, holding or not


@dataclass(frozen=True)
class PartOutcome:
    """What happened to one counted or universal part: its verdict, and `start`, the evaluated
    index of its first shape (a universal's requirement is `start + 1`)."""

    index: int
    id: str
    start: int
    verdict: CountVerdict | UniversalVerdict

    @property
    def part(self) -> CountedPart | Universal:
        return self.verdict.part

    @property
    def holds(self) -> bool:
        return self.verdict.holds


@dataclass(frozen=True)
class GoalDistance:
    """Variations not met, Boolean checks failing on their closest candidates, and the sum of
    those candidates' signed distances in absolute value (litres and metres)."""

    unmet: int
    failing: int
    gap: Decimal

    def to_json(self) -> dict:
        return {"unmet": self.unmet, "failing": self.failing, "gap": str(self.gap)}


@dataclass(frozen=True)
class CheckResult:
    status: CheckStatus
    environment: Environment
    goal: GoalDocument
    report: MembershipReport
    outcomes: tuple[VariationOutcome, ...]
    knowledge: Knowledge
    parts: tuple[PartOutcome, ...] = ()

    @property
    def satisfied(self) -> bool:
        return self.status is CheckStatus.SATISFIED

    @property
    def assignment(self) -> dict[str, str | None]:
        """The one-entity parts and their entity; counted and universal parts are in `matched`
        and `parts` (they have no single entity)."""
        return {o.id: (str(o.entity) if o.entity is not None else None) for o in self.outcomes}

    @property
    def matched(self) -> dict[str, list[str]]:
        """Every part that takes entities of its own, and the entities matched to it: each
        one-entity part, and each counted part with a least count (at most, none and every
        take none: they count or judge, they do not match)."""
        out = {o.id: [str(o.entity)] if o.entity is not None else [] for o in self.outcomes}
        for p in self.parts:
            if isinstance(p.verdict, CountVerdict) and p.part.least:
                out[p.id] = [str(e) for e in p.verdict.matched]
        return out

    def instance_comparison(self, index: int, entity: URIRef) -> Comparison:
        """The reasons an entity does (not) satisfy evaluated variation `index`, with the
        engine's results attached: each report result becomes (or confirms) one reason."""
        node = self._nodes[entity]
        base = explain_instance(node, self.goal.goal.evaluated[index], self.knowledge,
                                self.goal.variation_id(index))
        violations = self.report.violations_of(index, entity)
        return attach_violations(base, violations)

    @cached_property
    def _nodes(self):
        """The entities' nodes as the engines judged them (linked when the goal resolves
        entity IRIs, kgoal.variations.entities)."""
        return {n.id: n for n in self.goal.goal.nodes(self.environment)}

    @cached_property
    def reasons(self) -> Comparison:
        """The whole comparison tree: goal -> variations -> entities -> properties -> Booleans."""
        children = [self._variation_reasons(o) for o in self.outcomes]
        children += [self._part_reasons(p) for p in self.parts]
        holds = self.satisfied
        matched = sum(1 for o in self.outcomes if o.entity is not None)
        message = (f"all {len(self.outcomes)} instance variations met by distinct entities" if holds
                   else f"{matched} of {len(self.outcomes)} instance variations met by distinct "
                        "entities")
        if self.parts or self.goal.goal.shared:
            met = matched + sum(p.holds for p in self.parts)
            total = len(self.outcomes) + len(self.parts)
            how = "parts may share entities" if self.goal.goal.shared else "with distinct entities"
            message = (f"all {total} goal parts hold, {how}" if holds else
                       f"{met} of {total} goal parts hold, {how}")
        return Comparison("Environment", holds, value=self.environment.iri,
                          target=self.goal.goal.iri, reasons=tuple(children), message=message)

    def _variation_reasons(self, outcome: VariationOutcome) -> Comparison:
        if outcome.entity is not None:
            return Comparison("Assignment", True, value=outcome.entity, variation=outcome.id,
                              reasons=(self.instance_comparison(outcome.index, outcome.entity),
                                       *outcome.relations),
                              message=f"{short_id(outcome.id)} is met by {short(outcome.entity)}")
        unmet = [r for r in outcome.relations if not r.holds]
        if unmet:
            return unmet[0] if len(unmet) == 1 else Comparison(
                "Relation", False, variation=outcome.id, reasons=tuple(unmet),
                message="; ".join(r.message for r in unmet))
        if outcome.members:
            taken = ", ".join(short(e) for e in outcome.members)
            rivals = ", ".join(short_id(c) for c in outcome.competitors)
            reasons = tuple(
                Comparison("Taken", False, value=e, entity=e, variation=outcome.id,
                           message=f"{short(e)} satisfies it but is assigned to "
                                   f"{short_id(self._owner(e))}")
                for e in outcome.members)
            return Comparison(
                "Competition", False, variation=outcome.id, reasons=reasons,
                message=f"{short_id(outcome.id)} competes with {rivals} for the same "
                        f"entities ({taken}); each variation needs a different entity")
        impossible = unsatisfiable_because(outcome.variation, self.knowledge)
        if impossible is not None:
            return Comparison("Impossible", False, variation=outcome.id,
                              message=f"nothing can satisfy {short_id(outcome.id)}: {impossible}")
        return Comparison("Unmatched", False, variation=outcome.id,
                          reasons=self._candidate_reasons(outcome),
                          message=f"no entity satisfies {short_id(outcome.id)} "
                                  f"({describe(outcome.variation)})")

    def _candidate_reasons(self, outcome: VariationOutcome) -> tuple[Comparison, ...]:
        return self.candidate_reasons(outcome.index)

    def candidate_reasons(self, index: int, skip: frozenset = frozenset()) -> tuple[Comparison, ...]:
        """Why each candidate of evaluated variation `index` fails, closest first (entities in
        `skip` left out); entities excluded by identity or concept alone are grouped per concept
        (one line for 3 000 tables, not 3 000 lines)."""
        variation, variation_id = self.goal.goal.evaluated[index], self.goal.variation_id(index)
        candidates: list[Comparison] = []
        excluded: dict[tuple[str, frozenset], list[URIRef]] = {}
        for entity in self.environment.entities:
            if entity in skip:
                continue
            violations = self.report.violations_of(index, entity)
            aspects = [v.aspect for v in violations if v.aspect in (IDENTITY, CONCEPT)]
            if aspects:
                types = self.environment.entities[entity].types
                excluded.setdefault((aspects[0], types), []).append(entity)
            else:
                candidates.append(self.instance_comparison(index, entity))
        candidates.sort(key=_closeness)
        groups = []
        for (aspect, types), entities in excluded.items():
            concepts = ", ".join(sorted(short(t) for t in types))
            count = f"{len(entities)} entit{'y is' if len(entities) == 1 else 'ies are'}"
            if aspect == IDENTITY:
                message = f"{count} not {short(variation.entity)}"
            else:
                message = f"{count} {concepts}, not {describe(variation.concept)}"
            groups.append(Comparison("Excluded", False, value=tuple(entities), target=types,
                                     variation=variation_id, message=message))
        return (*candidates, *groups)

    def _part_reasons(self, outcome: PartOutcome) -> Comparison:
        verdict = outcome.verdict
        if isinstance(verdict, UniversalVerdict):
            return self._universal_reasons(outcome, verdict)
        return self._count_reasons(outcome, verdict)

    def _count_reasons(self, outcome: PartOutcome, verdict: CountVerdict) -> Comparison:
        """At least n: the entities matched, those taken by other parts, then the closest
        failing candidates; at most m: every entity in the variation, each with the comparisons
        that put it there. The distance is signed: entities still needed (+) or too many (-)."""
        part, index = verdict.part, outcome.start
        name = self._shape_name(index)
        count = f"{part.count_text()} {part.noun()} in {name}"
        reasons: list[Comparison] = [
            Comparison("Matched", True, value=e, entity=e, variation=outcome.id,
                       reasons=(self.instance_comparison(index, e),),
                       message=f"{short(e)} is matched to {name}") for e in verdict.matched]
        messages = []
        if verdict.short:
            taken = [e for e in verdict.members if e not in verdict.matched]
            found = f"only {names(verdict.matched)} {'does' if len(verdict.matched) == 1 else 'do'}" \
                if verdict.matched else "none does"
            messages.append(f"{found}, {verdict.short} short")
            if taken:
                owners = self._owners()
                rivals = sorted({owners.get(e, "?") for e in taken})
                reasons += [Comparison("Taken", False, value=e, entity=e, variation=outcome.id,
                                       message=f"{short(e)} is in {name} but is matched to "
                                               f"{short_id(owners.get(e, '?'))}") for e in taken]
                messages.append(f"{names(taken)} also {'is' if len(taken) == 1 else 'are'} but "
                                f"{'is' if len(taken) == 1 else 'are'} needed by "
                                + ", ".join(short_id(r) for r in rivals)
                                + "; each part needs entities of its own")
            reasons += [c for c in self.candidate_reasons(index, frozenset(verdict.members))]
        if verdict.over:
            reasons += [Comparison("Counted", False, value=e, entity=e, variation=outcome.id,
                                   reasons=(self.instance_comparison(index, e),),
                                   message=f"{short(e)} is in {name}")
                        for e in verdict.members if e not in verdict.matched]
            messages.append(f"{len(verdict.members)} {'is' if len(verdict.members) == 1 else 'are'}"
                            f" ({names(verdict.members)}), {verdict.over} over")
        if verdict.holds:
            messages.append(f"{len(verdict.members)} {'is' if len(verdict.members) == 1 else 'are'}"
                            + (f", {names(verdict.matched)} matched" if verdict.matched else ""))
        distance = Decimal(verdict.short) if verdict.short else \
            Decimal(-verdict.over) if verdict.over else None
        return Comparison("Count", verdict.holds, value=Decimal(len(verdict.members)),
                          target=part.variation, reasons=tuple(reasons), distance=distance,
                          variation=outcome.id, message=f"{count}: " + "; ".join(messages))

    def _universal_reasons(self, outcome: PartOutcome, verdict: UniversalVerdict) -> Comparison:
        """Every entity in scope satisfies the requirement: one reason per entity that does
        not, with the requirement's failing comparisons on it."""
        scope = self._shape_name(outcome.start)
        head = (f"every entity in {self._shape_name(outcome.start, True)} satisfies "
                f"{self._shape_name(outcome.start + 1, True)}")
        reasons = tuple(self._requirement_reason(outcome, e) for e in verdict.failing)
        if verdict.vacuous:
            message = f"{head}: holds, as no entity is in {scope}"
        elif verdict.holds:
            message = f"{head}: all {len(verdict.scope)} do ({names(verdict.scope)})"
        else:
            first = reasons[0]
            because = "; ".join(r.message for r in first.failing()) or first.message
            message = (f"{head}: {names(verdict.failing)} "
                       f"{'does' if len(verdict.failing) == 1 else 'do'} not{BECAUSE}{because}"
                       + (" (and so on)" if len(reasons) > 1 else ""))
        return Comparison("Universal", verdict.holds, value=tuple(verdict.scope),
                          target=verdict.part.requirement, reasons=reasons,
                          variation=outcome.id, message=message)

    def _requirement_reason(self, outcome: PartOutcome, entity: URIRef) -> Comparison:
        """Why `entity` fails a universal's requirement: its comparisons, or, when it meets them,
        that it does not refer to the entity matched to the part the universal is anchored to."""
        base = self.instance_comparison(outcome.start + 1, entity)
        if not base.holds:
            return base
        ref = reference_in(self.environment.entities)(entity)
        for anchor in self._anchors:
            target = self.outcomes[anchor.target]
            if anchor.universal == outcome.index and target.entity is not None and ref != target.entity:
                return Comparison("Relation", False, value=ref, target=target.entity, entity=entity,
                                  variation=outcome.id,
                                  message=f"{short(entity)}'s reference is "
                                          f"{short(ref) if ref is not None else 'none'}, not "
                                          f"{short(target.entity)}, the entity matched to "
                                          f"{short_id(target.id)}")
        return base

    @cached_property
    def _anchors(self):
        goal = self.goal.goal
        return universal_anchors(goal.instance_variations, goal.parts, self.goal.source)

    def _shape_name(self, index: int, described: bool = False) -> str:
        """An evaluated shape as a reason names it: `Cup` (`Cup (kg:Cup or a subconcept)` when
        `described`), or its description in brackets when it is a blank node."""
        shape_id = self.goal.variation_id(index)
        text = describe(self.goal.goal.evaluated[index])
        if shape_id.startswith("_:"):
            return f"[{text}]"
        return f"{short_id(shape_id)} ({text})" if described else short_id(shape_id)

    def _owners(self) -> dict[URIRef, str]:
        """Which part each matched entity serves."""
        owners = {o.entity: o.id for o in self.outcomes if o.entity is not None}
        for p in self.parts:
            if isinstance(p.verdict, CountVerdict):
                owners.update({e: p.id for e in p.verdict.matched})
        return owners

    def distance(self) -> GoalDistance:
        """How far the environment is from the goal: the variations not met and, for each,
        its closest candidate's failing checks and summed numeric gap."""
        unmet = [o for o in self.outcomes if o.entity is None]
        failing, gap = 0, Decimal(0)
        for outcome in unmet:
            if any(not r.holds for r in outcome.relations):
                failing += 1
                continue
            closest = next((c for c in self._candidate_reasons(outcome) if c.kind != "Excluded"), None)
            if closest is None:
                failing += 1
                continue
            reasons = closest.failing()
            failing += len(reasons)
            gap += sum((abs(r.distance) for r in reasons if r.distance is not None), start=Decimal(0))
        broken = [p for p in self.parts if not p.holds]
        for part in broken:
            verdict = part.verdict
            if isinstance(verdict, UniversalVerdict):
                failing += len(verdict.failing)
                concerned = [self.instance_comparison(part.start + 1, e) for e in verdict.failing]
            else:
                failing += verdict.short + verdict.over
                concerned = [c for c in self.candidate_reasons(part.start, frozenset(verdict.members))
                             if c.kind != "Excluded"][:verdict.short]
            gap += sum((abs(r.distance) for c in concerned for r in c.failing()
                        if r.distance is not None), start=Decimal(0))
        return GoalDistance(len(unmet) + len(broken), failing, gap)

    def _owner(self, entity: URIRef) -> str:
        return self._owners().get(entity, "?")

    def to_json(self, shown: int | None = SHOWN_CANDIDATES) -> dict:
        """The answer as JSON. An unmet variation explains its `shown` closest candidates and
        counts the others by kind of failure, and each variation lists `shown` of its members
        (the assigned one first) with their count (None: every candidate and member), so the
        answer on 10 000 entities stays a few kilobytes."""
        if shown is None:
            reasons = self.reasons.to_dict()
        else:
            reasons = replace(self.reasons, reasons=()).to_dict()
            reasons["reasons"] = [_bounded(node, shown) for node in self.reasons.reasons]
        return {
            "satisfied": self.satisfied,
            "status": self.status.value,
            "environment": str(self.environment.iri),
            "goal": str(self.goal.goal.iri) if self.goal.goal.iri else None,
            "engine": self.report.engine,
            "assignment": self.assignment,
            "variations": [
                {"variation": o.id, "entity": str(o.entity) if o.entity else None,
                 "description": describe(o.variation),
                 "members": [str(m) for m in _first(o.members, shown, o.entity)],
                 "member_count": len(o.members),
                 "competitors": list(o.competitors)}
                for o in self.outcomes
            ],
            "reasons": reasons,
            **self._parts_json(shown),
        }

    def _parts_json(self, shown: int | None) -> dict:
        """`matched` and `parts`, present when the goal has counted or universal parts (a plain
        goal's answer stays as it was)."""
        if not self.parts:
            return {}
        parts = []
        for p in self.parts:
            verdict, part = p.verdict, p.part
            entry = {"part": p.id, "quantifier": part.quantifier.value, "holds": p.holds,
                     "description": part.describe()}
            if isinstance(verdict, CountVerdict):
                entry.update({"variation": self.goal.variation_id(p.start), "least": part.least,
                              "most": part.most, "matched": [str(e) for e in verdict.matched],
                              "members": [str(e) for e in _first(verdict.members, shown, None)],
                              "member_count": len(verdict.members), "short": verdict.short,
                              "over": verdict.over})
            else:
                entry.update({"scope": self.goal.variation_id(p.start),
                              "requirement": self.goal.variation_id(p.start + 1),
                              "scope_count": len(verdict.scope),
                              "failing": [str(e) for e in _first(verdict.failing, shown, None)],
                              "failing_count": len(verdict.failing), "vacuous": verdict.vacuous})
            parts.append(entry)
        return {"matched": self.matched, "parts": parts}


def _first(members: tuple[URIRef, ...], shown: int | None, entity: URIRef | None) -> tuple[URIRef, ...]:
    """All members, or the assigned entity and the first others up to `shown`."""
    if shown is None or len(members) <= shown:
        return members
    head = tuple(m for m in members if m != entity)[: shown - 1 if entity in members else shown]
    return (entity, *head) if entity in members else head


BOUNDED_KINDS = frozenset({"Unmatched", "Count", "Universal"})
"""The reasons nodes whose children are one per entity, so an answer shows the first few."""


def _bounded(variation: Comparison, shown: int) -> dict:
    """One variation's reasons with at most `shown` candidates explained: the closest (they come
    first), each Excluded group as its count and first entities, and one Omitted node that
    counts the hidden candidates by what fails on them."""
    if variation.kind == "Relation" and len(variation.reasons) > shown:  # candidates failing it
        out = replace(variation, reasons=variation.reasons[:shown]).to_dict()
        out["reasons"].append(omitted(list(variation.reasons[shown:]), variation.variation))
        return out
    if variation.kind not in BOUNDED_KINDS:
        return variation.to_dict()
    out = replace(variation, reasons=()).to_dict()
    candidates = [c for c in variation.reasons if c.kind != "Excluded"]
    groups = [c for c in variation.reasons if c.kind == "Excluded"]
    children = [c.to_dict() for c in candidates[:shown]]
    for group in groups:
        entities = group.value
        child = replace(group, value=tuple(entities[:shown])).to_dict()
        child["count"] = len(entities)
        children.append(child)
    hidden = candidates[shown:]
    if hidden:
        children.append(omitted(hidden, variation.variation))
    out["reasons"] = children
    return out


def omitted(hidden: list[Comparison], variation: str | None) -> dict:
    """The candidates an answer does not explain: how many, and how many fail on each aspect
    (`Property <path>`, `Concept`, ...; a candidate failing on two aspects counts in both)."""
    failures: dict[str, int] = {}
    for candidate in hidden:
        for aspect in dict.fromkeys(_aspect(r) for r in candidate.failing()):
            failures[aspect] = failures.get(aspect, 0) + 1
    count = len(hidden)
    return {"kind": "Omitted", "holds": False, "variation": variation, "count": count,
            "failures": dict(sorted(failures.items(), key=lambda item: (-item[1], item[0]))),
            "message": f"... and {count} more candidate{'s' if count > 1 else ''} "
                       "(--all-reasons shows all)"}


def _aspect(reason: Comparison) -> str:
    if reason.kind == "Property" and reason.path:
        return f"Property {path_text(reason.path)}"
    return reason.kind


def unsatisfiable_because(variation: InstanceVariation, knowledge: Knowledge) -> str | None:
    """Why no entity could ever satisfy the variation (an empty part), or None."""
    if isinstance(variation.concept, Empty):
        return "its concept variation is empty"
    for prop in variation.properties:
        if not prop.required or not is_numeric(prop.variation):
            continue
        members = interval_set(prop.variation)
        domain = domain_set(prop.path[-1], knowledge)
        if (members.intersection(domain) if domain is not None else members).is_empty:
            return f"{path_text(prop.path)} ∈ {describe(prop.variation)} is an empty set"
    return None


def _closeness(c: Comparison):
    """Candidates closest to satisfying come first: right concept, fewer failures, small gap."""
    failing = c.failing()
    wrong_kind = any(r.kind in ("Concept", "Identity") for r in failing)
    gap = sum((abs(r.distance) for r in failing if r.distance is not None), start=0)
    return (wrong_kind, len(failing), gap, str(c.entity))


def short_id(variation_id: str) -> str:
    return variation_id if variation_id.startswith("_:") else short(URIRef(variation_id))


def attach_violations(base: Comparison, violations: list[Violation]) -> Comparison:
    """Mark each reason with the SHACL component that reported it; a result the algebra did not
    predict becomes a reason of its own, so nothing in the engine's report is lost."""
    if not violations:
        return base
    reasons = list(base.reasons)
    for violation in violations:
        for i, reason in enumerate(reasons):
            if _same_aspect(reason, violation):
                if reason.component is None:
                    reasons[i] = replace(reason, component=violation.component, holds=False)
                break
        else:
            reasons.append(Comparison("ShaclResult", False, value=violation.value,
                                      entity=violation.entity, path=violation.path,
                                      component=violation.component,
                                      message=violation.message or str(violation.component)))
    return replace(base, reasons=tuple(reasons), holds=False)


def _same_aspect(reason: Comparison, violation: Violation) -> bool:
    if violation.aspect == IDENTITY:
        return reason.kind == "Identity"
    if violation.aspect == CONCEPT:
        return reason.kind == "Concept"
    return reason.kind in ("Property", "Share") and reason.path == violation.path and \
        reason.component in (None, violation.component)  # a relative bound names its own


def check(env: Environment, doc: GoalDocument, knowledge: Knowledge,
          engine: ValidationEngine | None = None) -> CheckResult:
    """Compare an environment with a goal (type-A: distinct entities per variation)."""
    engine = engine or NativeEngine()
    with paused_collection():  # the report's many small records hold no cycles
        report = engine.evaluate(env, doc, knowledge)
    variations = doc.goal.instance_variations
    if doc.goal.parts or doc.goal.shared:
        return _check_parts(env, doc, knowledge, report)
    candidates = {i: report.members(i) for i in range(len(variations))}
    relations = part_relations(variations, doc.source)
    related = None
    if relations:  # else the plain matching below, as for every goal before relations
        from kgoal.check.relations import assign_related  # with the world layer: only when needed

        ids = [doc.variation_id(i) for i in range(len(variations))]
        related = assign_related(env, knowledge, candidates, relations, [short_id(i) for i in ids],
                                 ids, SHOWN_CANDIDATES)
    matching = related.matching if related is not None else maximum_matching(candidates)
    outcomes = []
    for i, variation in enumerate(variations):
        competitors: tuple[str, ...] = ()
        if i not in matching and candidates[i] and related is None:
            group, _ = competing_group(candidates, matching, i)
            competitors = tuple(doc.variation_id(j) for j in sorted(group - {i}))
        outcomes.append(VariationOutcome(i, doc.variation_id(i), variation, matching.get(i),
                                         tuple(candidates[i]), competitors,
                                         related.reasons.get(i, ()) if related else ()))
    status = CheckStatus.SATISFIED if len(matching) == len(variations) else CheckStatus.UNSATISFIED
    return CheckResult(status, env, doc, report, tuple(outcomes), knowledge)


def _check_parts(env: Environment, doc: GoalDocument, knowledge: Knowledge,
                 report: MembershipReport) -> CheckResult:
    """A goal with counted or universal parts: one b-matching for the one-entity parts and the
    least counts together, SHACL's counts for the most counts, and each universal's failures."""
    goal = doc.goal
    variations = goal.instance_variations
    members = [report.members(i) for i in range(len(goal.evaluated))]
    anchors = universal_anchors(variations, goal.parts, doc.source)
    decision, related, members = decide_anchored(
        len(variations), goal.parts, members, goal.shared, anchors, reference_in(env.entities),
        lambda members: _related_decision(env, doc, knowledge, members))
    outcomes = []
    for i, variation in enumerate(variations):
        taken = decision.matching.get(i) or []
        competitors: tuple[str, ...] = ()
        if not taken and members[i] and not goal.shared:
            group, _ = b_competing_group(decision.candidates, decision.matching, i)
            competitors = tuple(doc.variation_id(j) for j in sorted(group - {i}))
        outcomes.append(VariationOutcome(i, doc.variation_id(i), variation,
                                         taken[0] if taken else None, tuple(members[i]),
                                         competitors if related is None else (),
                                         related.reasons.get(i, ()) if related else ()))
    starts = part_indices(len(variations), goal.parts)
    parts = tuple(PartOutcome(j, doc.part_id(j), start, verdict)
                  for j, (start, verdict) in enumerate(zip(starts, decision.verdicts, strict=True)))
    status = CheckStatus.SATISFIED if decision.holds else CheckStatus.UNSATISFIED
    return CheckResult(status, env, doc, report, tuple(outcomes), knowledge, parts)


def _related_decision(env: Environment, doc: GoalDocument, knowledge: Knowledge, members):
    """The decision on the shapes' members, and the assignment meeting the relations between
    one-entity parts together with the counted parts' capacities (None without relations)."""
    goal = doc.goal
    variations = goal.instance_variations
    relations = part_relations(variations, doc.source)
    if not relations:
        return decide(len(variations), goal.parts, members, goal.shared), None
    from kgoal.check.relations import related_decision  # with the world layer: only when needed

    ids = [doc.variation_id(i) for i in range(len(goal.evaluated))]
    return related_decision(env, knowledge, len(variations), goal.parts, relations, members,
                            goal.shared, [short_id(i) for i in ids], ids, SHOWN_CANDIDATES)
