"""How `kgoal sweep` scales: serial against a local Dask cluster, and the kitchen's success rate.

Run by hand (not a test; these machines are shared and noisy):

    .venv/bin/python benchmarks/sweep_scaling.py [--run-variants 40] [--checks 10000] [--rate-variants 200]

Prints three markdown tables. Baseline, in the same run: the same sweep in this process
(`--workers 0`), against which the 2-worker local cluster is a ratio.

1. `--mode run` episodes per second on `--run-variants` variants of the example kitchen.
2. `--mode check` episodes per second on `--checks` variants (each drawn, validated and
   checked), with the default batching and, on a tenth of them, with one variant per task (what
   batching saves).
3. The success rate of `kgoal run` over `--rate-variants` variants for each goal, with its 95 %
   Wilson interval, and the failures grouped by cause.
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from kgoal.sweep.episode import Mode  # noqa: E402
from kgoal.sweep.fanout import Workers  # noqa: E402
from kgoal.sweep.job import variant_job  # noqa: E402

KITCHEN = ROOT / "examples" / "kitchen"
GOALS = ("interval", "bowl_from_cup", "cup_in_small_zone", "carton_open_cup_filled")  # issue 13's four


def timed_sweep(goal: str, mode: Mode, variants: int, workers: int, batch: int | None = None, seed: int = 0):
    with tempfile.TemporaryDirectory() as folder:
        job = variant_job(str(KITCHEN / "kitchen.ttl"), str(KITCHEN / "goals" / f"{goal}.ttl"), folder,
                          variants=variants, seed=seed, mode=mode, workers=Workers(workers), batch=batch)
        started = time.perf_counter()
        results, summary, _ = job.run()
        return time.perf_counter() - started, results, summary


def throughput_table(title: str, mode: Mode, variants: int, rows) -> None:
    print(f"\n### {title}\n")
    print("| where | episodes | batch | wall s | episodes/s | vs serial |")
    print("| --- | ---: | ---: | ---: | ---: | ---: |")
    baseline = None
    for label, workers, batch, count in rows:
        wall, _, _ = timed_sweep("interval", mode, count, workers, batch)
        rate = count / wall
        baseline = baseline or rate
        print(f"| {label} | {count} | {batch or 'auto'} | {wall:.1f} | {rate:.1f} | {rate / baseline:.2f}x |",
              flush=True)


def rate_table(variants: int) -> None:
    print(f"\n### `kgoal run` over {variants} variants of the example kitchen (seed 0, default spec)\n")
    print("| goal | reached | rate | 95 % interval | litres lost (episodes) | wall s |")
    print("| --- | ---: | ---: | --- | --- | ---: |")
    causes = {}
    for goal in GOALS:
        wall, _, summary = timed_sweep(goal, Mode.RUN, variants, 2)
        low, high = summary.interval
        print(f"| {goal} | {summary.successes}/{summary.total} | {summary.rate:.1%} | {low:.1%}–{high:.1%} | "
              f"{summary.litres_lost} ({summary.episodes_losing_liquid}) | {wall:.0f} |", flush=True)
        causes[goal] = summary.causes
    print("\n| goal | episodes | first failure (numbers as #) |")
    print("| --- | ---: | --- |")
    for goal, rows in causes.items():
        for cause, count, _ in rows[:6]:
            print(f"| {goal} | {count} | {cause.replace('|', '/')} |")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--run-variants", type=int, default=40)
    parser.add_argument("--checks", type=int, default=10000)
    parser.add_argument("--rate-variants", type=int, default=200)
    parser.add_argument("--skip", nargs="*", default=[], choices=("run", "check", "rate"))
    args = parser.parse_args()
    if "run" not in args.skip:
        throughput_table("run episodes", Mode.RUN, args.run_variants,
                         [("serial (baseline)", 0, None, args.run_variants),
                          ("local cluster, 2 workers", 2, 1, args.run_variants)])
    if "check" not in args.skip:
        tenth = max(1, args.checks // 10)
        throughput_table("checks", Mode.CHECK, args.checks,
                         [("serial (baseline)", 0, None, args.checks),
                          ("local cluster, 2 workers", 2, None, args.checks),
                          ("local cluster, 2 workers, unbatched", 2, 1, tenth)])
    if "rate" not in args.skip:
        rate_table(args.rate_variants)


if __name__ == "__main__":
    main()
