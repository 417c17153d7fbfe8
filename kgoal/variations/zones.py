"""Location variations: a reference instance plus a pose region (a box or a ball) relative to it."""

from __future__ import annotations

from abc import abstractmethod
from dataclasses import dataclass, replace
from decimal import Decimal

from rdflib import RDF, BNode, Literal, URIRef
from rdflib.namespace import SH

from kgoal.model.errors import VariationError
from kgoal.model.knowledge import local, short
from kgoal.model.terms import KG
from kgoal.variations.base import ShaclForm, ShapeSink, ShapeSource, Variation, not_numeric
from kgoal.variations.comparison import Comparison, Why, boolean
from kgoal.variations.concepts import NODE
from kgoal.variations.spans import IntervalSet
from kgoal.variations.values import AXES, as_decimal, location_parts, show

__all__ = ["AXES", "BallZone", "BoxZone", "location_parts"]


class _Zone(Variation):
    """What both zones share: the reference, their SHACL node, and its reasons."""

    reference: URIRef | None

    def spans(self) -> IntervalSet:
        raise not_numeric(self)

    def components(self, value, knowledge) -> tuple[URIRef, ...]:
        return (NODE,)

    def where(self) -> str:
        return f"on {short(self.reference)}" if self.reference else "anywhere"

    def reference_reasons(self, reference) -> list[Comparison]:
        if self.reference is None:
            return []
        same = reference == self.reference
        return [Comparison("Reference", same, value=reference, target=self.reference,
                           path=(KG.reference,),
                           message=f"reference {show(reference)} {'is' if same else 'is not'} "
                                   f"{show(self.reference)}")]

    def write_shacl(self, sink: ShapeSink, node) -> None:
        inner = BNode()
        sink.add(node, SH.node, inner)
        if self.reference is not None:
            ref = BNode()
            sink.add(inner, SH.property, ref)
            sink.add(ref, SH.path, KG.reference)
            sink.add(ref, SH.hasValue, self.reference)
        self.write_region(sink, node, inner)

    @abstractmethod
    def write_region(self, sink: ShapeSink, node, inner) -> None:
        """Add the region's constraints: per-axis shapes on `inner`, or a centre and radius."""


@dataclass(frozen=True)
class BoxZone(_Zone):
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

    def describe(self) -> str:
        axes = ", ".join(f"{local(a)} ∈ {v.describe()}" for a, v in self.axes())
        return f"{self.where()} with {axes}" if axes else self.where()

    def why(self, value, holds, knowledge) -> Why:
        reference, position = location_parts(value)
        reasons = self.reference_reasons(reference)
        for axis, variation in self.axes():
            coordinate = position.get(axis)
            if coordinate is None:
                reasons.append(Comparison("Missing", False, path=(KG.pose, axis),
                                          message=f"the pose has no {short(axis)}"))
            else:
                reasons.append(replace(variation.explain(coordinate), path=(KG.pose, axis)))
        return Why(tuple(reasons))

    def write_region(self, sink: ShapeSink, node, inner) -> None:
        for axis, variation in self.axes():
            sink.property_shape(inner, (KG.pose, axis), variation, required=True)


@dataclass(frozen=True)
class BallZone(_Zone):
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

    def describe(self) -> str:
        centre = ", ".join(map(str, self.center))
        return f"{self.where()} within {self.radius} m of ({centre})"

    def why(self, value, holds, knowledge) -> Why:
        reference, position = location_parts(value)
        reasons = self.reference_reasons(reference)
        squared = self.squared_distance(position)
        if squared is None:
            reasons.append(Comparison("Missing", False, path=(KG.pose,),
                                      message="the pose lacks x, y or z"))
        else:
            reasons.append(boolean("LessEqual", squared <= self.radius**2,
                                   distance=squared.sqrt().quantize(Decimal("0.0001")),
                                   radius=self.radius))
        return Why(tuple(reasons))

    def write_region(self, sink: ShapeSink, node, inner) -> None:
        center = BNode()
        sink.add(node, KG.center, center)
        for axis, c in zip(AXES, self.center, strict=True):
            sink.add(center, axis, sink.term(c))
        sink.add(node, KG.radius, sink.term(self.radius))
        constraint = BNode()
        sink.add(inner, SH.sparql, constraint)
        sink.add(constraint, RDF.type, SH.SPARQLConstraint)
        sink.add(constraint, SH.message, Literal(
            f"position is farther than {self.radius} m from ({', '.join(map(str, self.center))})"))
        sink.add(constraint, SH.select, Literal(self.ball_query()))

    def ball_query(self) -> str:
        coords = "".join(f" ?p <{axis}> ?{local(axis)} ." for axis in AXES)
        squares = " + ".join(f"(?{local(a)} - {c}) * (?{local(a)} - {c})"
                             for a, c in zip(AXES, self.center, strict=True))
        return (f"SELECT $this ?value WHERE {{ OPTIONAL {{ $this <{KG.pose}> ?p .{coords} "
                f"BIND ({squares} AS ?value) }} FILTER (!bound(?value) || ?value > {self.radius ** 2}) }}")


def _read_inner(reader: ShapeSource, inner) -> tuple[URIRef | None, dict[URIRef, Variation]]:
    reference, axes = None, {}
    for shape in reader.graph.objects(inner, SH.property):
        path = reader.path(shape)
        if path == (KG.reference,):
            value = reader.single(shape, SH.hasValue)
            if not isinstance(value, URIRef):
                reader.fail("a zone's reference must be sh:hasValue of an entity IRI")
            reference = value
        elif len(path) == 2 and path[0] == KG.pose and path[1] in AXES:
            axes[path[1]] = reader.variation(shape)
        else:
            reader.fail(f"a zone may constrain kg:reference and (kg:pose kg:x|y|z), "
                        f"not {' / '.join(short(p) for p in path)}")
    return reference, axes


def _read_zone(reader: ShapeSource, node) -> list[Variation]:
    inner = reader.single(node, SH.node)
    reference, axes = _read_inner(reader, inner) if inner is not None else (None, {})
    has_sparql = inner is not None and (inner, SH.sparql, None) in reader.graph
    radius = reader.number(node, KG.radius)
    if radius is None and KG.BallZoneVariation not in reader.types(node):
        return [BoxZone(reference, axes.get(KG.x), axes.get(KG.y), axes.get(KG.z))]
    center = reader.single(node, KG.center)
    if radius is None or center is None or not has_sparql:
        reader.fail("a ball zone needs kg:center, kg:radius and its sh:sparql constraint")
    coords = [reader.number(center, axis) for axis in AXES]
    if any(c is None for c in coords):
        reader.fail("a ball zone's kg:center needs kg:x, kg:y and kg:z")
    return [BallZone(reference, tuple(coords), radius)]


BoxZone.shacl_forms = (ShaclForm((), _read_zone, marker=KG.BoxZoneVariation, claims=(SH.node,)),)
BallZone.shacl_forms = (ShaclForm((KG.radius, KG.center), _read_zone, marker=KG.BallZoneVariation,
                                  claims=(SH.node,)),)
