"""How well `kgoal observe` sees: pose errors, detection rates and recognised skills.

Run by hand (not a test; rendering is slow and these machines are shared):

    .venv/bin/python benchmarks/observe_accuracy.py [--fps 10]

Renders the bundled demonstrations in PyBullet (ground truth known): the pour (0.20 L from the
carton into the bowl, camera 1 m from the table, 640 x 480) and the move (cup C1 onto the back
table). Prints one markdown table per demonstration, comparing in the same run the baseline
"RGB" (pose from the tag's corners only, IPPE's ambiguity settled by the tag's last pose) with
"RGB-D" (the tag's distance and face taken from the depth image, as kgoal does with depth).
Errors are of the entities' frames (their bottom centre), medians and 90th percentiles.
"""

from __future__ import annotations

import argparse
import json
import shutil
import statistics
import sys
import tempfile
import time
from decimal import Decimal
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

import pybullet as p  # noqa: E402
from rdflib import URIRef  # noqa: E402

from kgoal.model.knowledge import short  # noqa: E402
from kgoal.perception.camera import look_at, read_camera  # noqa: E402
from kgoal.perception.markers import marker_map  # noqa: E402
from kgoal.perception.observe import observe  # noqa: E402
from kgoal.rdf.environment_file import read_environment  # noqa: E402
from kgoal.rdf.ontology import load_knowledge  # noqa: E402
from kgoal.simulation.render import move_script, pose_errors, pour_script, render  # noqa: E402
from kgoal.simulation.scene import build_scene  # noqa: E402

DEMO = ROOT / "examples" / "demonstrations" / "camera"
NS = "https://w3id.org/kgoal/examples/kitchen#"


def without_depth(recording: Path, folder: Path) -> Path:
    """The same frames with the depth column emptied."""
    shutil.copytree(recording, folder, dirs_exist_ok=True)
    lines = (folder / "frames.csv").read_text().splitlines()
    (folder / "frames.csv").write_text("\n".join([lines[0]] + [",".join(line.split(",")[:3]) + ","
                                                              for line in lines[1:]]) + "\n")
    return folder


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--fps", type=float, default=10.0)
    args = parser.parse_args()
    knowledge = load_knowledge()
    kitchen = read_environment(DEMO / "markers.ttl", knowledge)
    markers = marker_map(kitchen, DEMO / "markers.ttl")
    with tempfile.TemporaryDirectory() as work, build_scene(kitchen, knowledge, robots=False) as scene:
        work = Path(work)
        back = scene.world_frame(URIRef(NS + "BackTable"))
        cases = {
            "pour 0.20 L M -> B": (pour_script(scene, URIRef(NS + "M"), URIRef(NS + "B"), Decimal("0.20")),
                                   read_camera(DEMO / "camera.yaml")),
            "move C1 -> back table": (move_script(scene, URIRef(NS + "C1"),
                                                  p.multiplyTransforms(*back, (0.3, -0.17, 0), (0, 0, 0, 1))[0]),
                                      look_at((0.3, -0.45, 1.05), (0.3, 0.25, 0.85))),
        }
        for name, (script, camera) in cases.items():
            started = time.perf_counter()
            recording = render(kitchen, knowledge, markers, script, camera, work / name, fps=args.fps)
            rendered = time.perf_counter() - started
            truth = json.loads((recording / "truth.json").read_text())
            print(f"\n### {name}: {len(truth['frames'])} frames {camera.width}x{camera.height}, "
                  f"rendered in {rendered:.1f} s; scripted {truth['skills']}")
            print("| input | position median mm | p90 mm | orientation median ° | p90 ° | observe s | "
                  "detection rate per tag | recognised |")
            print("|---|---:|---:|---:|---:|---:|---|---|")
            for label, folder in (("RGB (baseline)", without_depth(recording, work / f"{name} rgb")),
                                  ("RGB-D", recording)):
                started = time.perf_counter()
                observation = observe(folder, camera, kitchen, knowledge, DEMO / "markers.ttl", fps=args.fps)
                seconds = time.perf_counter() - started
                positions, angles = pose_errors(observation.tracks, recording)
                rates = ", ".join(f"{short(markers[i].entity)} {n / observation.frames:.0%}"
                                  for i, n in sorted(observation.seen.items()))
                skills = "; ".join(f"{short(s.skill)}({', '.join(str(short(v)) if isinstance(v, URIRef) else str(v) for k, v in s.parameters if k != 'destination')})"
                                   for s in observation.skills)
                print(f"| {label} | {statistics.median(positions):.1f} | "
                      f"{sorted(positions)[int(0.9 * len(positions))]:.1f} | {statistics.median(angles):.2f} | "
                      f"{sorted(angles)[int(0.9 * len(angles))]:.2f} | {seconds:.2f} | {rates} | {skills} |")


if __name__ == "__main__":
    main()
