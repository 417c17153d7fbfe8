"""Marker detectors behind one interface (`Detector`), chosen by name.

A detector finds markers in an image (with its depth, if known) and gives each one's pose in
the world. The bundled ones are listed in `BUNDLED` as "module:Class" and imported when first
asked for (`detector("apriltag", camera, markers)`); a new detector is one module with a
Detector subclass, made available by `register(name, Class)`.
"""

from __future__ import annotations

import importlib
from abc import ABC, abstractmethod

import numpy as np

from kgoal.model.errors import KGoalError
from kgoal.perception.camera import Camera
from kgoal.perception.markers import Detection, Marker

DEFAULT = "apriltag"
BUNDLED = {"apriltag": "kgoal.perception.detectors.apriltag:AprilTagDetector"}
_REGISTERED: dict[str, type[Detector]] = {}


class Detector(ABC):
    """Finds markers in images and gives each one's pose in the world."""

    def __init__(self, camera: Camera, markers: dict[int, Marker]):
        self.camera, self.markers = camera, markers

    @abstractmethod
    def detect(self, image: np.ndarray, depth: np.ndarray | None = None) -> list[Detection]:
        """Markers in an RGB (or grey) image; `depth` in metres along the view axis, if known.
        Ids absent from the marker map are returned with no pose (the caller decides)."""


class UnknownDetector(KGoalError):
    """No detector has the name asked for."""


def register(name: str, detector_class: type[Detector]) -> None:
    """Make `detector_class` available as `detector(name, ...)`."""
    _REGISTERED[name] = detector_class


def detector(name: str, camera: Camera, markers: dict[int, Marker]) -> Detector:
    """A detector of the given name for this camera and marker map."""
    if name not in _REGISTERED and name in BUNDLED:
        module, cls = BUNDLED[name].split(":")
        register(name, getattr(importlib.import_module(module), cls))
    if name not in _REGISTERED:
        known = ", ".join(sorted({*BUNDLED, *_REGISTERED}))
        raise UnknownDetector(f"there is no marker detector {name!r} (known: {known})")
    return _REGISTERED[name](camera, markers)
