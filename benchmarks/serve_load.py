"""`kgoal serve` under load: 100 concurrent clients with one slow client and one slow update.

Run by hand (not a test; these machines are shared and noisy):

    .venv/bin/python benchmarks/serve_load.py [--clients 100] [--seconds 8] [--rounds 2]

Starts `kgoal serve examples/kitchen/kitchen.ttl` on a loopback port (defaults: 32 workers,
5 s query/update limit, 5 s request deadline) and, in rounds, measures two scenarios one after
the other in the same run:

* baseline  - `--clients` threads, each sending small queries back to back (a POSTed SELECT of
              the kitchen's liquid containers), nothing else
* attacked  - the same load, plus one slow client that opens a connection and trickles one byte
              every 0.5 s (cut off at the request deadline, it reconnects at once), plus one
              slow update (a cross-join INSERT ... WHERE, stopped at the time limit, sent again
              at once) with the token

For each: requests per second, median and p95 latency of the small queries, and errors (any
answer but 200, or no answer within 30 s). Prints one markdown table with the median over the
rounds and the attacked/baseline ratios, and what happened to the slow client and update.
"""

from __future__ import annotations

import argparse
import socket
import statistics
import subprocess
import sys
import threading
import time
import urllib.error
import urllib.parse
import urllib.request
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
TOKEN = "bench-token"
SMALL = "SELECT ?e WHERE { ?e a/rdfs:subClassOf* kg:LiquidContainer }"
SLOW_UPDATE = "INSERT { ?a ?b ?c } WHERE { ?a ?b ?c . ?d ?e ?f . ?g ?h ?i }"


@dataclass
class Tally:
    latencies: list[float] = field(default_factory=list)
    errors: int = 0
    kinds: dict[str, int] = field(default_factory=dict)
    seconds: float = 0.0

    @property
    def rate(self) -> float:
        return len(self.latencies) / self.seconds

    def quantile(self, q: float) -> float:
        ordered = sorted(self.latencies)
        return ordered[min(len(ordered) - 1, int(q * len(ordered)))] if ordered else float("nan")


def free_port() -> int:
    with socket.socket() as probe:
        probe.bind(("127.0.0.1", 0))
        return probe.getsockname()[1]


def post(url: str, form: dict, token: str | None = None) -> int:
    headers = {"Content-Type": "application/x-www-form-urlencoded"}
    if token:
        headers["Authorization"] = f"Bearer {token}"
    request = urllib.request.Request(url, urllib.parse.urlencode(form).encode(), headers)
    try:
        with urllib.request.urlopen(request, timeout=30) as response:
            response.read()
            return response.status
    except urllib.error.HTTPError as error:
        return error.code


def load(url: str, clients: int, seconds: float) -> Tally:
    tally, lock, stop = Tally(), threading.Lock(), time.monotonic() + seconds

    def client():
        while time.monotonic() < stop:
            started = time.monotonic()
            try:
                status = post(f"{url}/query", {"query": SMALL})
                kind = "" if status == 200 else f"HTTP {status}"
            except OSError as exc:
                kind = type(getattr(exc, "reason", exc)).__name__
            with lock:
                if not kind:
                    tally.latencies.append(time.monotonic() - started)
                else:
                    tally.errors += 1
                    tally.kinds[kind] = tally.kinds.get(kind, 0) + 1

    started = time.monotonic()
    with ThreadPoolExecutor(clients) as pool:
        for _ in range(clients):
            pool.submit(client)
    tally.seconds = time.monotonic() - started
    return tally


def trickle(port: int, stop: threading.Event, seen: dict) -> None:
    """One byte every 0.5 s on one connection at a time; count how long each lasted."""
    while not stop.is_set():
        opened = time.monotonic()
        with socket.create_connection(("127.0.0.1", port)) as sock:
            try:
                for byte in b"POST /query HTTP/1.0\r\nContent-Length: 100000\r\n\r\n" * 100:
                    if stop.is_set():
                        break
                    sock.sendall(bytes([byte]))
                    time.sleep(0.5)
            except OSError:
                pass
        seen["connections"] += 1
        seen["held"].append(time.monotonic() - opened)


def slow_updates(url: str, stop: threading.Event, seen: dict) -> None:
    while not stop.is_set():
        started = time.monotonic()
        seen.setdefault(post(f"{url}/update", {"update": SLOW_UPDATE}, TOKEN), []).append(
            time.monotonic() - started)


def attacked(url: str, port: int, clients: int, seconds: float) -> tuple[Tally, dict, dict]:
    stop = threading.Event()
    slow_client = {"connections": 0, "held": []}
    update = {}
    helpers = [threading.Thread(target=trickle, args=(port, stop, slow_client)),
               threading.Thread(target=slow_updates, args=(url, stop, update))]
    for helper in helpers:
        helper.start()
    time.sleep(0.5)
    try:
        tally = load(url, clients, seconds)
    finally:
        stop.set()
        for helper in helpers:
            helper.join()
    return tally, slow_client, update


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--clients", type=int, default=100)
    parser.add_argument("--seconds", type=float, default=8.0)
    parser.add_argument("--rounds", type=int, default=2)
    args = parser.parse_args()
    port = free_port()
    server = subprocess.Popen([sys.executable, "-m", "kgoal.cli", "serve", str(ROOT / "examples/kitchen/kitchen.ttl"),
                               "--port", str(port), "--update-token", TOKEN],
                              stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, cwd=ROOT)
    print(server.stdout.readline().strip(), file=sys.stderr)
    url = f"http://127.0.0.1:{port}"
    results = {"baseline": [], "attacked": []}
    slow_client = {"connections": 0, "held": []}
    update = {}
    try:
        for _ in range(args.rounds):
            results["baseline"].append(load(url, args.clients, args.seconds))
            tally, client_seen, update_seen = attacked(url, port, args.clients, args.seconds)
            results["attacked"].append(tally)
            slow_client["connections"] += client_seen["connections"]
            slow_client["held"] += client_seen["held"]
            for status, times in update_seen.items():
                update.setdefault(status, []).extend(times)
    finally:
        server.terminate()
        server.wait(timeout=10)
    log = server.stderr.read()
    report(args, results, slow_client, update, log)


def report(args, results, slow_client, update, log) -> None:
    def med(scenario, measure):
        return statistics.median(measure(t) for t in results[scenario])

    rows = {
        "requests/s": lambda t: t.rate,
        "median latency (ms)": lambda t: 1000 * t.quantile(0.5),
        "p95 latency (ms)": lambda t: 1000 * t.quantile(0.95),
        "max latency (ms)": lambda t: 1000 * max(t.latencies),
        "errors": lambda t: t.errors,
        "requests": lambda t: len(t.latencies),
    }
    print(f"`kgoal serve`, {args.clients} clients x {args.seconds:g} s, median of {args.rounds} rounds\n")
    print("| measure | baseline | attacked | attacked / baseline |")
    print("| --- | ---: | ---: | ---: |")
    for name, measure in rows.items():
        base, hit = med("baseline", measure), med("attacked", measure)
        ratio = f"{hit / base:.2f}" if base else "-"
        print(f"| {name} | {base:.1f} | {hit:.1f} | {ratio} |")
    kinds = {}
    for scenario, tallies in results.items():
        for tally in tallies:
            for kind, n in tally.kinds.items():
                kinds[f"{scenario}: {kind}"] = kinds.get(f"{scenario}: {kind}", 0) + n
    if kinds:
        print("\nerrors by kind (all rounds): " + ", ".join(f"{k} x {n}" for k, n in sorted(kinds.items())))
    held = slow_client["held"]
    print(f"\nslow client: {slow_client['connections']} connections, each cut off after "
          f"{statistics.median(held):.1f} s (median)" if held else "\nslow client: no connection ended")
    for status, times in sorted(update.items()):
        print(f"slow update: {len(times)} x HTTP {status} after {statistics.median(times):.1f} s (median)")
    print(f"server log: {len(log.splitlines())} lines{', a traceback' if 'Traceback' in log else ''}")


if __name__ == "__main__":
    main()
