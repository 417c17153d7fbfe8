"""Bounds relative to another property of the same entity (issue 18, spec item 8):
"contentLevel >= 0.3 x contentVolume", "the canteen is filled".

A `RelativeBound` is part of an instance variation, beside its property variations: it compares
each value of one property with `share` times each value of another property of the same
entity, as SHACL's property-pair constraints do (an entity lacking either property has no pair
to compare, so the bound holds; a value that is not a number fails it). In a goal file it is a
property shape of its own:

    sh:property [ sh:path kg:contentLevel ;
                  kg:atLeastShareOf kg:contentVolume ; kg:share 0.3 ;
                  sh:sparql [ a sh:SPARQLConstraint ; sh:select "..." ] ]

The kgoal terms carry the meaning; the SHACL-SPARQL constraint carries it to other engines, and
its text is generated from the terms, so a file whose query says anything else is refused on
reading. A share of 1 needs no SPARQL: `x <= y` is `sh:lessThanOrEquals`, `x < y` `sh:lessThan`,
and `x >= y` is `y <= x`, which is the form such a bound is kept in (one form per constraint, so
equal goals compare equal and a file round-trips).
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from decimal import Decimal
from enum import Enum

from rdflib import RDF, BNode, Literal, URIRef
from rdflib.namespace import SH

from kgoal.model.errors import VariationError
from kgoal.model.knowledge import short
from kgoal.model.terms import KG
from kgoal.variations.base import META_PARAMETERS, ShapeSink, ShapeSource
from kgoal.variations.comparison import Comparison, boolean
from kgoal.variations.values import as_decimal, is_number, path_text, show

SPARQL_COMPONENT = SH.SPARQLConstraintComponent
CORE_COMPONENTS = {SH.lessThan: SH.LessThanConstraintComponent,
                   SH.lessThanOrEquals: SH.LessThanOrEqualsConstraintComponent}


class Comparator(Enum):
    """How the value stands to the share: (kgoal term, SPARQL operator, words, SHACL core
    parameter for a share of 1 or None, whether the bound is a minimum)."""

    AT_LEAST = (KG.atLeastShareOf, ">=", "≥", "at least", None, True)
    MORE_THAN = (KG.moreThanShareOf, ">", ">", "more than", None, True)
    AT_MOST = (KG.atMostShareOf, "<=", "≤", "at most", SH.lessThanOrEquals, False)
    LESS_THAN = (KG.lessThanShareOf, "<", "<", "less than", SH.lessThan, False)

    def __init__(self, term, operator, symbol, words, core, minimum):
        self.term, self.operator, self.symbol, self.words, self.core, self.minimum = (
            term, operator, symbol, words, core, minimum)

    def holds(self, value: Decimal, bound: Decimal) -> bool:
        return {">=": value >= bound, ">": value > bound,
                "<=": value <= bound, "<": value < bound}[self.operator]

    @property
    def flipped(self) -> Comparator:
        """The comparator with its sides swapped (x >= y is y <= x)."""
        return {Comparator.AT_LEAST: Comparator.AT_MOST, Comparator.MORE_THAN: Comparator.LESS_THAN,
                Comparator.AT_MOST: Comparator.AT_LEAST,
                Comparator.LESS_THAN: Comparator.MORE_THAN}[self]


BY_TERM = {c.term: c for c in Comparator}
BY_CORE = {c.core: c for c in Comparator if c.core is not None}
ONE = Decimal(1)


@dataclass(frozen=True)
class RelativeBound:
    """Every value of `path` is `comparator` `share` x every value of `other`, on one entity."""

    path: URIRef
    other: URIRef
    share: Decimal
    comparator: Comparator

    def __post_init__(self):
        if not isinstance(self.path, URIRef) or not isinstance(self.other, URIRef):
            raise VariationError("a relative bound compares two properties (IRIs)")
        if self.path == self.other:
            raise VariationError(f"a relative bound compares {short(self.path)} with another "
                                 "property, not with itself")
        if not isinstance(self.comparator, Comparator):
            raise VariationError("a relative bound's comparator is a shares.Comparator")
        share = as_decimal(self.share, "the share")
        if share < 0:
            raise VariationError(f"the share {share} of {short(self.other)} is negative")
        object.__setattr__(self, "share", share)
        if share == ONE and self.comparator.minimum:  # x >= y is kept as y <= x
            path, other = self.other, self.path
            object.__setattr__(self, "path", path)
            object.__setattr__(self, "other", other)
            object.__setattr__(self, "comparator", self.comparator.flipped)

    @property
    def core(self) -> bool:
        """Written in SHACL core (sh:lessThan / sh:lessThanOrEquals) rather than SPARQL."""
        return self.share == ONE and self.comparator.core is not None

    @property
    def component(self) -> URIRef:
        """The SHACL constraint component a failure is reported under."""
        return CORE_COMPONENTS[self.comparator.core] if self.core else SPARQL_COMPONENT

    def bound_text(self) -> str:
        other = path_text((self.other,))
        return other if self.share == ONE else f"{self.share} × {other}"

    def describe(self) -> str:
        return f"{path_text((self.path,))} {self.comparator.symbol} {self.bound_text()}"

    def pairs(self, node) -> list[tuple[object, object]]:
        return [(v, w) for v in node.values_at((self.path,)) for w in node.values_at((self.other,))]

    def pair_holds(self, value, other) -> bool:
        return is_number(value) and is_number(other) and \
            self.comparator.holds(value, self.share * other)

    def contains(self, node, knowledge=None) -> bool:
        return all(self.pair_holds(v, w) for v, w in self.pairs(node))

    def explain(self, node, knowledge=None, variation_id: str | None = None) -> Comparison:
        """`C1 contentLevel 0.05 is below 0.3 × contentVolume 0.3 = 0.09`, with the signed change
        of the value that reaches the bound (+: raise it)."""
        entity, name = node.id, path_text((self.path,))
        pairs = self.pairs(node)
        if not pairs:
            return Comparison("Share", True, entity=entity, path=(self.path,),
                              variation=variation_id, component=self.component, message=(
                                  f"{short(entity)} has no {name} or no {path_text((self.other,))}"
                                  f", so {self.describe()} has nothing to compare"))
        reasons = tuple(self._pair(v, w) for v, w in pairs)
        first = next((r for r in reasons if not r.holds), reasons[0])
        holds = all(r.holds for r in reasons)
        return Comparison("Share", holds, value=first.value, target=self, reasons=reasons,
                          distance=first.distance, entity=entity, path=(self.path,),
                          variation=variation_id, component=self.component,
                          message=f"{short(entity)} {first.message}")

    def _pair(self, value, other) -> Comparison:
        name, comparator, other_name = path_text((self.path,)), self.comparator, path_text((self.other,))
        if not (is_number(value) and is_number(other)):
            return Comparison("Pair", False, value=value, message=(
                f"{name} {show(value)} and {other_name} {show(other)} are not both numbers"))
        bound = self.share * other
        holds = comparator.holds(value, bound)
        of = f"{other_name} {show(other)}" if self.share == ONE else \
            f"{self.share} × {other_name} {show(other)} = {show(bound)}"
        lower, strict = comparator.minimum, comparator in (Comparator.MORE_THAN, Comparator.LESS_THAN)
        leaf = boolean("Less" if strict else "LessEqual", holds,
                       **({"bound": bound, "value": value} if lower else {"value": value, "bound": bound}))
        if holds:
            word = "is " + comparator.words
        else:
            word = ("is below" if value < bound else "equals") if lower else \
                ("is above" if value > bound else "equals")
        return Comparison("Pair", holds, value=value, target=bound, reasons=(leaf,),
                          distance=None if holds else bound - value,
                          message=f"{name} {show(value)} {word} {of}")

    # --- SHACL -----------------------------------------------------------------------------

    def query(self) -> str:
        """The SHACL-SPARQL text for other engines: a violation per value pair that is not
        numeric or does not compare (COALESCE turns a type error into a violation, as kgoal
        reads a non-number)."""
        return (f"SELECT $this ?value WHERE {{ $this <{self.path}> ?value . "
                f"$this <{self.other}> ?other . "
                f"FILTER (!COALESCE(?value {self.comparator.operator} {self.share} * ?other, false)) }}")

    def write_shacl(self, sink: ShapeSink, owner) -> None:
        shape = BNode()
        sink.add(owner, SH.property, shape)
        sink.add(shape, SH.path, self.path)
        if self.core:
            sink.add(shape, self.comparator.core, self.other)
            return
        sink.add(shape, self.comparator.term, self.other)
        sink.add(shape, KG.share, sink.term(self.share))
        constraint = BNode()
        sink.add(shape, SH.sparql, constraint)
        sink.add(constraint, RDF.type, SH.SPARQLConstraint)
        sink.add(constraint, SH.message, Literal(f"{path_text((self.path,))} is not "
                                                 f"{self.comparator.words} {self.bound_text()}"))
        sink.add(constraint, SH.select, Literal(self.query()))

    @staticmethod
    def is_bound_shape(reader: ShapeSource, shape) -> bool:
        keys = set(reader.graph.predicates(shape, None))
        return bool(keys & (set(BY_TERM) | set(BY_CORE) | {KG.share}))

    @staticmethod
    def read_shacl(reader: ShapeSource, shape) -> RelativeBound:
        """A bound's property shape; refused when its query is not the one its terms give."""
        path = reader.path(shape)
        keys = set(reader.graph.predicates(shape, None))
        used = [k for k in (*BY_TERM, *BY_CORE) if k in keys]
        where = f"the relative bound on {' / '.join(short(p) for p in path)}"
        if len(used) != 1:
            reader.fail(f"{where} needs exactly one of kg:atLeastShareOf, kg:moreThanShareOf, "
                        "kg:atMostShareOf, kg:lessThanShareOf, sh:lessThan, sh:lessThanOrEquals "
                        f"(found {len(used)})", used[0] if used else KG.share)
        if len(path) != 1:
            reader.fail(f"{where} compares two properties of the same entity, so its sh:path is "
                        "one property", used[0])
        key = used[0]
        other = reader.single(shape, key)
        if not isinstance(other, URIRef):
            reader.fail(f"{where}: {short(key)} names a property", key)
        extra = {k for k in keys if str(k).startswith(str(SH))} - {SH.path, SH.sparql, key} \
            - META_PARAMETERS
        if extra:
            reader.fail(f"{where} uses {', '.join(sorted(short(k) for k in extra))}; give the "
                        "property's other constraints a property shape of their own", sorted(extra)[0])
        if key in BY_CORE:
            if (shape, KG.share, None) in reader.graph or (shape, SH.sparql, None) in reader.graph:
                reader.fail(f"{where}: {short(key)} compares with a share of 1; kg:share and "
                            "sh:sparql go with the kgoal terms", key)
            return RelativeBound(path[0], other, ONE, BY_CORE[key])
        share = reader.number(shape, KG.share)
        if share is None:
            reader.fail(f"{where}: {short(key)} needs kg:share, the factor", KG.share)
        if share < 0:
            reader.fail(f"{where}: kg:share {share} must be a number, 0 or more", KG.share)
        try:
            bound = RelativeBound(path[0], other, share, BY_TERM[key])
        except VariationError as error:
            reader.fail(f"{where}: {error.detail}", key)
        if share == ONE and bound.core:
            reader.fail(f"{where}: a share of 1 is written in SHACL core ({short(bound.path)} "
                        f"{short(bound.comparator.core)} {short(bound.other)}), not with "
                        f"{short(key)}", KG.share)
        _check_query(reader, shape, bound, where)
        return bound


def _normal(text: str) -> str:
    return re.sub(r"\s+", " ", text).strip()


def _check_query(reader: ShapeSource, shape, bound: RelativeBound, where: str) -> None:
    """The shape's sh:sparql must be the query kgoal generates from its terms: another engine
    runs the query and kgoal the terms, so any difference would give two verdicts."""
    constraints = list(reader.graph.objects(shape, SH.sparql))
    if len(constraints) != 1:
        reader.fail(f"{where} needs one sh:sparql constraint, the query kgoal writes for it "
                    f"(found {len(constraints)}): {bound.query()}", SH.sparql)
    constraint = constraints[0]
    keys = set(reader.graph.predicates(constraint, None)) - {RDF.type, SH.select} - META_PARAMETERS
    if keys:
        reader.fail(f"{where}: its sh:sparql constraint uses {', '.join(sorted(short(k) for k in keys))}, "
                    "which kgoal does not generate", sorted(keys)[0])
    text = reader.single(constraint, SH.select)
    if not isinstance(text, Literal) or _normal(str(text)) != _normal(bound.query()):
        reader.fail(f"{where}: its sh:sparql query is not the one its kgoal terms give "
                    f"({bound.describe()}), so SHACL engines would check something else; "
                    f"write: {bound.query()}", SH.select)
