"""Liquid that flows while a container is tipped: the paper's pouring convention, simulated.

Liquid is not simulated as fluid. Instead, each physics step, a source tipped past the pouring
angle loses `rate × dt` litres, which land in the target if the source's mouth is over the
target's opening, and otherwise wherever they fall (`ledger.surfaces`: into another open
container, onto a table, the floor). With the paper's t = 10 s/L, a pour of a litres therefore
takes a × 10 s of simulated tipping, and the amount that arrives is what the simulated motion
achieved, not what the plan assumed. The flow is exact (fractions), capped at the planned
amount (the robot tips back as the amount is reached); the litres it moves are whole
microlitres, so the ledger's total never changes by rounding.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from decimal import ROUND_FLOOR, Decimal
from fractions import Fraction

from rdflib import URIRef

from kgoal.simulation.liquid.ledger import LiquidLedger, surfaces, tidy
from kgoal.simulation.liquid.model import LiquidModel
from kgoal.world.rotations import Vector

POURING_ANGLE = math.radians(90.0)  # tipped past horizontal, the liquid runs out
MICROLITRE = Decimal("0.000001")
OVER_TARGET = 0.9  # the mouth must be within this share of the target's radius of its middle
SPILL_PER_STEP = Decimal("0.01")  # litres a fallen open container loses per physics step


class FlowModel(LiquidModel):
    """Contents as numbers the flow observers change (the abstract model; the default).
    Besides the scene's contents it keeps what was spilled where, what went into a container
    it was not meant for, and what a utensil carries (a spoonful)."""

    name = "flow"

    def __init__(self) -> None:
        self.spills: dict[URIRef | None, Decimal] = {}
        self.astray: dict[URIRef, Decimal] = {}
        self.carried: dict[URIRef, Decimal] = {}  # utensil -> litres on it

    def fill(self, scene, container: URIRef, litres: Decimal) -> None:
        """Nothing to build: the contents are the numbers in scene.contents."""

    def measured(self, scene) -> dict[URIRef, Decimal]:
        return scene.contents

    def observers(self) -> list:
        return [Spillage()]

    def ledger(self, scene, held: frozenset[URIRef] = frozenset()) -> LiquidLedger:
        hand = {c: v for c, v in scene.contents.items() if c in held}
        hand.update((u, v) for u, v in self.carried.items() if v > 0)
        return LiquidLedger({c: v for c, v in scene.contents.items() if c not in held}, hand,
                            dict(self.spills), dict(self.astray))

    def fall(self, scene, litres: Decimal, point: Vector, exclude=(),
             meant_for: URIRef | None = None) -> None:
        """`litres`, already taken from where they were, fall from `point`: into the open
        container below it or onto the surface below it (`meant_for` is never landed in)."""
        if litres <= 0:
            return
        landing = surfaces(scene, exclude, () if meant_for is None else (meant_for,)).below(point)
        if landing.into:
            scene.contents[landing.place] = tidy(scene.contents[landing.place] + litres)
            self.astray[landing.place] = tidy(self.astray.get(landing.place, Decimal(0)) + litres)
        else:
            self.spills[landing.place] = tidy(self.spills.get(landing.place, Decimal(0)) + litres)
            scene.spilled += litres

    def scoop(self, scene, source: URIRef, utensil: URIRef, litres: Decimal) -> Decimal:
        """A utensil dipped into `source` takes up to `litres` of it; returns what it took."""
        taken = min(litres, scene.contents[source])
        scene.contents[source] = tidy(scene.contents[source] - taken)
        self.carried[utensil] = self.carried.get(utensil, Decimal(0)) + taken
        return taken

    def tip_off(self, scene, utensil: URIRef, point: Vector, target: URIRef) -> Decimal:
        """What the utensil carries leaves it at `point`: into `target` when the point is over
        its opening, else wherever it falls. Returns the litres that went into `target`."""
        litres = self.carried.pop(utensil, Decimal(0))
        mouth = scene.top_centre(target)
        if (math.dist(point[:2], mouth[:2]) < scene.bodies[target].size[0] / 2 * OVER_TARGET
                and point[2] > mouth[2] and scene.is_open(target)):
            scene.contents[target] = tidy(scene.contents[target] + litres)
            return litres
        self.fall(scene, litres, point, exclude=(utensil,), meant_for=target)
        return Decimal(0)


def _decimal(value: Fraction) -> Decimal:
    exact = Decimal(value.numerator) / Decimal(value.denominator)
    return exact.quantize(MICROLITRE).normalize() + 0


def _whole_microlitres(value: Fraction) -> Decimal:
    exact = Decimal(value.numerator) / Decimal(value.denominator)
    return exact.quantize(MICROLITRE, rounding=ROUND_FLOOR)


@dataclass
class Flow:
    """An observer of the scene that moves liquid from `source` to `target` while tipped."""

    source: URIRef
    target: URIRef
    limit: Fraction  # litres this pour may move
    rate: Fraction  # litres per simulated second
    into_target: Fraction = Fraction(0)
    spilled: Fraction = Fraction(0)  # what missed the target, wherever it went
    _moved: Decimal = Decimal(0)  # whole microlitres taken from the source so far
    _arrived: Decimal = Decimal(0)  # of those, into the target

    @property
    def poured(self) -> Fraction:
        return self.into_target + self.spilled

    def __call__(self, scene) -> None:
        held = scene.contents[self.source]
        if self.poured >= self.limit or held <= 0 or scene.tilt(self.source) < POURING_ANGLE:
            return
        amount = min(self.rate * Fraction(scene.timestep), self.limit - self.poured, Fraction(held))
        over = self.over_target(scene)
        if over:
            self.into_target += amount
        else:
            self.spilled += amount
        litres = min(_whole_microlitres(self.poured) - self._moved, held)
        if self.poured >= self.limit or litres == held:  # the last drop: exact, not floored
            litres = min(_decimal(self.poured) - self._moved, held)
        if litres <= 0:
            return
        self._moved += litres
        scene.contents[self.source] = tidy(held - litres)
        # what the target is owed (this step's or an earlier one's rounding) goes to it first
        into = min(litres, max(Decimal(0), _decimal(self.into_target) - self._arrived))
        self._arrived += into
        scene.contents[self.target] = tidy(scene.contents[self.target] + into)
        scene.liquid.fall(scene, litres - into, scene.top_centre(self.source), exclude=(self.source,),
                          meant_for=self.target)

    def over_target(self, scene) -> bool:
        mouth = scene.top_centre(self.source)
        opening = scene.top_centre(self.target)
        radius = scene.bodies[self.target].size[0] / 2
        return math.dist(mouth[:2], opening[:2]) < radius * OVER_TARGET and mouth[2] > opening[2]

    @property
    def arrived(self) -> Decimal:
        return _decimal(self.into_target)

    @property
    def missed(self) -> Decimal:
        return _decimal(self.spilled)


@dataclass
class Spillage:
    """An observer that empties open containers lying tipped past the pouring angle (a cup
    that fell over), except the source of a pour in progress, which its Flow accounts for.
    They empty fast: 10 mL per physics step (2.4 L/s), which also keeps the decimals exact;
    what runs out lands where the ledger says (`FlowModel.fall`)."""

    per_step: Decimal = SPILL_PER_STEP
    spilled: dict = field(default_factory=dict)  # container -> litres lost

    def __call__(self, scene) -> None:
        pouring = {o.source for o in scene.observers if isinstance(o, Flow)}
        for iri, litres in tuple(scene.contents.items()):
            if litres <= 0 or iri in pouring or scene.tilt(iri) < POURING_ANGLE or not scene.is_open(iri):
                continue
            lost = min(self.per_step, litres)
            self.spilled[iri] = self.spilled.get(iri, Decimal(0)) + lost
            scene.contents[iri] = tidy(litres - lost)
            scene.liquid.fall(scene, lost, scene.top_centre(iri), exclude=(iri,))
