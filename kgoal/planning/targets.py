"""What a plan aims at: the entities a variation admits and the levels inside its bounds.

Shared by the strategies and the proofs of unreachability, so that all of them read a numeric
variation the same way (its members within the property's domain and the entity's volume).
"""

from __future__ import annotations

from decimal import Decimal

from kgoal.check.comparison import domain_set
from kgoal.model.environment import Environment
from kgoal.model.knowledge import Knowledge
from kgoal.model.terms import KG
from kgoal.variations.algebra import InstanceVariation, PropertyVariation
from kgoal.variations.intervals import IntervalSet, Span, interval_set

RESOLUTION = Decimal("0.001")  # one millilitre: how far inside an open bound a plan aims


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
