"""How fast `kgoal run` executes plans in PyBullet, headless.

Run by hand (not a test; these machines are shared and noisy):

    .venv/bin/python benchmarks/run_speed.py [--repeat 3]

Prints one markdown table, one row per kitchen scenario. Baseline, in the same run: the same
scene stepped for the same simulated time with no robot control at all ("physics only"): the
speed PyBullet itself allows on this machine, so the ratio shows what inverse kinematics,
control and the per-step checks cost. Columns, each the median of `--repeat` runs:

* sim s     - simulated seconds the run took (skills, settling, holding the pour)
* wall s    - wall seconds of the execution (scene built, plan executed, states read back)
* RTF       - simulated seconds per wall second (the target is at least 20x)
* physics   - real-time factor of the physics-only baseline
* process s - `kgoal run` as a whole process, imports and file writing included
* check s   - the feasibility check of the first plan in a private scene (`check_plan`)
"""

from __future__ import annotations

import argparse
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from kgoal.rdf.environment_file import read_environment  # noqa: E402
from kgoal.rdf.goals import read_goal  # noqa: E402
from kgoal.rdf.ontology import load_knowledge  # noqa: E402
from kgoal.simulation.feasibility import check_plan  # noqa: E402
from kgoal.simulation.run import run  # noqa: E402
from kgoal.simulation.scene import build_scene  # noqa: E402

KITCHEN = ROOT / "examples" / "kitchen"
SCENARIOS = ("interval", "bowl_from_cup", "cup_by_the_bowl", "open_carton")


def physics_only(env, knowledge, seconds: float) -> float:
    with build_scene(env, knowledge) as scene:
        started = time.perf_counter()
        scene.settle(seconds)
        return seconds / (time.perf_counter() - started)


def process_seconds(goal: Path) -> float:
    with tempfile.TemporaryDirectory() as folder:
        started = time.perf_counter()
        subprocess.run([sys.executable, "-m", "kgoal.cli", "run", str(KITCHEN / "kitchen.ttl"), str(goal),
                        "-o", folder], check=True, capture_output=True)
        return time.perf_counter() - started


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=3)
    args = parser.parse_args()
    knowledge = load_knowledge(())
    env = read_environment(KITCHEN / "kitchen.ttl", knowledge)
    print("| scenario | steps | sim s | wall s | RTF | physics-only RTF (baseline) | ours / baseline | process s "
          "| check s |")
    print("|---|---:|---:|---:|---:|---:|---:|---:|---:|")
    for name in SCENARIOS:
        goal = KITCHEN / "goals" / f"{name}.ttl"
        doc = read_goal(goal, knowledge)
        results = [run(env, doc, knowledge) for _ in range(args.repeat)]
        assert all(r.satisfied for r in results), name
        sim = statistics.median(r.simulated for r in results)
        wall = statistics.median(r.wall for r in results)
        rtf = statistics.median(r.real_time_factor for r in results)
        physics = statistics.median(physics_only(env, knowledge, sim) for _ in range(args.repeat))
        process = statistics.median(process_seconds(goal) for _ in range(args.repeat))
        steps = len(results[0].entries) - 1
        planned = results[0].plans[0].steps
        checked = statistics.median(check_plan(env, knowledge, planned).seconds for _ in range(args.repeat))
        print(f"| {name} | {steps} | {sim:.1f} | {wall:.2f} | {rtf:.0f}x | {physics:.0f}x | "
              f"{rtf / physics:.2f} | {process:.2f} | {checked:.2f} |")


if __name__ == "__main__":
    main()
