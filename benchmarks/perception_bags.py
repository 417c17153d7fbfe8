"""How fast `kgoal observe` reads a ROS 2 bag of a demonstration, against its frame folder.

Run by hand (not a test; rendering is slow and these machines are shared):

    .venv/bin/python benchmarks/perception_bags.py [--repeats 3]

Renders the bundled pour demonstration in PyBullet (0.20 L from the carton into the bowl, the
640 x 480 RGB-D camera of examples/demonstrations/camera, 10 frames a second), writes it as
ROS 2 bags the way an RGB-D driver publishes it (`kgoal.perception.bag_export`): MCAP and
sqlite3, raw rgb8 with 16UC1 depth, and MCAP with JPEG CompressedImage colour. Then runs
`kgoal observe` on the folder (the baseline) and on each bag, as a user would (a subprocess:
start-up and ontology loading included), and prints frames per second (median of the repeats),
the ratio to the folder and the recognised skills.
"""

from __future__ import annotations

import argparse
import json
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))


from kgoal.perception.bag_export import BagLayout, Storage, write_bag  # noqa: E402
from kgoal.rdf.ontology import load_knowledge  # noqa: E402
from kgoal.simulation.render import render_pour_demonstration  # noqa: E402

DEMO = ROOT / "examples" / "demonstrations" / "camera"


def observe(recording: Path, work: Path, *extra: str) -> tuple[float, dict, str]:
    """(seconds, skills JSON, first line printed) of one `kgoal observe` run."""
    skills = work / "skills.json"
    started = time.perf_counter()
    done = subprocess.run([sys.executable, "-m", "kgoal.cli", "observe", str(recording), "--markers",
                           str(DEMO / "markers.ttl"), "-o", str(work / "before.ttl"), str(work / "after.ttl"),
                           "--skills", str(skills), *extra], capture_output=True, text=True,
                          env={"PYTHONPATH": str(ROOT), "PATH": "/usr/bin:/bin"})
    seconds = time.perf_counter() - started
    if done.returncode != 0:
        raise SystemExit(f"kgoal observe {recording} failed: {done.stderr.strip()}")
    return seconds, json.loads(skills.read_text()), done.stdout.splitlines()[0]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=3)
    args = parser.parse_args()
    knowledge = load_knowledge()
    with tempfile.TemporaryDirectory() as work:
        work = Path(work)
        shown = render_pour_demonstration(knowledge, work / "frames")
        camera, folder = shown.camera, shown.recording
        recordings = {"frame folder (baseline)": (folder, ("--camera", str(shown.camera_file)))}
        for label, storage, layout in (("MCAP rgb8 + 16UC1", Storage.MCAP, BagLayout()),
                                       ("sqlite3 rgb8 + 16UC1", Storage.SQLITE3, BagLayout()),
                                       ("MCAP JPEG + 16UC1", Storage.MCAP, BagLayout(colour="jpeg"))):
            started = time.perf_counter()
            bag = write_bag(folder, camera, work / label.replace(" ", "_"), storage, layout)
            size = sum(p.stat().st_size for p in bag.iterdir()) / 1e6
            print(f"wrote {label} in {time.perf_counter() - started:.1f} s ({size:.0f} MB)")
            recordings[label] = (bag, ())
        print(f"\n| recording | frames | kgoal observe s (median of {args.repeats}) | frames/s | "
              "vs folder | recognised |")
        print("|---|---:|---:|---:|---:|---|")
        baseline = None
        for label, (recording, extra) in recordings.items():
            runs = [observe(recording, work, *extra) for _ in range(args.repeats)]
            seconds = statistics.median(r[0] for r in runs)
            found = runs[0][1]
            rate = found["frames"] / seconds
            baseline = baseline or rate
            skills = "; ".join(f"{s['skill'].split('#')[-1]}({', '.join(f'{k}={str(v).split(chr(35))[-1]}' for k, v in s['parameters'].items())})"
                               for s in found["skills"])
            print(f"| {label} | {found['frames']} | {seconds:.2f} | {rate:.1f} | {rate / baseline:.2f} | {skills} |")


if __name__ == "__main__":
    main()
