"""Where every litre is: in a container, spilled (onto which surface, or the floor), or in the hand.

A liquid model answers `ledger(scene, held)` after every step of a run; the trace keeps the
answers, so the litres a run loses are named with the place they went and the step that lost
them. The total of a ledger is the same at every step of a run: liquid is moved, never made or
destroyed (`tests/test_liquid_ledger.py` checks this over runs that spill).

Liquid that leaves a container lands on whatever lies highest under the point it leaves from:
into an open, upright container whose mouth is there, else onto the top of a body (a table,
another object) whose extent covers the point, else the floor (`None` in a ledger).
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field
from decimal import Decimal

from rdflib import URIRef

from kgoal.world.rotations import Vector

FLOOR = "floor"  # the key of liquid on the floor in JSON (it is no entity of the environment)
UPRIGHT = math.radians(45.0)  # a container leaning further than this takes in nothing poured


def litres_text(litres: Decimal) -> str:
    """A litre figure as the project writes numbers: a plain decimal, no exponent."""
    text = format(litres.normalize(), "f")
    return "0" if text in ("-0", "0") else text


def tidy(litres: Decimal) -> Decimal:
    """The same number without trailing zeros (0.020000 -> 0.02), as files should show it."""
    return Decimal(litres_text(litres))


def _total(values: Iterable[Decimal]) -> Decimal:
    return sum(values, start=Decimal(0))


@dataclass(frozen=True)
class LiquidLedger:
    """The litres in each container, in the hand and spilled (by place: an entity, or None for
    the floor) at one moment. `astray` says how much of the containers' litres went into a
    container other than the one a skill poured into (counted in `containers` too)."""

    containers: Mapping[URIRef, Decimal]
    in_hand: Mapping[URIRef, Decimal] = field(default_factory=dict)  # held container or utensil
    spilled_where: Mapping[URIRef | None, Decimal] = field(default_factory=dict)
    astray: Mapping[URIRef, Decimal] = field(default_factory=dict)

    @property
    def in_containers(self) -> Decimal:
        return _total(self.containers.values())

    @property
    def held(self) -> Decimal:
        return _total(self.in_hand.values())

    @property
    def spilled(self) -> Decimal:
        return _total(self.spilled_where.values())

    @property
    def total(self) -> Decimal:
        return self.in_containers + self.held + self.spilled

    def spilled_since(self, earlier: LiquidLedger) -> dict[URIRef | None, Decimal]:
        """Litres that landed at each place after `earlier` was taken."""
        out = {}
        for place, litres in self.spilled_where.items():
            more = litres - earlier.spilled_where.get(place, Decimal(0))
            if more > 0:
                out[place] = more
        return out

    def astray_since(self, earlier: LiquidLedger) -> dict[URIRef, Decimal]:
        """Litres that went into each container not meant to receive them after `earlier`."""
        return {c: litres - earlier.astray.get(c, Decimal(0)) for c, litres in self.astray.items()
                if litres > earlier.astray.get(c, Decimal(0))}

    def to_json(self) -> dict:
        return {"total": litres_text(self.total), "in_containers": litres_text(self.in_containers),
                "containers": {str(c): litres_text(v) for c, v in self.containers.items()},
                "spilled": litres_text(self.spilled),
                "spilled_where": {FLOOR if p is None else str(p): litres_text(v)
                                  for p, v in self.spilled_where.items()},
                "in_hand": litres_text(self.held),
                "held": {str(c): litres_text(v) for c, v in self.in_hand.items()},
                "spilled_into": {str(c): litres_text(v) for c, v in self.astray.items()}}


@dataclass(frozen=True)
class Landing:
    """Where liquid falling from a point ends up: `into` an open container, or `onto` a
    surface (None: the floor)."""

    place: URIRef | None
    into: bool


@dataclass(frozen=True)
class Surfaces:
    """What falling liquid can land on, as the scene stands now (looked up once)."""

    openings: tuple[tuple[URIRef, Vector, float], ...]  # open upright container, mouth, radius
    tops: tuple[tuple[URIRef, tuple], ...]  # body, its axis-aligned bounding box

    def below(self, point: Vector) -> Landing:
        best: tuple[float, Landing] | None = None
        for iri, mouth, radius in self.openings:
            if math.dist(point[:2], mouth[:2]) < radius and mouth[2] <= point[2]:
                if best is None or mouth[2] > best[0]:
                    best = (mouth[2], Landing(iri, True))
        for iri, (low, high) in self.tops:
            if best is not None and best[1].place == iri:
                continue  # its mouth took the liquid in
            inside = all(low[i] <= point[i] <= high[i] for i in range(2))
            if inside and high[2] <= point[2] + 1e-6 and (best is None or high[2] > best[0]):
                best = (high[2], Landing(iri, False))
        return best[1] if best is not None else Landing(None, False)


def surfaces(scene, exclude: Iterable[URIRef] = (), no_opening: Iterable[URIRef] = ()) -> Surfaces:
    """The landing places of the scene but the bodies in `exclude` (the container pouring);
    containers in `no_opening` count as surfaces only (the target, which its pour accounts for)."""
    import pybullet as p

    skip, closed = set(exclude), set(no_opening)
    openings, tops = [], []
    for iri, body in scene.bodies.items():
        if iri in skip:
            continue
        if (iri in scene.contents and iri not in closed and scene.is_open(iri)
                and scene.tilt(iri) < UPRIGHT):
            openings.append((iri, scene.top_centre(iri), body.size[0] / 2))
        tops.append((iri, p.getAABB(body.body, physicsClientId=scene.client)))
    return Surfaces(tuple(openings), tuple(tops))
