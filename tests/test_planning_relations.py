"""Planning "the cup on the saucer" (a part's reference is the entity matched to another part):
the pairing and the moves chosen together, optimal against brute force, every plan verified."""

from __future__ import annotations

from decimal import Decimal

import pytest
from brute_force import optimum_related
from helpers import run_cli
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from rdflib import URIRef

from kgoal.check.verdict import check
from kgoal.model.environment import Node, build_environment, entity, location
from kgoal.model.terms import KG
from kgoal.planning.planner import PlanStatus, plan
from kgoal.planning.steps import apply_plan
from kgoal.rdf.goals import goal_from_graph, goal_to_graph
from kgoal.variations.algebra import (
    CollectionTypeA,
    ConceptVariation,
    EnvironmentVariation,
    Fixed,
    InstanceVariation,
    PropertyVariation,
    closed,
)
from kgoal.variations.quantifiers import Universal
from kgoal.variations.relations import MatchedReference

G = "urn:goal:"
TEA = closed("0.23", "0.27")


def on(reference: str, x="0", y="0") -> Node:
    loc = location(f"urn:e:{reference}", x=Decimal(x), y=Decimal(y))
    return Node(loc.id, loc.types, {**loc.values, KG.relation: (KG.OnTop,)})


def tableware(knowledge, cups: dict, saucers: dict | None = None):
    """Table T, bowls standing in for saucers (S1, S2 on T unless given), cups: name -> (place,
    level)."""
    saucers = saucers if saucers is not None else {"S1": (on("T", "-0.3"), "0"), "S2": (on("T", "0.3"), "0")}
    nodes = [entity("urn:e:T", KG.Table, width="2", depth="1")]
    for concept, volume, things in ((KG.Bowl, "0.5", saucers), (KG.Cup, "0.3", cups)):
        nodes += [entity(f"urn:e:{name}", concept, location=loc, contentVolume=volume, contentLevel=level,
                         isOpen=True) for name, (loc, level) in things.items()]
    return build_environment("urn:e:K", nodes, knowledge)


def cup_on(name: str, saucer: str, level=None) -> InstanceVariation:
    properties = [PropertyVariation((KG.location, KG.reference), MatchedReference(URIRef(G + saucer))),
                  PropertyVariation((KG.location, KG.relation), Fixed(KG.OnTop))]
    if level is not None:
        properties.append(PropertyVariation(KG.contentLevel, level))
    return InstanceVariation(iri=URIRef(G + name), concept=ConceptVariation(KG.Cup),
                             properties=tuple(properties))


def saucer(name: str, level=None) -> InstanceVariation:
    properties = () if level is None else (PropertyVariation(KG.contentLevel, level),)
    return InstanceVariation(iri=URIRef(G + name), concept=ConceptVariation(KG.Bowl), properties=properties)


def document(knowledge, *parts):
    goal = EnvironmentVariation(URIRef(G + "Goal"), CollectionTypeA(list(parts)))
    return goal_from_graph(goal_to_graph(goal), knowledge)


CASES = {
    "a cup onto a saucer": ({"C1": (on("T", "0.6"), "0")}, None,
                            lambda: (cup_on("Cup", "Saucer"), saucer("Saucer"))),
    "a cup already on one": ({"C1": (on("T", "0.6"), "0"), "C2": (on("S2"), "0")}, None,
                             lambda: (cup_on("Cup", "Saucer"), saucer("Saucer"))),
    "the tea cup on a saucer: pour or carry": (
        {"C1": (on("T", "0.6"), "0.25"), "C2": (on("S1"), "0")}, None,
        lambda: (cup_on("Cup", "Saucer", TEA), saucer("Saucer"))),
    "two cups on two saucers": (
        {"C1": (on("S1"), "0"), "C2": (on("T", "0.6"), "0")}, None,
        lambda: (cup_on("CupA", "A"), saucer("A"), cup_on("CupB", "B"), saucer("B"))),
    "a cup on an empty saucer": (
        {"C1": (on("S1"), "0"), "C2": (on("T", "0.6"), "0.1")},
        {"S1": (on("T", "-0.3"), "0.1"), "S2": (on("T", "0.3"), "0.4")},
        lambda: (cup_on("Cup", "Saucer"), saucer("Saucer", closed("0", "0.05")))),
}


@pytest.mark.parametrize("name", CASES)
def test_pairing_and_moves_are_optimal_and_verified(knowledge, name):
    cups, saucers, parts = CASES[name]
    env = tableware(knowledge, cups, saucers)
    doc = document(knowledge, *parts())
    best = optimum_related(env, doc, knowledge)
    assert best is not None
    for metric in ("steps", "duration"):
        result = plan(env, doc, knowledge, metric=metric)
        assert result.status in (PlanStatus.PLANNED, PlanStatus.SATISFIED) and result.verified
        assert check(apply_plan(env, result.steps), doc, knowledge).satisfied
        if metric == "steps":
            assert len(result.steps) == best, [s.describe() for s in result.steps]


@st.composite
def random_tableware(draw):
    """One or two cups, each on the table or on its own saucer, at levels 0, 0.1 or 0.25 L;
    saucers holding 0 or 0.1 L; one of the goals above."""
    places = [on("T", "0.6"), on("T", "0.9"), on("S1"), on("S2")]
    count = draw(st.integers(1, 2))
    chosen = draw(st.lists(st.sampled_from(range(len(places))), min_size=count, max_size=count, unique=True))
    cups = {f"C{i + 1}": (places[j], draw(st.sampled_from(["0", "0.1", "0.25"])))
            for i, j in enumerate(chosen)}
    saucers = {name: (on("T", x), draw(st.sampled_from(["0", "0.1"])))
               for name, x in (("S1", "-0.3"), ("S2", "0.3"))}
    return cups, saucers, draw(st.sampled_from(sorted(CASES)))


@settings(max_examples=12, deadline=None, derandomize=True,
          suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(case=random_tableware())
def test_random_tableware_agrees_with_brute_force(knowledge, case):
    """Status and fewest steps as `optimum_related` finds them over every pairing."""
    cups, saucers, name = case
    env = tableware(knowledge, cups, saucers)
    doc = document(knowledge, *CASES[name][2]())
    best = optimum_related(env, doc, knowledge)
    result = plan(env, doc, knowledge)
    if best is None:
        assert result.status is PlanStatus.UNREACHABLE or len(result.steps) > 2
    else:
        expected = PlanStatus.SATISFIED if best == 0 else PlanStatus.PLANNED
        assert result.status is expected and len(result.steps) == best, \
            (result.explanation, [s.describe() for s in result.steps])
        assert check(apply_plan(env, result.steps), doc, knowledge).satisfied


def test_the_nearer_saucer_is_quicker(knowledge):
    """Both saucers are free: one carry either way, but the nearer one takes less time."""
    env = tableware(knowledge, {"C1": (on("T", "0.6"), "0")})
    doc = document(knowledge, cup_on("Cup", "Saucer"), saucer("Saucer"))
    (step,) = plan(env, doc, knowledge, metric="duration").steps
    assert "onto S2" in step.describe()


def test_no_saucer_at_all_is_proven_unreachable(tmp_path, knowledge):
    env = tableware(knowledge, {"C1": (on("T", "0.6"), "0")}, saucers={})
    doc = document(knowledge, cup_on("Cup", "Saucer"), saucer("Saucer"))
    result = plan(env, doc, knowledge)
    assert result.status is PlanStatus.UNREACHABLE and result.proven
    env_path, goal_path = tmp_path / "env.ttl", tmp_path / "goal.ttl"
    env.write(env_path, knowledge)
    goal_to_graph(doc.goal).serialize(goal_path, format="turtle")
    code, out, _ = run_cli("plan", env_path, goal_path)
    assert code == 1 and "Bowl" in out


def test_plans_for_relations_are_inside_the_fragment(knowledge):
    """The carry sets the reference and how the cup stands on it: the search is complete, its
    plan the cheapest, and a cup on the right saucer but inside it (not on top) is moved."""
    doc = document(knowledge, cup_on("Cup", "Saucer"), saucer("Saucer"))
    result = plan(tableware(knowledge, {"C1": (on("T", "0.6"), "0")}), doc, knowledge)
    assert result.fallback is None and result.status is PlanStatus.PLANNED
    inside = on("S1")
    inside = Node(inside.id, inside.types, {**inside.values, KG.relation: (KG.Inside,)})
    env = tableware(knowledge, {"C1": (inside, "0")}, {"S1": (on("T", "-0.3"), "0")})
    (step,) = plan(env, doc, knowledge).steps
    assert "C1 onto S1" in step.describe()


def every_cup_on(table_part: str) -> Universal:
    """Every cup stands on the entity matched to `table_part` (a universal anchored to it)."""
    requirement = InstanceVariation(properties=(
        PropertyVariation((KG.location, KG.reference), MatchedReference(URIRef(G + table_part))),
        PropertyVariation((KG.location, KG.relation), Fixed(KG.OnTop))))
    return Universal(InstanceVariation(concept=ConceptVariation(KG.Cup)), requirement)


@pytest.mark.parametrize("cups, steps", [
    ({"C1": ("T1", "0.3"), "C2": ("T2", "0.2"), "C3": ("T1", "-0.3")}, 1),
    ({"C1": ("T1", "0.3"), "C2": ("T2", "0.3"), "C3": ("T2", "-0.3"), "C4": ("T1", "-0.3")}, 2),
    ({"C1": ("T2", "0.3"), "C2": ("T2", "-0.3")}, 0),
])
def test_every_cup_on_the_matched_table(knowledge, cups, steps):
    """The universal anchored to a part (BDDL's `exists ?t (forall ?c (ontop ?c ?t))`): the
    planner's goal test is the check's, so it picks the table most cups already stand on and
    carries the others there."""
    nodes = [entity(f"urn:e:{t}", KG.Table, width="2", depth="1") for t in ("T1", "T2")]
    nodes += [entity(f"urn:e:{c}", KG.Cup, location=on(t, x), contentVolume="0.3", contentLevel="0",
                     isOpen=True) for c, (t, x) in cups.items()]
    env = build_environment("urn:e:K", nodes, knowledge)
    table = InstanceVariation(iri=URIRef(G + "Table"), concept=ConceptVariation(KG.Table))
    goal = EnvironmentVariation(URIRef(G + "Goal"), CollectionTypeA([table]),
                                parts=(every_cup_on("Table"),))
    doc = goal_from_graph(goal_to_graph(goal), knowledge)
    result = plan(env, doc, knowledge)
    assert result.status is (PlanStatus.SATISFIED if steps == 0 else PlanStatus.PLANNED), result.explanation
    assert len(result.steps) == steps and (steps == 0 or result.verified)
    after = apply_plan(env, result.steps)
    assert check(after, doc, knowledge).satisfied
    references = {after.entities[URIRef(f"urn:e:{c}")].values_at((KG.location, KG.reference))[0]
                  for c in cups}
    assert len(references) == 1  # every cup on one table


def test_a_relation_beside_a_counted_part(knowledge):
    """A cup on the saucer, and at least two other cups with tea: the pairing, the counted
    part's distinct entities and the move are chosen together (one carry: C3 onto a saucer)."""
    from kgoal.variations.quantifiers import CountedPart

    cups = {"C1": (on("T", "0.6"), "0.25"), "C2": (on("T", "0.9"), "0.25"), "C3": (on("T", "-0.6"), "0")}
    env = tableware(knowledge, cups)
    tea = InstanceVariation(iri=URIRef(G + "Tea"), concept=ConceptVariation(KG.Cup),
                            properties=(PropertyVariation(KG.contentLevel, TEA),))
    parts = CollectionTypeA([cup_on("Cup", "Saucer"), saucer("Saucer")])
    goal = EnvironmentVariation(URIRef(G + "Goal"), parts, parts=(CountedPart(tea, 2),))
    doc = goal_from_graph(goal_to_graph(goal), knowledge)
    result = plan(env, doc, knowledge)
    assert result.status is PlanStatus.PLANNED and result.verified, result.explanation
    assert len(result.steps) == 1
    assert URIRef("urn:e:C3") in [v for _, v in result.steps[0].arguments]
    assert check(apply_plan(env, result.steps), doc, knowledge).satisfied
