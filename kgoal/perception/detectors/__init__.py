"""Marker detectors behind one interface (`base.Detector`), chosen by name.

A detector finds markers in an image (with its depth, if known) and gives each one's pose in
the world; `detector(name, camera, markers)` makes one. A new detector is one module with a
Detector subclass (with a `name`), made available by `register(MyDetector)`.
"""

from __future__ import annotations

from kgoal.model.errors import KGoalError
from kgoal.perception.camera import Camera
from kgoal.perception.detectors.apriltag import AprilTagDetector
from kgoal.perception.detectors.base import Detector
from kgoal.perception.markers import Marker

DEFAULT = AprilTagDetector.name
DETECTORS: dict[str, type[Detector]] = {AprilTagDetector.name: AprilTagDetector}


class UnknownDetector(KGoalError):
    """No detector has the name asked for."""


def register(detector_class: type[Detector]) -> None:
    """Make `detector_class` available as `detector(detector_class.name, ...)`."""
    DETECTORS[detector_class.name] = detector_class


def detector(name: str, camera: Camera, markers: dict[int, Marker]) -> Detector:
    """A detector of the given name for this camera and marker map."""
    if name not in DETECTORS:
        raise UnknownDetector(f"there is no marker detector {name!r} (known: {', '.join(sorted(DETECTORS))})")
    return DETECTORS[name](camera, markers)
