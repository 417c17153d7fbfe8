"""Planning goals with counted and universal parts and relative bounds (issue 18), against brute force.

Small kitchens (two or three open cups and a carton): for every, none, at most, at least,
exactly and shares of a cup's own volume, the joint planner's plan must verify (its effects,
applied, satisfy the check) and be as short, and as quick, as the best plan
`brute_force.optimum_with_parts` finds over every pour sequence with amounts chosen by linear
programming and the goal decided by the check itself.
"""

from __future__ import annotations

import importlib.util
import json
import random
from decimal import Decimal

import pytest
from brute_force import optimum_with_parts
from helpers import run_cli
from rdflib import URIRef

from kgoal.check.verdict import check
from kgoal.model.environment import build_environment, entity, location
from kgoal.model.terms import KG
from kgoal.planning.planner import PlanStatus, plan
from kgoal.planning.skills import load_skills
from kgoal.planning.steps import apply_plan
from kgoal.rdf.goals import goal_from_graph, goal_to_graph
from kgoal.variations.algebra import (
    CollectionTypeA,
    ConceptVariation,
    EnvironmentVariation,
    Fixed,
    InstanceVariation,
    Interval,
    PropertyVariation,
    closed,
)
from kgoal.variations.quantifiers import CountedPart, Universal
from kgoal.variations.shares import Comparator, RelativeBound

TEA = closed("0.23", "0.27")
KAIROS = importlib.util.find_spec("up_kairos") is not None


def kitchen(knowledge, levels, volumes=None, carton="0.5"):
    """Cups C1.. at `levels` (0.3 L each unless `volumes`) and, unless None, a carton M."""
    volumes = volumes or ["0.3"] * len(levels)
    nodes = [entity("urn:e:T", KG.Table, width="2", depth="1")]
    for i, (level, volume) in enumerate(zip(levels, volumes, strict=True)):
        nodes.append(entity(f"urn:e:C{i + 1}", KG.Cup, contentVolume=volume, contentLevel=level,
                            isOpen=True, location=location("urn:e:T", x=Decimal(i) / 10)))
    if carton is not None:
        nodes.append(entity("urn:e:M", KG.Carton, contentVolume="1.0", contentLevel=carton, isOpen=True,
                            location=location("urn:e:T", y=Decimal("0.3"))))
    return build_environment("urn:e:env", nodes, knowledge)


def shape(name, concept=KG.Cup, level=None, entity_iri=None, bounds=()):
    properties = () if level is None else (PropertyVariation(KG.contentLevel, level),)
    return InstanceVariation(iri=URIRef(f"urn:goal:{name}"), entity=entity_iri, bounds=tuple(bounds),
                             concept=ConceptVariation(concept) if concept is not None else None,
                             properties=properties)


def document(knowledge, parts, elements=()):
    goal = EnvironmentVariation(URIRef("urn:goal:G"), CollectionTypeA(list(elements)), parts=tuple(parts))
    return goal_from_graph(goal_to_graph(goal), knowledge)


def share(factor, comparator=Comparator.AT_LEAST):
    return RelativeBound(KG.contentLevel, KG.contentVolume, Decimal(factor), comparator)


CUPS = shape("Cups")
GOALS = {
    "every cup holds tea": lambda: ([Universal(CUPS, shape("Tea", None, TEA))], ()),
    "every cup holding some holds at least 0.2": lambda: (
        [Universal(shape("Some", level=Interval("0.05", None, False, False)),
                   shape("Full", None, Interval("0.2", None, True, False)))], ()),
    "no cup holds tea": lambda: ([CountedPart(shape("TeaCup", level=TEA), most=0)], ()),
    "at most one cup holds tea": lambda: ([CountedPart(shape("TeaCup", level=TEA), most=1)], ()),
    "at least two cups hold tea": lambda: ([CountedPart(shape("TeaCup", level=TEA), least=2)], ()),
    "exactly two cups hold tea": lambda: ([CountedPart(shape("TeaCup", level=TEA), least=2, most=2)], ()),
    "at least two cups hold tea, C1 at most 0.05": lambda: (
        [CountedPart(shape("TeaCup", level=TEA), least=2)],
        (shape("Low", level=closed("0", "0.05"), entity_iri=URIRef("urn:e:C1")),)),
    "every cup is four-fifths full": lambda: (
        [Universal(CUPS, shape("Filled", None, bounds=[share("0.8")]))], ()),
    "at least two cups half full": lambda: ([CountedPart(shape("Half", bounds=[share("0.5")]), least=2)], ()),
    "a cup at most a third full": lambda: ((), (shape("Third", bounds=[share("0.34", Comparator.AT_MOST)]),)),
}
CASES = [
    ("every cup holds tea", ["0.1", "0.25", "0.0"], None),
    ("every cup holds tea", ["0.3", "0.0"], None),
    ("every cup holds tea", ["0.25", "0.0"], None),  # C1 is fine: no plan may pour it out
    ("every cup holding some holds at least 0.2", ["0.1", "0.0", "0.3"], None),
    ("no cup holds tea", ["0.24", "0.25", "0.0"], None),
    ("at most one cup holds tea", ["0.24", "0.25", "0.26"], None),
    ("at least two cups hold tea", ["0.1", "0.25", "0.0"], None),
    ("exactly two cups hold tea", ["0.24", "0.25", "0.26"], None),
    ("at least two cups hold tea, C1 at most 0.05", ["0.25", "0.25", "0.0"], None),
    ("every cup is four-fifths full", ["0.1", "0.2"], ["0.3", "0.25"]),
    ("at least two cups half full", ["0.1", "0.2", "0.0"], ["0.3", "0.25", "0.2"]),
    ("a cup at most a third full", ["0.3", "0.2"], ["0.3", "0.25"]),
]


@pytest.fixture(scope="module")
def pouring(knowledge):
    return load_skills(knowledge)[KG.Pouring]


@pytest.mark.parametrize("name, levels, volumes", CASES,
                         ids=[f"{n} {'/'.join(lv)}" for n, lv, _ in CASES])
def test_plans_are_optimal_and_verified(knowledge, pouring, name, levels, volumes):
    env = kitchen(knowledge, levels, volumes)
    parts, elements = GOALS[name]()
    doc = document(knowledge, parts, elements)
    steps = plan(env, doc, knowledge)
    best = optimum_with_parts(env, doc, knowledge, max_steps=2)
    assert best is not None, "every case here is reachable in two pours"
    assert steps.status in (PlanStatus.PLANNED, PlanStatus.SATISFIED) and steps.verified
    assert check(apply_plan(env, steps.steps), doc, knowledge).satisfied
    assert len(steps.steps) == best, [s.describe() for s in steps.steps]
    _kairos_agrees(env, doc, knowledge, steps)
    quick = plan(env, doc, knowledge, metric="duration")
    assert check(apply_plan(env, quick.steps), doc, knowledge).satisfied
    # the least duration over plans of up to one pour more than the planner's, two at most (three
    # pours between four containers take the oracle half a minute on this machine)
    fastest = optimum_with_parts(env, doc, knowledge, max_steps=min(len(quick.steps) + 1, 2),
                                 base=float(pouring.duration_base),
                                 per_litre=float(pouring.duration_per_litre))
    # open bounds: the planner stays 1 mL inside, the linear program 0.1 mL (10 s/L: 0.009 s)
    assert float(quick.cost) == pytest.approx(fastest, abs=0.011)


GRID = [str(Decimal(k) / 20) for k in range(7)]  # 0.0, 0.05, ... 0.3 L


def random_kitchen(seed: int):
    """Two or three cups of 0.2-0.3 L at levels on a 50 mL grid, a carton holding 0.2-0.5 L
    (none, or an empty one, one time in four), and one of the goals above."""
    draw = random.Random(seed)
    count = draw.choice([2, 3])
    volumes = [draw.choice(["0.2", "0.25", "0.3"]) for _ in range(count)]
    levels = [draw.choice([g for g in GRID if Decimal(g) <= Decimal(v)]) for v in volumes]
    carton = draw.choice([None, "0.0", "0.2", "0.5", "0.5", "0.3", "0.4", "0.2"])
    return draw.choice(sorted(GOALS)), levels, volumes, carton


@pytest.mark.parametrize("seed", range(16))
def test_random_kitchens_agree_with_brute_force(knowledge, seed):
    """Status and fewest steps as the oracle finds them within two pours: a goal it reaches is
    planned (or satisfied) in as many steps; one it cannot reach in two is unreachable or
    planned in more; a proven unreachable goal the oracle never reaches. A kitchen already in
    its goal is drawn again (up to four times), so most cases ask for a plan."""
    for attempt in range(4):
        name, levels, volumes, carton = random_kitchen(100 * seed + attempt)
        env = kitchen(knowledge, levels, volumes, carton)
        doc = document(knowledge, *GOALS[name]())
        if not check(env, doc, knowledge).satisfied:
            break
    result = plan(env, doc, knowledge)
    best = optimum_with_parts(env, doc, knowledge, max_steps=2)
    if best is None:
        assert result.status is PlanStatus.UNREACHABLE or len(result.steps) > 2, \
            [s.describe() for s in result.steps]
    else:
        expected = PlanStatus.SATISFIED if best == 0 else PlanStatus.PLANNED
        assert result.status is expected and len(result.steps) == best, \
            (result.explanation, [s.describe() for s in result.steps])
    if result.status is PlanStatus.PLANNED:
        assert result.verified and check(apply_plan(env, result.steps), doc, knowledge).satisfied
    if result.status is PlanStatus.UNREACHABLE:
        assert result.proven, result.explanation
    _kairos_agrees(env, doc, knowledge, result)


def _kairos_agrees(env, doc, knowledge, joint) -> None:
    """Where up-kairos is installed, the kairos strategy (its own encoding of the parts) gives
    the same status and a verified plan never cheaper than the joint planner's optimum."""
    if not KAIROS:
        return
    other = plan(env, doc, knowledge, strategy="kairos")
    assert other.status is joint.status, other.explanation
    if other.status is PlanStatus.PLANNED:
        assert other.verified and other.cost >= joint.cost, [s.describe() for s in other.steps]


def test_a_cup_that_is_fine_is_not_poured_out(knowledge):
    """C1 holds tea already and could give C2 enough for its share, but then it would not."""
    env = kitchen(knowledge, ["0.25", "0.0"], carton="0.23")
    doc = document(knowledge, *GOALS["every cup holds tea"]())
    (step,) = plan(env, doc, knowledge).steps
    assert step.argument("source") == URIRef("urn:e:M")


def test_no_liquid_anywhere_is_proven_unreachable(knowledge):
    env = kitchen(knowledge, ["0.0", "0.0"], carton=None)
    doc = document(knowledge, *GOALS["at least two cups hold tea"]())
    result = plan(env, doc, knowledge)
    assert result.status is PlanStatus.UNREACHABLE and result.proven
    assert optimum_with_parts(env, doc, knowledge, max_steps=2) is None


def test_more_entities_than_there_are_is_proven_at_once(knowledge):
    env = kitchen(knowledge, ["0.0", "0.0"])
    doc = document(knowledge, [CountedPart(shape("TeaCup", level=TEA), least=3)])
    result = plan(env, doc, knowledge)
    assert result.status is PlanStatus.UNREACHABLE and result.proven and result.expanded == 0
    assert "3" in result.explanation and "2" in result.explanation


def _files(tmp_path, knowledge, env, doc_parts):
    env_path, goal_path = tmp_path / "env.ttl", tmp_path / "goal.ttl"
    env.write(env_path, knowledge)
    parts, elements = doc_parts
    goal = EnvironmentVariation(URIRef("urn:goal:G"), CollectionTypeA(list(elements)), parts=tuple(parts))
    goal_to_graph(goal).serialize(goal_path, format="turtle")
    return env_path, goal_path


def test_cli_plans_a_universal_and_proves_what_cannot_be(tmp_path, knowledge):
    env_path, goal_path = _files(tmp_path, knowledge, kitchen(knowledge, ["0.1", "0.0"]),
                                 GOALS["every cup holds tea"]())
    code, out, err = run_cli("plan", "--json", env_path, goal_path)
    assert code == 0, err
    answer = json.loads(out)
    assert answer["status"] == "planned" and len(answer["steps"]) == 2
    dry = tmp_path / "dry"
    dry.mkdir()
    env_path, goal_path = _files(dry, knowledge, kitchen(knowledge, ["0.0", "0.0"], carton=None),
                                 GOALS["at least two cups hold tea"]())
    code, out, err = run_cli("plan", env_path, goal_path)
    assert code == 1, (out, err)


def test_cli_paper_strategy_still_refuses_parts_in_one_sentence(tmp_path, knowledge):
    env_path, goal_path = _files(tmp_path, knowledge, kitchen(knowledge, ["0.1", "0.0"]),
                                 GOALS["every cup holds tea"]())
    code, out, err = run_cli("plan", "--strategy", "paper", env_path, goal_path)
    assert code == 2 and "goal.ttl" in err and "paper strategy" in err and err.count("\n") == 1


def test_a_count_left_by_a_place_is_planned_but_not_claimed_cheapest(knowledge):
    """No move takes a cup off the table to leave "a cup on T holding tea": outside the joint
    fragment, and Kairos encodes no counted part, so the joint search answers, saying so."""
    on_table = PropertyVariation((KG.location, KG.reference), Fixed(URIRef("urn:e:T")))
    tea_on_table = InstanceVariation(iri=URIRef("urn:goal:TeaOnT"), concept=ConceptVariation(KG.Cup),
                                     properties=(on_table, PropertyVariation(KG.contentLevel, TEA)))
    env = kitchen(knowledge, ["0.25", "0.0"])
    doc = document(knowledge, [CountedPart(tea_on_table, most=0)])
    result = plan(env, doc, knowledge)
    assert result.status is PlanStatus.PLANNED and result.verified and len(result.steps) == 1
    assert "takes an entity out of a place a goal part counts" in result.fallback
    assert "not proven the cheapest" in result.fallback
    dry = kitchen(knowledge, ["0.25"], carton=None)  # nothing to pour C1 into: only a carry would do
    result = plan(dry, doc, knowledge)
    assert result.status is PlanStatus.UNREACHABLE and not result.proven
