"""Video of a run from PyBullet's own camera (the TinyRenderer needs no screen).

Frames are taken every 1/fps simulated seconds, captioned with the skill being executed, and
written when the run ends: MP4 (H.264 through the ffmpeg that imageio-ffmpeg ships) or GIF, to
a temporary file first and renamed, so a failed run never leaves half a video.
"""

from __future__ import annotations

import os
import tempfile
from pathlib import Path

import numpy as np

from kgoal.model.errors import InputFileError
from kgoal.simulation.scene import Scene

FORMATS = (".mp4", ".gif")


class Recorder:
    """An observer of the scene that keeps a captioned frame every 1/fps simulated seconds."""

    def __init__(self, path: str | Path, fps: int = 10, size: tuple[int, int] = (400, 300),
                 target=(0.0, 0.05, 0.8), distance: float = 1.35, yaw: float = 150.0, pitch: float = -32.0):
        self.path = path = Path(path)
        if path.suffix.lower() not in FORMATS:
            kind = path.suffix or "suffix-less"
            raise InputFileError(f"cannot record a {kind} file; use .mp4 or .gif", file=path)
        if not path.parent.is_dir():
            raise InputFileError(f"cannot be written: folder {path.parent} does not exist", file=path)
        self.fps, self.size = fps, size
        self.camera = (target, distance, yaw, pitch)
        self.frames: list[np.ndarray] = []
        self._next = 0.0

    def __call__(self, scene: Scene) -> None:
        if scene.time + 1e-9 >= self._next:
            self._next = scene.time + 1.0 / self.fps
            self.frames.append(self.frame(scene))

    def frame(self, scene: Scene) -> np.ndarray:
        import pybullet as p

        target, distance, yaw, pitch = self.camera
        width, height = self.size
        view = p.computeViewMatrixFromYawPitchRoll(target, distance, yaw, pitch, 0, 2,
                                                   physicsClientId=scene.client)
        projection = p.computeProjectionMatrixFOV(55, width / height, 0.05, 10, physicsClientId=scene.client)
        _, _, rgba, _, _ = p.getCameraImage(width, height, view, projection,
                                            renderer=p.ER_TINY_RENDERER, physicsClientId=scene.client)
        image = np.asarray(rgba, dtype=np.uint8).reshape(height, width, 4)[:, :, :3]
        return self._captioned(image, f"{scene.time:5.1f} s  {scene.caption}")

    @staticmethod
    def _captioned(image: np.ndarray, text: str) -> np.ndarray:
        from PIL import Image, ImageDraw

        picture = Image.fromarray(image)
        draw = ImageDraw.Draw(picture)
        draw.rectangle((0, 0, picture.width, 18), fill=(0, 0, 0))
        draw.text((6, 3), text, fill=(255, 255, 255))
        return np.asarray(picture)

    def encode(self) -> bytes:
        """The video, encoded (MP4 or GIF by the path's suffix), not yet written to its path."""
        import imageio.v2 as imageio

        if not self.frames:
            raise InputFileError("no frames were recorded", file=self.path)
        suffix = self.path.suffix.lower()
        handle, temporary = tempfile.mkstemp(suffix=suffix, dir=self.path.parent, prefix=".kgoal-")
        os.close(handle)
        try:
            if suffix == ".gif":
                imageio.mimsave(temporary, self.frames, duration=1000 / self.fps, loop=0)
            else:
                with imageio.get_writer(temporary, fps=self.fps, codec="libx264", quality=7,
                                        macro_block_size=8, ffmpeg_log_level="error") as writer:
                    for frame in self.frames:
                        writer.append_data(frame)
            return Path(temporary).read_bytes()
        finally:
            Path(temporary).unlink(missing_ok=True)

    def write(self) -> Path:
        """Write the video (atomically) and return its path."""
        from kgoal.model.files import write_together

        write_together({self.path: self.encode()})
        return self.path
