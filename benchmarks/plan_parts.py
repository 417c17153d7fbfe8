"""What planning a universal or counted part costs, next to the same goal written as one-entity parts.

    .venv/bin/python benchmarks/plan_parts.py [--sizes 2 3 4 5] [--repeat 3]

For n open cups of 0.3 L (levels 0.0, 0.1, 0.2, ... cycling) and an open 2 L carton holding
0.2 L per cup:
* every      - "every cup holds 0.23-0.27 L" (a universal), against the baseline
* pinned     - the same goal as n one-entity parts, each naming its cup (the planner before issue 18
               could plan only this form), measured in the same run;
* at least   - "at least n-1 cups hold 0.23-0.27 L" (a counted part: which cups is the planner's
               choice), against the baseline
* any n-1    - n-1 one-entity parts "a cup holds 0.23-0.27 L" (distinct cups, type-A matching);
* every/kairos, at least/kairos - the same goals solved by the kairos strategy (Kairos through
               unified-planning, which encodes the parts itself), where up-kairos is installed.
Printed: median planning time (seconds) over `--repeat` runs, plan length, the ratio of each
kind to its baseline.
"""

from __future__ import annotations

import argparse
import importlib.util
import statistics
import sys
import time
from decimal import Decimal
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from rdflib import URIRef  # noqa: E402

from kgoal.model.environment import build_environment, entity, location  # noqa: E402
from kgoal.model.terms import KG  # noqa: E402
from kgoal.planning.planner import plan  # noqa: E402
from kgoal.rdf.goals import goal_from_graph, goal_to_graph  # noqa: E402
from kgoal.rdf.ontology import load_knowledge  # noqa: E402
from kgoal.variations.algebra import (  # noqa: E402
    CollectionTypeA,
    ConceptVariation,
    EnvironmentVariation,
    InstanceVariation,
    PropertyVariation,
    closed,
)
from kgoal.variations.quantifiers import CountedPart, Universal  # noqa: E402

TEA = closed("0.23", "0.27")
LEVELS = ("0.0", "0.1", "0.2", "0.25")


def kitchen(knowledge, n: int):
    nodes = [entity("urn:e:T", KG.Table, width="3", depth="1")]
    for i in range(n):
        nodes.append(entity(f"urn:e:C{i + 1}", KG.Cup, contentVolume="0.3", contentLevel=LEVELS[i % len(LEVELS)],
                            isOpen=True, location=location("urn:e:T", x=Decimal(i) / 10)))
    nodes.append(entity("urn:e:M", KG.Carton, contentVolume="2.0", contentLevel=str(Decimal("0.2") * n),
                        isOpen=True, location=location("urn:e:T", y=Decimal("0.3"))))
    return build_environment("urn:e:env", nodes, knowledge)


def tea(name: str, cup: str | None = None, concept=True) -> InstanceVariation:
    return InstanceVariation(iri=URIRef(f"urn:goal:{name}"), entity=URIRef(cup) if cup else None,
                             concept=ConceptVariation(KG.Cup) if concept else None,
                             properties=(PropertyVariation(KG.contentLevel, TEA),))


def goal(knowledge, elements=(), parts=()):
    variation = EnvironmentVariation(URIRef("urn:goal:G"), CollectionTypeA(list(elements)), parts=tuple(parts))
    return goal_from_graph(goal_to_graph(variation), knowledge)


def goals(knowledge, n: int) -> dict:
    cups = InstanceVariation(iri=URIRef("urn:goal:Cups"), concept=ConceptVariation(KG.Cup))
    return {
        "every": goal(knowledge, parts=[Universal(cups, tea("Tea", concept=False))]),
        "pinned": goal(knowledge, [tea(f"Tea{i + 1}", f"urn:e:C{i + 1}") for i in range(n)]),
        "at least": goal(knowledge, parts=[CountedPart(tea("Tea"), least=n - 1)]) if n > 2 else None,
        "any n-1": goal(knowledge, [tea(f"Tea{i + 1}") for i in range(n - 1)]),
    }


def timed(env, doc, knowledge, repeat: int, strategy: str = "joint") -> tuple[float, int]:
    times, length = [], 0
    for _ in range(repeat):
        start = time.perf_counter()
        result = plan(env, doc, knowledge, strategy=strategy)
        times.append(time.perf_counter() - start)
        length = len(result.steps)
    return statistics.median(times), length


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sizes", type=int, nargs="+", default=[2, 3, 4, 5])
    parser.add_argument("--repeat", type=int, default=3)
    args = parser.parse_args()
    knowledge = load_knowledge()
    print(f"{'cups':>4} {'kind':>15} {'median s':>9} {'steps':>5} {'vs baseline':>11}")
    for n in args.sizes:
        env = kitchen(knowledge, n)
        docs = goals(knowledge, n)
        measured = {kind: timed(env, doc, knowledge, args.repeat) for kind, doc in docs.items() if doc}
        if importlib.util.find_spec("up_kairos") is not None:
            measured |= {f"{kind}/kairos": timed(env, docs[kind], knowledge, args.repeat, "kairos")
                         for kind in ("every", "at least") if docs[kind]}
        for kind, baseline in (("pinned", None), ("every", "pinned"), ("every/kairos", "every"),
                               ("any n-1", None), ("at least", "any n-1"), ("at least/kairos", "at least")):
            if kind not in measured:
                continue
            seconds, steps = measured[kind]
            ratio = f"{seconds / measured[baseline][0]:.2f}x" if baseline else "baseline"
            print(f"{n:>4} {kind:>15} {seconds:>9.3f} {steps:>5} {ratio:>11}")


if __name__ == "__main__":
    main()
