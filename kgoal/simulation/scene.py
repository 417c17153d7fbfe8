"""A PyBullet scene built from an environment state, and the state read back from it.

Frames: every entity has one. For furniture it is the centre of its top surface (what things
stand on); for any other object it is the centre of its bottom; for a robot it is its base. A
location's pose is the entity's frame expressed in its reference's frame, so a cup at z = 0 on
a table stands on the table top. An entity without a location has its furniture top at its
height above the world origin, or stands on the floor.

Shapes follow the concept: furniture is a box from the floor to its top; cups, mugs, glasses,
jars and pots are cylinders about as tall as wide, bowls are wide and low, cartons are tall
square boxes, each sized so that its inside holds its contentVolume (kg:width / kg:height win
when given). The Panda comes from pybullet_data on a fixed base at the robot's location.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from decimal import Decimal

from rdflib import URIRef

from kgoal.model.environment import Environment, Node, location
from kgoal.model.errors import KGoalError
from kgoal.model.knowledge import Knowledge, short
from kgoal.model.terms import KG
from kgoal.variations.algebra import location_parts

Vector = tuple[float, float, float]
Quaternion = tuple[float, float, float, float]
IDENTITY: Quaternion = (0.0, 0.0, 0.0, 1.0)
COLOURS = {
    "white": (0.95, 0.95, 0.95, 1), "blue": (0.2, 0.35, 0.85, 1), "red": (0.85, 0.15, 0.15, 1),
    "green": (0.2, 0.7, 0.3, 1), "oak": (0.65, 0.5, 0.3, 1), "black": (0.1, 0.1, 0.1, 1),
    "yellow": (0.95, 0.85, 0.2, 1), "grey": (0.5, 0.5, 0.5, 1),
}
DEFAULT_TABLE = (1.2, 0.8, 0.75)  # width, depth, height in metres
# height / diameter of each kind of container, from most specific concept to most general
ASPECTS = ((KG.Bowl, 0.45), (KG.Carton, 3.6), (KG.Bottle, 3.6), (KG.Glass, 1.8), (KG.Mug, 1.4),
           (KG.Cup, 1.8), (KG.Jar, 1.4), (KG.Pot, 0.8), (KG.Container, 1.0))


class SimulationError(KGoalError):
    """The scene cannot be built or a body cannot be read back."""


@dataclass(frozen=True)
class Body:
    """One entity in the simulation: its body id and where its kgoal frame sits in the body."""

    entity: URIRef
    body: int
    offset: Vector  # from the body's centre of mass frame to the entity's frame
    shape: str
    size: Vector  # box extents, or (diameter, diameter, height) for cylinders


@dataclass(frozen=True)
class Cap:
    """The lid of a closed container: a body fixed on its top until it is taken off."""

    body: int
    height: float
    constraint: int | None


@dataclass
class Scene:
    """The simulated world. Contents are not simulated as fluid: `contents` holds the litres in
    each container and changes only when liquid flows (see kgoal.simulation.flow)."""

    env: Environment
    client: int
    bodies: dict[URIRef, Body] = field(default_factory=dict)
    robots: dict[URIRef, int] = field(default_factory=dict)
    caps: dict[URIRef, Cap] = field(default_factory=dict)
    contents: dict[URIRef, Decimal] = field(default_factory=dict)
    spilled: Decimal = Decimal(0)
    time: float = 0.0  # simulated seconds
    observers: list = field(default_factory=list)  # called as observer(scene) after each step
    timestep: float = 1.0 / 240.0
    caption: str = ""  # what is happening now, for recordings
    particles: list[int] | None = None  # sphere bodies standing for liquid, if simulated so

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

    def world_frame(self, entity: URIRef) -> tuple[Vector, Quaternion]:
        """The entity's frame in world coordinates, as the simulation has it now."""
        import pybullet as p

        body = self.bodies[entity]
        position, orientation = p.getBasePositionAndOrientation(body.body, physicsClientId=self.client)
        return p.multiplyTransforms(position, orientation, body.offset, IDENTITY)

    def top_centre(self, entity: URIRef) -> Vector:
        """The middle of the entity's top face (a container's mouth), in world coordinates."""
        import pybullet as p

        position, orientation = self.world_frame(entity)
        return p.multiplyTransforms(position, orientation, (0, 0, self.bodies[entity].size[2]),
                                    IDENTITY)[0]

    def tilt(self, entity: URIRef) -> float:
        """Radians between the entity's up axis and the world's."""
        import pybullet as p

        _, orientation = self.world_frame(entity)
        up = p.getMatrixFromQuaternion(orientation)[8]
        return math.acos(max(-1.0, min(1.0, up)))

    def is_open(self, entity: URIRef) -> bool:
        """A container is open when no cap sits on its mouth."""
        cap = self.caps.get(entity)
        if cap is None:
            return True
        import pybullet as p

        position, _ = p.getBasePositionAndOrientation(cap.body, physicsClientId=self.client)
        return math.dist(position, self.top_centre(entity)) > cap.height + 0.01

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
        import pybullet as p

        env = self.env
        for iri in self.bodies:
            node = env.entities[iri]
            loc = node.value(KG.location)
            reference, _ = location_parts(loc)
            if reference is None or reference not in self.bodies:
                continue
            ref_pos, ref_orn = self.world_frame(reference)
            pos, orn = self.world_frame(iri)
            inv_pos, inv_orn = p.invertTransform(ref_pos, ref_orn)
            rel_pos, rel_orn = p.multiplyTransforms(inv_pos, inv_orn, pos, orn)
            env = env.with_value(iri, KG.location, location(reference, *decimals(rel_pos),
                                                            *decimals(canonical_quaternion(rel_orn))))
        if self.particles is not None:
            from kgoal.simulation.particles import measured_contents

            self.contents = measured_contents(self)
        for iri, litres in self.contents.items():
            if env.entities[iri].value(KG.contentLevel) != litres:
                env = env.with_value(iri, KG.contentLevel, litres)
        for iri in self.caps:
            now_open = self.is_open(iri)
            if now_open != env.entities[iri].value(KG.isOpen):
                env = env.with_value(iri, KG.isOpen, now_open)
        return env


def decimals(values, places: int = 4) -> tuple[Decimal, ...]:
    """Floats as decimals rounded to `places` (what a state read from a simulation records)."""
    step = Decimal(1).scaleb(-places)
    return tuple(Decimal(repr(v)).quantize(step) + 0 for v in values)


def canonical_quaternion(q: Quaternion) -> Quaternion:
    """The same rotation with qw >= 0, normalised."""
    norm = math.sqrt(sum(c * c for c in q)) or 1.0
    sign = -1.0 if q[3] < 0 else 1.0
    return tuple(sign * c / norm for c in q)


def _number(node: Node, prop: URIRef) -> float | None:
    value = node.value(prop)
    return float(value) if isinstance(value, Decimal) else None


def _pose(loc: Node) -> tuple[URIRef | None, Vector, Quaternion]:
    reference, position = location_parts(loc)
    pose = loc.value(KG.pose)
    orientation = IDENTITY
    quaternion = (KG.qx, KG.qy, KG.qz, KG.qw)
    if isinstance(pose, Node) and all(isinstance(pose.value(a), Decimal) for a in quaternion):
        orientation = tuple(float(pose.value(a)) for a in quaternion)
    xyz = tuple(float(position.get(a, Decimal(0))) for a in (KG.x, KG.y, KG.z))
    return reference, xyz, orientation


def container_size(node: Node, knowledge: Knowledge) -> tuple[str, Vector]:
    """(shape, size) of a container: a cylinder (diameter, diameter, height) or a box."""
    ancestors = knowledge.ancestors_of_all(node.types)
    aspect = next((a for concept, a in ASPECTS if concept in ancestors), 1.0)
    litres = _number(node, KG.contentVolume) or 0.3
    volume = litres / 1000.0
    width, height = _number(node, KG.width), _number(node, KG.height)
    if KG.Carton in ancestors:
        side = width or (volume / aspect) ** (1 / 3)
        return "box", (side, side, height or side * aspect)
    if width is None:
        # inside volume pi r^2 h with h = aspect * 2r, walls adding about 10 % to each size
        radius = (volume / (2 * math.pi * aspect)) ** (1 / 3) * 1.1
        width = 2 * radius
    return "cylinder", (width, width, height or width * aspect)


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
                robots: bool = True) -> Scene:
    """A headless (or GUI) PyBullet world holding the environment's furniture, objects and
    robots (unless `robots` is false); with `particles`, containers are hollow and hold
    spheres for their contents."""
    p = import_pybullet()
    import pybullet_data

    client = p.connect(p.GUI if gui else p.DIRECT)
    if client < 0:
        raise SimulationError("PyBullet could not start a physics server")
    p.setAdditionalSearchPath(pybullet_data.getDataPath(), physicsClientId=client)
    p.setGravity(0, 0, -9.81, physicsClientId=client)
    p.loadURDF("plane.urdf", physicsClientId=client)
    scene = Scene(env, client, particles=[] if particles else None)
    try:
        _populate(scene, env, knowledge, robot_urdf if robots else None)
        if particles:
            from kgoal.simulation.particles import fill

            for iri, litres in scene.contents.items():
                fill(scene, iri, litres)
    except BaseException:
        scene.close()
        raise
    return scene


def _populate(scene: Scene, env: Environment, knowledge: Knowledge, robot_urdf: str | None) -> None:
    import pybullet as p

    client = scene.client
    placed: dict[URIRef, tuple[Vector, Quaternion]] = {}

    def frame_of(iri: URIRef, trail: tuple = ()) -> tuple[Vector, Quaternion]:
        if iri in placed:
            return placed[iri]
        if iri in trail:
            raise SimulationError(f"the locations of {short(iri)} refer to each other in a loop")
        node = env.entities.get(iri)
        if node is None:
            raise SimulationError(f"{short(iri)} is a reference but not an entity of the environment")
        loc = node.value(KG.location)
        is_furniture = KG.Furniture in knowledge.ancestors_of_all(node.types)
        if not isinstance(loc, Node):
            height = _number(node, KG.height) or (DEFAULT_TABLE[2] if is_furniture else 0.0)
            placed[iri] = ((0.0, 0.0, height if is_furniture else 0.0), IDENTITY)
        else:
            reference, xyz, orientation = _pose(loc)
            base_pos, base_orn = frame_of(reference, (*trail, iri))
            placed[iri] = p.multiplyTransforms(base_pos, base_orn, xyz, orientation)
        return placed[iri]

    for iri, node in env.entities.items():
        ancestors = knowledge.ancestors_of_all(node.types)
        if KG.Person in ancestors:
            continue  # people are not simulated
        position, orientation = frame_of(iri)
        if KG.Robot in ancestors:
            if robot_urdf is None:
                continue
            scene.robots[iri] = p.loadURDF(robot_urdf, position, orientation, useFixedBase=True,
                                           physicsClientId=client)
            continue
        if KG.Furniture in ancestors:
            width = _number(node, KG.width) or DEFAULT_TABLE[0]
            depth = _number(node, KG.depth) or DEFAULT_TABLE[1]
            height = max(_number(node, KG.height) or DEFAULT_TABLE[2], 0.02)
            shape, size, mass = "box", (width, depth, height), 0.0  # furniture does not move
        elif KG.Container in ancestors:
            shape, size = container_size(node, knowledge)
            mass = _number(node, KG.mass) or 0.3
        elif KG.Object in ancestors:
            shape, size = "box", (_number(node, KG.width) or 0.03, _number(node, KG.depth) or 0.15,
                                  _number(node, KG.height) or 0.02)
            mass = _number(node, KG.mass) or 0.05
        else:
            continue
        # furniture frames are at the top surface, other objects' at their bottom
        offset_z = size[2] / 2 if KG.Furniture in ancestors else -size[2] / 2
        centre, _ = p.multiplyTransforms(position, orientation, (0, 0, -offset_z), IDENTITY)
        colour = COLOURS.get(str(node.value(KG.color, "grey")), COLOURS["grey"])
        if scene.particles is not None and KG.Container in ancestors:
            from kgoal.simulation.particles import hollow_shapes

            collision, visual = hollow_shapes(client, shape, size)
        elif shape == "box":
            half = [s / 2 for s in size]
            collision = p.createCollisionShape(p.GEOM_BOX, halfExtents=half, physicsClientId=client)
            visual = p.createVisualShape(p.GEOM_BOX, halfExtents=half, rgbaColor=colour,
                                         physicsClientId=client)
        else:
            collision = p.createCollisionShape(p.GEOM_CYLINDER, radius=size[0] / 2, height=size[2],
                                               physicsClientId=client)
            visual = p.createVisualShape(p.GEOM_CYLINDER, radius=size[0] / 2, length=size[2],
                                         rgbaColor=colour, physicsClientId=client)
        body = p.createMultiBody(mass, collision, visual, centre, orientation, physicsClientId=client)
        p.changeDynamics(body, -1, lateralFriction=0.9, physicsClientId=client)
        p.changeVisualShape(body, -1, rgbaColor=colour, physicsClientId=client)
        scene.bodies[iri] = Body(iri, body, (0.0, 0.0, offset_z), shape, size)
        if KG.Container in ancestors and isinstance(node.value(KG.contentLevel), Decimal):
            scene.contents[iri] = node.value(KG.contentLevel)
        if node.value(KG.isOpen) is False:
            scene.caps[iri] = _cap(scene, iri, size)


def _cap(scene: Scene, iri: URIRef, size: Vector) -> Cap:
    """A red cap fixed on the container's mouth: what opening takes off."""
    import pybullet as p

    client = scene.client
    radius, height = min(max(size[0] * 0.3, 0.012), 0.025), 0.02
    top = scene.top_centre(iri)
    centre = (top[0], top[1], top[2] + height / 2)
    collision = p.createCollisionShape(p.GEOM_CYLINDER, radius=radius, height=height, physicsClientId=client)
    visual = p.createVisualShape(p.GEOM_CYLINDER, radius=radius, length=height,
                                 rgbaColor=COLOURS["red"], physicsClientId=client)
    body = p.createMultiBody(0.02, collision, visual, centre, physicsClientId=client)
    p.changeDynamics(body, -1, lateralFriction=1.0, physicsClientId=client)
    container = scene.bodies[iri].body
    base_pos, base_orn = p.getBasePositionAndOrientation(container, physicsClientId=client)
    inv_pos, inv_orn = p.invertTransform(base_pos, base_orn)
    rel_pos, rel_orn = p.multiplyTransforms(inv_pos, inv_orn, centre, IDENTITY)
    constraint = p.createConstraint(container, -1, body, -1, p.JOINT_FIXED, (0, 0, 0), rel_pos,
                                    (0, 0, 0), rel_orn, IDENTITY, physicsClientId=client)
    return Cap(body, height, constraint)
