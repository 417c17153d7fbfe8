"""Relations between the entities matched to two parts of one goal (issue 18, forms 6 and 7).

* `MatchedReference` (kg:MatchedReferenceVariation), form 6: in part V1,
  `sh:property [ sh:path ( kg:location kg:reference ) ; sh:node V2 ]` with V2 another part of
  the goal. SHACL reads "the reference satisfies V2"; kgoal demands more, that the reference be
  the very entity matched to V2, so kgoal-satisfied implies SHACL-conforms. How the entity
  stands to it is the location's kg:relation, an ordinary property variation
  (`( kg:location kg:relation ) sh:hasValue kg:OnTop`), and a pose region relative to it is a
  zone without a reference of its own.
* `NextTo` (kg:NextToVariation), form 7: the entity's frame in the world lies within `within`
  metres of the frame of the entity matched to part `part`. Written as a SHACL-SPARQL
  constraint on V1 whose query kgoal generates (`next_to_query`) and checks on reading: SPARQL
  cannot compose frames, so the query measures the pairs whose poses share a frame (the same
  reference, or one standing on the other), and rejects an entity without a pose; a pair in
  different frames it accepts, leaving it to kgoal. Both readings reject what the query can
  measure, so kgoal-satisfied implies SHACL-conforms here too.

As values these kinds admit any entity: whether a relation holds depends on which entity the
other part is matched to, which the assignment (`assignment.py`) decides.
"""

from __future__ import annotations

from dataclasses import dataclass
from decimal import Decimal

from rdflib import RDF, RDFS, BNode, Literal, URIRef
from rdflib.namespace import SH

from kgoal.model.errors import GoalFormatError, VariationError
from kgoal.model.knowledge import short
from kgoal.model.terms import KG
from kgoal.variations.base import ShapeSink, ShapeSource, Variation, not_numeric
from kgoal.variations.comparison import Why
from kgoal.variations.concepts import single_class
from kgoal.variations.spans import IntervalSet
from kgoal.variations.values import as_decimal, show

REFERENCE_PATH = (KG.location, KG.reference)
SPARQL = SH.SPARQLConstraintComponent


class _Relation(Variation):
    part: URIRef

    def spans(self) -> IntervalSet:
        raise not_numeric(self)


@dataclass(frozen=True)
class MatchedReference(_Relation):
    """kg:MatchedReferenceVariation — the reference is the entity matched to part `part`."""

    part: URIRef
    kind = KG.MatchedReferenceVariation
    relation = "is"

    def contains(self, value, knowledge=None) -> bool:
        return isinstance(value, URIRef)

    def describe(self) -> str:
        return f"the entity matched to {short(self.part)}"

    def why(self, value, holds, knowledge) -> Why:
        if holds:
            return Why(message=f"{show(value)} is an entity (whether it is the one matched to "
                               f"{short(self.part)} the assignment decides)")
        return Why(message=f"{show(value)} is not an entity")

    def components(self, value, knowledge) -> tuple[URIRef, ...]:
        return (SH.NodeConstraintComponent,)

    def write_shacl(self, sink: ShapeSink, node) -> None:
        sink.add(node, SH.node, self.part)


@dataclass(frozen=True)
class NextTo(_Relation):
    """kg:NextToVariation — within `within` metres of the entity matched to part `part`.

    `of` is the concept the SPARQL query asks of the other entity: None (any entity) or the
    part's `sh:class` when it has exactly one (a sharper query; the goal reader refuses another).
    """

    part: URIRef
    within: Decimal
    of: URIRef | None = None
    kind = KG.NextToVariation

    def __post_init__(self):
        within = as_decimal(self.within, "next-to distance kg:within").normalize()
        if within.as_tuple().exponent > 0:  # 1E+1 reads as 10
            within = within.quantize(Decimal(1))
        if within < 0:
            raise VariationError(f"next-to distance kg:within {within} is negative")
        object.__setattr__(self, "within", within)

    def contains(self, value, knowledge=None) -> bool:
        return True

    def describe(self) -> str:
        return f"within {self.within} m of the entity matched to {short(self.part)}"

    def why(self, value, holds, knowledge) -> Why:
        return Why(message=f"whether {show(value)} is {self.describe()} the assignment decides")

    def components(self, value, knowledge) -> tuple[URIRef, ...]:
        return (SPARQL,)

    def message(self) -> str:
        return f"not within {self.within} m of an entity that could be matched to {short(self.part)}"

    def write_shacl(self, sink: ShapeSink, node) -> None:
        """An `sh:sparql` constraint on the instance variation `node`."""
        constraint = BNode()
        sink.add(node, SH.sparql, constraint)
        sink.add(constraint, RDF.type, SH.SPARQLConstraint)
        sink.add(constraint, RDF.type, self.kind)
        sink.add(constraint, KG.nextToPart, self.part)
        sink.add(constraint, KG.within, sink.term(self.within))
        sink.add(constraint, SH.message, Literal(self.message()))
        sink.add(constraint, SH.select, Literal(next_to_query(self.within, self.of)))


def next_to_query(within: Decimal, of: URIRef | None) -> str:
    """The SHACL-SPARQL query of a next-to constraint: a result (a violation) for `$this` unless
    it has a pose and some other entity of the environment (of concept `of`) with a pose is
    within `within` of it where both poses share a frame (the same reference, or one standing
    on the other), or stands in another frame, which SPARQL cannot compare (kgoal's world
    frames decide those)."""
    loc, ref, pose = (f"<{KG.location}>", f"<{KG.reference}>", f"<{KG.pose}>")
    x, y, z = (f"<{a}>" for a in (KG.x, KG.y, KG.z))
    concept = f"?c <{RDFS.subClassOf}>* <{of}> . ?other a ?c . " if of is not None else ""
    square = " + ".join(f"(?{a}1 - ?{a}2) * (?{a}1 - ?{a}2)" for a in "xyz")
    own, theirs = (" + ".join(f"?{a}{n} * ?{a}{n}" for a in "xyz") for n in "12")
    limit = format((within * within).normalize(), "f")
    return (  # the other entity's concept first: rdflib evaluates the patterns in this order
        f"SELECT $this WHERE {{ FILTER NOT EXISTS {{ {concept}"
        f"?other {loc} ?l2 . ?l2 {ref} ?r2 ; {pose} ?p2 . ?p2 {x} ?x2 ; {y} ?y2 ; {z} ?z2 . "
        f"$this {loc} ?l1 . ?l1 {ref} ?r1 ; {pose} ?p1 . ?p1 {x} ?x1 ; {y} ?y1 ; {z} ?z1 . "
        f"?env <{KG.hasEntity}> $this , ?other . FILTER (?other != $this) "
        f"FILTER ((?r1 = ?r2 && {square} <= {limit}) "
        f"|| (?r1 = ?other && {own} <= {limit}) "
        f"|| (?r2 = $this && {theirs} <= {limit}) "
        "|| (?r1 != ?r2 && ?r1 != ?other && ?r2 != $this)) } }"
    )

def read_matched_reference(reader: ShapeSource, holder, part) -> MatchedReference:
    """Form 6 from the property shape `holder` whose `sh:node` names the goal part `part`; a
    part named anywhere else is refused (it would read differently in SHACL and in kgoal)."""
    if holder is None or (holder, SH.node, part) not in reader.graph \
            or reader.path(holder) != REFERENCE_PATH:
        reader.fail(f"{short(part)} is a part of the goal; another part may name it only as "
                    "sh:node of ( kg:location kg:reference ), the entity its location refers to, "
                    "in a property shape of its own (not inside sh:or, sh:not or a nested shape)",
                    part)
    if not isinstance(part, URIRef):
        reader.fail("a goal part named by sh:node on ( kg:location kg:reference ) must be an IRI, "
                    "so that the relation can name it", part)
    return MatchedReference(part)


def read_next_to(reader: ShapeSource, owner, constraint) -> NextTo:
    """Form 7 from an `sh:sparql` constraint of the instance variation `owner`; the query must
    be the one kgoal writes for its kg:nextToPart and kg:within, asking any entity or one of the
    part's single sh:class (whether kg:nextToPart names a part the goal reader checks)."""
    if KG.NextToVariation not in reader.types(constraint):
        reader.fail(f"instance variation {short(owner)} has an sh:sparql constraint that is not a "
                    "kg:NextToVariation; kgoal cannot tell what an arbitrary query means", SH.sparql)
    part = reader.single(constraint, KG.nextToPart)
    if not isinstance(part, URIRef):
        reader.fail(f"the next-to constraint of {short(owner)} needs kg:nextToPart naming a part of "
                    "the goal by its IRI", KG.nextToPart)
    within = reader.number(constraint, KG.within)
    if within is None:
        reader.fail(f"the next-to constraint of {short(owner)} needs kg:within (metres)", KG.within)
    if within < 0:
        reader.fail(f"the next-to constraint of {short(owner)} has kg:within {within}, a negative "
                    "distance", KG.within)
    classes = list(reader.graph.objects(part, SH["class"]))
    query = reader.single(constraint, SH.select)
    text = " ".join(str(query).split()) if query is not None else None
    for of in ([classes[0]] if len(classes) == 1 else []) + [None]:
        relation = NextTo(part, within, of)
        if text == " ".join(next_to_query(relation.within, of).split()):
            return relation
    reader.fail(f"the sh:select of {short(owner)}'s next-to constraint is not the query kgoal "
                f"writes for kg:nextToPart {short(part)} and kg:within {relation.within}, so SHACL "
                "engines would check something else; let kgoal write it (write_goal_file)", SH.select)

@dataclass(frozen=True)
class PartRelation:
    """One relation of a goal: part `source` (an index into the goal's instance variations)
    stands to part `target` as `variation` says."""

    source: int
    target: int
    variation: MatchedReference | NextTo

    def describe(self, names) -> str:
        """In words, with `names[i]` naming part i."""
        if isinstance(self.variation, MatchedReference):
            return f"{names[self.source]}'s reference is the entity matched to {names[self.target]}"
        return (f"{names[self.source]} is within {self.variation.within} m of the entity matched "
                f"to {names[self.target]}")


def part_relations(elements, source: str | None = None, counted=frozenset()) -> tuple[PartRelation, ...]:
    """The relations between the parts `elements` (instance variations, in the goal's order),
    refusing a part related to itself, a relation to a shape that is not a part or is one of the
    `counted` (or universal) parts' shapes, and parts whose references form a loop (no
    environment has one: its locations may not loop)."""
    index = {e.iri: i for i, e in enumerate(elements) if e.iri is not None}
    found: list[PartRelation] = []
    for i, element in enumerate(elements):
        named = short(element.iri) if element.iri is not None else f"part {i + 1}"
        wanted = [p.variation for p in element.properties if isinstance(p.variation, MatchedReference)]
        for variation in (*wanted, *element.relations):
            j = index.get(variation.part)
            if j is None and variation.part in counted:
                raise GoalFormatError(f"{named} relates to {short(variation.part)}, a counted or "
                                      "universal part; a relation names one entity, so it may "
                                      "point only at a part asking for one entity", file=source,
                                      term=str(variation.part))
            if j is None:
                raise GoalFormatError(f"{named} relates to {short(variation.part)}, which is not a "
                                      "part of the goal (a kg:hasEntity shape's "
                                      "sh:qualifiedValueShape)", file=source, term=str(variation.part))
            if j == i:
                what = "its location's reference" if isinstance(variation, MatchedReference) \
                    else "next to"
                raise GoalFormatError(f"{named} relates to itself ({what} is the entity matched to "
                                      f"{named}); a relation needs two parts", file=source,
                                      term=str(variation.part))
            if isinstance(variation, NextTo) \
                    and variation.of not in (None, single_class(elements[j].concept)):
                raise GoalFormatError(f"{named}'s next-to query asks for {short(variation.of)}, which "
                                      f"is not the concept of {short(variation.part)}", file=source,
                                      term=str(variation.of))
            found.append(PartRelation(i, j, variation))
    _refuse_reference_loops(elements, found, source)
    return tuple(found)


def _refuse_reference_loops(elements, found, source) -> None:
    refers = {r.source: r.target for r in found if isinstance(r.variation, MatchedReference)}
    names = [short(e.iri) if e.iri is not None else f"part {i + 1}" for i, e in enumerate(elements)]
    for start in refers:
        trail = [start]
        while trail[-1] in refers:
            nxt = refers[trail[-1]]
            if nxt in trail:
                loop = " -> ".join(names[k] for k in trail[trail.index(nxt):] + [nxt])
                raise GoalFormatError(f"the parts' references form a loop ({loop}), which no "
                                      "environment can meet: locations may not refer to each other "
                                      "in a loop", file=source, term=str(elements[nxt].iri))
            trail.append(nxt)
