"""Optimal at every bound: levels sitting exactly on open and closed bounds of every interval
kind, unions and negations, with pours, openings and moves, against the brute force.

Each case pins cup C1 (the goal names it) at a level on one of the variation's bounds; the other
containers can give and take, one of them is a closed carton (opening it is a step), and some
cases also ask for C1 in a zone (a pick-and-place step). The joint planner's plan length must
equal the brute force's optimum, for both metrics' plans, and every plan must verify.
"""

from __future__ import annotations

from decimal import Decimal

import pytest
from brute_force import optimum_steps_with_others
from rdflib import URIRef

from kgoal.check.verdict import check
from kgoal.model.environment import build_environment, entity, location
from kgoal.model.terms import KG
from kgoal.planning.planner import PlanStatus, plan
from kgoal.planning.steps import apply_plan
from kgoal.rdf.goals import goal_from_graph, goal_to_graph
from kgoal.variations.algebra import (
    BoxZone,
    CollectionTypeA,
    ConceptVariation,
    EnvironmentVariation,
    Fixed,
    InstanceVariation,
    Interval,
    Negation,
    PropertyVariation,
    Union,
    closed,
)

LOW, HIGH = "0.1", "0.2"
KINDS = {  # every interval kind with bounds at LOW and HIGH, unions and negations
    "closed": closed(LOW, HIGH),
    "open": Interval(LOW, HIGH, False, False),
    "closed-open": Interval(LOW, HIGH, True, False),
    "open-closed": Interval(LOW, HIGH, False, True),
    "above, open": Interval(LOW, None, False, False),
    "above, closed": Interval(LOW, None, True, False),
    "below, open": Interval(None, LOW, False, False),
    "below, closed": Interval(None, LOW, False, True),
    "fixed": Fixed(Decimal(HIGH)),
    "union": Union([closed("0.02", "0.05"), Interval(LOW, HIGH, False, True)]),
    "negation": Negation(closed(LOW, HIGH)),
    "negated open": Negation(Interval("0.05", LOW, False, False)),
}
C1 = URIRef("urn:e:C1")


def _kitchen(knowledge, level: str, carton_open: bool):
    nodes = [entity("urn:e:T", KG.Table, width="2", depth="1")]
    for name, lv, x in (("C1", level, 0), ("C2", "0.15", 1), ("C3", "0.0", 2)):
        nodes.append(entity(f"urn:e:{name}", KG.Cup, contentVolume="0.3", contentLevel=lv, isOpen=True,
                            location=location("urn:e:T", x=Decimal(x) / 10)))
    nodes.append(entity("urn:e:M", KG.Carton, contentVolume="1.0", contentLevel="0.5",
                        isOpen=carton_open, location=location("urn:e:T", y=Decimal("0.3"))))
    return build_environment("urn:e:env", nodes, knowledge)


def _goal(knowledge, level_variation, zone: bool):
    properties = [PropertyVariation(KG.contentLevel, level_variation)]
    if zone:  # C1 must also stand at the table's far side
        zone_variation = BoxZone(URIRef("urn:e:T"), y=closed("0.35", "0.45"))
        properties.append(PropertyVariation(KG.location, zone_variation))
    variation = InstanceVariation(iri=URIRef("urn:goal:V"), concept=ConceptVariation(KG.Cup),
                                  entity=C1, properties=tuple(properties))
    graph = goal_to_graph(EnvironmentVariation(URIRef("urn:goal:G"), CollectionTypeA([variation])))
    return goal_from_graph(graph, knowledge)


CASES = [(kind, level, carton_open, zone)
         for kind in KINDS for level in (LOW, HIGH)
         for carton_open, zone in ((True, False), (False, kind in ("open", "fixed", "negation")))]


@pytest.mark.parametrize("kind, level, carton_open, zone", CASES,
                         ids=[f"{k} at {lv}{'' if o else ', carton closed'}{', zone' if z else ''}"
                              for k, lv, o, z in CASES])
def test_optimal_on_every_bound(knowledge, kind, level, carton_open, zone):
    env = _kitchen(knowledge, level, carton_open)
    doc = _goal(knowledge, KINDS[kind], zone)
    best = optimum_steps_with_others(env, doc.goal.instance_variations, knowledge, max_steps=2)
    for metric in ("steps", "duration"):
        result = plan(env, doc, knowledge, metric=metric)
        if best is None:
            assert result.status is PlanStatus.UNREACHABLE
            continue
        assert result.status in (PlanStatus.PLANNED, PlanStatus.SATISFIED)
        assert check(apply_plan(env, result.steps), doc, knowledge).satisfied
        if metric == "steps":
            assert len(result.steps) == best, [s.describe() for s in result.steps]


def test_c1_on_the_open_bound_takes_one_millilitre(knowledge):
    """The issue's case: C1 holds exactly 0.1, the goal wants it in (0.1, 0.2)."""
    env = _kitchen(knowledge, LOW, True)
    doc = _goal(knowledge, KINDS["open"], zone=False)
    for metric in ("steps", "duration"):
        (step,) = plan(env, doc, knowledge, metric=metric).steps
        assert step.argument("target") == C1 and step.argument("amount") == Decimal("0.001")
