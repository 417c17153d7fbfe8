"""Variants of an environment, drawn the way users' own kitchens differ from the example.

Variant `i` of seed `s` depends on (s, i) alone: its random stream is seeded with both, so the
same variant comes out serially, on a local cluster or on a remote worker, in any order. What
each draw chose is kept as named quantities for the report (success over each quantity).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from decimal import Decimal

import numpy as np
from rdflib import URIRef

from kgoal.model.environment import Environment, Node
from kgoal.model.errors import KGoalError
from kgoal.model.knowledge import Knowledge, short
from kgoal.model.terms import KG
from kgoal.sweep.spec import Contents, Physics, Placement, VarySpec, share_of
from kgoal.variations.algebra import location_parts
from kgoal.world.frames import Pose, point_in, relative
from kgoal.world.layout import footprint_radius, layout
from kgoal.world.rotations import IDENTITY, about_vertical

PLACEMENT_TRIES = 400
MILLIMETRE = Decimal("0.001")
QUATERNION_PLACES = Decimal("0.000001")


class VariantError(KGoalError):
    """A variant cannot be drawn: the spec asks for more room than the supports have."""


@dataclass(frozen=True)
class Placed:
    """Where a movable entity was put: its support and its position in the support's frame."""

    entity: URIRef
    support: URIRef
    x: float
    y: float
    radius: float


@dataclass(frozen=True)
class Variant:
    index: int
    environment: Environment
    quantities: dict[str, float] = field(default_factory=dict)  # "B contentLevel" -> 0.12
    placed: tuple[Placed, ...] = ()
    attempt: int = 0


def draw_variant(env: Environment, knowledge: Knowledge, spec: VarySpec, seed: int, index: int,
                 attempt: int = 0) -> Variant:
    """Variant `index` of `env` under `spec` (attempt > 0: a redraw of a rejected one)."""
    rng = np.random.default_rng([seed, index, attempt])
    quantities: dict[str, float] = {}
    env = _vary_volumes(env, knowledge, spec.volumes, rng, quantities)
    if spec.contents is not None:
        env = _vary_contents(env, knowledge, spec.contents, rng, quantities)
    if spec.physics is not None:
        env = _vary_physics(env, knowledge, spec.physics, rng, quantities)
    placed: tuple[Placed, ...] = ()
    if spec.placement is not None:
        env, placed = _Placer(env, knowledge, spec.placement, rng, quantities).place_all()
    return Variant(index, env, quantities, placed, attempt)


def movable_entities(env: Environment, knowledge: Knowledge) -> list[URIRef]:
    """Objects standing on furniture: what a person would move around between kitchens."""
    found = []
    for iri, node in env.entities.items():
        ancestors = knowledge.ancestors_of_all(node.types)
        reference, _ = location_parts(node.value(KG.location))
        support = env.entities.get(reference) if reference is not None else None
        if KG.Object in ancestors and KG.Furniture not in ancestors and support is not None \
                and KG.Furniture in knowledge.ancestors_of_all(support.types):
            found.append(iri)
    return found


def _containers(env: Environment, knowledge: Knowledge):
    for iri, node in env.entities.items():
        ancestors = knowledge.ancestors_of_all(node.types)
        if KG.Container in ancestors:
            yield iri, node, ancestors


def _vary_volumes(env, knowledge, volumes, rng, quantities) -> Environment:
    for iri, node, ancestors in _containers(env, knowledge):
        matching = [c for c in volumes if c in ancestors]
        if not matching:
            continue
        concept = max(matching, key=lambda c: len(knowledge.ancestors(c)))  # the most specific
        litres = Decimal(repr(volumes[concept].draw(rng))).quantize(MILLIMETRE)
        level = node.value(KG.contentLevel)
        node = node.with_value(KG.contentVolume, litres)
        if isinstance(level, Decimal) and level > litres:
            node = node.with_value(KG.contentLevel, litres)
        env = env.with_entity(node)
        quantities[f"{short(iri)} contentVolume"] = float(litres)
    return env


def _vary_contents(env, knowledge, contents: Contents, rng, quantities) -> Environment:
    types = [n.value(KG.contentType) for _, n, _ in _containers(env, knowledge) if n.value(KG.contentType)]
    common = max(set(types), key=types.count) if types else None
    for iri, node, ancestors in _containers(env, knowledge):
        volume = node.value(KG.contentVolume)
        if contents.level_share is not None and isinstance(volume, Decimal):
            level = share_of(volume, contents.level_share.draw(rng))
            node = node.with_value(KG.contentLevel, level)
            if level > 0 and node.value(KG.contentType) is None and common is not None:
                node = node.with_value(KG.contentType, common)
            quantities[f"{short(iri)} contentLevel"] = float(level)
        chances = [p for c, p in contents.open_probability.items() if c in ancestors]
        if chances:
            is_open = bool(rng.random() < chances[0])
            node = node.with_value(KG.isOpen, is_open)
            quantities[f"{short(iri)} isOpen"] = float(is_open)
        env = env.with_entity(node)
    return env


def _vary_physics(env, knowledge, physics: Physics, rng, quantities) -> Environment:
    for iri in movable_entities(env, knowledge):
        node = env.entities[iri]
        if physics.friction is not None:
            friction = Decimal(repr(physics.friction.draw(rng))).quantize(Decimal("0.01"))
            node = node.with_value(KG.friction, friction)
            quantities[f"{short(iri)} friction"] = float(friction)
        mass = node.value(KG.mass)
        if physics.mass_factor is not None and isinstance(mass, Decimal):
            factor = Decimal(repr(physics.mass_factor.draw(rng)))
            node = node.with_value(KG.mass, (mass * factor).quantize(MILLIMETRE))
            quantities[f"{short(iri)} mass"] = float(node.value(KG.mass))
        env = env.with_entity(node)
    return env


class _Placer:
    """Puts the movable entities on their supports by rejection sampling, one after another."""

    def __init__(self, env: Environment, knowledge: Knowledge, placement: Placement, rng, quantities):
        self.env, self.knowledge, self.placement = env, knowledge, placement
        self.rng, self.quantities = rng, quantities
        self.world = layout(env, knowledge)
        self.robot = self._robot()

    def _robot(self) -> tuple[np.ndarray, float] | None:
        if not self.world.robots:
            return None
        robot = self.world.robots[0]
        reach = self.env.entities[robot].value(KG.reach)
        return np.array(self.world.frames[robot][0]), float(reach) if isinstance(reach, Decimal) else math.inf

    def place_all(self) -> tuple[Environment, tuple[Placed, ...]]:
        chosen = self.placement.entities or movable_entities(self.env, self.knowledge)
        placed: list[Placed] = []
        for iri in chosen:
            spot = self._place(iri, placed)
            placed.append(spot)
            self.env = self.env.with_entity(self._moved(spot))
        return self.env, tuple(placed)

    def _place(self, iri: URIRef, placed: list[Placed]) -> Placed:
        node = self.env.entities[iri]
        support, _ = location_parts(node.value(KG.location))
        if support not in self.env.entities:
            raise VariantError(f"{short(iri)} stands on nothing the environment holds: it cannot be placed")
        top = self.env.entities[support]
        body = self.world.solids[iri]
        radius = footprint_radius(body.shape, body.size)
        half_x = float(top.value(KG.width, Decimal("1.2"))) / 2 - self.placement.margin - radius
        half_y = float(top.value(KG.depth, Decimal("0.8"))) / 2 - self.placement.margin - radius
        if half_x < 0 or half_y < 0:
            raise VariantError(f"{short(support)} is too small for {short(iri)} with a margin of "
                               f"{self.placement.margin} m")
        neighbours = [p for p in placed if p.support == support]
        top_frame = self.world.frames[support]
        reachable = self._reaches_some_of(top_frame, half_x, half_y)
        for _ in range(PLACEMENT_TRIES):
            x, y = self.rng.uniform(-half_x, half_x), self.rng.uniform(-half_y, half_y)
            if self._fits(x, y, radius, neighbours) \
                    and self._clear_of_robot(top_frame, x, y, radius, reachable):
                return Placed(iri, support, float(x), float(y), radius)
        raise VariantError(f"no free spot for {short(iri)} on {short(support)} after {PLACEMENT_TRIES} "
                           "tries: lower the spacing, the margin or the base clearance")

    def _fits(self, x, y, radius, neighbours: list[Placed]) -> bool:
        gap = self.placement.spacing
        return all(math.hypot(x - p.x, y - p.y) >= radius + p.radius + gap for p in neighbours)

    def _clear_of_robot(self, top_frame: Pose, x, y, radius, reachable: bool) -> bool:
        if self.robot is None:
            return True
        base, reach = self.robot
        where = np.array(point_in(top_frame, (x, y, 0.0)))
        if math.hypot(*(where - base)[:2]) < self.placement.base_clearance + radius:
            return False
        return not reachable or float(np.linalg.norm(where - base)) <= self.placement.reach_share * reach

    def _reaches_some_of(self, top_frame: Pose, half_x, half_y) -> bool:
        """Whether any spot of the support's usable top lies within the reach share (where none
        does, as for a back table across the room, the entity stays on it, anywhere)."""
        if self.robot is None:
            return False
        base, reach = self.robot
        local = np.array(relative(top_frame, (tuple(base), IDENTITY))[0])
        nearest = np.array([np.clip(local[0], -half_x, half_x), np.clip(local[1], -half_y, half_y), 0.0])
        return float(np.linalg.norm(nearest - local)) <= self.placement.reach_share * reach

    def _moved(self, spot: Placed) -> Node:
        node = self.env.entities[spot.entity]
        loc = node.value(KG.location)
        pose = loc.value(KG.pose)
        yaw = self.placement.yaw.draw(self.rng) if self.placement.yaw is not None else None
        name = short(spot.entity)
        self.quantities[f"{name} x"], self.quantities[f"{name} y"] = spot.x, spot.y
        pose = pose.with_value(KG.x, Decimal(repr(spot.x)).quantize(MILLIMETRE))
        pose = pose.with_value(KG.y, Decimal(repr(spot.y)).quantize(MILLIMETRE))
        if yaw is not None:
            self.quantities[f"{name} yaw"] = yaw
            quaternion = about_vertical(math.radians(yaw))
            for axis, value in zip((KG.qx, KG.qy, KG.qz, KG.qw), quaternion, strict=True):
                pose = pose.with_value(axis, Decimal(repr(float(value))).quantize(QUATERNION_PLACES))
        return node.with_value(KG.location, loc.with_value(KG.pose, pose))
