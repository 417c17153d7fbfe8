"""The marker-detector interface."""

from __future__ import annotations

from abc import ABC, abstractmethod

import numpy as np

from kgoal.perception.camera import Camera
from kgoal.perception.markers import Detection, Marker


class Detector(ABC):
    """Finds markers in images and gives each one's pose in the world."""

    name: str  # what `kgoal.perception.detectors.detector` knows it by

    def __init__(self, camera: Camera, markers: dict[int, Marker]):
        self.camera, self.markers = camera, markers

    @abstractmethod
    def detect(self, image: np.ndarray, depth: np.ndarray | None = None) -> list[Detection]:
        """Markers in an RGB (or grey) image; `depth` in metres along the view axis, if known.
        Ids absent from the marker map are returned with no pose (the caller decides)."""
