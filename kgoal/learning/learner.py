"""Learn a goal from one demonstration (paper III-C): the difference, a few questions, a goal.

The questions follow the paper — which changed entities matter, which of their changed
properties, which variation kind (from those the property's ValueDomain supports), its
parameters with defaults from the final value, whether to add another range (a union), and how
far to generalise the entity's concept — but any question whose answer follows from the
ontology or the difference is skipped and its assumption stated, so the user can override it
by answering that question id anyway:

* an entity whose only changes are irrelevant by default is left out: it gave content away (a
  means, like the milk carton), was opened on the way, got dirty, or is an agent;
* a location that moved less than `NUDGE` on the same reference was nudged by accident;
* a Boolean, concept or text property takes its final value;
* when one candidate remains, it is chosen.

Beyond one part per entity, a demonstration suggests the other goal kinds: entities of one
concept that changed alike become "every C like this" or "at least n C like this" (asked), and
an entity set on another object (not furniture) stands on whichever entity plays that object's
part, which joins the goal.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from decimal import Decimal

from rdflib import URIRef

from kgoal.check.difference import Difference, EntityChange, PropertyChange
from kgoal.learning.questions import AnswerError, Question
from kgoal.model.knowledge import Knowledge, local, short
from kgoal.model.terms import KG
from kgoal.variations.algebra import (
    BallZone,
    BoxZone,
    CollectionTypeA,
    ConceptVariation,
    EnvironmentVariation,
    Fixed,
    InstanceVariation,
    Interval,
    Negation,
    PropertyVariation,
    Union,
    Variation,
    WholeDomain,
    closed,
    location_parts,
)
from kgoal.variations.instances import domain_set
from kgoal.variations.quantifiers import CountedPart, Universal
from kgoal.variations.relations import MatchedReference
from kgoal.variations.spans import interval_set

NUDGE = Decimal("0.03")  # metres: a smaller move on the same support is taken as accidental
LEVEL_TOLERANCE = Decimal("0.02")  # litres around the final content level
ZONE_HALF_SIZE = Decimal("0.05")  # metres around the final position
GOAL_NS = "https://w3id.org/kgoal/learned#"

NUMBER_KINDS = (
    ("closed", "closed interval [a, b]"), ("fixed", "exactly the final value"),
    ("open", "open interval (a, b)"), ("left-open", "half-open (a, b]"),
    ("right-open", "half-open [a, b)"), ("at-least", "at least a: [a, ∞)"),
    ("at-most", "at most b: (-∞, b]"), ("outside", "anything but [a, b] (negation)"),
    ("any", "any value (whole domain)"),
)
KIND_TERMS = {
    "closed": KG.ClosedIntervalVariation, "fixed": KG.FixedVariation,
    "open": KG.OpenIntervalVariation, "left-open": KG.LeftOpenIntervalVariation,
    "right-open": KG.RightOpenIntervalVariation, "at-least": KG.UnboundedIntervalVariation,
    "at-most": KG.UnboundedIntervalVariation, "outside": KG.NegationVariation,
    "any": KG.WholeDomainVariation,
}
ON_PART = "on-part"  # a location whose reference is the entity matched to another part
EXACTLY, SEVERAL = "exactly-", "several"  # concept answers beside the ladder's concept names
LOCATION_KINDS = (
    ("box", "a box around the final position, on the same reference"),
    ("ball", "a ball around the final position, on the same reference"),
    ("reference", "anywhere on the same reference"), ("any", "anywhere (whole domain)"),
)


@dataclass
class LearnResult:
    goal: EnvironmentVariation
    asked: list[str] = field(default_factory=list)
    assumed: list[str] = field(default_factory=list)
    noted: list[str] = field(default_factory=list)  # answers that may not be what was meant


class Learner:
    """Runs the questionnaire over a difference; `answers` is a ScriptedAnswers or TerminalAnswers."""

    def __init__(self, diff: Difference, knowledge: Knowledge, answers, ask_all: bool = False):
        self.diff = diff
        self.knowledge = knowledge
        self.answers = answers
        self.ask_all = ask_all
        self.asked: list[str] = []
        self.assumed: list[str] = []
        self.noted: list[str] = []
        self.known_ids: set[str] = set()

    # --- asking --------------------------------------------------------------------------------
    def ask(self, question: Question):
        self.known_ids.add(question.id)
        self.asked.append(question.id)
        return self.answers.ask(question)

    def ask_or_assume(self, question: Question, assumption: str | None):
        """Skip a question whose answer follows, unless the user answers it anyway (in a file)
        or, shown the assumption first in a terminal, chooses to change it."""
        self.known_ids.add(question.id)
        if assumption is not None and not self.ask_all and self.answers.keeps(question, assumption):
            self.assumed.append(f"{question.id}: {assumption}")
            return question.default
        return self.ask(question)

    # --- the flow -------------------------------------------------------------------------------
    def learn(self) -> LearnResult:
        entities = self._entities()
        self.joined: list[URIRef] = []  # references that became parts (the cup's saucer)
        elements = [self._instance_variation(iri) for iri in entities]
        for iri in self.joined:
            if iri not in entities:
                entities.append(iri)
                elements.append(self._instance_variation(iri))
        elements, parts = self._quantified(entities, elements)
        self.answers.check_all_used(self.known_ids)
        source = f"{self.diff.before.source or 'before'} → {self.diff.after.source or 'after'}"
        goal = EnvironmentVariation(URIRef(GOAL_NS + "Goal"), CollectionTypeA(elements),
                                    comment=f"learned from the demonstration {source}",
                                    parts=tuple(parts))
        return LearnResult(goal, list(self.asked), list(self.assumed), list(self.noted))

    def _quantified(self, entities: list[URIRef], elements: list[InstanceVariation]
                    ) -> tuple[list[InstanceVariation], list]:
        """Entities of one concept that changed alike (the same variation learnt for each) may
        be one part: every entity of the concept like this, at least as many as changed, or
        still one part each. No other part may relate to them (a relation names one entity)."""
        related = {p.variation.part for e in elements for p in e.properties
                   if isinstance(p.variation, MatchedReference)}
        groups: dict[tuple, list[int]] = {}
        for i, element in enumerate(elements):
            if element.concept is not None and element.entity is None and element.properties \
                    and element.iri not in related:
                groups.setdefault((element.concept, element.properties), []).append(i)
        merged: set[int] = set()
        parts = []
        for (concept, properties), members in groups.items():
            if len(members) < 2:
                continue
            names = [short(entities[i]) for i in members]
            alike = [n for n in self.diff.after.entities.values()
                     if concept.contains(n.types, self.knowledge)]
            every = len(alike) == len(members)
            kind = self.ask(Question(
                f"quantifier.{'+'.join(names)}",
                f"{', '.join(names)} changed alike: how many entities of {concept.describe()} "
                "should?", "choice",
                (("every", f"every one ({len(alike)} in the final state)"),
                 ("at-least", f"at least {len(members)}, as many as in the demonstration"),
                 ("each", "these, each a part of its own")),
                default="every" if every else "at-least"))
            if kind == "each":
                continue
            merged.update(members)
            first = elements[members[0]]
            label = "every" if kind == "every" else f"at least {len(members)}"
            comment = f"learned from {', '.join(names)} in the demonstration ({label})"
            if kind == "every":
                parts.append(Universal(InstanceVariation(concept=concept),
                                       InstanceVariation(properties=properties, comment=comment)))
            else:
                parts.append(CountedPart(InstanceVariation(
                    iri=first.iri, concept=concept, properties=properties, comment=comment),
                    least=len(members)))
        return [e for i, e in enumerate(elements) if i not in merged], parts

    def _entities(self) -> list[URIRef]:
        changed = [c for c in self.diff.entities if c.status != "disappeared"]
        relevant = [c.entity for c in changed
                    if c.status == "appeared" or self._relevant_changes(c)]
        choices = tuple((short(c.entity), f"{short(c.entity)}: "
                         + ", ".join(p.describe() for p in c.changes) if c.changes else
                         f"{short(c.entity)}: {c.status}") for c in changed)
        choices += tuple((short(iri), f"{short(iri)} (unchanged)") for iri in self.diff.unchanged)
        skipped = [short(c.entity) for c in changed if c.entity not in relevant]
        assumption = None
        if len(relevant) == 1:
            why = "; ".join(f"{n} only {self._means(n)}" for n in skipped)
            assumption = f"only {short(relevant[0])} is relevant" + (f" ({why})" if why else "")
        question = Question("entities", "Which entities matter for the goal?", "multi", choices,
                            default=[short(i) for i in relevant],
                            help="The demonstration changed these; the others are listed as unchanged.")
        picked = self.ask_or_assume(question, assumption)
        by_name = {short(i): i for i in [*(c.entity for c in changed), *self.diff.unchanged]}
        return [by_name[n] for n in picked]

    def _means(self, name: str) -> str:
        change = next(c for c in self.diff.entities if short(c.entity) == name)
        return ", ".join(p.describe() for p in change.changes) or change.status

    def _relevant_changes(self, change: EntityChange) -> list[PropertyChange]:
        """The changes that are not irrelevant by default."""
        if self.knowledge.ancestors_of_all(change.concepts) & {KG.Agent}:
            return []
        gave = change.change(KG.contentLevel)
        gave_content = gave is not None and isinstance(gave.before, Decimal) and \
            isinstance(gave.after, Decimal) and gave.after < gave.before
        out = []
        for p in change.changes:
            if p.prop == KG.contentLevel and gave_content:
                continue  # a means: it gave its content to something else
            if p.prop == KG.isOpen and gave_content:
                continue  # opened to pour from it
            if p.prop == KG.isDirty and p.after is True:
                continue  # a side effect of using it
            if p.prop == KG.location and not p.reference_changed and p.moved is not None \
                    and p.moved < NUDGE:
                continue  # nudged by accident
            out.append(p)
        return out

    def _instance_variation(self, iri: URIRef) -> InstanceVariation:
        name = short(iri)
        change = next((c for c in self.diff.entities if c.entity == iri), None)
        changes = change.changes if change else self._kept(iri)
        default = [local(p.prop) for p in (self._relevant_changes(change) if change else [])]
        choices = tuple((local(p.prop), p.describe()) for p in changes)
        assumption = None
        if len(default) == 1 and len(changes) >= 1:
            others = [p.describe() for p in changes if local(p.prop) not in default]
            assumption = f"only {default[0]} matters" + (
                f" ({'; '.join(others)}: assumed incidental)" if others else "")
        properties: list[PropertyVariation] = []
        if changes:
            question = Question(f"properties.{name}", f"Which changes of {name} matter?", "multi",
                                choices, default=default or ([k for k, _ in choices] if change else []))
            picked = self.ask_or_assume(question, assumption)
            for p in changes:
                if local(p.prop) in picked:
                    properties.extend(self._property_variations(name, p))
        node = self.diff.after.entities[iri]
        concept = self._concept(name, iri, node.types)
        source = ", ".join(p.describe() for p in changes) or "unchanged"
        return InstanceVariation(
            iri=URIRef(GOAL_NS + _local(name)), concept=concept[0], entity=concept[1],
            properties=tuple(properties),
            comment=f"learned from {name} in the demonstration ({source})")

    def _kept(self, iri: URIRef) -> tuple[PropertyChange, ...]:
        """An unchanged entity's properties, offered as "stays as it is" when the user adds it."""
        from kgoal.check.comparison import compare_values

        node = self.diff.after.entities[iri]
        return tuple(PropertyChange(iri, p, node.value(p), node.value(p),
                                    compare_values(node.value(p), node.value(p)))
                     for p in node.values if p in self.knowledge.properties)

    def _concept(self, name: str, iri: URIRef, types: frozenset) -> tuple[Variation | None, URIRef | None]:
        """Every concept variation the model has for the entity: itself, its concept or a
        broader one with subconcepts (the ladder, most specific first), exactly its concept, or
        one of several concepts (asked next) with or without their subconcepts."""
        own = sorted(types)[0] if types else None
        ladder = [c for c in self.knowledge.generalisations(own)
                  if self.knowledge.is_subconcept(c, KG.PhysicalEntity)] if own else []
        choices = (("this", f"this very entity, {name}"),) + tuple(
            (local(c), f"any {self.knowledge.label(c)} ({short(c)} or a subconcept)")
            for c in ladder)
        if own is not None:
            choices += ((EXACTLY + local(own), f"exactly {short(own)}, not a subconcept of it"),
                        (SEVERAL, "one of several concepts (asked next)"))
        question = Question(f"concept.{name}", f"Which entities may play {name}'s part?", "choice",
                            choices, default=local(own) if own else "this",
                            help="Generalise from this entity to its concept or a broader one.")
        picked = self.ask(question)
        if picked == "this":
            return None, iri
        if picked.startswith(EXACTLY):
            return ConceptVariation(own, include_subconcepts=False), None
        if picked == SEVERAL:
            return self._several_concepts(name, own, ladder), None
        return ConceptVariation(next(c for c in ladder if local(c) == picked)), None

    def _several_concepts(self, name: str, own: URIRef, ladder: list[URIRef]) -> ConceptVariation:
        """A set of concepts from the branch of the hierarchy the entity is in (every concept
        below its broadest ancestor under kg:PhysicalEntity)."""
        top = next((c for c in reversed(ladder) if c != KG.PhysicalEntity), own)
        branch = sorted((c for c in self.knowledge.classes if self.knowledge.is_subconcept(c, top)),
                        key=local)
        picked = self.ask(Question(
            f"concepts.{name}", f"Which concepts may {name}'s part be?", "multi",
            tuple((local(c), f"{self.knowledge.label(c)} ({short(c)})") for c in branch),
            default=[local(own)]))
        if not picked:
            raise AnswerError(f"question concepts.{name}: choose at least one concept")
        subconcepts = self.ask(Question(f"subconcepts.{name}",
                                        f"Also the subconcepts of {', '.join(picked)}?", "yesno",
                                        default=True))
        chosen = [c for c in branch if local(c) in picked]
        return ConceptVariation(chosen, include_subconcepts=subconcepts)

    def _property_variations(self, name: str, change: PropertyChange) -> list[PropertyVariation]:
        """The variations one picked change becomes: one, or for a location on another part its
        matched reference plus the spatial relation shown (a cup *inside* the box, not only
        somewhere at it), since "on whichever entity plays B's part" alone would accept either."""
        prop = change.prop
        note = f"{name}'s {local(prop)}: {change.describe()}"
        if prop != KG.location:
            return [self._property_variation(name, change, note)]
        variation = self._location_variation(name, change)
        if not isinstance(variation, MatchedReference):
            return [PropertyVariation(prop, variation, comment=note)]
        located = [PropertyVariation((KG.location, KG.reference), variation, comment=note)]
        relations = getattr(change.after, "values", {}).get(KG.relation, ())
        if relations and isinstance(relations[0], URIRef):
            located.append(PropertyVariation((KG.location, KG.relation), Fixed(relations[0]),
                                             comment=f"{name} {local(relations[0])} it, as shown"))
        return located

    def _property_variation(self, name: str, change: PropertyChange, note: str) -> PropertyVariation:
        prop = change.prop
        pname = local(prop)
        kinds = self._number_kinds(prop)
        if not isinstance(change.after, Decimal) or [k for k, _ in kinds if k != "any"] in ([], ["fixed"]):
            self.known_ids.add(f"kind.{name}.{pname}")
            self.assumed.append(f"kind.{name}.{pname}: {pname} = {_text(change.after)} (its value "
                                "domain allows no range)")
            return PropertyVariation(prop, Fixed(change.after), comment=note)
        parts = []
        index = 1
        while True:
            parts.append(self._number_variation(name, pname, change, index))
            more = self.ask(Question(f"another.{name}.{pname}" + (f".{index}" if index > 1 else ""),
                                     f"Add another range for {name}'s {pname} (a union)?", "yesno",
                                     default=False))
            if not more:
                break
            index += 1
        variation = parts[0] if len(parts) == 1 else Union(parts)
        self._judge_range(name, pname, change, variation)
        return PropertyVariation(prop, variation, comment=note)

    def _judge_range(self, name: str, pname: str, change: PropertyChange, variation: Variation) -> None:
        """Refuse answers that leave no value the property can hold (a goal no state meets), and
        say so when the range leaves out the value the demonstration ended with."""
        members = interval_set(variation)
        domain = domain_set(change.prop, self.knowledge)
        ids = f"lower.{name}.{pname} / upper.{name}.{pname}"
        if members.is_empty:
            raise AnswerError(f"questions {ids}: {variation.describe()} is empty, so no state "
                              "could meet the goal")
        if domain is not None and members.intersection(domain).is_empty:
            raise AnswerError(f"questions {ids}: {variation.describe()} holds no value {pname} "
                              "can have (it is never negative), so no state could meet the goal")
        if not members.contains(change.after):
            self.noted.append(f"{ids}: {name}'s {pname} ∈ {variation.describe()} leaves out "
                              f"{_text(change.after)}, the value the demonstration ended with")

    def _number_variation(self, name: str, pname: str, change: PropertyChange, index: int) -> Variation:
        suffix = f".{index}" if index > 1 else ""
        final = change.after
        tolerance = LEVEL_TOLERANCE if change.prop in (KG.contentLevel, KG.contentVolume) else \
            max(abs(final) / 20, Decimal("0.01"))
        kinds = self._number_kinds(change.prop)
        kind = self.ask(Question(f"kind.{name}.{pname}{suffix}",
                                 f"What may {name}'s {pname} be? (final value {final})", "choice",
                                 kinds, default="closed" if ("closed", NUMBER_KINDS[0][1]) in kinds
                                 else kinds[0][0]))
        if kind == "any":
            return WholeDomain()
        if kind == "fixed":
            return Fixed(self.ask(Question(f"value.{name}.{pname}{suffix}", f"{name}'s {pname}",
                                           "number", default=final)))
        centre = change.before if kind == "outside" and isinstance(change.before, Decimal) else final
        lower = upper = None
        if kind != "at-most":
            lower = self.ask(Question(f"lower.{name}.{pname}{suffix}", f"Lower bound of {name}'s {pname}",
                                      "number", default=max(centre - tolerance, Decimal(0))))
        if kind != "at-least":
            upper = self.ask(Question(f"upper.{name}.{pname}{suffix}", f"Upper bound of {name}'s {pname}",
                                      "number", default=centre + tolerance))
        if kind == "outside":
            return Negation(closed(lower, upper))
        return Interval(lower, upper, kind in ("closed", "right-open", "at-least"),
                        kind in ("closed", "left-open", "at-most"))

    def _number_kinds(self, prop: URIRef) -> tuple[tuple[str, str], ...]:
        """The kinds the property's ValueDomain supports (kg:supportsVariation in the ontology)."""
        info = self.knowledge.properties.get(prop)
        domain = info.value_domain if info else None
        supported = set(self.knowledge.graph.objects(domain, KG.supportsVariation)) if domain else set()
        return tuple((key, label) for key, label in NUMBER_KINDS if KIND_TERMS[key] in supported)

    def _location_variation(self, name: str, change: PropertyChange) -> Variation:
        reference, position = location_parts(change.after)
        kinds, default = LOCATION_KINDS, "box"
        movable = reference is not None and reference in self.diff.after.entities and not (
            self.knowledge.ancestors_of_all(self.diff.after.entities[reference].types) & {KG.Furniture})
        if movable:  # set on another object, as a cup on a saucer: on whichever plays its part
            kinds = ((ON_PART, f"on whichever entity plays {short(reference)}'s part "
                      f"({short(reference)} joins the goal)"),) + LOCATION_KINDS
            default = ON_PART
        kind = self.ask(Question(f"kind.{name}.location", f"Where may {name} be? (now on "
                                 f"{short(reference) if reference else '?'})", "choice",
                                 kinds, default=default))
        if kind == ON_PART:
            self.joined.append(reference)
            return MatchedReference(URIRef(GOAL_NS + _local(short(reference))))
        if kind == "any":
            return WholeDomain()
        if kind == "reference":
            return BoxZone(reference)
        size = self.ask(Question(f"size.{name}.location",
                                 "Half-width of the box (m)" if kind == "box" else "Radius (m)",
                                 "number", default=ZONE_HALF_SIZE))
        centre = [position.get(a, Decimal(0)) for a in (KG.x, KG.y, KG.z)]
        if kind == "ball":
            return BallZone(reference, tuple(centre), size)
        x, y = centre[0], centre[1]
        return BoxZone(reference, x=closed(x - size, x + size), y=closed(y - size, y + size))


def _text(value) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    return short(value) if isinstance(value, URIRef) else str(value)


def _local(name: str) -> str:
    return "".join(ch if ch.isalnum() else "_" for ch in name)


def learn(diff: Difference, knowledge: Knowledge, answers, ask_all: bool = False) -> LearnResult:
    return Learner(diff, knowledge, answers, ask_all).learn()
