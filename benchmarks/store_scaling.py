"""Check and plan on big environments kept in a file, the embedded store or a remote store.

Run by hand (not a test; these machines are shared and noisy):

    .venv/bin/python benchmarks/store_scaling.py [--sizes 10000 100000] [--repeat 3]

Generates the kitchens of `check_scaling.py` (one table per 50 entities, containers and spoons)
and the same 5-variation goal, then for each size measures, each in a fresh process so that its
peak memory is its own (max resident set size), the median of `--repeat` runs of:

* file      - read the Turtle file, check the goal (the baseline: no store at all)
* memory    - put the environment into an in-memory embedded store as a named graph, read it
              back, check
* embedded  - the same with the embedded store on disk (a folder)
* remote    - the same against `oxigraph serve` on loopback (Graph Store Protocol PUT/GET)
* plan      - plan into a goal no container meets yet ("some liquid container holds exactly
              0.333 L": the kitchens' levels have two decimals) on the environment read from
              the file

An atomic replace of a named graph costs the store a transactional copy of every quad: on disk
that, not parsing, dominates the store columns at 100 000 entities.

Prints one markdown table.
"""

from __future__ import annotations

import argparse
import json
import shutil
import socket
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "benchmarks"))

from check_scaling import GOAL, kitchen_turtle  # noqa: E402

GRAPH = "https://example.org/homes/bench/kitchen"

WORKER = r"""
import json, resource, sys, time
sys.path.insert(0, sys.argv[1])
from kgoal.knowledge import load_knowledge
from kgoal.environment import read_environment
from kgoal.goal import read_goal
from kgoal.check import check
from kgoal.planning.planner import plan
from kgoal.store import EmbeddedStore, open_store
mode, env_file, goal_file, location, graph = sys.argv[2:7]
knowledge = load_knowledge()
goal = read_goal(goal_file, knowledge)
started = time.perf_counter()
if mode == "file":
    env = read_environment(env_file, knowledge)
    outcome = check(env, goal, knowledge).satisfied
elif mode == "plan":
    env = read_environment(env_file, knowledge)
    started = time.perf_counter()
    outcome = plan(env, goal, knowledge).status.value
else:
    store = EmbeddedStore() if mode == "memory" else open_store(location, timeout=900)
    store.put(graph, open(env_file, "rb").read())
    env = read_environment(graph, knowledge, data=store.get(graph))
    outcome = check(env, goal, knowledge).satisfied
seconds = time.perf_counter() - started
print(json.dumps({"seconds": seconds, "outcome": str(outcome),
                  "peak_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024}))
"""

INTERVAL = """@prefix sh: <http://www.w3.org/ns/shacl#> . @prefix kg: <https://w3id.org/kgoal#> .
@prefix ex: <https://w3id.org/kgoal/bench/goal#> .
ex:Goal a sh:NodeShape, kg:Goal ; sh:targetClass kg:Environment ;
  sh:property [ sh:path kg:hasEntity ; sh:qualifiedValueShape ex:Bowlish ; sh:qualifiedMinCount 1 ] .
ex:Bowlish a sh:NodeShape, kg:InstanceVariation ; sh:class kg:LiquidContainer ;
  sh:property [ sh:path kg:contentLevel ; sh:minCount 1 ; sh:minInclusive 0.333 ; sh:maxInclusive 0.333 ] .
"""


def measure(mode: str, env: Path, goal: Path, location: str, repeat: int,
            timeout: float = 1800) -> dict:
    runs = []
    for _ in range(repeat):
        try:
            out = subprocess.run([sys.executable, "-c", WORKER, str(ROOT), mode, str(env), str(goal), location,
                                  GRAPH], check=True, capture_output=True, text=True, timeout=timeout).stdout
        except subprocess.TimeoutExpired:
            return {"seconds": float("inf"), "peak_mb": float("nan"), "outcome": f"over {timeout:g} s"}
        runs.append(json.loads(out.strip().splitlines()[-1]))
    return {"seconds": statistics.median(r["seconds"] for r in runs),
            "peak_mb": max(r["peak_mb"] for r in runs), "outcome": runs[0]["outcome"]}


def start_server(folder: Path) -> tuple[subprocess.Popen, str]:
    binary = shutil.which("oxigraph") or str(Path(sys.executable).parent / "oxigraph")
    with socket.socket() as probe:
        probe.bind(("127.0.0.1", 0))
        port = probe.getsockname()[1]
    process = subprocess.Popen([binary, "serve", "--location", str(folder), "--bind", f"127.0.0.1:{port}"],
                               stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    time.sleep(1.5)
    return process, f"http://127.0.0.1:{port}"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sizes", type=int, nargs="+", default=[10000, 100000])
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--plan-timeout", type=float, default=120, help="seconds before a plan is given up")
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as work:
        work = Path(work)
        goal, interval = work / "goal.ttl", work / "interval.ttl"
        goal.write_text(GOAL)
        interval.write_text(INTERVAL)
        server, url = start_server(work / "oxigraph")
        try:
            print("| entities | triples | file s (baseline) | MB | memory s | MB | embedded s | MB | "
                  "remote s | MB | plan s | MB | plan |")
            print("|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---|")
            for n in args.sizes:
                env = work / f"kitchen{n}.ttl"
                env.write_text(kitchen_turtle(n))
                triples = sum(line.count(" ; ") + 1 for line in env.read_text().splitlines()[2:])
                file = measure("file", env, goal, "", args.repeat)
                memory = measure("memory", env, goal, "", args.repeat)
                embedded = measure("store", env, goal, str(work / f"embedded{n}"), args.repeat)
                remote = measure("store", env, goal, url, args.repeat)
                planned = measure("plan", env, interval, "", args.repeat, timeout=args.plan_timeout)
                print(f"| {n} | ~{triples} | {file['seconds']:.2f} | {file['peak_mb']:.0f} | "
                      f"{memory['seconds']:.2f} | {memory['peak_mb']:.0f} | {embedded['seconds']:.2f} | {embedded['peak_mb']:.0f} | {remote['seconds']:.2f} | "
                      f"{remote['peak_mb']:.0f} | {planned['seconds']:.2f} | {planned['peak_mb']:.0f} | "
                      f"{planned['outcome']} |", flush=True)
        finally:
            server.terminate()
            server.wait(timeout=10)


if __name__ == "__main__":
    main()
