"""What `kgoal observe` checks of its camera and recording before any frame is decoded.

The detectors assume frames of the camera's size and a calibrated, finite camera; handed
anything else they fail deep inside OpenCV (an assertion text) or, worse, "succeed" (a 10 x 10
depth image read for 640 x 480 frames, a NaN focal length). Image headers are read without
decoding the pixels, so a decompression bomb is refused by its declared size.
"""

from __future__ import annotations

import csv
import io
import math
from pathlib import Path

from kgoal.model.errors import InputFileError
from kgoal.model.files import read_text

MAX_SIDE = 16384
"""The widest or tallest frame kgoal observes, in pixels (an 8K camera is 7680 wide)."""

IMAGE_SUFFIXES = (".png", ".jpg", ".jpeg")


def camera_file(path: str | Path):
    """The camera of a camera file, checked: readable UTF-8 text, numbers that fit, every
    number finite, a size within MAX_SIDE and the centre inside the image."""
    from kgoal.perception.camera import read_camera

    read_text(path, "a camera file")  # a folder, an unreadable or a binary file: one sentence
    try:
        camera = read_camera(path)
    except OverflowError:
        raise InputFileError("camera width or height is too large a number", file=path) from None
    except ValueError as exc:  # YAML's integers past Python's 4300-digit limit
        raise InputFileError(f"is not a readable camera file ({exc})", file=path) from None
    check_camera(camera, path)
    return camera


def check_camera(camera, path: str | Path) -> None:
    """Every number of the camera finite, its size within MAX_SIDE and its centre inside it."""
    numbers = {"fx": camera.fx, "fy": camera.fy, "cx": camera.cx, "cy": camera.cy,
               **{f"distortion[{i}]": d for i, d in enumerate(camera.distortion)},
               **{f"position[{i}]": c for i, c in enumerate(camera.position)},
               **{f"orientation[{i}]": c for i, c in enumerate(camera.orientation)}}
    for name, value in numbers.items():
        if not math.isfinite(value):
            raise InputFileError(f"camera {name} is {value}, not a finite number", file=path)
    if not (0 < camera.width <= MAX_SIDE and 0 < camera.height <= MAX_SIDE):
        raise InputFileError(f"camera size {camera.width} x {camera.height} must be between 1 and "
                             f"{MAX_SIDE} pixels a side", file=path)
    if not (0 <= camera.cx <= camera.width and 0 <= camera.cy <= camera.height):
        raise InputFileError(f"camera centre ({camera.cx}, {camera.cy}) lies outside its "
                             f"{camera.width} x {camera.height} image", file=path)
    if len(camera.distortion) not in (4, 5, 8, 12, 14):
        raise InputFileError(f"camera distortion has {len(camera.distortion)} coefficients; "
                             "OpenCV takes 4, 5, 8, 12 or 14", file=path)


def check_recording(recording: str | Path, camera) -> None:
    """A folder's listing readable, and each frame (and depth frame) the camera's size; a
    video's frames the camera's size."""
    path = Path(recording)
    if path.is_dir():
        for image, depth in _folder_entries(path):
            _check_image(image, camera)
            if depth is not None:
                _check_depth(depth, camera)
    elif path.is_file():
        _check_video(path, camera)


def _folder_entries(folder: Path) -> list[tuple[Path, Path | None]]:
    listing = folder / "frames.csv"
    if not listing.exists():
        return [(p, None) for p in sorted(folder.iterdir()) if p.suffix.lower() in IMAGE_SUFFIXES]
    entries = []
    for row in csv.DictReader(io.StringIO(read_text(listing, "a frames listing"), newline="")):
        image, depth = row.get("image"), row.get("depth")
        if isinstance(image, str) and image:
            entries.append((folder / image, folder / depth if isinstance(depth, str) and depth else None))
    return entries


def _check_image(path: Path, camera) -> None:
    from PIL import Image

    if not path.is_file():
        return  # the reader says the frame does not exist
    try:
        with Image.open(path) as picture:  # reads the header only
            width, height = picture.size
    except Exception:  # PIL's own errors, a bomb among them: the size is what is checked here
        width, height = _declared_size(path)
        if width is None:
            return  # not an image: the reader says so
    if (width, height) != (camera.width, camera.height):
        raise InputFileError(f"frame is {width} x {height} pixels but the camera's are "
                             f"{camera.width} x {camera.height}", file=path)


def _declared_size(path: Path) -> tuple[int | None, int | None]:
    """Width and height from a PNG header (PIL refuses to open a bomb at all)."""
    with open(path, "rb") as handle:
        head = handle.read(24)
    if head[:8] == b"\x89PNG\r\n\x1a\n" and head[12:16] == b"IHDR":
        return int.from_bytes(head[16:20], "big"), int.from_bytes(head[20:24], "big")
    return None, None


def _check_depth(path: Path, camera) -> None:
    import numpy as np

    if not path.is_file():
        return
    try:
        depth = np.load(path, mmap_mode="r", allow_pickle=False)  # the header, not the data
    except (ValueError, OSError):
        return  # the reader says it is not a NumPy array
    if depth.shape != (camera.height, camera.width):
        raise InputFileError(f"depth frame has shape {tuple(depth.shape)} but the camera's frames are "
                             f"{camera.height} x {camera.width} (height x width)", file=path)


def _check_video(path: Path, camera) -> None:
    import cv2

    capture = cv2.VideoCapture(str(path))
    try:
        if not capture.isOpened():
            return  # the reader says it cannot be read
        size = int(capture.get(cv2.CAP_PROP_FRAME_WIDTH)), int(capture.get(cv2.CAP_PROP_FRAME_HEIGHT))
    finally:
        capture.release()
    if size != (0, 0) and size != (camera.width, camera.height):
        raise InputFileError(f"video frames are {size[0]} x {size[1]} pixels but the camera's are "
                             f"{camera.width} x {camera.height}", file=path)
