"""Liquid that flows while a container is tipped: the paper's pouring convention, simulated.

Liquid is not simulated as fluid. Instead, each physics step, a source tipped past the pouring
angle loses `rate × dt` litres, which land in the target if the source's mouth is over the
target's opening, and on the table otherwise. With the paper's t = 10 s/L, a pour of a litres
therefore takes a × 10 s of simulated tipping, and the amount that arrives is what the
simulated motion achieved, not what the plan assumed. Arithmetic is exact (fractions), capped
at the planned amount (the robot tips back as the amount is reached); read-back rounds to 1 µL.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from decimal import Decimal
from fractions import Fraction

from rdflib import URIRef

from kgoal.simulation.liquid.model import LiquidModel

POURING_ANGLE = math.radians(90.0)  # tipped past horizontal, the liquid runs out
MICROLITRE = Decimal("0.000001")
OVER_TARGET = 0.9  # the mouth must be within this share of the target's radius of its middle
SPILL_PER_STEP = Decimal("0.01")  # litres a fallen open container loses per physics step


class FlowModel(LiquidModel):
    """Contents as numbers the flow observers change (the abstract model; the default)."""

    name = "flow"

    def fill(self, scene, container: URIRef, litres: Decimal) -> None:
        """Nothing to build: the contents are the numbers in scene.contents."""

    def measured(self, scene) -> dict[URIRef, Decimal]:
        return scene.contents

    def observers(self) -> list:
        return [Spillage()]


def _decimal(value: Fraction) -> Decimal:
    exact = Decimal(value.numerator) / Decimal(value.denominator)
    return exact.quantize(MICROLITRE).normalize() + 0


@dataclass
class Flow:
    """An observer of the scene that moves liquid from `source` to `target` while tipped."""

    source: URIRef
    target: URIRef
    limit: Fraction  # litres this pour may move
    rate: Fraction  # litres per simulated second
    into_target: Fraction = Fraction(0)
    spilled: Fraction = Fraction(0)
    _start: dict = field(default_factory=dict)  # the scene's litres when the flow began

    @property
    def poured(self) -> Fraction:
        return self.into_target + self.spilled

    def __call__(self, scene) -> None:
        if not self._start:
            self._start = {e: Fraction(scene.contents[e]) for e in (self.source, self.target)}
            self._start[None] = Fraction(scene.spilled)
        held = self._start[self.source] - self.poured
        if self.poured >= self.limit or held <= 0 or scene.tilt(self.source) < POURING_ANGLE:
            return
        amount = min(self.rate * Fraction(scene.timestep), self.limit - self.poured, held)
        if self.over_target(scene):
            self.into_target += amount
        else:
            self.spilled += amount
        scene.contents[self.source] = _decimal(self._start[self.source] - self.poured)
        scene.contents[self.target] = _decimal(self._start[self.target] + self.into_target)
        scene.spilled = _decimal(self._start[None] + self.spilled)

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
    They empty fast: 10 mL per physics step (2.4 L/s), which also keeps the decimals exact."""

    per_step: Decimal = SPILL_PER_STEP
    spilled: dict = field(default_factory=dict)  # container -> litres lost

    def __call__(self, scene) -> None:
        pouring = {o.source for o in scene.observers if isinstance(o, Flow)}
        for iri, litres in scene.contents.items():
            if litres <= 0 or iri in pouring or scene.tilt(iri) < POURING_ANGLE or not scene.is_open(iri):
                continue
            lost = min(self.per_step, litres)
            self.spilled[iri] = self.spilled.get(iri, Decimal(0)) + lost
            scene.contents[iri] = litres - lost
            scene.spilled += lost
