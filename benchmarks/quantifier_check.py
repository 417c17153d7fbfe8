"""What counted, universal and share parts cost `check`: generated kitchens, in this process.

Run by hand (not a test; these machines are shared and noisy):

    .venv/bin/python benchmarks/quantifier_check.py [--sizes 1000 10000] [--repeat 5]

Prints one markdown table. Baseline: check_scaling's 5-variation plain goal (one entity per
part) on the same kitchen in the same run. The goal measured, QUANTIFIED, has one plain part, "at
least 100 cups holding 0.1 L or more" (a b-matching of 100 units), "between 1 and 5 000
cartons", "no dirty spoon", and "every cup on Table0 holds at least 0.3 of its capacity" (a
universal whose requirement is a share bound). Columns are medians of `--repeat` runs of read
goal + check + `--json` answer, native engine; `pyshacl engine` is the same with
`--engine pyshacl` (the reference, which also gives plain SHACL's verdict), up to
`--pyshacl-up-to` entities (default none: pyshacl runs the share's SPARQL once per entity and
took 155 s on 1 000 entities here).
"""

from __future__ import annotations

import argparse
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "benchmarks"))

from check_scaling import GOAL, kitchen_turtle, median_time  # noqa: E402

from kgoal.check.engines import NativeEngine, PyShaclEngine  # noqa: E402
from kgoal.check.verdict import check  # noqa: E402
from kgoal.model.terms import KG  # noqa: E402
from kgoal.rdf.environment_file import read_environment  # noqa: E402
from kgoal.rdf.goals import read_goal  # noqa: E402
from kgoal.rdf.ontology import load_knowledge  # noqa: E402
from kgoal.variations.shares import Comparator, RelativeBound  # noqa: E402

SHARE = RelativeBound(KG.contentLevel, KG.contentVolume, "0.3", Comparator.AT_LEAST)

QUANTIFIED = f"""@prefix sh: <http://www.w3.org/ns/shacl#> .
@prefix kg: <https://w3id.org/kgoal#> .
@prefix ex: <https://w3id.org/kgoal/bench/goal#> .
@prefix env: <https://w3id.org/kgoal/bench/env#> .
ex:Goal a sh:NodeShape, kg:Goal ; sh:targetClass kg:Environment ;
  sh:property [ sh:path kg:hasEntity ; sh:qualifiedValueShape ex:Bowl ; sh:qualifiedMinCount 1 ] ,
    [ sh:path kg:hasEntity ; sh:qualifiedValueShape ex:TenthCup ; sh:qualifiedMinCount 100 ] ,
    [ sh:path kg:hasEntity ; sh:qualifiedValueShape ex:Carton ; sh:qualifiedMinCount 1 ; sh:qualifiedMaxCount 5000 ] ,
    [ sh:path kg:hasEntity ; sh:qualifiedValueShape ex:DirtySpoon ; sh:qualifiedMaxCount 0 ] ,
    [ sh:path kg:hasEntity ; sh:qualifiedMaxCount 0 ;
      sh:qualifiedValueShape [ sh:and ( ex:CupOnTable0 [ sh:not ex:ThirtyPercent ] ) ] ] .
ex:Bowl a sh:NodeShape ; sh:class kg:Bowl .
ex:TenthCup a sh:NodeShape ; sh:class kg:Cup ; sh:property [ sh:path kg:contentLevel ; sh:minInclusive 0.1 ] .
ex:Carton a sh:NodeShape ; sh:class kg:Carton .
ex:DirtySpoon a sh:NodeShape ; sh:class kg:Spoon ; sh:property [ sh:path kg:isDirty ; sh:hasValue true ] .
ex:CupOnTable0 a sh:NodeShape ; sh:class kg:Cup ;
  sh:property [ sh:path ( kg:location kg:reference ) ; sh:hasValue env:Table0 ] .
ex:ThirtyPercent a sh:NodeShape ; sh:property [ sh:path kg:contentLevel ;
  kg:atLeastShareOf kg:contentVolume ; kg:share 0.3 ;
  sh:sparql [ a sh:SPARQLConstraint ; sh:select "{SHARE.query()}" ] ] .
"""


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sizes", type=int, nargs="+", default=[1000, 10000])
    parser.add_argument("--repeat", type=int, default=5)
    parser.add_argument("--pyshacl-up-to", type=int, default=0)
    args = parser.parse_args()
    knowledge = load_knowledge()
    print("| entities | plain goal (baseline) | quantified goal | quantified / plain | "
          "pyshacl engine, quantified | satisfied (plain, quantified) |")
    print("|---:|---:|---:|---:|---:|---|")
    with tempfile.TemporaryDirectory() as folder:
        folder = Path(folder)
        (folder / "plain.ttl").write_text(GOAL)
        (folder / "quantified.ttl").write_text(QUANTIFIED)
        for n in args.sizes:
            (folder / "env.ttl").write_text(kitchen_turtle(n))
            env = read_environment(folder / "env.ttl", knowledge)

            def run(name, engine, env=env):
                result = check(env, read_goal(folder / name, knowledge), knowledge, engine)
                result.to_json()
                return result

            plain, p = median_time(lambda: run("plain.ttl", NativeEngine()), args.repeat)
            quantified, q = median_time(lambda: run("quantified.ttl", NativeEngine()), args.repeat)
            reference = "-"
            if n <= args.pyshacl_up_to:
                seconds, r = median_time(lambda: run("quantified.ttl", PyShaclEngine()), 1)
                assert r.satisfied == q.satisfied, "the engines disagree"
                reference = f"{seconds:.2f} s"
            print(f"| {n} | {plain * 1000:.0f} ms | {quantified * 1000:.0f} ms | "
                  f"{quantified / plain:.1f}x | {reference} | {p.satisfied}, {q.satisfied} |")


if __name__ == "__main__":
    main()
