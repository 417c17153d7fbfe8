"""How `check` scales: generated kitchens of 10, 1 000 and 10 000 entities, a 5-variation goal.

Run by hand (not a test; these machines are shared and noisy):

    .venv/bin/python benchmarks/check_scaling.py [--sizes 10 1000 10000] [--repeat 3]

Prints one markdown table. Baseline: plain pyshacl on the same files in the same run
(`pyshacl.validate(data, shacl_graph=goal, ont_graph=concept hierarchy)`, which parses the data
with rdflib and does not demand distinct entities). Columns, each the median of `--repeat` runs:

* read      - kgoal reads and checks the environment file against the ontology
* native    - kgoal's full explained check on the read environment (engine run, matching and
              the whole reasons tree, as `--json` prints it)
* k+pyshacl - the same explained check with pyshacl as kgoal's engine
* pyshacl   - plain pyshacl on the files (parse + validate), the baseline
"""

from __future__ import annotations

import argparse
import random
import statistics
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from kgoal.check.engines import NativeEngine, PyShaclEngine  # noqa: E402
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


def plain_pyshacl(env_path: Path, goal_path: Path, ontology):
    import pyshacl
    from rdflib import Graph

    data = Graph().parse(env_path, format="turtle")
    shapes = Graph().parse(goal_path, format="turtle")
    conforms, _, _ = pyshacl.validate(data, shacl_graph=shapes, ont_graph=ontology, inference="none")
    return conforms


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sizes", type=int, nargs="+", default=[10, 1000, 10000])
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--skip-pyshacl-above", type=int, default=100000,
                        help="skip the pyshacl columns above this many entities")
    args = parser.parse_args()
    knowledge = load_knowledge()
    ontology = knowledge.hierarchy_graph  # the concept hierarchy, as kgoal's pyshacl engine passes
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        goal_path = Path(tmp) / "goal.ttl"
        goal_path.write_text(GOAL)
        doc = read_goal(goal_path, knowledge)
        for n in args.sizes:
            env_path = Path(tmp) / f"kitchen{n}.ttl"
            env_path.write_text(kitchen_turtle(n))
            t_read, env = median_time(lambda p=env_path: read_environment(p, knowledge), args.repeat)

            def explained(engine, env=env):
                result = check(env, doc, knowledge, engine)
                result.to_json()  # the whole reasons tree, as --json prints it
                return result

            t_native, native = median_time(lambda: explained(NativeEngine()), args.repeat)
            if n <= args.skip_pyshacl_above:
                t_kps, reference = median_time(lambda: explained(PyShaclEngine()), args.repeat)
                t_plain, conforms = median_time(
                    lambda p=env_path: plain_pyshacl(p, goal_path, ontology), args.repeat)
                agree = all(native.report.members(i) == reference.report.members(i)
                            for i in range(native.report.variation_count))
            else:
                t_kps = t_plain = float("nan")
                conforms, agree = None, None
            rows.append((n, t_read, t_native, t_kps, t_plain, native.satisfied, conforms, agree))
    print(f"check scaling, 5-variation goal, median of {args.repeat} (seconds)\n")
    print("| entities | read | native | k+pyshacl | pyshacl (baseline) | native vs pyshacl | "
          "kgoal satisfied | pyshacl conforms | engines agree |")
    print("|---:|---:|---:|---:|---:|---:|---|---|---|")
    for n, t_read, t_native, t_kps, t_plain, sat, conforms, agree in rows:
        ratio = t_plain / t_native if t_native else float("nan")
        print(f"| {n} | {t_read:.3f} | {t_native:.3f} | {t_kps:.3f} | {t_plain:.3f} | {ratio:.0f}x | "
              f"{sat} | {conforms} | {agree} |")


if __name__ == "__main__":
    main()
