"""Liquid as particles: hollow containers filled with small spheres, contents measured by counting.

With `--particles`, every container is built hollow (a bottom and walls) and holds one sphere
per 10 mL of its contentLevel. A pour then moves real bodies: what arrives is counted in the
target, not assumed from the plan, and read-back contents are the counts everywhere. The
spheres are 16 mm across and weigh 10 g (water), so a litre is 100 of them.
"""

from __future__ import annotations

import math
from decimal import Decimal

from rdflib import URIRef

from kgoal.simulation.liquid.ledger import LiquidLedger, surfaces
from kgoal.simulation.liquid.model import LiquidModel
from kgoal.simulation.transforms import invert, point_in
from kgoal.world.layout import Shape, Solid
from kgoal.world.rotations import IDENTITY, Vector, about_vertical

PARTICLE_LITRES = Decimal("0.01")
RADIUS = 0.008
MASS = 0.01
WALL = 0.004
SEGMENTS = 16
SPACING = 2.05 * RADIUS  # between sphere centres as they are stacked
FRICTION, ROLLING_FRICTION, RESTITUTION = 0.05, 0.0, 0.0
COLOUR = (0.97, 0.97, 1.0, 1)


class ParticleModel(LiquidModel):
    """Contents as spheres in hollow containers, counted when read back (`--particles`)."""

    name = "particles"

    def __init__(self) -> None:
        self.spheres: list[int] = []

    @property
    def bodies(self) -> list[int]:
        return self.spheres

    def container_shapes(self, client: int, solid: Solid) -> tuple[int, int]:
        return hollow_shapes(client, solid.shape, solid.size)

    def fill(self, scene, container: URIRef, litres: Decimal) -> None:
        self.spheres += fill(scene, container, litres)

    def measured(self, scene) -> dict[URIRef, Decimal]:
        return measured_contents(scene)

    def ledger(self, scene, held: frozenset[URIRef] = frozenset()) -> LiquidLedger:
        """Every sphere counted once: in the first container it lies inside (or falls into),
        else spilled onto the surface under it (or the floor)."""
        tests = {iri: _inside(scene, iri) for iri in scene.contents}
        counts = dict.fromkeys(scene.contents, 0)
        spilled: dict[URIRef | None, int] = {}
        below = surfaces(scene).below
        for sphere in self.spheres:
            where = _where(scene, sphere)
            container = next((iri for iri, inside in tests.items() if inside(where)), None)
            landing = below(where) if container is None else None
            if landing is not None and landing.into:  # falling into a container's mouth
                container = landing.place
            if container is not None:
                counts[container] += 1
            else:
                spilled[landing.place] = spilled.get(landing.place, 0) + 1
        litres = {iri: n * PARTICLE_LITRES for iri, n in counts.items()}
        return LiquidLedger({c: v for c, v in litres.items() if c not in held},
                            {c: v for c, v in litres.items() if c in held},
                            {place: n * PARTICLE_LITRES for place, n in spilled.items()})


def hollow_shapes(client: int, shape: Shape, size: Vector) -> tuple[int, int]:
    """(collision, visual) shape ids of an open-topped box or cylinder of the given size,
    centred like the solid shape it replaces."""
    import pybullet as p

    width, depth, height = size
    # (kind, half extents or (radius, length, 0), where, turn)
    parts: list[tuple[int, tuple[float, float, float], Vector, tuple]] = []
    bottom = (0, 0, -height / 2 + WALL / 2)
    if shape is Shape.BOX:
        parts.append((p.GEOM_BOX, (width / 2, depth / 2, WALL / 2), bottom, IDENTITY))
    else:
        parts.append((p.GEOM_CYLINDER, (width / 2, WALL, 0), bottom, IDENTITY))
    if shape is Shape.BOX:
        for sign in (-1, 1):
            parts.append((p.GEOM_BOX, (width / 2, WALL / 2, height / 2),
                          (0, sign * (depth / 2 - WALL / 2), 0), IDENTITY))
            parts.append((p.GEOM_BOX, (WALL / 2, depth / 2, height / 2),
                          (sign * (width / 2 - WALL / 2), 0, 0), IDENTITY))
    else:
        radius = width / 2 - WALL / 2
        chord = 2 * (width / 2) * math.tan(math.pi / SEGMENTS)
        for k in range(SEGMENTS):
            angle = 2 * math.pi * k / SEGMENTS
            parts.append((p.GEOM_BOX, (WALL / 2, chord / 2, height / 2),
                          (radius * math.cos(angle), radius * math.sin(angle), 0),
                          about_vertical(angle)))
    # pybullet wants lists here (tuples crash it)
    kinds = [part[0] for part in parts]
    halves = [list(part[1]) for part in parts]
    radii = [part[1][0] if part[0] == p.GEOM_CYLINDER else 0.0 for part in parts]
    lengths = [part[1][1] if part[0] == p.GEOM_CYLINDER else 0.0 for part in parts]
    positions = [list(part[2]) for part in parts]
    turns = [list(part[3]) for part in parts]
    collision = p.createCollisionShapeArray(kinds, radii=radii, halfExtents=halves, lengths=lengths,
                                            collisionFramePositions=positions,
                                            collisionFrameOrientations=turns, physicsClientId=client)
    visual = p.createVisualShapeArray(kinds, radii=radii, halfExtents=halves, lengths=lengths,
                                      visualFramePositions=positions, visualFrameOrientations=turns,
                                      physicsClientId=client)
    return collision, visual


def fill(scene, iri: URIRef, litres: Decimal) -> list[int]:
    """Spheres for `litres`, stacked in a grid inside the container, resting on its bottom."""
    import pybullet as p

    count = int((litres / PARTICLE_LITRES).to_integral_value())
    if count == 0:
        return []
    body = scene.bodies[iri]
    spacing = SPACING
    inner_x, inner_y = _inner(scene, iri)
    across = [(x, y) for x in _steps(inner_x - RADIUS, spacing) for y in _steps(inner_y - RADIUS, spacing)
              if body.shape is Shape.BOX or math.hypot(x, y) <= inner_x - RADIUS]
    if not across:
        return []
    client = scene.client
    collision = p.createCollisionShape(p.GEOM_SPHERE, radius=RADIUS, physicsClientId=client)
    visual = p.createVisualShape(p.GEOM_SPHERE, radius=RADIUS, rgbaColor=COLOUR,
                                 physicsClientId=client)
    frame = scene.world_frame(iri)
    spheres = []
    for n in range(count):
        x, y = across[n % len(across)]
        z = WALL + RADIUS * 1.05 + spacing * (n // len(across))
        where = point_in(frame, (x, y, z))
        sphere = p.createMultiBody(MASS, collision, visual, where, physicsClientId=client)
        p.changeDynamics(sphere, -1, lateralFriction=FRICTION, rollingFriction=ROLLING_FRICTION,
                         restitution=RESTITUTION,
                         activationState=p.ACTIVATION_STATE_ENABLE_SLEEPING, physicsClientId=client)
        spheres.append(sphere)
    return spheres


def _steps(half: float, spacing: float) -> list[float]:
    count = max(1, int(2 * half / spacing) + 1)
    start = -(count - 1) * spacing / 2
    return [start + i * spacing for i in range(count)]


def _inner(scene, iri: URIRef) -> tuple[float, float]:
    size = scene.bodies[iri].size
    return size[0] / 2 - WALL, size[1] / 2 - WALL


def count_inside(scene, iri: URIRef) -> int:
    """Spheres inside the container (within its walls, below its rim)."""
    inside = _inside(scene, iri)
    return sum(1 for sphere in scene.particles if inside(_where(scene, sphere)))


def count_left(scene, iri: URIRef, below: float) -> int:
    """Spheres outside the container and lower than `below`: poured out, not just at the lip."""
    inside = _inside(scene, iri)
    return sum(1 for sphere in scene.particles
               if (where := _where(scene, sphere))[2] < below and not inside(where))


def _where(scene, sphere: int) -> Vector:
    import pybullet as p

    return p.getBasePositionAndOrientation(sphere, physicsClientId=scene.client)[0]


def _inside(scene, iri: URIRef):
    """A test of whether a world point lies inside the container as it stands now (its frame
    is looked up once, not per sphere)."""
    to_local = invert(scene.world_frame(iri))
    height = scene.bodies[iri].size[2] + RADIUS
    inner_x, inner_y = _inner(scene, iri)
    box = scene.bodies[iri].shape is Shape.BOX

    def test(world: Vector) -> bool:
        x, y, z = point_in(to_local, world)
        if not 0.0 <= z <= height:
            return False
        return abs(x) <= inner_x and abs(y) <= inner_y if box else math.hypot(x, y) <= inner_x
    return test


def measured_contents(scene) -> dict[URIRef, Decimal]:
    """Litres in every container, counted."""
    return {iri: count_inside(scene, iri) * PARTICLE_LITRES for iri in scene.contents}
