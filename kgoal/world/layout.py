"""Every entity's frame and solid shape, as an environment describes them.

Frames: every entity has one. For furniture it is the centre of its top surface (what things
stand on); for any other object it is the centre of its bottom; for a robot it is its base. A
location's pose is the entity's frame expressed in its reference's frame, so a cup at z = 0 on
a table stands on the table top. An entity without a location has its furniture top at its
height above the world origin, or stands on the floor.

Shapes follow the concept: furniture is a box from the floor to its top; cups, mugs, glasses,
jars and pots are cylinders about as tall as wide, bowls are wide and low, cartons are tall
square boxes, each sized so that its inside holds its contentVolume (kg:width / kg:height win
when given). People are not laid out; robots have a frame but no solid.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from decimal import Decimal
from enum import Enum, StrEnum

from rdflib import URIRef

from kgoal.model.environment import Environment, Node
from kgoal.model.errors import KGoalError
from kgoal.model.knowledge import Knowledge, short
from kgoal.model.terms import KG
from kgoal.variations.algebra import location_parts
from kgoal.world import frames
from kgoal.world.frames import Pose
from kgoal.world.rotations import IDENTITY, Vector

DEFAULT_TABLE = (1.2, 0.8, 0.75)  # width, depth, height in metres
MIN_FURNITURE_HEIGHT = 0.02
DEFAULT_CAPACITY = 0.3  # litres, for a container that states none
CONTAINER_MASS = 0.3  # kg
OBJECT_SIZE = (0.03, 0.15, 0.02)  # width, depth, height of a small object (a spoon)
OBJECT_MASS = 0.05
WALL_ALLOWANCE = 1.1  # walls add about 10 % to each size of a container
# height / diameter of each kind of container, from most specific concept to most general
ASPECTS = ((KG.Bowl, 0.45), (KG.Carton, 3.6), (KG.Bottle, 3.6), (KG.Glass, 1.8), (KG.Mug, 1.4),
           (KG.Cup, 1.8), (KG.Jar, 1.4), (KG.Pot, 0.8), (KG.Container, 1.0))


class LayoutError(KGoalError):
    """The environment's locations do not place every entity."""


class Shape(StrEnum):
    """A StrEnum: a shape equals its name as text ("box")."""

    BOX = "box"
    CYLINDER = "cylinder"


class Kind(Enum):
    """What an entity is to the world: it decides the shape and where its frame sits."""

    FURNITURE = "furniture"  # frame at the top surface; does not move
    CONTAINER = "container"
    OBJECT = "object"


@dataclass(frozen=True)
class Solid:
    """An entity's body: its shape, extents (box) or (diameter, diameter, height), and mass."""

    entity: URIRef
    kind: Kind
    shape: Shape
    size: Vector
    mass: float

    @property
    def frame_height(self) -> float:
        """The entity's frame above the solid's centre: its top for furniture, else its bottom."""
        return self.size[2] / 2 if self.kind is Kind.FURNITURE else -self.size[2] / 2


@dataclass(frozen=True)
class Layout:
    frames: dict[URIRef, Pose]  # every laid-out entity's frame in the world
    solids: dict[URIRef, Solid]  # furniture, containers and objects
    robots: tuple[URIRef, ...]


def grip_width(size: Vector) -> float:
    """Metres a parallel gripper closes over to hold a solid of this size: its smaller
    horizontal extent (a cylinder's diameter, a box's narrower side)."""
    return min(size[0], size[1])


ROOM = 0.02  # metres a planner leaves between footprints when it has the choice: room for the fingers


def footprint_radius(shape: Shape, size: Vector) -> float:
    """The radius of the circle around a solid's footprint."""
    return math.hypot(size[0], size[1]) / 2 if shape is Shape.BOX else size[0] / 2


def crowds(at: Sequence[float], radius: float, other: Sequence[float], other_radius: float,
           room: float = 0.0) -> bool:
    """Whether a footprint of `radius` at `at` comes nearer another than `room` (x, y only): the
    one rule the planner and the simulator use for "the place is taken". Footprints may not
    overlap at all: an object set down on a neighbour's rim tips over."""
    return math.dist(at[:2], other[:2]) < radius + other_radius + room


def number(node: Node, prop: URIRef) -> float | None:
    value = node.value(prop)
    return float(value) if isinstance(value, Decimal) else None


def location_pose(loc: Node) -> tuple[URIRef | None, Pose]:
    """A location's reference and its pose (position, orientation) in the reference's frame."""
    reference, position = location_parts(loc)
    pose = loc.value(KG.pose)
    orientation = IDENTITY
    quaternion = (KG.qx, KG.qy, KG.qz, KG.qw)
    if isinstance(pose, Node) and all(isinstance(pose.value(a), Decimal) for a in quaternion):
        orientation = tuple(float(pose.value(a)) for a in quaternion)
    xyz = tuple(float(position.get(a, Decimal(0))) for a in (KG.x, KG.y, KG.z))
    return reference, (xyz, orientation)


def container_size(node: Node, knowledge: Knowledge) -> tuple[Shape, Vector]:
    """(shape, size) of a container: a cylinder (diameter, diameter, height) or a box."""
    ancestors = knowledge.ancestors_of_all(node.types)
    aspect = next((a for concept, a in ASPECTS if concept in ancestors), 1.0)
    litres = number(node, KG.contentVolume) or DEFAULT_CAPACITY
    volume = litres / 1000.0
    width, height = number(node, KG.width), number(node, KG.height)
    if KG.Carton in ancestors:
        side = width or (volume / aspect) ** (1 / 3)
        return Shape.BOX, (side, side, height or side * aspect)
    if width is None:
        # inside volume pi r^2 h with h = aspect * 2r
        radius = (volume / (2 * math.pi * aspect)) ** (1 / 3) * WALL_ALLOWANCE
        width = 2 * radius
    return Shape.CYLINDER, (width, width, height or width * aspect)


def solid(iri: URIRef, node: Node, knowledge: Knowledge) -> Solid | None:
    """The entity's body, or None for what has none (robots, people, abstract things)."""
    ancestors = knowledge.ancestors_of_all(node.types)
    if KG.Furniture in ancestors:
        width = number(node, KG.width) or DEFAULT_TABLE[0]
        depth = number(node, KG.depth) or DEFAULT_TABLE[1]
        height = max(number(node, KG.height) or DEFAULT_TABLE[2], MIN_FURNITURE_HEIGHT)
        return Solid(iri, Kind.FURNITURE, Shape.BOX, (width, depth, height), 0.0)
    if KG.Container in ancestors:
        shape, size = container_size(node, knowledge)
        return Solid(iri, Kind.CONTAINER, shape, size, number(node, KG.mass) or CONTAINER_MASS)
    if KG.Object in ancestors:
        size = tuple(number(node, prop) or default
                     for prop, default in zip((KG.width, KG.depth, KG.height), OBJECT_SIZE, strict=True))
        return Solid(iri, Kind.OBJECT, Shape.BOX, size, number(node, KG.mass) or OBJECT_MASS)
    return None


class WorldFrames:
    """Each entity's frame in the world, composed along its locations on demand and kept.

    An entity with no location has its furniture top at its height above the world origin, or
    stands on the floor. A location that gives a reference (and how the entity stands to it,
    kg:relation) but no kg:pose does not say where the entity is, so asking for its frame, or the
    frame of anything standing on it, is a LayoutError that says so.
    """

    def __init__(self, env: Environment, knowledge: Knowledge,
                 chain: Callable[[Pose, Pose], Pose] = frames.chain):
        self.env = env
        self.knowledge = knowledge
        self.chain = chain
        self.placed: dict[URIRef, Pose] = {}

    def frame(self, iri: URIRef, trail: tuple = ()) -> Pose:
        if iri in self.placed:
            return self.placed[iri]
        if iri in trail:
            raise LayoutError(f"the locations of {short(iri)} refer to each other in a loop")
        node = self.env.entities.get(iri)
        if node is None:
            raise LayoutError(f"{short(iri)} is a reference but not an entity of the environment")
        loc = node.value(KG.location)
        if not isinstance(loc, Node):
            is_furniture = KG.Furniture in self.knowledge.ancestors_of_all(node.types)
            height = number(node, KG.height) or (DEFAULT_TABLE[2] if is_furniture else 0.0)
            self.placed[iri] = ((0.0, 0.0, height if is_furniture else 0.0), IDENTITY)
        else:
            reference, pose = location_pose(loc)
            if not isinstance(loc.value(KG.pose), Node):
                raise LayoutError(no_pose(iri, loc, self.knowledge)
                                  + (f" (needed to place {short(trail[0])})" if trail else ""))
            self.placed[iri] = self.chain(self.frame(reference, (*trail, iri)), pose)
        return self.placed[iri]


def no_pose(iri: URIRef, loc: Node, knowledge: Knowledge) -> str:
    """Why an entity whose location has no pose cannot be placed in the world."""
    reference, relation = loc.value(KG.reference), loc.value(KG.relation)
    how = f" and that it is {knowledge.label(relation)} it" if isinstance(relation, URIRef) else ""
    return (f"{short(iri)} has no pose: its location says only that its reference is "
            f"{short(reference) if isinstance(reference, URIRef) else '?'}{how}, not where it is")


def layout(env: Environment, knowledge: Knowledge,
           chain: Callable[[Pose, Pose], Pose] = frames.chain) -> Layout:
    """Frames and solids of every entity but people; LayoutError for locations that loop,
    refer to something that is not an entity or give no pose. A simulator passes its own
    `chain` so that its bodies are placed exactly as it composes frames (see
    kgoal.simulation.transforms)."""
    world = WorldFrames(env, knowledge, chain)
    frames, solids, robots = {}, {}, []
    for iri, node in env.entities.items():
        ancestors = knowledge.ancestors_of_all(node.types)
        if KG.Person in ancestors:
            continue  # people are not laid out
        frames[iri] = world.frame(iri)
        if KG.Robot in ancestors:
            robots.append(iri)
        elif (body := solid(iri, node, knowledge)) is not None:
            solids[iri] = body
    return Layout(frames, solids, tuple(robots))
