"""A PyBullet scene built from an environment state, and the state read back from it.

Where each entity stands and how big it is comes from `kgoal.world.layout` (its docstring says
the frames and shapes); here the layout becomes bodies: furniture fixed, everything else under
gravity, a cap on every closed container, and the Panda from pybullet_data on a fixed base at
the robot's location. Contents are the chosen liquid model's (`kgoal.simulation.liquid`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from decimal import Decimal

from rdflib import URIRef

from kgoal.model.environment import Environment, location
from kgoal.model.errors import KGoalError
from kgoal.model.knowledge import Knowledge
from kgoal.model.terms import KG
from kgoal.simulation.liquid.flow import FlowModel
from kgoal.simulation.liquid.model import LiquidModel
from kgoal.simulation.liquid.particles import ParticleModel
from kgoal.simulation.liquid.registry import liquid_model
from kgoal.simulation.transforms import chain, point_in, relative, tilt
from kgoal.variations.algebra import location_parts
from kgoal.world.frames import Pose, decimals
from kgoal.world.layout import Kind, Layout, LayoutError, Shape, Solid, layout
from kgoal.world.rotations import IDENTITY, Quaternion, Vector, canonical

PHYSICS_RATE = 240  # physics steps per simulated second
TIMESTEP = 1.0 / PHYSICS_RATE
GRAVITY = -9.81
FRICTION = 0.9  # lateral friction of a body whose entity states no kg:friction
CAP_HEIGHT = 0.02
CAP_MASS = 0.02
CAP_RADIUS = (0.3, 0.012, 0.025)  # share of the container's width, clamped between these
CAP_FRICTION = 1.0
CAP_SEATED = 0.01  # a cap further than its height plus this from the mouth is off
COLOURS = {
    "white": (0.95, 0.95, 0.95, 1), "blue": (0.2, 0.35, 0.85, 1), "red": (0.85, 0.15, 0.15, 1),
    "green": (0.2, 0.7, 0.3, 1), "oak": (0.65, 0.5, 0.3, 1), "black": (0.1, 0.1, 0.1, 1),
    "yellow": (0.95, 0.85, 0.2, 1), "grey": (0.5, 0.5, 0.5, 1),
}
__all__ = ["IDENTITY", "Quaternion", "Vector", "Scene", "SimulationError", "build_scene", "decimals"]


class SimulationError(KGoalError):
    """The scene cannot be built or a body cannot be read back."""


@dataclass(frozen=True)
class Body:
    """One entity in the simulation: its body id and where its kgoal frame sits in the body."""

    entity: URIRef
    body: int
    offset: Vector  # from the body's centre of mass frame to the entity's frame
    shape: Shape
    size: Vector  # box extents, or (diameter, diameter, height) for cylinders


@dataclass(frozen=True)
class Cap:
    """The lid of a closed container: a body fixed on its top until it is taken off."""

    body: int
    height: float
    constraint: int | None


@dataclass
class Scene:
    """The simulated world. `contents` holds the litres in each container; the liquid model
    decides how they change and how they are measured."""

    env: Environment
    client: int
    liquid: LiquidModel
    bodies: dict[URIRef, Body] = field(default_factory=dict)
    robots: dict[URIRef, int] = field(default_factory=dict)
    caps: dict[URIRef, Cap] = field(default_factory=dict)
    contents: dict[URIRef, Decimal] = field(default_factory=dict)
    spilled: Decimal = Decimal(0)
    time: float = 0.0  # simulated seconds
    observers: list = field(default_factory=list)  # called as observer(scene) after each step
    timestep: float = TIMESTEP
    caption: str = ""  # what is happening now, for recordings
    # (entity, property) -> value a skill set that physics does not model (a spoon made dirty)
    unsimulated: dict = field(default_factory=dict)

    @property
    def particles(self) -> list[int]:
        """The bodies standing for liquid (none unless the liquid model simulates them)."""
        return self.liquid.bodies

    def step(self, count: int = 1) -> None:
        import pybullet as p

        for _ in range(count):
            p.stepSimulation(physicsClientId=self.client)
            self.time += self.timestep
            for observer in tuple(self.observers):
                observer(self)

    def close(self) -> None:
        import pybullet as p

        if p.isConnected(self.client):
            p.disconnect(self.client)

    def __enter__(self) -> Scene:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def settle(self, seconds: float = 1.0) -> None:
        """Let gravity act: things come to rest on their supports."""
        self.step(int(seconds / self.timestep))

    def base_pose(self, body: int) -> Pose:
        import pybullet as p

        return p.getBasePositionAndOrientation(body, physicsClientId=self.client)

    def world_frame(self, entity: URIRef) -> Pose:
        """The entity's frame in world coordinates, as the simulation has it now."""
        body = self.bodies[entity]
        return chain(self.base_pose(body.body), (body.offset, IDENTITY))

    def top_centre(self, entity: URIRef) -> Vector:
        """The middle of the entity's top face (a container's mouth), in world coordinates."""
        return point_in(self.world_frame(entity), (0, 0, self.bodies[entity].size[2]))

    def tilt(self, entity: URIRef) -> float:
        """Radians between the entity's up axis and the world's."""
        return tilt(self.world_frame(entity)[1])

    def is_open(self, entity: URIRef) -> bool:
        """A container is open when no cap sits on its mouth."""
        cap = self.caps.get(entity)
        if cap is None:
            return True
        position, _ = self.base_pose(cap.body)
        return math.dist(position, self.top_centre(entity)) > cap.height + CAP_SEATED

    def remove_cap(self, entity: URIRef) -> int:
        """Loosen the cap (unscrewed): from now on it moves freely. Returns its body."""
        import pybullet as p

        cap = self.caps[entity]
        if cap.constraint is not None:
            p.removeConstraint(cap.constraint, physicsClientId=self.client)
            self.caps[entity] = Cap(cap.body, cap.height, None)
        return cap.body

    def read_back(self) -> Environment:
        """The environment with every simulated object's location taken from the simulation,
        expressed relative to the reference it had (references do not change by physics)."""
        env = self.env
        for iri in self.bodies:
            reference, _ = location_parts(env.entities[iri].value(KG.location))
            if reference is None or reference not in self.bodies:
                continue
            position, orientation = relative(self.world_frame(reference), self.world_frame(iri))
            env = env.with_value(iri, KG.location, location(reference, *decimals(position),
                                                            *decimals(canonical(orientation))))
        self.contents = self.liquid.measured(self)
        for iri, litres in self.contents.items():
            if env.entities[iri].value(KG.contentLevel) != litres:
                env = env.with_value(iri, KG.contentLevel, litres)
        for iri in self.caps:
            now_open = self.is_open(iri)
            if now_open != env.entities[iri].value(KG.isOpen):
                env = env.with_value(iri, KG.isOpen, now_open)
        for (iri, prop), value in self.unsimulated.items():
            env = env.with_value(iri, prop, value)
        return env


def import_pybullet():
    """pybullet, imported without the build banner its C code prints (noise on the terminal)."""
    import sys

    if "pybullet" not in sys.modules:
        import os

        sys.stdout.flush()
        sys.stderr.flush()
        saved = {fd: os.dup(fd) for fd in (1, 2)}
        try:
            with open(os.devnull, "w") as null:
                for fd in saved:
                    os.dup2(null.fileno(), fd)
                import pybullet  # noqa: F401
        finally:
            for fd, copy in saved.items():
                os.dup2(copy, fd)
                os.close(copy)
    return sys.modules["pybullet"]


def build_scene(env: Environment, knowledge: Knowledge, gui: bool = False,
                robot_urdf: str | None = "franka_panda/panda.urdf", particles: bool = False,
                robots: bool = True, liquid: str | None = None) -> Scene:
    """A headless (or GUI) PyBullet world holding the environment's furniture, objects and
    robots (unless `robots` is false). Liquid follows the model named `liquid`, by default
    "particles" with `particles` (hollow containers holding spheres) and "flow" without."""
    p = import_pybullet()
    import pybullet_data

    try:
        placed = layout(env, knowledge, chain)
    except LayoutError as error:
        raise SimulationError(error.detail, file=env.source) from None
    client = p.connect(p.GUI if gui else p.DIRECT)
    if client < 0:
        raise SimulationError("PyBullet could not start a physics server")
    p.setAdditionalSearchPath(pybullet_data.getDataPath(), physicsClientId=client)
    p.setGravity(0, 0, GRAVITY, physicsClientId=client)
    p.loadURDF("plane.urdf", physicsClientId=client)
    scene = Scene(env, client, liquid_model(liquid or (ParticleModel.name if particles else FlowModel.name)))
    try:
        _populate(scene, placed, robot_urdf if robots else None)
        for iri, litres in scene.contents.items():
            scene.liquid.fill(scene, iri, litres)
    except BaseException:
        scene.close()
        raise
    return scene


def _populate(scene: Scene, placed: Layout, robot_urdf: str | None) -> None:
    import pybullet as p

    for iri, frame in placed.frames.items():  # in the environment's order: body ids follow it
        if iri in placed.robots and robot_urdf is not None:
            scene.robots[iri] = p.loadURDF(robot_urdf, *frame, useFixedBase=True,
                                           physicsClientId=scene.client)
        if iri not in placed.solids:
            continue
        solid, node = placed.solids[iri], scene.env.entities[iri]
        friction = node.value(KG.friction)
        scene.bodies[iri] = _body(scene, solid, frame, str(node.value(KG.color, "grey")),
                                  float(friction) if isinstance(friction, Decimal) else FRICTION)
        if solid.kind is Kind.CONTAINER and isinstance(node.value(KG.contentLevel), Decimal):
            scene.contents[iri] = node.value(KG.contentLevel)
        if node.value(KG.isOpen) is False:
            scene.caps[iri] = _cap(scene, iri, solid.size)


def _body(scene: Scene, solid: Solid, frame: Pose, colour_name: str, friction: float) -> Body:
    """The solid as a PyBullet body whose entity frame lies at `frame`."""
    import pybullet as p

    client = scene.client
    offset_z = solid.frame_height
    centre = point_in(frame, (0, 0, -offset_z))
    colour = COLOURS.get(colour_name, COLOURS["grey"])
    shapes = scene.liquid.container_shapes(client, solid) if solid.kind is Kind.CONTAINER else None
    collision, visual = shapes or _solid_shapes(client, solid, colour)
    body = p.createMultiBody(solid.mass, collision, visual, centre, frame[1], physicsClientId=client)
    p.changeDynamics(body, -1, lateralFriction=friction, physicsClientId=client)
    p.changeVisualShape(body, -1, rgbaColor=colour, physicsClientId=client)
    return Body(solid.entity, body, (0.0, 0.0, offset_z), solid.shape, solid.size)


def _solid_shapes(client: int, solid: Solid, colour) -> tuple[int, int]:
    import pybullet as p

    size = solid.size
    if solid.shape is Shape.BOX:
        half = [s / 2 for s in size]
        collision = p.createCollisionShape(p.GEOM_BOX, halfExtents=half, physicsClientId=client)
        visual = p.createVisualShape(p.GEOM_BOX, halfExtents=half, rgbaColor=colour, physicsClientId=client)
        return collision, visual
    collision = p.createCollisionShape(p.GEOM_CYLINDER, radius=size[0] / 2, height=size[2],
                                       physicsClientId=client)
    visual = p.createVisualShape(p.GEOM_CYLINDER, radius=size[0] / 2, length=size[2],
                                 rgbaColor=colour, physicsClientId=client)
    return collision, visual


def _cap(scene: Scene, iri: URIRef, size: Vector) -> Cap:
    """A red cap fixed on the container's mouth: what opening takes off."""
    import pybullet as p

    client = scene.client
    share, smallest, largest = CAP_RADIUS
    radius, height = min(max(size[0] * share, smallest), largest), CAP_HEIGHT
    top = scene.top_centre(iri)
    centre = (top[0], top[1], top[2] + height / 2)
    collision = p.createCollisionShape(p.GEOM_CYLINDER, radius=radius, height=height, physicsClientId=client)
    visual = p.createVisualShape(p.GEOM_CYLINDER, radius=radius, length=height,
                                 rgbaColor=COLOURS["red"], physicsClientId=client)
    body = p.createMultiBody(CAP_MASS, collision, visual, centre, physicsClientId=client)
    p.changeDynamics(body, -1, lateralFriction=CAP_FRICTION, physicsClientId=client)
    container = scene.bodies[iri].body
    rel_pos, rel_orn = relative(scene.base_pose(container), (centre, IDENTITY))
    constraint = p.createConstraint(container, -1, body, -1, p.JOINT_FIXED, (0, 0, 0), rel_pos,
                                    (0, 0, 0), rel_orn, IDENTITY, physicsClientId=client)
    return Cap(body, height, constraint)
