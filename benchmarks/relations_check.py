"""What relations cost `check`, and that goals without them cost what they did.

Run by hand (not a test; these machines are shared and noisy):

    .venv/bin/python benchmarks/relations_check.py --baseline /path/to/a/checkout/of/main [--size 1000]

On check_scaling.py's generated kitchen (default 1 000 entities) it times, in fresh processes
that alternate between the two trees so that the machine's load falls on both alike:

* 5 parts     - check_scaling's 5-variation goal, no relations: this tree against `--baseline`
                (the named baseline), in-process `check` (engine, matching, reasons) and the
                whole `kgoal check --json` process
* + on table  - the same goal plus a cup whose reference is the entity matched to a table part
                (form 6), this tree only
* + next to   - the same goal plus a cup within 0.2 m of the entity matched to Bowlish (form 7),
                this tree only

Prints one markdown table of medians and the ratio this tree / baseline.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "benchmarks"))

from check_scaling import GOAL, kitchen_turtle  # noqa: E402

ON_TABLE = """
ex:Goal sh:property [ sh:path kg:hasEntity ; sh:qualifiedValueShape ex:TheTable ; sh:qualifiedMinCount 1 ] ,
    [ sh:path kg:hasEntity ; sh:qualifiedValueShape ex:CupOnTheTable ; sh:qualifiedMinCount 1 ] .
ex:TheTable a sh:NodeShape, kg:InstanceVariation ; sh:class kg:Table ; sh:hasValue env:Table3 .
ex:CupOnTheTable a sh:NodeShape, kg:InstanceVariation ; sh:class kg:Cup ;
  sh:property [ sh:path ( kg:location kg:reference ) ; sh:minCount 1 ; sh:node ex:TheTable ] ;
  sh:property [ sh:path kg:contentLevel ; sh:minCount 1 ; sh:minInclusive 0.1 ] .
"""

WORKER = """import json, statistics, sys, time
from kgoal.check.verdict import check
from kgoal.rdf.environment_file import read_environment
from kgoal.rdf.goals import read_goal
from kgoal.rdf.ontology import load_knowledge
knowledge = load_knowledge()
env = read_environment(sys.argv[1], knowledge)
doc = read_goal(sys.argv[2], knowledge)
times = []
for _ in range(int(sys.argv[3])):
    start = time.perf_counter()
    result = check(env, doc, knowledge)
    result.to_json()
    times.append(time.perf_counter() - start)
print(json.dumps({"median": statistics.median(times), "satisfied": result.satisfied}))
"""


def in_process(tree: Path, env: Path, goal: Path, repeat: int) -> tuple[float, bool]:
    out = subprocess.run([sys.executable, "-c", WORKER, str(env), str(goal), str(repeat)],
                         capture_output=True, text=True, check=True, cwd=tree,
                         env={**os.environ, "PYTHONPATH": str(tree)})
    answer = json.loads(out.stdout)
    return answer["median"], answer["satisfied"]


def whole(tree: Path, env: Path, goal: Path) -> float:
    import time

    start = time.perf_counter()
    subprocess.run([sys.executable, "-m", "kgoal.cli", "check", "--json", str(env), str(goal)],
                   capture_output=True, cwd=tree, env={**os.environ, "PYTHONPATH": str(tree)})
    return time.perf_counter() - start


def next_to_goal(tmp: Path, env: Path) -> Path:
    """The 5-part goal plus a cup next to Bowlish, written by kgoal (it generates the query)."""
    sys.path.insert(0, str(ROOT))
    from decimal import Decimal

    from rdflib import URIRef

    from kgoal.model.terms import KG
    from kgoal.rdf.goals import read_goal, write_goal_file
    from kgoal.rdf.ontology import load_knowledge
    from kgoal.variations.algebra import (
        CollectionTypeA,
        ConceptVariation,
        EnvironmentVariation,
        InstanceVariation,
        NextTo,
    )

    base = tmp / "five.ttl"
    doc = read_goal(base, load_knowledge())
    bowlish = URIRef("https://w3id.org/kgoal/bench/goal#Bowlish")
    near = InstanceVariation(iri=URIRef("https://w3id.org/kgoal/bench/goal#CupNear"),
                             concept=ConceptVariation(KG.Cup),
                             relations=(NextTo(bowlish, Decimal("0.2"), KG.LiquidContainer),))
    goal = EnvironmentVariation(doc.goal.iri, CollectionTypeA([*doc.goal.instance_variations, near]))
    path = tmp / "near.ttl"
    write_goal_file(goal, path)
    return path


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--baseline", type=Path, required=True, help="a checkout of the tree to compare with")
    parser.add_argument("--size", type=int, default=1000)
    parser.add_argument("--rounds", type=int, default=7, help="processes per tree, alternating")
    parser.add_argument("--repeat", type=int, default=20, help="checks per process")
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as tmp_name:
        tmp = Path(tmp_name)
        env = tmp / "kitchen.ttl"
        env.write_text(kitchen_turtle(args.size))
        five = tmp / "five.ttl"
        five.write_text(GOAL)
        on_table = tmp / "on_table.ttl"
        on_table.write_text(GOAL + ON_TABLE)
        near = next_to_goal(tmp, env)
        ours, theirs, ours_cli, theirs_cli, table, close = [], [], [], [], [], []
        for _ in range(args.rounds):
            theirs.append(in_process(args.baseline, env, five, args.repeat)[0])
            ours.append(in_process(ROOT, env, five, args.repeat)[0])
            theirs_cli.append(whole(args.baseline, env, five))
            ours_cli.append(whole(ROOT, env, five))
            table.append(in_process(ROOT, env, on_table, args.repeat))
            close.append(in_process(ROOT, env, near, args.repeat))
    med = statistics.median
    print(f"relations and check, {args.size} entities, median of {args.rounds} processes "
          f"(in-process: median of {args.repeat} checks each; seconds)\n")
    print("| goal | baseline | this tree | this / baseline |")
    print("|---|---:|---:|---:|")
    print(f"| 5 parts, check() | {med(theirs):.4f} | {med(ours):.4f} | {med(ours) / med(theirs):.2f} |")
    print(f"| 5 parts, kgoal check process | {med(theirs_cli):.3f} | {med(ours_cli):.3f} | "
          f"{med(ours_cli) / med(theirs_cli):.2f} |")
    for name, runs in (("+ cup on the table part (form 6)", table), ("+ cup next to Bowlish (form 7)", close)):
        times = [t for t, _ in runs]
        print(f"| {name}, check() | — | {med(times):.4f} (satisfied: {runs[-1][1]}) | "
              f"{med(times) / med(ours):.2f} of 5 parts |")


if __name__ == "__main__":
    main()
