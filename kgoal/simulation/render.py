"""Demonstrations rendered in PyBullet: test data with the ground truth known.

A scripted demonstration moves entities along keyframes (a person's hands are not drawn: the
objects move as if carried). Every tagged entity wears its AprilTag as a textured plate where the
marker map puts it. Each frame is rendered by PyBullet's TinyRenderer from the camera file's
camera and written as PNG, with its depth in metres (NumPy .npy) and its time in `frames.csv`;
`truth.json` holds every entity's true pose per frame and the scripted skills.
"""

from __future__ import annotations

import csv
import io
import json
import math
import tempfile
from dataclasses import dataclass, field
from decimal import Decimal
from pathlib import Path

import numpy as np
from rdflib import URIRef

from kgoal.model.environment import Environment
from kgoal.model.files import write_together
from kgoal.model.knowledge import Knowledge, short
from kgoal.perception.camera import GL_TO_CV, Camera
from kgoal.perception.markers import QUIET_ZONE, Marker, tag_image
from kgoal.simulation.scene import Scene, build_scene
from kgoal.simulation.transforms import about_axis, chain, compose, invert, point_in, slerp
from kgoal.world.rotations import IDENTITY, Quaternion, Vector, angle_between, inverse, matrix

NEAR, FAR = 0.05, 10.0  # metres: the rendering's clipping planes
PLATE_LIFT = 0.001  # metres a tag's plate stands off its entity's face
CARRY_SPEED = 0.3  # m/s of a scripted carry
LIFT_SECONDS = 0.8  # a scripted lift or set-down
MIN_MOVE_SECONDS = 1.0  # the shortest scripted carry
LINGER_SECONDS = 1.0  # a script runs on this long after its last keyframe
POUR_LIFT = 0.12  # metres the source is lifted before it is carried over the target
MOUTH_OVER_TARGET = 0.06  # metres above the target's rim the tipped mouth pours from
SWING = 0.2  # metres higher the mouth comes in above the target before it is lowered
RIM_CLEARANCE = 0.02  # metres the upright source's bottom clears the target's rim by
TIP_STEPS, TIP_SECONDS = 12, 1.2  # keyframes and seconds of tipping one way


@dataclass(frozen=True)
class Keyframe:
    time: float
    position: Vector  # the entity's frame in the world
    orientation: Quaternion


@dataclass
class Script:
    """Keyframes per entity and the skills they show (the ground truth for recognition)."""

    duration: float
    keyframes: dict[URIRef, list[Keyframe]] = field(default_factory=dict)
    skills: list[dict] = field(default_factory=list)

    def pose(self, entity: URIRef, time: float) -> tuple[Vector, Quaternion] | None:
        frames = self.keyframes.get(entity)
        if not frames:
            return None
        if time <= frames[0].time:
            return frames[0].position, frames[0].orientation
        for a, b in zip(frames, frames[1:], strict=False):
            if a.time <= time <= b.time:
                t = (time - a.time) / (b.time - a.time) if b.time > a.time else 1.0
                position = tuple(x + (y - x) * t for x, y in zip(a.position, b.position, strict=True))
                return position, slerp(a.orientation, b.orientation, t)
        return frames[-1].position, frames[-1].orientation


def _carry(script: Script, scene: Scene, entity: URIRef, start: float, to: Vector,
           lift: float = 0.15) -> float:
    """Lift, carry at height and set down at `to` (bottom centre); returns when it is down."""
    home, orientation = scene.world_frame(entity)
    up = (home[0], home[1], home[2] + lift)
    over = (to[0], to[1], max(to[2], home[2]) + lift)
    frames = script.keyframes.setdefault(entity, [Keyframe(0.0, home, orientation)])
    travel = max(MIN_MOVE_SECONDS, math.dist(up, over) / CARRY_SPEED)
    times = (start, start + LIFT_SECONDS, start + LIFT_SECONDS + travel, start + 2 * LIFT_SECONDS + travel)
    for time, where in zip(times, (home, up, over, to), strict=True):
        frames.append(Keyframe(time, where, orientation))
    return times[-1]


def pour_script(scene: Scene, source: URIRef, target: URIRef, litres: Decimal,
                seconds_per_litre: float = 10.0, tilt: float = 115.0, start: float = 1.0) -> Script:
    """Someone lifts the source, tips it over the target past 90 degrees for litres x 10 s, puts it
    back where it was (the paper's convention for reading the amount from the tilt's duration)."""
    script = Script(0.0)
    home, upright = scene.world_frame(source)
    height = scene.bodies[source].size[2]
    opening = scene.top_centre(target)
    mouth_at = (opening[0], opening[1], opening[2] + MOUTH_OVER_TARGET)
    frames = script.keyframes.setdefault(source, [Keyframe(0.0, home, upright)])
    t = start
    lifted = (home[0], home[1], home[2] + POUR_LIFT)
    frames.append(Keyframe(t := t + LIFT_SECONDS, lifted, upright))
    above = (mouth_at[0], mouth_at[1], mouth_at[2] - height + RIM_CLEARANCE + SWING)
    travel = max(MIN_MOVE_SECONDS, math.dist(lifted, above) / CARRY_SPEED)
    frames.append(Keyframe(t := t + travel, above, upright))
    # tip about the mouth, bottom swinging away from the target's middle along +x
    steps, tip_time = TIP_STEPS, TIP_SECONDS
    over_threshold = tip_time * (tilt - 90) / tilt  # seconds above 90 degrees while tipping one way
    hold = float(litres) * seconds_per_litre - 2 * over_threshold
    if hold < 0:
        raise ValueError(f"{litres} L is too little to show with a {tilt} degree tilt")
    mouth_top = (mouth_at[0], mouth_at[1], mouth_at[2] + SWING)

    def tipped(angle: float, mouth: Vector) -> tuple[Vector, Quaternion]:
        orientation = compose(about_axis((0, 1, 0), math.radians(angle)), upright)
        bottom = point_in((mouth, orientation), (0, 0, -height))
        return bottom, orientation

    for k in range(1, steps + 1):
        mouth = tuple(a + (b - a) * k / steps for a, b in zip(mouth_top, mouth_at, strict=True))
        frames.append(Keyframe(t := t + tip_time / steps, *tipped(tilt * k / steps, mouth)))
    frames.append(Keyframe(t := t + hold, *tipped(tilt, mouth_at)))
    for k in range(steps - 1, -1, -1):
        mouth = tuple(a + (b - a) * k / steps for a, b in zip(mouth_top, mouth_at, strict=True))
        frames.append(Keyframe(t := t + tip_time / steps, *tipped(tilt * k / steps, mouth)))
    frames.append(Keyframe(t := t + travel, lifted, upright))  # the same way back
    frames.append(Keyframe(t := t + LIFT_SECONDS, home, upright))
    script.duration = t + LINGER_SECONDS
    script.skills.append({"skill": "Pouring", "source": str(source), "target": str(target),
                          "amount": str(litres)})
    return script


def move_script(scene: Scene, entity: URIRef, to: Vector, start: float = 1.0) -> Script:
    """Someone carries the entity to `to` (its bottom centre in the world)."""
    script = Script(0.0)
    end = _carry(script, scene, entity, start, to)
    script.duration = end + LINGER_SECONDS
    script.skills.append({"skill": "PickAndPlace", "object": str(entity), "destination": list(to)})
    return script


def render(env: Environment, knowledge: Knowledge, markers: dict[int, Marker], script: Script,
           camera: Camera, folder: str | Path, fps: float = 10.0, depth: bool = True) -> Path:
    """Render the scripted demonstration into `folder` (frames, depth, frames.csv, truth.json)."""
    import pybullet as p

    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    view, projection = view_matrices(camera)
    with build_scene(env, knowledge, robots=False) as scene, tempfile.TemporaryDirectory() as textures:
        plates = {m.id: _plate(scene, m, Path(textures)) for m in markers.values()
                  if m.entity in scene.bodies}
        rows, truth = [], []
        count = int(script.duration * fps) + 1
        for index in range(count):
            time = index / fps
            poses = {}
            for iri, body in scene.bodies.items():
                pose = script.pose(iri, time) or scene.world_frame(iri)
                poses[iri] = pose
                centre = chain(pose, invert((body.offset, IDENTITY)))
                p.resetBasePositionAndOrientation(body.body, *centre, physicsClientId=scene.client)
            for marker in markers.values():
                if marker.entity in poses:
                    where = chain(poses[marker.entity], (marker.position, marker.orientation))
                    lifted = chain(where, ((0, 0, PLATE_LIFT), IDENTITY))
                    p.resetBasePositionAndOrientation(plates[marker.id], *lifted,
                                                      physicsClientId=scene.client)
            _, _, rgba, buffer, _ = p.getCameraImage(camera.width, camera.height, view, projection,
                                                     renderer=p.ER_TINY_RENDERER,
                                                     physicsClientId=scene.client)
            image = np.asarray(rgba, dtype=np.uint8).reshape(camera.height, camera.width, 4)[:, :, :3]
            name = f"frame_{index:05d}.png"
            _write_png(folder / name, image)
            depth_name = ""
            if depth:
                z = np.asarray(buffer, dtype=np.float64).reshape(camera.height, camera.width)
                metres = FAR * NEAR / (FAR - (FAR - NEAR) * z)
                depth_name = f"depth_{index:05d}.npy"
                np.save(folder / depth_name, metres.astype(np.float32))
            rows.append((index, f"{time:.3f}", name, depth_name))
            truth.append({"time": round(time, 3), "poses": {str(k): [list(v[0]), list(v[1])]
                                                            for k, v in poses.items()}})
    listing = io.StringIO(newline="")
    writer = csv.writer(listing)
    writer.writerow(("index", "time", "image", "depth"))
    writer.writerows(rows)
    # replaced, not rewritten in place: a recording that is being read keeps its own listing
    write_together({folder / "frames.csv": listing.getvalue(),
                    folder / "truth.json": json.dumps({"skills": script.skills, "frames": truth}, indent=1)})
    return folder


def _write_png(path: Path, image: np.ndarray) -> None:
    from PIL import Image

    Image.fromarray(image).save(path)


def _plate(scene: Scene, marker: Marker, folder: Path) -> int:
    """A flat, textured square carrying the tag, with no collision shape."""
    import pybullet as p

    picture = folder / f"tag{marker.id}.png"
    _write_png(picture, np.stack([tag_image(marker.id)] * 3, axis=-1))
    texture = p.loadTexture(str(picture), physicsClientId=scene.client)
    half = marker.size / (1 - 2 * QUIET_ZONE) / 2
    vertices = [[-half, -half, 0], [half, -half, 0], [half, half, 0], [-half, half, 0]]
    visual = p.createVisualShape(p.GEOM_MESH, vertices=vertices, indices=[0, 1, 2, 0, 2, 3],
                                 uvs=[[0, 0], [1, 0], [1, 1], [0, 1]], normals=[[0, 0, 1]] * 4,
                                 physicsClientId=scene.client)
    body = p.createMultiBody(0, -1, visual, (0, 0, -5), physicsClientId=scene.client)
    p.changeVisualShape(body, -1, textureUniqueId=texture, rgbaColor=(1, 1, 1, 1),
                        physicsClientId=scene.client)
    if body < 0:
        raise RuntimeError(f"PyBullet could not make the plate of {short(marker.entity)}'s tag")
    return body


def pose_errors(tracks, recording: str | Path) -> tuple[list[float], list[float]]:
    """(millimetres, degrees): how far each tracked pose lies from the rendered truth of its
    frame, in position and in orientation."""
    frames = json.loads((Path(recording) / "truth.json").read_text())["frames"]
    period = frames[1]["time"] - frames[0]["time"] if len(frames) > 1 else 1.0
    positions, angles = [], []
    for iri, track in tracks.items():
        for sample in track.samples:
            true_position, true_orientation = frames[round(sample.time / period)]["poses"][str(iri)]
            positions.append(math.dist(sample.position, true_position) * 1000)
            angles.append(math.degrees(angle_between(sample.orientation, true_orientation)))
    return positions, angles


def view_matrices(camera: Camera):
    """PyBullet's (view, projection) for rendering what this camera sees."""
    import pybullet as p

    world_from_gl = np.eye(4)
    world_from_gl[:3, :3] = matrix(compose(camera.orientation, inverse(GL_TO_CV)))
    world_from_gl[:3, 3] = camera.position
    view = np.linalg.inv(world_from_gl).T.reshape(-1)
    projection = p.computeProjectionMatrixFOV(camera.fov, camera.width / camera.height, NEAR, FAR)
    return tuple(view), projection


@dataclass(frozen=True)
class PourDemonstration:
    """The bundled demonstration, rendered: its kitchen (the marker map), camera and files, the
    script played and the folder of frames it was rendered into."""

    kitchen: Environment
    camera: Camera
    markers_file: Path
    camera_file: Path
    script: Script
    recording: Path


DEMONSTRATION_NS = "https://w3id.org/kgoal/examples/kitchen#"  # the bundled demonstration's entities


def render_pour_demonstration(knowledge: Knowledge, folder: str | Path,
                              fps: float = 10.0) -> PourDemonstration:
    """Someone pours 0.20 L from the carton M into the bowl B, seen by the bundled 640 x 480 RGB-D
    camera, rendered into `folder`: what `kgoal demo` observes, and its tests and the perception
    benchmarks with it."""
    from kgoal.model.resources import data_dir
    from kgoal.perception.camera import read_camera
    from kgoal.perception.markers import marker_map
    from kgoal.rdf.environment_file import read_environment

    files = data_dir("examples") / "demonstrations" / "camera"
    markers_file, camera_file = files / "markers.ttl", files / "camera.yaml"
    kitchen = read_environment(markers_file, knowledge)
    camera = read_camera(camera_file)
    with build_scene(kitchen, knowledge, robots=False) as scene:
        script = pour_script(scene, URIRef(DEMONSTRATION_NS + "M"), URIRef(DEMONSTRATION_NS + "B"),
                             Decimal("0.20"))
    recording = render(kitchen, knowledge, marker_map(kitchen, markers_file), script, camera, folder, fps=fps)
    return PourDemonstration(kitchen, camera, markers_file, camera_file, script, recording)
