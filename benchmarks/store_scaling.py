"""Writes and reads of big environments in the embedded store and a remote store, against bulk loads.

Run by hand (not a test; these machines are shared and noisy):

    .venv/bin/python benchmarks/store_scaling.py [--sizes 1000 10000 100000] [--repeat 3]

Generates the kitchens of `check_scaling.py` (one table per 50 entities, containers and spoons)
and measures, each in a fresh process so that its peak memory is its own (max resident set
size), the median of `--repeat` runs of:

* bulk      - the baseline: the store's own bulk load of the file into a fresh named graph
              (embedded: `pyoxigraph.Store.bulk_load`; remote: Oxigraph server's Graph Store PUT
              with `no_transaction`), not atomic for a reader of that graph
* replace   - `kgoal store put` of the same file over a graph that already holds it: atomic
              (a fresh version bulk-loaded, the pointer switched, the old version collected)
* get+check - read the graph back from the store and check the 5-variation goal
* file      - read the Turtle file and check the goal (no store at all)

embedded = a store folder on disk; remote = `oxigraph serve` on loopback.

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
import json, resource, sys, time, uuid
sys.path.insert(0, sys.argv[1])
mode, env_file, goal_file, location, graph = sys.argv[2:7]
data = open(env_file, "rb").read()
started = time.perf_counter()
if mode == "bulk-embedded":
    import pyoxigraph as ox
    ox.Store(location).bulk_load(data, format=ox.RdfFormat.TURTLE, to_graph=ox.NamedNode(f"{graph}/bulk/{uuid.uuid4()}"))
    outcome = "loaded"
elif mode == "bulk-remote":
    from kgoal.rdf.http_exchange import exchange
    answer = exchange(f"{location}/store?graph={graph}/bulk/{uuid.uuid4()}&no_transaction", "PUT", data,
                      {"Content-Type": "text/turtle"}, seconds=1800)
    outcome = f"HTTP {answer.status}"
elif mode in ("replace-embedded", "replace-remote"):
    from kgoal.rdf.store import open_store
    store = open_store(location, timeout=1800)
    store.put(graph, data)  # the graph now holds the data; what is timed is replacing it
    started = time.perf_counter()
    store.put(graph, data)
    outcome = "replaced"
else:
    from kgoal.check.verdict import check
    from kgoal.rdf.environment_file import read_environment
    from kgoal.rdf.goals import read_goal
    from kgoal.rdf.ontology import load_knowledge
    from kgoal.rdf.store import open_store
    knowledge = load_knowledge()
    goal = read_goal(goal_file, knowledge)
    started = time.perf_counter()
    if mode == "file":
        env = read_environment(env_file, knowledge)
    else:
        env = read_environment(graph, knowledge, data=open_store(location, timeout=1800).get(graph))
    outcome = check(env, goal, knowledge).satisfied
seconds = time.perf_counter() - started
print(json.dumps({"seconds": seconds, "outcome": str(outcome),
                  "peak_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024}))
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
    parser.add_argument("--sizes", type=int, nargs="+", default=[1000, 10000, 100000])
    parser.add_argument("--repeat", type=int, default=3)
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as work:
        work = Path(work)
        goal = work / "goal.ttl"
        goal.write_text(GOAL)
        server, url = start_server(work / "oxigraph")
        try:
            print("| entities | triples | where | bulk s (baseline) | MB | replace s | MB | replace / bulk "
                  "| get+check s | MB | file+check s |")
            print("|---:|---:|---|---:|---:|---:|---:|---:|---:|---:|---:|")
            for n in args.sizes:
                env = work / f"kitchen{n}.ttl"
                env.write_text(kitchen_turtle(n))
                triples = sum(line.count(" ; ") + 1 for line in env.read_text().splitlines()[2:])
                file = measure("file", env, goal, "", args.repeat)
                for where, location in (("embedded", str(work / f"embedded{n}")), ("remote", url)):
                    bulk = measure(f"bulk-{where}", env, goal, location, args.repeat)
                    replace = measure(f"replace-{where}", env, goal, location, args.repeat)
                    read = measure("get", env, goal, location, args.repeat)
                    print(f"| {n} | ~{triples} | {where} | {bulk['seconds']:.2f} | {bulk['peak_mb']:.0f} | "
                          f"{replace['seconds']:.2f} | {replace['peak_mb']:.0f} | "
                          f"{replace['seconds'] / bulk['seconds']:.2f} | {read['seconds']:.2f} | "
                          f"{read['peak_mb']:.0f} | {file['seconds']:.2f} |", flush=True)
        finally:
            server.terminate()
            server.wait(timeout=10)


if __name__ == "__main__":
    main()
