"""A calibrated camera: intrinsics, distortion and where it stands in the world.

The camera file is YAML (or JSON): `width`, `height`, `fx`, `fy`, `cx`, `cy`, `distortion`
(OpenCV's k1 k2 p1 p2 [k3]), `position` (metres) and `orientation` (a quaternion x y z w) of the
camera frame in the world. The camera frame is OpenCV's: x right, y down, z along the view.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from kgoal.model.errors import InputFileError
from kgoal.model.files import write_text_atomically
from kgoal.world.rotations import from_matrix

FIELDS = ("width", "height", "fx", "fy", "cx", "cy", "distortion", "position", "orientation")
# OpenGL's camera looks along -z with y up; OpenCV's along +z with y down: a half turn about x
GL_TO_CV = (1.0, 0.0, 0.0, 0.0)
UNIT_TOLERANCE = 1e-3  # how far from 1 an orientation's norm may be


@dataclass(frozen=True)
class Camera:
    width: int
    height: int
    fx: float
    fy: float
    cx: float
    cy: float
    distortion: tuple[float, ...]
    position: tuple[float, float, float]
    orientation: tuple[float, float, float, float]

    @property
    def matrix(self) -> np.ndarray:
        return np.array([[self.fx, 0, self.cx], [0, self.fy, self.cy], [0, 0, 1]], dtype=np.float64)

    @property
    def fov(self) -> float:
        """Vertical field of view in degrees."""
        return math.degrees(2 * math.atan(self.height / 2 / self.fy))

    def to_dict(self) -> dict:
        return {f: (list(getattr(self, f)) if isinstance(getattr(self, f), tuple) else getattr(self, f))
                for f in FIELDS}

    def write(self, path: str | Path) -> None:
        import yaml

        write_text_atomically(path, yaml.safe_dump(self.to_dict(), sort_keys=False))


def read_camera(path: str | Path) -> Camera:
    """The camera in a YAML or JSON file; InputFileError naming what is missing or wrong."""
    import yaml

    path = Path(path)
    try:
        data = yaml.safe_load(path.read_text(encoding="utf-8")) if path.suffix != ".json" else \
            json.loads(path.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise InputFileError("camera file does not exist", file=path) from None
    except (yaml.YAMLError, json.JSONDecodeError, UnicodeDecodeError) as exc:
        raise InputFileError(f"is not a readable camera file ({exc})", file=path) from None
    if not isinstance(data, dict):
        raise InputFileError("a camera file holds a mapping of fields", file=path)
    missing = [f for f in FIELDS if f not in data]
    if missing:
        raise InputFileError(f"the camera file lacks {', '.join(missing)}", file=path)
    try:
        camera = Camera(int(data["width"]), int(data["height"]), float(data["fx"]), float(data["fy"]),
                        float(data["cx"]), float(data["cy"]),
                        tuple(float(d) for d in data["distortion"]),
                        tuple(float(c) for c in data["position"]),
                        tuple(float(c) for c in data["orientation"]))
    except (TypeError, ValueError) as exc:
        raise InputFileError(f"camera field has a value that is not a number ({exc})", file=path) from None
    if len(camera.position) != 3 or len(camera.orientation) != 4:
        raise InputFileError("camera position needs 3 numbers and orientation 4 (x y z w)", file=path)
    if camera.width <= 0 or camera.height <= 0 or camera.fx <= 0 or camera.fy <= 0:
        raise InputFileError("camera width, height, fx and fy must be positive", file=path)
    norm = math.sqrt(sum(c * c for c in camera.orientation))
    if abs(norm - 1) > UNIT_TOLERANCE:
        raise InputFileError(f"camera orientation is not a unit quaternion (norm {norm:.4f})", file=path)
    return camera


def look_at(eye, target, width: int = 640, height: int = 480, fov: float = 50.0) -> Camera:
    """A distortion-free camera at `eye` looking at `target` (world z up)."""
    forward = np.subtract(target, eye).astype(np.float64)
    forward /= np.linalg.norm(forward)
    right = np.cross(forward, (0.0, 0.0, 1.0))
    right /= np.linalg.norm(right)
    down = np.cross(forward, right)
    orientation = from_matrix(np.column_stack((right, down, forward)))  # OpenCV: x right, y down
    f = height / 2 / math.tan(math.radians(fov) / 2)
    return Camera(width, height, f, f, width / 2, height / 2, (0.0, 0.0, 0.0, 0.0, 0.0),
                  tuple(float(c) for c in eye), orientation)
