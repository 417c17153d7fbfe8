"""How many of the hostile inputs of tests/test_hostile.py break the CLI's contract, per command.

Run by hand:

    .venv/bin/python benchmarks/hostile_contract.py [--baseline DIR]

The contract: exit 2, one line on stderr starting "kgoal: ", no exception name or traceback,
nothing written. Each case runs as a subprocess against the kgoal of this checkout and (with
`--baseline`, e.g. a checkout of main) against the kgoal of that tree, on the same inputs in
the same run. Prints one markdown table: cases tried per command, and how many
break the contract in each tree.
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


def breaking(trees: dict[str, Path]) -> dict[str, dict]:
    """{tree: {command: [tried, breaking, names of the breaking cases]}}: each case run as
    `python -m kgoal.cli ARGV` with each tree's kgoal (a subprocess, since a baseline may crash
    the interpreter), on the same input files."""
    sys.path.insert(0, str(ROOT / "tests"))
    from test_hostile import CASES, contract_breaches

    out: dict[str, dict] = {name: {} for name in trees}
    for case in CASES:
        with tempfile.TemporaryDirectory() as folder:
            argv = [str(a) for a in case.argv(Path(folder))]
            for name, tree in trees.items():
                run = subprocess.run([sys.executable, "-m", "kgoal.cli", *argv], capture_output=True, text=True,
                                     env={**os.environ, "PYTHONPATH": str(tree)}, stdin=subprocess.DEVNULL,
                                     cwd=folder)
                row = out[name].setdefault(argv[0], [0, 0, []])
                row[0] += 1
                if contract_breaches(run.returncode, run.stderr):
                    row[1] += 1
                    row[2].append(case.name)
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--baseline", metavar="DIR", help="another checkout whose kgoal to measure too")
    args = parser.parse_args()
    trees = {"this tree": ROOT, **({"baseline": Path(args.baseline)} if args.baseline else {})}
    results = breaking(trees)
    commands = sorted(results["this tree"])
    print("| command | hostile inputs | " + " | ".join(f"breaking ({n})" for n in trees) + " |")
    print("| --- | ---: | " + " | ".join("---:" for _ in trees) + " |")
    for command in commands:
        row = [str(results[n].get(command, [0, 0])[1]) for n in trees]
        print(f"| {command} | {results['this tree'][command][0]} | " + " | ".join(row) + " |")
    totals = [str(sum(v[1] for v in results[n].values())) for n in trees]
    print(f"| all | {sum(v[0] for v in results['this tree'].values())} | " + " | ".join(totals) + " |")
    for name in trees:
        still = [case for v in results[name].values() for case in v[2]]
        if still and name == "this tree":
            print(f"\nstill breaking in {name}: " + "; ".join(still))


if __name__ == "__main__":
    main()
