"""How fast `kgoal observe` runs with the person extra: tags alone (the baseline), with the
skeleton, and with the skeleton and both hands.

Run by hand in the person environment (README: "The person's hands and skeleton"):

    /path/to/person-venv/bin/python benchmarks/person_speed.py [--repeats 3]

Renders the bundled pour demonstration in PyBullet (0.20 L from the carton into the bowl, the
640 x 480 RGB-D camera of examples/demonstrations/camera, 10 frames a second; no person is drawn,
so the trackers search every frame and find no one: the cost a frame without a hit), then runs
`kgoal.perception.observe.observe` in-process on the frame folder three ways and prints frames
per second (median of the repeats, the three ways interleaved), the ratio to the baseline and what was recognised.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))


from kgoal.perception.observe import observe  # noqa: E402
from kgoal.rdf.ontology import load_knowledge  # noqa: E402
from kgoal.simulation.render import render_pour_demonstration  # noqa: E402

DEMO = ROOT / "examples" / "demonstrations" / "camera"
WAYS = {"tags alone (baseline)": {"person": False}, "tags + skeleton": {"hands": False},
        "tags + skeleton + hands": {}}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=3)
    args = parser.parse_args()
    knowledge = load_knowledge()
    with tempfile.TemporaryDirectory() as work:
        shown = render_pour_demonstration(knowledge, Path(work) / "frames")
        kitchen, camera, folder = shown.kitchen, shown.camera, shown.recording
        print(f"\n| observe | frames | s (median of {args.repeats}) | frames/s | vs baseline | person | skills |")
        print("|---|---:|---:|---:|---:|---|---|")
        seconds = {label: [] for label in WAYS}
        results = {}
        for _ in range(args.repeats):  # interleaved, so that a busy spell on the machine hits all three
            for label, options in WAYS.items():
                started = time.perf_counter()
                results[label] = observe(folder, camera, kitchen, knowledge, DEMO / "markers.ttl", **options)
                seconds[label].append(time.perf_counter() - started)
        baseline = None
        for label, result in results.items():
            median = statistics.median(seconds[label])
            rate = result.frames / median
            baseline = baseline or rate
            skills = "; ".join(s.call() for s in result.skills)
            print(f"| {label} | {result.frames} | {median:.2f} | {rate:.1f} | {rate / baseline:.2f} | "
                  f"{result.person.status.value} | {skills} |")
        _tracker_alone(folder, camera)


def _tracker_alone(folder: Path, camera) -> None:
    """Milliseconds a frame of the person tracker by itself (median over the frames), skeleton
    alone and with the hands: the part of observe's time the extra adds, without the noise of
    the rest of observe on a shared machine."""
    from kgoal.perception.demonstrator import person_tracker
    from kgoal.perception.recording import frames

    print("\n| person tracker alone | ms a frame (median) | p90 |")
    print("|---|---:|---:|")
    for label, hands in (("skeleton", False), ("skeleton + hands", True)):
        tracker = person_tracker(camera, hands)
        spent = []
        for frame in frames(folder):
            started = time.perf_counter()
            tracker.track(frame.image, frame.depth, frame.time)
            spent.append((time.perf_counter() - started) * 1000)
        tracker.close()
        spent.sort()
        print(f"| {label} | {statistics.median(spent):.1f} | {spent[int(0.9 * len(spent))]:.1f} |")

if __name__ == "__main__":
    main()
