"""Start-up cost of `kgoal check` and `kgoal plan` on the kitchen, as whole processes.

Run by hand (not a test; these machines are shared and noisy):

    .venv/bin/python benchmarks/startup.py [--runs 15] [--baseline main]

Prints one markdown table: for each command, the median CPU seconds (user + sys, from
`resource.getrusage(RUSAGE_CHILDREN)` around each child) of `--runs` fresh processes of this
checkout and of the baseline, a git revision unpacked (`git archive`) into a temporary folder.
The two are run alternately, so both see the same load; each is run once first so that both
have their bytecode cached (as an installed package has). CPU time, not wall time: on a shared
machine the wall clock mostly measures the other users.
"""

from __future__ import annotations

import argparse
import os
import resource
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
KITCHEN = "examples/kitchen/kitchen.ttl"
GOAL = "examples/kitchen/goals/interval.ttl"
COMMANDS = {
    "check": (["check", KITCHEN, GOAL], 0.15),
    "plan": (["plan", KITCHEN, GOAL], 0.25),
}
"""The commands timed, with the CPU seconds issue 17 asks of each."""


def cpu_seconds(root: Path, argv: list[str]) -> float:
    """User + sys CPU seconds of one `python -m kgoal.cli ARGV` process run from `root`."""
    env = {k: v for k, v in os.environ.items() if k != "PYTHONDONTWRITEBYTECODE"}
    env["PYTHONPATH"] = str(root)
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    subprocess.run([sys.executable, "-m", "kgoal.cli", *argv], cwd=root, env=env,
                   stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, check=False)
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    return (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=15)
    parser.add_argument("--baseline", default="main", help="git revision to compare with")
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        baseline = Path(tmp) / "baseline"
        baseline.mkdir()
        archive = subprocess.run(["git", "-C", str(ROOT), "archive", args.baseline], check=True,
                                 capture_output=True).stdout
        subprocess.run(["tar", "-x", "-C", str(baseline)], input=archive, check=True)
        trees = {args.baseline: baseline, "this": ROOT}
        rows = []
        for name, (argv, target) in COMMANDS.items():
            times: dict[str, list[float]] = {t: [] for t in trees}
            for root in trees.values():
                cpu_seconds(root, argv)  # bytecode written, files in the page cache
            for _ in range(args.runs):
                for tree, root in trees.items():
                    times[tree].append(cpu_seconds(root, argv))
            base, this = (statistics.median(times[t]) for t in trees)
            rows.append((name, base, this, target))
            print(f"measured {name}", file=sys.stderr, flush=True)
    print(f"start-up CPU seconds (user + sys), median of {args.runs} processes each, kitchen, "
          f"goal {Path(GOAL).name}\n")
    print(f"| command | {args.baseline} (baseline) | this checkout | this / baseline | target |")
    print("|---|---:|---:|---:|---:|")
    for name, base, this, target in rows:
        print(f"| kgoal {name} | {base:.3f} | {this:.3f} | {this / base:.2f} | ≤ {target:.2f} |")


if __name__ == "__main__":
    main()
