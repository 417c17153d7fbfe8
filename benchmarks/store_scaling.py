"""Writes and reads of big environments in the embedded store and a remote store, against bulk loads.

Run by hand (not a test; these machines are shared and noisy):

    .venv/bin/python benchmarks/store_scaling.py [--sizes 1000 10000 100000] [--repeat 3]
        [--virtuoso] [--only embedded oxigraph virtuoso] [--no-read] [--fleet GRAPHS PUTS]

Generates the kitchens of `check_scaling.py` (one table per 50 entities, containers and spoons)
and measures, each in a fresh process so that its peak memory is its own (max resident set
size), the median of `--repeat` runs of:

* bulk      - the baseline: the store's own bulk load of the file into a fresh named graph
              (embedded: `pyoxigraph.Store.bulk_load` of the file; Oxigraph server: its Graph
              Store PUT with `no_transaction`; Virtuoso: its Graph Store PUT), not atomic for a
              reader of that graph
* replace   - `GraphStore.put` of the same file over a graph that already holds it (written by
              an earlier process), returning once the old version is collected: atomic (a fresh
              version bulk-loaded, the pointer switched; embedded: the store's one graph, so the
              new version goes into a fresh segment and the old one is deleted as files; remote:
              the old version emptied in bounded updates, then dropped)
* later     - the same with `--collect-later`: the write ends once the switch is done; this is
              also what `kgoal store put` to a remote store waits for, before the detached
* collect   - `kgoal store collect` afterwards, in a process of its own, empties the old version
* get+check - read the graph back from the store and check the 5-variation goal
* file      - read the Turtle file and check the goal (no store at all)

embedded = a store folder on disk; oxigraph = `oxigraph serve` on loopback; virtuoso (with
`--virtuoso`) = Virtuoso Open Source on loopback, started as the store tests start it.
`--no-read` leaves out get+check and file+check (at 100 000 entities they take minutes).
`--fleet GRAPHS PUTS` adds a second table: an embedded store of GRAPHS graphs of each size, the
first one replaced PUTS times in one process, where old versions wait until copying the rest pays
for them: each put's time, and all of them against PUTS bulk loads (the amortized cost).

Prints markdown tables.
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
from pathlib import Path
sys.path.insert(0, sys.argv[1])
mode, env_file, goal_file, location, graph = sys.argv[2:7]
outcome = mode  # what is timed is the store's work, not imports or opening the store
if mode == "bulk-embedded":
    import pyoxigraph as ox
    embedded = ox.Store(location + "-bulk")  # a store of its own: kgoal's folder holds segments
    started = time.perf_counter()
    embedded.bulk_load(path=env_file, format=ox.RdfFormat.TURTLE,
                       to_graph=ox.NamedNode(f"{graph}/bulk/{uuid.uuid4()}"))
elif mode == "bulk-remote":
    from kgoal.rdf.http_exchange import exchange
    from kgoal.rdf.store import RemoteStore
    url = RemoteStore(location)._graph_url(f"{graph}/bulk/{uuid.uuid4()}", bulk=True)
    started = time.perf_counter()
    answer = exchange(url, "PUT", Path(env_file), {"Content-Type": "text/turtle"}, seconds=1800)
    outcome = f"HTTP {answer.status}"
elif mode.startswith("fleet"):  # fleet-K-M: K graphs, then the first one replaced M times
    from kgoal.rdf.store import open_store
    _, others, rounds = mode.split("-")
    store = open_store(location, timeout=1800)
    for home in range(int(others)):
        store.put(f"{graph}/home{home}", Path(env_file))
    puts = []
    for _ in range(int(rounds)):
        started = time.perf_counter()
        store.put(f"{graph}/home0", Path(env_file))
        puts.append(time.perf_counter() - started)
    garbage = store._garbage(None).graphs
    waiting, rest = store._weights(garbage, store._named() - garbage)
    outcome = json.dumps({"puts": puts, "waiting": waiting, "rest": rest})
    started = time.perf_counter() - sum(puts)
elif mode in ("setup", "replace", "later", "collect"):
    from kgoal.rdf.store import open_store
    store = open_store(location, timeout=1800)
    started = time.perf_counter()
    if mode == "collect":
        outcome = f"removed {store.collect(graph)}"
    else:
        store.put(graph, Path(env_file), collect=mode != "later")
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

def run_worker(mode: str, env: Path, goal: Path, location: str, timeout: float = 1800) -> dict:
    """One worker process: its time and its own peak memory (max resident set size)."""
    try:
        out = subprocess.run([sys.executable, "-c", WORKER, str(ROOT), mode, str(env), str(goal), location,
                              GRAPH], check=True, capture_output=True, text=True, timeout=timeout).stdout
    except subprocess.TimeoutExpired:
        return {"seconds": float("inf"), "peak_mb": float("nan"), "outcome": f"over {timeout:g} s"}
    return json.loads(out.strip().splitlines()[-1])


def measure(modes: list[str], env: Path, goal: Path, location: str, repeat: int) -> list[dict]:
    """`repeat` rounds of the modes in turn, each a process of its own: per mode the median time
    and the highest peak memory (a round's first modes prepare the store for its later ones)."""
    runs = [[run_worker(mode, env, goal, location) for mode in modes] for _ in range(repeat)]
    return [{"seconds": statistics.median(r[i]["seconds"] for r in runs),
             "peak_mb": max(r[i]["peak_mb"] for r in runs), "outcome": runs[0][i]["outcome"]}
            for i in range(len(modes))]


def start_server(folder: Path) -> tuple[subprocess.Popen, str]:
    binary = shutil.which("oxigraph") or str(Path(sys.executable).parent / "oxigraph")
    with socket.socket() as probe:
        probe.bind(("127.0.0.1", 0))
        port = probe.getsockname()[1]
    process = subprocess.Popen([binary, "serve", "--location", str(folder), "--bind", f"127.0.0.1:{port}"],
                               stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    time.sleep(1.5)
    return process, f"http://127.0.0.1:{port}"


def start_virtuoso(folder: Path) -> tuple[subprocess.Popen, str]:
    sys.path.insert(0, str(ROOT / "tests"))
    from store_servers import _virtuoso  # the store tests' own start (loopback, grants, row limit)

    folder.mkdir()
    return _virtuoso(folder)


def print_fleet(work: Path, goal: Path, sizes: list[int], graphs: int, puts: int) -> None:
    """The amortized cost of a replace in an embedded store of many graphs, where old versions
    wait until copying the rest pays for them: every put of a sequence against the bulk load."""
    print(f"\nEmbedded store of {graphs} graphs, the first replaced {puts} times (one process):\n")
    print("| entities per graph | bulk s (baseline) | put median s | put max s | all puts / (puts x bulk) "
          "| waiting at the end / rest of the store |")
    print("|---:|---:|---:|---:|---:|---:|")
    for n in sizes:
        env = work / f"kitchen{n}.ttl"
        env.write_text(kitchen_turtle(n))
        bulk = measure(["bulk-embedded"], env, goal, str(work / f"fleet-bulk{n}"), 3)[0]["seconds"]
        run = run_worker(f"fleet-{graphs}-{puts}", env, goal, str(work / f"fleet{n}"))
        result = json.loads(run["outcome"])
        times = result["puts"]
        print(f"| {n} | {bulk:.2f} | {statistics.median(times):.2f} | {max(times):.2f} | "
              f"{sum(times) / (len(times) * bulk):.2f} | {result['waiting'] / result['rest']:.2f} |",
              flush=True)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sizes", type=int, nargs="+", default=[1000, 10000, 100000])
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--virtuoso", action="store_true", help="measure Virtuoso Open Source too")
    parser.add_argument("--no-read", action="store_true", help="leave out get+check and file+check")
    parser.add_argument("--only", nargs="+", choices=["embedded", "oxigraph", "virtuoso"],
                        help="measure these stores only")
    parser.add_argument("--fleet", type=int, nargs=2, metavar=("GRAPHS", "PUTS"),
                        help="also: an embedded store of GRAPHS graphs of each size, the first one "
                             "replaced PUTS times in one process (amortized cost of collecting)")
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as work:
        work = Path(work)
        goal = work / "goal.ttl"
        goal.write_text(GOAL)
        servers = [start_server(work / "oxigraph")]
        if args.virtuoso or "virtuoso" in (args.only or []):
            servers.append(start_virtuoso(work / "virtuoso"))
        try:
            print("| entities | triples | where | bulk s (baseline) | MB | replace s | MB | replace / bulk "
                  "| later s | MB | later / bulk | collect s | MB | get+check s | MB | file+check s |")
            print("|---:|---:|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|")
            for n in args.sizes:
                env = work / f"kitchen{n}.ttl"
                env.write_text(kitchen_turtle(n))
                triples = sum(line.count(" ; ") + 1 for line in env.read_text().splitlines()[2:])
                stores = [("embedded", str(work / f"embedded{n}"), "bulk-embedded"),
                          ("oxigraph", servers[0][1], "bulk-remote")]
                stores += [("virtuoso", url, "bulk-remote") for _, url in servers[1:]]
                stores = [store for store in stores if not args.only or store[0] in args.only]
                file = None if args.no_read else measure(["file"], env, goal, "", args.repeat)[0]
                for where, location, bulk_mode in stores:
                    modes = [bulk_mode, "setup", "replace", "later", "collect"] + ([] if args.no_read else ["get"])
                    bulk, _, replace, later, collect, *read = measure(modes, env, goal, location, args.repeat)
                    reading = (f"{read[0]['seconds']:.2f} | {read[0]['peak_mb']:.0f} | {file['seconds']:.2f}"
                               if read else "- | - | -")
                    print(f"| {n} | ~{triples} | {where} | {bulk['seconds']:.2f} | {bulk['peak_mb']:.0f} | "
                          f"{replace['seconds']:.2f} | {replace['peak_mb']:.0f} | "
                          f"{replace['seconds'] / bulk['seconds']:.2f} | {later['seconds']:.2f} | "
                          f"{later['peak_mb']:.0f} | {later['seconds'] / bulk['seconds']:.2f} | "
                          f"{collect['seconds']:.2f} | {collect['peak_mb']:.0f} | {reading} |", flush=True)
            if args.fleet:
                print_fleet(work, goal, args.sizes, *args.fleet)
        finally:
            for server, _ in servers:
                server.terminate()
                server.wait(timeout=30)


if __name__ == "__main__":
    main()
