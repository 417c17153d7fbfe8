"""The paper's planning experiment (III-D, result table) for both strategies, side by side.

    .venv/bin/python examples/paper_experiment.py [--repeat 5]

Prints a markdown table: each cell's environment, the joint planner's and the paper
procedure's status, plan length, whether the plan was verified (its effects applied and the
result checked against the goal), and the median planning time of `--repeat` runs.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from kgoal.planning.experiment import kitchen, lower_table, upper_table  # noqa: E402
from kgoal.planning.planner import PlanStatus, plan  # noqa: E402
from kgoal.rdf.ontology import load_knowledge  # noqa: E402


def timed(repeat: int, fn):
    times, result = [], None
    for _ in range(repeat):
        start = time.perf_counter()
        result = fn()
        times.append(time.perf_counter() - start)
    return result, statistics.median(times)


def show(result, seconds: float) -> str:
    if result.status is PlanStatus.UNREACHABLE:
        said = "unreachable" if result.proven else "no plan found"
        return f"{said} | – | {seconds * 1000:.1f} ms"
    verified = "yes" if result.verified else "**no**"
    count = len(result.steps)
    return f"{count} step{'' if count == 1 else 's'} | {verified} | {seconds * 1000:.1f} ms"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=5)
    args = parser.parse_args()
    knowledge = load_knowledge()
    warm = upper_table()[0]  # the first plan pays for lazy imports; keep that out of the table
    plan(kitchen(warm.environment, knowledge), warm.goal(knowledge), knowledge, strategy="paper")
    print("| cell | environment | joint | verified | time | paper | verified | time | joint plan |")
    print("|---|---|---|---|---:|---|---|---:|---|")
    for cell in upper_table() + lower_table():
        env, doc = kitchen(cell.environment, knowledge), cell.goal(knowledge)
        joint, t_joint = timed(args.repeat, lambda env=env, doc=doc: plan(env, doc, knowledge))
        paper, t_paper = timed(args.repeat,
                               lambda env=env, doc=doc: plan(env, doc, knowledge, strategy="paper"))
        steps = "; ".join(s.describe() for s in joint.steps) or (joint.explanation or "")
        print(f"| {cell.name} | {cell.environment} | {show(joint, t_joint)} | {show(paper, t_paper)} "
              f"| {steps} |")


if __name__ == "__main__":
    main()
