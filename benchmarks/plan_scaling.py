"""How `plan` scales, next to real numeric planners on the same problems in the same run.

    .venv/bin/pip install unified-planning up-kairos up-enhsp     # the baselines (once)
    .venv/bin/python benchmarks/plan_scaling.py [--sizes 4 8 16 32 64] [--repeat 3] [--timeout 30]

Problems, for n containers (an open bowl B of 1 L, n-1 open cups of 0.3 L holding 0.05-0.20 L):
* one goal      - B holds 0.28-0.32 L
* interacting   - B holds 0.28-0.32 L, two cups 0.25-0.30 L, one cup is empty (4 variations)
* precondition  - one goal, but the only source with enough is a closed carton
* unreachable   - B must hold 0.95-1.0 L while the whole kitchen holds less

Baselines through unified-planning, in integer millilitres (real-valued amounts drift and
repeated states never match): Kairos (C++) and ENHSP (Java). Their encoding is given the
easier problem: the goal names the entities (no type-A matching), and pour amounts come from
the goal's bounds (pour-all, and pour-to-lower-bound), as the issue suggests. Printed: the
median planning time of each (the same number of runs), the plan lengths, and kgoal's speed-up.
"""

from __future__ import annotations

import argparse
import random
import statistics
import sys
import time
from decimal import Decimal
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from rdflib import URIRef  # noqa: E402

from kgoal.model.environment import build_environment, entity, location  # noqa: E402
from kgoal.model.terms import KG  # noqa: E402
from kgoal.planning.planner import PlanStatus, plan  # noqa: E402
from kgoal.rdf.goals import goal_from_graph, goal_to_graph  # noqa: E402
from kgoal.rdf.ontology import load_knowledge  # noqa: E402
from kgoal.variations.algebra import (
    CollectionTypeA,
    ConceptVariation,
    EnvironmentVariation,
    InstanceVariation,
    PropertyVariation,
    closed,
)


def kitchen(n: int, problem: str, seed: int = 1):
    """(containers as (name, concept, volume, level, open), goal as [(concept, lo, hi)])."""
    rng = random.Random(seed)
    containers = [("B", KG.Bowl, Decimal("1.0"), Decimal(0), True)]
    for i in range(n - 1):
        containers.append((f"C{i}", KG.Cup, Decimal("0.3"), Decimal(rng.randint(5, 20)) / 100, True))
    goal = [(KG.Bowl, "B", Decimal("0.28"), Decimal("0.32"))]
    if problem == "interacting":
        goal += [(KG.Cup, None, Decimal("0.25"), Decimal("0.30")),
                 (KG.Cup, None, Decimal("0.25"), Decimal("0.30")),
                 (KG.Cup, None, Decimal("0"), Decimal("0"))]
    elif problem == "precondition":
        containers = [c[:3] + (Decimal("0.02"), True) if c[0] != "B" else c for c in containers]
        containers.append(("M", KG.Carton, Decimal("1.0"), Decimal("0.6"), False))
    elif problem == "unreachable":
        goal = [(KG.Bowl, "B", Decimal("0.95"), Decimal("1.0"))]
        containers = [c[:3] + (min(c[3], Decimal("0.01")), True) if c[0] != "B" else c
                      for c in containers]  # 63 cups of 0.01 L: 0.63 L, below the 0.95 L needed
    return containers, goal


def kgoal_problem(containers, goal, knowledge):
    ns = "urn:bench:"
    nodes = [entity(ns + "T", KG.Table)]
    for i, (name, concept, volume, level, is_open) in enumerate(containers):
        nodes.append(entity(ns + name, concept, contentVolume=volume, contentLevel=level,
                            isOpen=is_open, location=location(ns + "T", x=Decimal(i) / 10)))
    env = build_environment(ns + "env", nodes, knowledge)
    elements = [InstanceVariation(iri=URIRef(f"{ns}V{i}"), concept=ConceptVariation(concept),
                                  entity=URIRef(ns + pinned) if pinned else None,
                                  properties=(PropertyVariation(KG.contentLevel, closed(lo, hi)),))
                for i, (concept, pinned, lo, hi) in enumerate(goal)]
    graph = goal_to_graph(EnvironmentVariation(URIRef(ns + "G"), CollectionTypeA(elements)))
    return env, goal_from_graph(graph, knowledge)


def up_problem(containers, goal):
    """Numeric planning problem in millilitres; unnamed goal entities get the first fitting cups."""
    from unified_planning.shortcuts import (
        GE,
        LE,
        And,
        BoolType,
        Equals,
        Fluent,
        InstantaneousAction,
        IntType,
        Minus,
        Not,
        Object,
        Plus,
        Problem,
        UserType,
    )

    Container = UserType("Container")
    level = Fluent("level", IntType(), c=Container)
    cap = Fluent("cap", IntType(), c=Container)
    target = Fluent("target", IntType(), c=Container)  # the goal's lower bound, 0 if none
    is_open = Fluent("is_open", BoolType(), c=Container)
    problem = Problem("pouring")
    for f, default in ((level, 0), (cap, 0), (target, 0), (is_open, False)):
        problem.add_fluent(f, default_initial_value=default)
    objects = {name: Object(name, Container) for name, *_ in containers}
    problem.add_objects(objects.values())
    for name, _, volume, lv, op in containers:
        problem.set_initial_value(level(objects[name]), int(lv * 1000))
        problem.set_initial_value(cap(objects[name]), int(volume * 1000))
        problem.set_initial_value(is_open(objects[name]), op)
    opening = InstantaneousAction("open", c=Container)
    opening.add_precondition(Not(is_open(opening.parameter("c"))))
    opening.add_effect(is_open(opening.parameter("c")), True)
    pour_all = InstantaneousAction("pour_all", s=Container, t=Container)
    s, t = pour_all.parameter("s"), pour_all.parameter("t")
    pour_all.add_precondition(And(Not(Equals(s, t)), is_open(s), is_open(t), GE(level(s), 1),
                                  LE(Plus(level(t), level(s)), cap(t))))
    pour_all.add_increase_effect(level(t), level(s))
    pour_all.add_effect(level(s), 0)
    pour_to = InstantaneousAction("pour_to_target", s=Container, t=Container)
    s, t = pour_to.parameter("s"), pour_to.parameter("t")
    need = Minus(target(t), level(t))
    pour_to.add_precondition(And(Not(Equals(s, t)), is_open(s), is_open(t), GE(need, 1),
                                 GE(level(s), need)))
    pour_to.add_decrease_effect(level(s), need)
    pour_to.add_effect(level(t), target(t))
    problem.add_actions([opening, pour_all, pour_to])
    free = [name for name, concept, *_ in containers if concept == KG.Cup]
    for _, pinned, lo, hi in goal:
        name = pinned or free.pop(0)
        obj = objects[name]
        problem.set_initial_value(target(obj), int(lo * 1000))
        problem.add_goal(And(GE(level(obj), int(lo * 1000)), LE(level(obj), int(hi * 1000))))
    return problem


def run_up(engine: str, problem, timeout: float):
    from unified_planning.engines import PlanGenerationResultStatus
    from unified_planning.shortcuts import OneshotPlanner, get_environment

    env = get_environment()
    env.credits_stream = None
    if engine == "kairos" and "kairos" not in env.factory.engines:
        env.factory.add_engine("kairos", "up_kairos", "KairosEngine")
    start = time.perf_counter()
    try:
        with OneshotPlanner(name=engine) as planner:
            result = planner.solve(problem, timeout=timeout)
    except Exception as exc:  # a baseline that fails is reported, not fatal
        return time.perf_counter() - start, f"error: {type(exc).__name__}"
    seconds = time.perf_counter() - start
    if result.status in (PlanGenerationResultStatus.SOLVED_SATISFICING,
                         PlanGenerationResultStatus.SOLVED_OPTIMALLY):
        return seconds, len(result.plan.actions)
    return seconds, result.status.name.lower()


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sizes", type=int, nargs="+", default=[4, 8, 16, 32, 64])
    parser.add_argument("--problems", nargs="+",
                        default=["one goal", "interacting", "precondition", "unreachable"])
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--timeout", type=float, default=30.0)
    parser.add_argument("--baselines", nargs="*", default=["kairos", "enhsp"])
    args = parser.parse_args()
    knowledge = load_knowledge()
    plan(*kgoal_problem(*kitchen(4, "interacting"), knowledge), knowledge)  # warm up lazy imports
    print(f"plan scaling: wall-clock medians of {args.repeat} runs each (kgoal and every "
          f"baseline), timeout {args.timeout:.0f} s\n")
    header = "| problem | containers | kgoal | kgoal steps | " + " | ".join(
        f"{b} | {b} steps" for b in args.baselines) + " | speed-up |"
    print(header)
    print("|---|---:|---:|---:|" + "---:|---:|" * len(args.baselines) + "---|")
    for problem in args.problems:
        for n in args.sizes:
            containers, goal = kitchen(n, problem)
            env, doc = kgoal_problem(containers, goal, knowledge)
            times, result = [], None
            for _ in range(args.repeat):
                start = time.perf_counter()
                result = plan(env, doc, knowledge)
                times.append(time.perf_counter() - start)
            t_kgoal = statistics.median(times)
            steps = len(result.steps) if result.status is PlanStatus.PLANNED else result.status.value
            cells, ratios = [], []
            for baseline in args.baselines:
                runs = [run_up(baseline, up_problem(containers, goal), args.timeout)
                        for _ in range(args.repeat)]
                seconds, found = statistics.median(r[0] for r in runs), runs[-1][1]
                cells.append(f"{seconds:.3f} | {found}")
                ratios.append(f"{baseline} {seconds / t_kgoal:.2g}x")
            print(f"| {problem} | {n} | {t_kgoal:.4f} | {steps} | " + " | ".join(cells) +
                  f" | {', '.join(ratios)} |", flush=True)


if __name__ == "__main__":
    main()
