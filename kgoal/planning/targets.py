"""What a plan aims at: the entities a variation admits and the levels inside its bounds.

Shared by the strategies and the proofs of unreachability, so that all of them read a numeric
variation the same way (its members within the property's domain and the entity's volume).
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Iterator
from dataclasses import dataclass
from decimal import Decimal

from rdflib import URIRef

from kgoal.check.comparison import domain_set
from kgoal.model.environment import Environment, Node
from kgoal.model.knowledge import Knowledge
from kgoal.model.terms import KG
from kgoal.variations.algebra import InstanceVariation, PropertyVariation, location_parts
from kgoal.variations.intervals import IntervalSet, Span, interval_set
from kgoal.world.layout import ROOM, Kind, crowds, footprint_radius, solid

RESOLUTION = Decimal("0.001")  # one millilitre: how far inside an open bound a plan aims
ASIDE_RADII = (0.10, 0.14, 0.18, 0.24, 0.30)  # metres from where a thing in the way stands
ASIDE_DIRECTIONS = 12
EDGE = 0.05  # metres a thing set aside keeps from its support's edge
EDGE_SLACK = 0.0002  # metres beyond a footprint's edge a place is tried at, so rounding keeps it free
SPREAD = (Decimal("0.5"), Decimal("0.25"), Decimal("0.75"), Decimal(0), Decimal(1))  # of a zone's span


def admitted(variation: InstanceVariation, env: Environment, knowledge: Knowledge) -> list:
    """Entities whose identity and concept fit the variation (skills never change those)."""
    return [
        node for node in env.entities.values()
        if (variation.entity is None or node.id == variation.entity)
        and (variation.concept is None or variation.concept.contains(node.types, knowledge))
    ]


def level_set(prop: PropertyVariation, node, knowledge: Knowledge):
    """The reachable members of a numeric property variation for this entity: the variation's
    numbers within the property's domain and, for contentLevel, the entity's volume."""
    members = interval_set(prop.variation)
    domain = domain_set(prop.path[-1], knowledge)
    if domain is not None:
        members = members.intersection(domain)
    if prop.path == (KG.contentLevel,):
        volume = node.value(KG.contentVolume)
        if isinstance(volume, Decimal):
            members = members.intersection(IntervalSet.of([Span(Decimal(0), volume, True, True)]))
    return members


class LevelSets:
    """`level_set` per property variation and entity, each computed once: it depends only on
    the variation and the entity's volume, which no skill inside the joint fragment changes.
    Keyed by the variation's identity, so one instance serves the goal it was made for."""

    def __init__(self, knowledge: Knowledge):
        self.knowledge = knowledge
        self._found: dict[tuple[int, URIRef], tuple[PropertyVariation, IntervalSet]] = {}

    def of(self, prop: PropertyVariation, node) -> IntervalSet:
        key = (id(prop), node.id)
        found = self._found.get(key)
        if found is None or found[0] is not prop:
            found = self._found[key] = (prop, level_set(prop, node, self.knowledge))
        return found[1]


def level_gap(members: IntervalSet, level: Decimal) -> Decimal:
    """How far `level` must move to reach the members (positive: up), 0 if it is inside."""
    distance = members.nearest(level)
    return distance if distance is not None else Decimal(0)


def aim_points(members: IntervalSet) -> list[Decimal]:
    """Levels a plan aims at: each span's bounds, one millilitre inside an open bound."""
    points = []
    for span in members.spans:
        for bound, is_closed, inward in ((span.lower, span.lower_closed, 1),
                                         (span.upper, span.upper_closed, -1)):
            if bound is None:
                continue
            point = bound if is_closed else bound + inward * RESOLUTION
            if span.contains(point):
                points.append(point)
            elif span.lower is not None and span.upper is not None:
                points.append((span.lower + span.upper) / 2)
    return points


def spots(ranges: dict[URIRef, tuple[Decimal, Decimal]]) -> Iterator[dict[URIRef, Decimal]]:
    """Coordinates inside a zone (`ranges`: axis -> lowest and highest aim point), its middle
    first, then spread over it, nearest the middle first: where a person would set a thing
    down when the middle is taken."""
    axes = list(ranges)
    grid = [[lo + (hi - lo) * share for share in SPREAD] for lo, hi in ranges.values()]
    middle = [(lo + hi) / 2 for lo, hi in ranges.values()]
    points = sorted(set(itertools.product(*grid)),
                    key=lambda p: sum((a - m) ** 2 for a, m in zip(p, middle, strict=True)))
    for point in points:
        yield dict(zip(axes, point, strict=True))


@dataclass(frozen=True)
class Footprints:
    """The footprints a place for one entity must keep clear of: every other entity standing
    on the same reference (furniture aside), gathered once for all the places tried."""

    radius: float  # the entity's own (0 for one without a solid)
    others: tuple[tuple[URIRef, tuple[float, float], float], ...]  # entity, (x, y), radius

    @classmethod
    def around(cls, env: Environment, knowledge: Knowledge, node: Node, reference: URIRef) -> Footprints:
        own = solid(node.id, node, knowledge)
        if own is None:
            return cls(0.0, ())
        others = []
        for other in env.entities.values():
            other_reference, position = location_parts(other.value(KG.location))
            if other.id == node.id or other_reference != reference:
                continue
            body = solid(other.id, other, knowledge)
            if body is not None and body.kind is not Kind.FURNITURE:
                others.append((other.id, _xy(position), footprint_radius(body.shape, body.size)))
        return cls(footprint_radius(own.shape, own.size), tuple(others))

    def occupants(self, coords: dict[URIRef, Decimal], room: float = 0.0) -> list[URIRef]:
        """The entities the one set down at `coords` would come nearer than `room` (see
        `kgoal.world.layout.crowds`): what stands where it should go."""
        here = _xy(coords)
        return [iri for iri, there, radius in self.others if crowds(here, self.radius, there, radius, room)]

    def crowded(self, coords: dict[URIRef, Decimal], room: float = 0.0) -> bool:
        return bool(self.occupants(coords, room))

    def uncovered(self, coords: dict[URIRef, Decimal], ranges: dict[URIRef, tuple[Decimal, Decimal]],
                  room: float = 0.0) -> dict[URIRef, Decimal] | None:
        """A place in the zone (`ranges` in x and y, the rest as in `coords`) that keeps `room`
        from every footprint, nearest the middle; None when there is none. Exact, not sampled:
        the places left free are the zone minus open discs, and if any is left, one of its
        corners is, so the zone's corners, where a disc's edge crosses the zone's and where two
        discs' edges cross are all that need trying (each pushed out by EDGE_SLACK so that
        rounding to 0.1 mm keeps it free)."""
        if not set(ranges) <= {KG.x, KG.y}:
            return None
        box = [tuple(float(v) for v in ranges.get(a, (coords.get(a, Decimal(0)),) * 2)) for a in (KG.x, KG.y)]
        discs = [(there, self.radius + room + EDGE_SLACK + radius) for _, there, radius in self.others]
        candidates = [(x, y) for x in box[0] for y in box[1]]
        for (cx, cy), r in discs:
            for axis, (lo, hi) in enumerate(box):
                for line in (lo, hi):  # where the circle crosses the zone's edge at x = line (or y)
                    offset = line - (cx, cy)[axis]
                    if abs(offset) <= r:
                        half = math.sqrt(r * r - offset * offset)
                        along = (cy, cx)[axis]
                        candidates += [(line, along + half), (line, along - half)] if axis == 0 else \
                            [(along + half, line), (along - half, line)]
        for (a, ra), (b, rb) in itertools.combinations(discs, 2):
            candidates += _crossings(a, ra, b, rb)
        middle = [(lo + hi) / 2 for lo, hi in box]
        for x, y in sorted(candidates, key=lambda c: math.dist(c, middle)):
            if not (box[0][0] <= x <= box[0][1] and box[1][0] <= y <= box[1][1]):
                continue
            point = {**coords, KG.x: Decimal(f"{x:.4f}"), KG.y: Decimal(f"{y:.4f}")}
            if not self.crowded(point, room):
                return point
        return None


def _crossings(a, ra: float, b, rb: float) -> list[tuple[float, float]]:
    """Where two circles cross (none when they do not)."""
    d = math.dist(a, b)
    if d == 0 or d > ra + rb or d < abs(ra - rb):
        return []
    along = (ra * ra - rb * rb + d * d) / (2 * d)
    height = math.sqrt(max(ra * ra - along * along, 0.0))
    mx, my = a[0] + along * (b[0] - a[0]) / d, a[1] + along * (b[1] - a[1]) / d
    return [(mx + height * (b[1] - a[1]) / d, my - height * (b[0] - a[0]) / d),
            (mx - height * (b[1] - a[1]) / d, my + height * (b[0] - a[0]) / d)]


def aside(env: Environment, knowledge: Knowledge, node: Node, keep_clear: tuple[Node, dict]
          ) -> Iterator[dict[URIRef, Decimal]]:
    """Free places for `node` on the support it stands on, nearest first, with room for the
    fingers beside every other entity and beside `keep_clear` (an entity and the coordinates
    it is about to be set down at): where a person puts a thing that is in the way."""
    reference, position = location_parts(node.value(KG.location))
    support = env.entities.get(reference)
    body = solid(support.id, support, knowledge) if support is not None else None
    around = Footprints.around(env, knowledge, node, reference)
    if body is None or not around.radius:
        return
    other, there = keep_clear
    other_body = solid(other.id, other, knowledge)
    centre = _xy(position)
    for distance in ASIDE_RADII:
        for k in range(ASIDE_DIRECTIONS):
            angle = 2 * math.pi * k / ASIDE_DIRECTIONS
            spot = (centre[0] + distance * math.cos(angle), centre[1] + distance * math.sin(angle))
            if any(abs(spot[i]) > body.size[i] / 2 - EDGE - around.radius for i in (0, 1)):
                continue
            coords = {**position, KG.x: Decimal(f"{spot[0]:.3f}"), KG.y: Decimal(f"{spot[1]:.3f}")}
            if other_body is not None and crowds(spot, around.radius, _xy(there),
                                                 footprint_radius(other_body.shape, other_body.size), ROOM):
                continue
            if not around.crowded(coords, ROOM):
                yield coords


def _xy(coords) -> tuple[float, float]:
    return float(coords.get(KG.x, Decimal(0))), float(coords.get(KG.y, Decimal(0)))
