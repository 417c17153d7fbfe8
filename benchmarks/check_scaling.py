"""How `check` scales: generated kitchens of 1 000, 10 000 and 100 000 entities, a 5-variation goal.

Run by hand (not a test; these machines are shared and noisy):

    .venv/bin/python benchmarks/check_scaling.py [--sizes 1000 10000 100000] [--repeat 3]

Prints one markdown table. Baseline: plain pyshacl on the same files in the same run
(`pyshacl.validate(data, shacl_graph=goal, ont_graph=concept hierarchy)`, which parses the data
with rdflib and does not demand distinct entities). Each process column is the median of
`--repeat` fresh processes, with the largest peak resident memory among them (as GNU time
measures it: a child's own figure counts the pages of this process, which forked it):

* kgoal     - `kgoal check --json ENV GOAL` as a whole process (read, validate, explain, print),
              its wall seconds and its CPU seconds (user + sys)
* before    - the same process of `--baseline` (a git revision, main by default, unpacked with
              `git archive` into a temporary folder), on the same files in the same run
* pyshacl   - plain pyshacl on the files as a whole process (parse + validate), the baseline
* JSON      - the bytes `--json` prints (bounded: closest candidates and counts) and with
              `--all-reasons` (every candidate explained, as before answers were bounded), on
              the 5-variation goal (met) and on UNMET, which no container meets

and, in this process, where kgoal's time goes:

* parse     - pyoxigraph's parse of the file alone (the floor)
* read      - kgoal reads and checks the environment file against the ontology
* native    - kgoal's explained check on the read environment (engine, matching, reasons)
"""

from __future__ import annotations

import argparse
import os
import random
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from kgoal.check.engines import NativeEngine  # noqa: E402
from kgoal.check.verdict import check  # noqa: E402
from kgoal.rdf.environment_file import read_environment  # noqa: E402
from kgoal.rdf.goals import read_goal  # noqa: E402
from kgoal.rdf.ontology import load_knowledge  # noqa: E402

GOAL = """@prefix sh: <http://www.w3.org/ns/shacl#> .
@prefix kg: <https://w3id.org/kgoal#> .
@prefix rdf: <http://www.w3.org/1999/02/22-rdf-syntax-ns#> .
@prefix ex: <https://w3id.org/kgoal/bench/goal#> .
@prefix env: <https://w3id.org/kgoal/bench/env#> .
ex:Goal a sh:NodeShape, kg:Goal ; sh:targetClass kg:Environment ;
  sh:property [ sh:path kg:hasEntity ; sh:qualifiedValueShape ex:Bowlish ; sh:qualifiedMinCount 1 ] ,
              [ sh:path kg:hasEntity ; sh:qualifiedValueShape ex:OpenCarton ; sh:qualifiedMinCount 1 ] ,
              [ sh:path kg:hasEntity ; sh:qualifiedValueShape ex:CupInZone ; sh:qualifiedMinCount 1 ] ,
              [ sh:path kg:hasEntity ; sh:qualifiedValueShape ex:FullishMug ; sh:qualifiedMinCount 1 ] ,
              [ sh:path kg:hasEntity ; sh:qualifiedValueShape ex:CleanSpoon ; sh:qualifiedMinCount 1 ] .
ex:Bowlish a sh:NodeShape, kg:InstanceVariation ; sh:class kg:LiquidContainer ;
  sh:property [ sh:path kg:contentLevel ; sh:minCount 1 ;
                sh:or ( [ sh:minInclusive 0.28 ; sh:maxInclusive 0.32 ] [ sh:minInclusive 0.45 ; sh:maxExclusive 0.5 ] ) ] .
ex:OpenCarton a sh:NodeShape, kg:InstanceVariation ; sh:class kg:Carton ;
  sh:property [ sh:path kg:isOpen ; sh:hasValue true ] ;
  sh:property [ sh:path kg:contentLevel ; sh:minCount 1 ; sh:minInclusive 0.5 ] .
ex:CupInZone a sh:NodeShape, kg:InstanceVariation ; sh:class kg:Cup ;
  sh:property [ sh:path ( kg:location kg:reference ) ; sh:minCount 1 ; sh:hasValue env:Table0 ] ;
  sh:property [ sh:path ( kg:location kg:pose kg:x ) ; sh:minCount 1 ; sh:minInclusive -0.25 ; sh:maxInclusive 0.25 ] ;
  sh:property [ sh:path ( kg:location kg:pose kg:y ) ; sh:minCount 1 ; sh:minInclusive -0.25 ; sh:maxInclusive 0.25 ] .
ex:FullishMug a sh:NodeShape, kg:InstanceVariation ;
  sh:property [ sh:path rdf:type ; sh:minCount 1 ; sh:in ( kg:Mug ) ] ;
  sh:property [ sh:path kg:contentLevel ; sh:minCount 1 ; sh:not [ sh:maxInclusive 0.2 ] ] .
ex:CleanSpoon a sh:NodeShape, kg:InstanceVariation ; sh:class kg:Spoon ;
  sh:property [ sh:path kg:isDirty ; sh:hasValue false ] .
"""

UNMET = """@prefix sh: <http://www.w3.org/ns/shacl#> . @prefix kg: <https://w3id.org/kgoal#> .
@prefix ex: <https://w3id.org/kgoal/bench/goal#> .
ex:Goal a sh:NodeShape, kg:Goal ; sh:targetClass kg:Environment ;
  sh:property [ sh:path kg:hasEntity ; sh:qualifiedValueShape ex:Third ; sh:qualifiedMinCount 1 ] .
ex:Third a sh:NodeShape, kg:InstanceVariation ; sh:class kg:LiquidContainer ;
  sh:property [ sh:path kg:contentLevel ; sh:minCount 1 ; sh:minInclusive 0.333 ; sh:maxInclusive 0.333 ] .
"""
"""A goal no container meets (the kitchens' levels have two decimals): every liquid container
is a candidate whose reasons an unbounded answer would print."""

CONTAINERS = [("Cup", "0.3"), ("Mug", "0.35"), ("Bowl", "0.5"), ("Carton", "1.0"), ("Glass", "0.25")]


def kitchen_turtle(n: int, seed: int = 7) -> str:
    """A kitchen of n entities: one table per 50 entities, spoons, and filled containers."""
    rng = random.Random(seed)
    tables = max(1, n // 50)
    lines = ["@prefix kg: <https://w3id.org/kgoal#> .", "@prefix env: <https://w3id.org/kgoal/bench/env#> .",
             "env:K a kg:Environment ."]
    for t in range(tables):
        lines.append(f"env:K kg:hasEntity env:Table{t} . env:Table{t} a kg:Table ; kg:width 1.2 .")
    for i in range(n - tables):
        table = rng.randrange(tables)
        x, y = (f"{rng.uniform(-0.5, 0.5):.3f}" for _ in range(2))
        where = (f"kg:location [ a kg:Location ; kg:reference env:Table{table} ; kg:pose [ a kg:Pose ; "
                 f"kg:x {x} ; kg:y {y} ; kg:z 0.0 ; kg:qx 0.0 ; kg:qy 0.0 ; kg:qz 0.0 ; kg:qw 1.0 ] ]")
        if i % 10 == 9:
            dirty = "true" if rng.random() < 0.9 else "false"
            lines.append(f"env:K kg:hasEntity env:E{i} . env:E{i} a kg:Spoon ; kg:isDirty {dirty} ; {where} .")
            continue
        concept, volume = CONTAINERS[i % len(CONTAINERS)]
        level = f"{rng.uniform(0, float(volume)):.2f}"
        is_open = "true" if rng.random() < 0.5 else "false"
        lines.append(f"env:K kg:hasEntity env:E{i} . env:E{i} a kg:{concept} ; kg:contentVolume {volume} ; "
                     f"kg:contentLevel {level} ; kg:isOpen {is_open} ; {where} .")
    return "\n".join(lines) + "\n"


def median_time(fn, repeat: int) -> tuple[float, object]:
    times, value = [], None
    for _ in range(repeat):
        start = time.perf_counter()
        value = fn()
        times.append(time.perf_counter() - start)
    return statistics.median(times), value


TIME = shutil.which("time", path="/usr/bin:/bin")
"""GNU time, whose `%M` is the peak of the process it starts alone. A child's own ru_maxrss
counts the pages of the process it was forked from (this one, holding an environment of up to
100 000 entities read for the in-process columns), so it cannot measure a small child."""


def process(argv: list[str], repeat: int, root: Path = ROOT) -> tuple[float, float, int, float]:
    """Median wall seconds and largest peak RSS (MB; NaN without GNU time) of `repeat` runs with
    `root` as the package's folder, the last run's stdout size in bytes, and the median CPU
    seconds."""
    times, peaks, size, cpu = [], [], 0, []
    env = {k: v for k, v in os.environ.items() if k != "PYTHONDONTWRITEBYTECODE"}
    wrapped = [TIME, "-f", "%M", *argv] if TIME else argv
    for _ in range(repeat):
        start = time.perf_counter()
        child = subprocess.Popen(wrapped, stdout=subprocess.PIPE, stderr=subprocess.PIPE, cwd=root,
                                 env={**env, "PYTHONPATH": str(root)})
        size = sum(len(chunk) for chunk in iter(lambda c=child: c.stdout.read(1 << 16), b""))
        said = child.stderr.read().decode(errors="replace").split()
        _, _, usage = os.wait4(child.pid, 0)
        child.returncode = 0
        times.append(time.perf_counter() - start)
        peaks.append(int(said[-1]) / 1024 if TIME and said and said[-1].isdigit() else float("nan"))
        cpu.append(usage.ru_utime + usage.ru_stime)
    return statistics.median(times), max(peaks), size, statistics.median(cpu)


def unpacked(revision: str, folder: Path) -> Path:
    """The package as it is at a git revision, unpacked into `folder` (no worktree is made)."""
    folder.mkdir()
    archive = subprocess.run(["git", "-C", str(ROOT), "archive", revision], check=True,
                             capture_output=True).stdout
    subprocess.run(["tar", "-x", "-C", str(folder)], input=archive, check=True)
    return folder


PYSHACL = """import sys, pyshacl
from rdflib import Graph
from kgoal.rdf.ontology import load_knowledge
data = Graph().parse(sys.argv[1], format="turtle")
shapes = Graph().parse(sys.argv[2], format="turtle")
conforms, _, _ = pyshacl.validate(data, shacl_graph=shapes, ont_graph=load_knowledge().hierarchy_graph,
                                  inference="none")
print(conforms)
"""


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sizes", type=int, nargs="+", default=[1000, 10000, 100000])
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--skip-pyshacl-above", type=int, default=10000,
                        help="skip plain pyshacl above this many entities")
    parser.add_argument("--baseline", default="main", help="git revision timed as 'before'")
    args = parser.parse_args()
    import pyoxigraph as ox

    knowledge = load_knowledge()
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        goal_path = Path(tmp) / "goal.ttl"
        goal_path.write_text(GOAL)
        unmet_path = Path(tmp) / "unmet.ttl"
        unmet_path.write_text(UNMET)
        doc = read_goal(goal_path, knowledge)
        before_root = unpacked(args.baseline, Path(tmp) / "baseline")
        for n in args.sizes:
            env_path = Path(tmp) / f"kitchen{n}.ttl"
            env_path.write_text(kitchen_turtle(n))
            data = env_path.read_bytes()
            t_parse, triples = median_time(lambda d=data: len(list(ox.parse(d, format=ox.RdfFormat.TURTLE))),
                                           args.repeat)
            t_read, env = median_time(lambda p=env_path: read_environment(p, knowledge), args.repeat)
            t_native, native = median_time(lambda env=env: check(env, doc, knowledge, NativeEngine()).to_json(),
                                           args.repeat)
            kgoal = [sys.executable, "-m", "kgoal.cli", "check", "--json", str(env_path), str(goal_path)]
            process(kgoal, 1, before_root)  # its bytecode written, as this checkout's is
            t_kgoal, mb_kgoal, json_bounded, cpu_kgoal = process(kgoal, args.repeat)
            t_before, mb_before, _, cpu_before = process(kgoal, args.repeat, before_root)
            _, _, json_all, _ = process([*kgoal, "--all-reasons"], 1)
            unmet = [*kgoal[:-1], str(unmet_path)]
            _, _, unmet_bounded, _ = process(unmet, 1)
            _, _, unmet_all, _ = process([*unmet, "--all-reasons"], 1)
            if n <= args.skip_pyshacl_above:
                t_plain, mb_plain, _, _ = process([sys.executable, "-c", PYSHACL, str(env_path), str(goal_path)],
                                                  args.repeat)
            else:
                t_plain = mb_plain = float("nan")
            rows.append((n, triples, t_parse, t_read, t_native, t_kgoal, cpu_kgoal, mb_kgoal,
                         t_before, cpu_before, mb_before, t_plain, mb_plain,
                         json_bounded, json_all, unmet_bounded, unmet_all))
            print(f"measured {n} entities", file=sys.stderr, flush=True)
    print(f"check scaling, 5-variation goal, median of {args.repeat} (seconds; CPU = user + sys; "
          f"MB = peak RSS; before = {args.baseline})\n")
    print("| entities | triples | parse | read | native | kgoal process | CPU | MB | before | CPU | MB "
          "| pyshacl process (baseline) | MB | pyshacl / kgoal | before / kgoal | JSON bytes | --all-reasons "
          "| UNMET JSON | --all-reasons |")
    print("|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|")
    for (n, triples, t_parse, t_read, t_native, t_kgoal, cpu_k, mb_k, t_before, cpu_b, mb_b, t_plain, mb_p,
         j_b, j_a, u_b, u_a) in rows:
        print(f"| {n} | {triples} | {t_parse:.3f} | {t_read:.3f} | {t_native:.3f} | {t_kgoal:.2f} | {cpu_k:.2f} "
              f"| {mb_k:.0f} | {t_before:.2f} | {cpu_b:.2f} | {mb_b:.0f} | {t_plain:.2f} | {mb_p:.0f} "
              f"| {t_plain / t_kgoal:.0f}x | {t_before / t_kgoal:.1f}x | {j_b} | {j_a} | {u_b} | {u_a} |")

if __name__ == "__main__":
    main()
