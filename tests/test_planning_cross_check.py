"""The joint planner against breadth-first search, with skills that do not conserve liquid.

Random small kitchens (three open cups, levels on a 50 mL grid), random goals (closed intervals
and unions of them, on the grid, for one or two cups) and a random choice of user skills beside
pouring: a tap (increase only), a drain (decrease only), emptying (assignment to 0). The oracle
searches every state of the grid breadth first with every amount; its depth is the fewest steps.
The planner must find a plan exactly when the oracle does, of that length, and verified — which
checks that its proofs are not used where a tap or a drain makes them false, and that its
estimate stays admissible with them. Where unified-planning and up-kairos are installed, the
`kairos` strategy answers the same problems: the same status, a verified plan, never cheaper
than the joint planner's.
"""

from __future__ import annotations

import itertools
from decimal import Decimal

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from rdflib import URIRef
from test_planning_effects import PREFIXES, SKILLS

from kgoal.model.environment import build_environment, entity, location
from kgoal.model.terms import KG
from kgoal.planning.planner import PlanStatus, plan
from kgoal.rdf.goals import goal_from_graph, goal_to_graph
from kgoal.rdf.ontology import load_knowledge
from kgoal.variations.algebra import (
    CollectionTypeA,
    ConceptVariation,
    EnvironmentVariation,
    InstanceVariation,
    PropertyVariation,
    Union,
    closed,
)
from kgoal.variations.intervals import interval_set

GRID = Decimal("0.05")  # litres
CAPACITY = 6  # grid units: 0.3 L cups
DEPTH = 3  # steps the oracle searches

USER = {"tap": "increase only", "drain": "decrease only", "empty": "assignment to a constant",
        "fill to": "assignment to a parameter"}


@pytest.fixture(scope="module")
def modules(tmp_path_factory):
    folder = tmp_path_factory.mktemp("cross")
    out = {}
    for name, form in USER.items():
        path = folder / f"{name.replace(' ', '_')}.ttl"
        path.write_text(PREFIXES + SKILLS[form])
        out[name] = path
    return out


def _units(value: Decimal) -> int:
    return int(value / GRID)


def _kitchen(knowledge, levels):
    nodes = [entity("urn:x:T", KG.Table)]
    nodes += [entity(f"urn:x:C{i}", KG.Cup, contentVolume="0.3", contentLevel=str(GRID * lv), isOpen=True,
                     location=location("urn:x:T", x=i)) for i, lv in enumerate(levels)]
    return build_environment("urn:x:env", nodes, knowledge)


def _goal(knowledge, variations):
    elements = [InstanceVariation(iri=URIRef(f"urn:x:V{i}"), concept=ConceptVariation(KG.Cup),
                                  properties=(PropertyVariation(KG.contentLevel, v),))
                for i, v in enumerate(variations)]
    graph = goal_to_graph(EnvironmentVariation(URIRef("urn:x:G"), CollectionTypeA(elements)))
    return goal_from_graph(graph, knowledge)


def _moves(state, skills):
    """Every successor on the grid: pours of any amount, and what the user skills allow."""
    n = len(state)
    for s, t in itertools.permutations(range(n), 2):
        for k in range(1, min(state[s], CAPACITY - state[t]) + 1):
            nxt = list(state)
            nxt[s] -= k
            nxt[t] += k
            yield tuple(nxt)
    for i in range(n):
        if "tap" in skills:
            for k in range(1, CAPACITY - state[i] + 1):
                yield state[:i] + (state[i] + k,) + state[i + 1:]
        if "drain" in skills:
            for k in range(1, state[i] + 1):
                yield state[:i] + (state[i] - k,) + state[i + 1:]
        if "empty" in skills and state[i]:
            yield state[:i] + (0,) + state[i + 1:]
        if "fill to" in skills:
            for k in range(CAPACITY + 1):
                if k != state[i]:
                    yield state[:i] + (k,) + state[i + 1:]


def _meets(state, variations) -> bool:
    sets = [interval_set(v) for v in variations]
    return any(all(s.contains(GRID * state[c]) for s, c in zip(sets, chosen, strict=True))
               for chosen in itertools.permutations(range(len(state)), len(variations)))


def _fewest_steps(levels, variations, skills) -> int | None:
    frontier, seen = [tuple(levels)], {tuple(levels)}
    for depth in range(DEPTH + 1):
        if any(_meets(s, variations) for s in frontier):
            return depth
        frontier = [n for s in frontier for n in _moves(s, skills) if not (n in seen or seen.add(n))]
    return None


def _interval(draw):
    low = draw(st.integers(0, CAPACITY))
    high = draw(st.integers(low, CAPACITY))
    return closed(str(GRID * low), str(GRID * high))


@st.composite
def problems(draw):
    levels = draw(st.lists(st.integers(0, CAPACITY), min_size=3, max_size=3))
    count = draw(st.integers(1, 2))
    variations = []
    for _ in range(count):
        first = _interval(draw)
        variations.append(Union([first, _interval(draw)]) if draw(st.booleans()) else first)
    skills = frozenset(draw(st.sets(st.sampled_from(sorted(USER)))))
    return levels, variations, skills


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(problem=problems())
def test_the_joint_planner_matches_breadth_first_search(modules, problem):
    levels, variations, skills = problem
    knowledge = load_knowledge([modules[s] for s in sorted(skills)])
    env, doc = _kitchen(knowledge, levels), _goal(knowledge, variations)
    best = _fewest_steps(levels, variations, skills)
    result = plan(env, doc, knowledge)
    if best is None:  # none within DEPTH: the planner must not find a shorter one
        assert result.status is PlanStatus.UNREACHABLE or len(result.steps) > DEPTH
        return
    assert result.status in (PlanStatus.PLANNED, PlanStatus.SATISFIED), result.explanation
    assert len(result.steps) == best, [s.describe() for s in result.steps]
    assert result.verified is True
    for step in result.steps:  # all its amounts are of the grid's kind: no drift
        for _, value in step.arguments:
            if isinstance(value, Decimal):
                assert _units(value) * GRID == value


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(problem=problems())
def test_kairos_agrees_and_is_never_cheaper(modules, problem):
    pytest.importorskip("up_kairos")
    levels, variations, skills = problem
    knowledge = load_knowledge([modules[s] for s in sorted(skills)])
    env, doc = _kitchen(knowledge, levels), _goal(knowledge, variations)
    joint = plan(env, doc, knowledge)
    kairos = plan(env, doc, knowledge, strategy="kairos", timeout=10)
    assert kairos.status is joint.status, (kairos.explanation, joint.explanation)
    if kairos.status is PlanStatus.PLANNED:
        assert kairos.verified is True and joint.cost <= kairos.cost
