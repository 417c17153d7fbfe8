"""How precisely kgoal's AprilTag detector poses tags, against plain OpenCV, on synthetic frames.

Run by hand (not a test; a few minutes on these shared machines):

    .venv/bin/python benchmarks/perception_accuracy.py [--per-cell 3] [--seed 0]

Frames are 640 x 480, 50 degree vertical field of view, grey clutter behind one 6 cm tag36h11
tag (`kgoal.perception.synthetic`: anti-aliased, truth exact), RGB only (no depth). The tag is
mounted on an upright entity on its side, its top or a 45-degree slope, seen from 0.4 to 2 m
at 0 to 60 degrees off its face, from random sides. Every frame is given, in the same run, to

* kgoal: `AprilTagDetector` (outline, pattern-aligned corners, IPPE settled by reprojection
  error; each frame alone, so no track helps it),
* OpenCV: the default `ArucoDetector` parameters and `cv2.solvePnP` (its default iterative
  method) on the corners it gives: what a user gets first,
* OpenCV apriltag: `CORNER_REFINE_APRILTAG` with IPPE's better-fitting solution.

Position error is the tag centre's, in millimetres; orientation error the angle between the
true and found tag frames (equal to the entity's, as the tag is fixed on it). Tables: per
distance bin, per angle bin (clean frames), per mounting (within 1.5 m), then per image
degradation (within 1.5 m): motion blur, sensor noise, JPEG compression, uneven lighting and
a hand over part of the tag.
"""

from __future__ import annotations

import argparse
import math
import statistics
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

import cv2  # noqa: E402
import numpy as np  # noqa: E402
from rdflib import URIRef  # noqa: E402

from kgoal.perception.camera import Camera  # noqa: E402
from kgoal.perception.detectors.apriltag import AprilTagDetector  # noqa: E402
from kgoal.perception.markers import Marker, dictionary, tag_corners  # noqa: E402
from kgoal.perception.synthetic import Mounting, Shot, shot  # noqa: E402
from kgoal.world.frames import chain  # noqa: E402
from kgoal.world.rotations import from_matrix  # noqa: E402

SIZE = 0.06
TAG = 7
DISTANCES = (0.4, 0.6, 0.8, 1.0, 1.25, 1.5, 1.75, 2.0)
ANGLES = (0, 15, 30, 45, 60)
NEAR = 1.5  # metres: the target's range
F = 240 / math.tan(math.radians(25))
INTRINSICS = Camera(640, 480, F, F, 320.0, 240.0, (0.0,) * 5, (0.0, 0.0, 0.0), (0.0, 0.0, 0.0, 1.0))
SKIN = (224, 172, 140)
ENTITY = URIRef("urn:benchmark:entity")


# --- image degradations (each a function of the image, the shot and a random generator) ------

def clean(image, _shot, _rng):
    return image


def motion_blur(image, _shot, rng, length=7):
    """A 7-pixel linear smear in a random direction (a hand-held camera or a quick carry)."""
    kernel = np.zeros((length, length), np.float32)
    a = rng.uniform(0, math.pi)
    c = (length - 1) / 2
    for t in np.linspace(-c, c, 4 * length):
        kernel[int(round(c + t * math.sin(a))), int(round(c + t * math.cos(a)))] = 1
    return cv2.filter2D(image, -1, kernel / kernel.sum())


def sensor_noise(image, _shot, rng, sigma=6.0):
    """Gaussian noise of 6 grey levels per pixel and channel (a small sensor indoors)."""
    return np.clip(image + rng.normal(0, sigma, image.shape), 0, 255).astype(np.uint8)


def jpeg(image, _shot, _rng, quality=50):
    """JPEG at quality 50 (a compressed ROS image topic)."""
    _, data = cv2.imencode(".jpg", image, (cv2.IMWRITE_JPEG_QUALITY, quality))
    return cv2.imdecode(data, cv2.IMREAD_UNCHANGED)


def uneven_light(image, _shot, rng):
    """Light falling off from 100 % to 35 % across the frame in a random direction, plus a
    soft shadow band (a window on one side, a person in the light)."""
    h, w = image.shape[:2]
    v, u = np.mgrid[0:h, 0:w].astype(np.float32)
    a = rng.uniform(0, 2 * math.pi)
    along = (u - w / 2) * math.cos(a) + (v - h / 2) * math.sin(a)
    gain = 0.675 + 0.325 * along / np.abs(along).max()
    band = 1 - 0.3 * np.exp(-((along - rng.uniform(-100, 100)) / 40) ** 2)
    return np.clip(image * (gain * band)[..., None], 0, 255).astype(np.uint8)


def hand(image, shot_: Shot, rng):
    """A finger-like skin-coloured ellipse reaching in over one edge of the tag, covering
    about a fifth of it (the corners stay visible)."""
    corners = _true_corners(shot_)
    side = np.linalg.norm(corners[1] - corners[0])
    edge = int(rng.integers(4))
    middle = (corners[edge] + corners[(edge + 1) % 4]) / 2
    outward = middle - corners.mean(axis=0)
    outward /= np.linalg.norm(outward)
    centre = middle + outward * side * 0.25
    angle = math.degrees(math.atan2(outward[1], outward[0]))
    out = image.copy()
    cv2.ellipse(out, tuple(int(round(c)) for c in centre), (int(round(side * 0.55)), int(round(side * 0.17))),
                angle, 0, 360, SKIN, -1, cv2.LINE_AA)
    return out


def fingertip(image, shot_: Shot, rng):
    """A fingertip (a skin-coloured disc a quarter of the tag's side across) on the tag's
    inside, its black border left whole."""
    corners = _true_corners(shot_)
    side = np.linalg.norm(corners[1] - corners[0])
    weights = rng.dirichlet(np.ones(4))
    centre = 0.5 * corners.mean(axis=0) + 0.5 * weights @ corners
    out = image.copy()
    cv2.circle(out, tuple(int(round(c)) for c in centre), max(1, int(round(side * 0.125))), SKIN, -1, cv2.LINE_AA)
    return out


def _true_corners(shot_: Shot) -> np.ndarray:
    points = tag_corners(shot_.view.size)
    projected = (shot_.camera.matrix @ (points @ shot_.view.rotation.T + shot_.view.position).T).T
    return projected[:, :2] / projected[:, 2:]


CONDITIONS = {"clean": clean, "motion blur 7 px": motion_blur, "noise σ 6": sensor_noise,
              "JPEG q50": jpeg, "uneven light": uneven_light, "hand over an edge": hand, "fingertip inside": fingertip}


# --- the three methods -------------------------------------------------------------------------

def kgoal_pose(shot_: Shot, image):
    marker = Marker(TAG, ENTITY, SIZE, *shot_.mounting.marker_pose)
    found = [d for d in AprilTagDetector(shot_.camera, {TAG: marker}).detect(image) if d.id == TAG and d.posed]
    return (found[0].position, found[0].orientation) if found else None


def _opencv(refinement, generic):
    parameters = cv2.aruco.DetectorParameters()
    if refinement is not None:
        parameters.cornerRefinementMethod = refinement
    detector = cv2.aruco.ArucoDetector(dictionary(), parameters)
    points = tag_corners(SIZE)

    def pose(shot_: Shot, image):
        corners, ids, _ = detector.detectMarkers(cv2.cvtColor(image, cv2.COLOR_RGB2GRAY))
        if ids is None or TAG not in ids.ravel():
            return None
        quad = corners[list(ids.ravel()).index(TAG)][0].astype(np.float64)
        if generic:
            _, rvecs, tvecs, errors = cv2.solvePnPGeneric(points, quad, shot_.camera.matrix, None,
                                                          flags=cv2.SOLVEPNP_IPPE_SQUARE)
            best = int(np.argmin(np.ravel(errors)))
            rvec, tvec = rvecs[best], tvecs[best]
        else:
            ok, rvec, tvec = cv2.solvePnP(points, quad, shot_.camera.matrix, None)
            if not ok:
                return None
        in_camera = (tuple(float(c) for c in tvec.ravel()), from_matrix(cv2.Rodrigues(rvec)[0]))
        return chain((shot_.camera.position, shot_.camera.orientation), in_camera)
    return pose


METHODS = {"kgoal": kgoal_pose, "OpenCV default + solvePnP": _opencv(None, False),
           "OpenCV apriltag refine + IPPE": _opencv(cv2.aruco.CORNER_REFINE_APRILTAG, True)}


# --- running and tables ------------------------------------------------------------------------

def run(condition, cells, per_cell, seed):
    """Per method, one record per shot: (distance, angle, mounting, error mm or None, error deg)."""
    rng = np.random.default_rng(seed)
    records = {m: [] for m in METHODS}
    seconds = {m: 0.0 for m in METHODS}
    for distance, angle, mounting in cells:
        for _ in range(per_cell):
            shot_ = shot(INTRINSICS, TAG, SIZE, distance, angle, mounting, rng)
            image = CONDITIONS[condition](shot_.image, shot_, rng)
            for name, method in METHODS.items():
                started = time.perf_counter()
                found = method(shot_, image)
                seconds[name] += time.perf_counter() - started
                errors = shot_.errors(*found) if found else (None, None)
                records[name].append((distance, angle, mounting, *errors))
    return records, seconds


def summary(rows):
    found = [r for r in rows if r[3] is not None]
    if not found:
        return f"0/{len(rows)} | – | – | –"
    mm = sorted(r[3] for r in found)
    return (f"{len(found)}/{len(rows)} | {statistics.median(mm):.2f} | {mm[int(0.9 * (len(mm) - 1))]:.2f} | "
            f"{statistics.median(r[4] for r in found):.2f}")


def table(title, records, key, keys):
    print(f"\n### {title}\n")
    print("| bin | " + " | ".join(f"{m}: detected | median mm | p90 mm | median °" for m in records) + " |")
    print("|---|" + "---:|---:|---:|---:|" * len(records))
    for k in keys:
        print(f"| {k} | " + " | ".join(summary([r for r in rows if key(r) == k]) for rows in records.values()) + " |")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--per-cell", type=int, default=3, help="frames per distance, angle and mounting")
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    everything = [(d, a, m) for d in DISTANCES for a in ANGLES for m in Mounting]
    records, seconds = run("clean", everything, args.per_cell, args.seed)
    frames = len(everything) * args.per_cell
    print(f"{frames} clean frames; seconds per frame: "
          + ", ".join(f"{m} {s / frames * 1000:.1f} ms" for m, s in seconds.items()))
    table("clean frames by distance (m), all angles and mountings", records, lambda r: r[0], DISTANCES)
    table("clean frames by view angle (°), all distances and mountings", records, lambda r: r[1], ANGLES)
    near = {m: [r for r in rows if r[0] <= NEAR] for m, rows in records.items()}
    table(f"clean frames within {NEAR} m by mounting", near, lambda r: r[2].value, [m.value for m in Mounting])
    table(f"clean frames within {NEAR} m (the target: every tag found, median ≤ 2 mm and ≤ 1°)",
          near, lambda r: "all", ["all"])
    close = [c for c in everything if c[0] <= NEAR]
    degraded = {}
    for condition in CONDITIONS:
        rows, _ = run(condition, close, args.per_cell, args.seed + 1)
        for method, found in rows.items():
            degraded.setdefault(method, []).extend((condition, *r) for r in found)
    table(f"image degradations, within {NEAR} m (all angles and mountings)",
          {m: [(r[0], None, None, r[4], r[5]) for r in rows] for m, rows in degraded.items()},
          lambda r: r[0], list(CONDITIONS))


if __name__ == "__main__":
    main()
