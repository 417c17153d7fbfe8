"""Reading a recorded demonstration: a folder of timestamped frames (with optional depth) or a video.

A folder holds PNG or JPEG frames. Their times come from `frames.csv` (columns `time` and
`image`, optionally `depth` naming a NumPy .npy of metres per pixel) when present, else from
the sorted file names at `fps` frames per second. A video file (anything OpenCV opens: .mp4,
.avi, ...) is read frame by frame at its own rate.
"""

from __future__ import annotations

import csv
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from kgoal.model.errors import InputFileError

IMAGE_SUFFIXES = (".png", ".jpg", ".jpeg")


@dataclass(frozen=True)
class Frame:
    time: float
    image: np.ndarray  # RGB
    depth: np.ndarray | None
    source: str


def frames(recording: str | Path, fps: float = 10.0) -> Iterator[Frame]:
    """The recording's frames in time order; InputFileError for what cannot be read."""
    path = Path(recording)
    if not path.exists():
        raise InputFileError("recording does not exist", file=path)
    if path.is_dir():
        yield from _folder(path, fps)
    else:
        yield from _video(path)


def _folder(folder: Path, fps: float) -> Iterator[Frame]:
    listing = folder / "frames.csv"
    if listing.exists():
        entries = []
        with open(listing, newline="") as handle:
            for number, row in enumerate(csv.DictReader(handle), start=2):
                try:
                    entries.append((float(row["time"]), folder / row["image"],
                                    folder / row["depth"] if row.get("depth") else None))
                except (KeyError, TypeError, ValueError):
                    raise InputFileError(f"line {number} needs a numeric time and an image",
                                         file=listing) from None
    else:
        images = sorted(p for p in folder.iterdir() if p.suffix.lower() in IMAGE_SUFFIXES)
        entries = [(i / fps, p, None) for i, p in enumerate(images)]
    if not entries:
        raise InputFileError("holds no frames (PNG or JPEG)", file=folder)
    for time, image, depth in sorted(entries, key=lambda e: e[0]):
        yield Frame(time, _image(image), _depth(depth) if depth is not None else None, str(image))


def _image(path: Path) -> np.ndarray:
    from PIL import Image, UnidentifiedImageError

    try:
        with Image.open(path) as picture:
            return np.asarray(picture.convert("RGB"))
    except FileNotFoundError:
        raise InputFileError("frame does not exist", file=path) from None
    except (UnidentifiedImageError, OSError) as exc:
        raise InputFileError(f"frame cannot be read as an image ({exc})", file=path) from None


def _depth(path: Path) -> np.ndarray:
    try:
        depth = np.load(path, allow_pickle=False)
    except FileNotFoundError:
        raise InputFileError("depth frame does not exist", file=path) from None
    except (ValueError, OSError) as exc:
        raise InputFileError(f"depth frame is not a NumPy array ({exc})", file=path) from None
    if depth.ndim != 2:
        raise InputFileError(f"depth frame has shape {depth.shape}, not height x width", file=path)
    return depth


def _video(path: Path) -> Iterator[Frame]:
    import cv2

    capture = cv2.VideoCapture(str(path))
    if not capture.isOpened():
        raise InputFileError("is neither a folder of frames nor a video OpenCV can read", file=path)
    rate = capture.get(cv2.CAP_PROP_FPS) or 10.0
    index = 0
    try:
        while True:
            ok, bgr = capture.read()
            if not ok:
                break
            yield Frame(index / rate, cv2.cvtColor(bgr, cv2.COLOR_BGR2RGB), None, f"{path}#{index}")
            index += 1
    finally:
        capture.release()
    if index == 0:
        raise InputFileError("video holds no frames", file=path)
