"""The assignment of goal parts to distinct entities under relations, against brute force:
every injective choice of entities (a part of capacity n takes n of them) on small random
problems."""

from __future__ import annotations

import itertools

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from kgoal.model.errors import VariationError
from kgoal.variations.assignment import AssignmentProblem, Link, minimal_conflict, solve
from kgoal.variations.matching import maximum_matching


def brute_force(problem: AssignmentProblem):
    """Every assignment, as {part: entities}, that meets all of `problem`'s links."""
    parts = list(problem.candidates)
    choices = [list(itertools.combinations(problem.candidates[p], problem.needs(p))) for p in parts]
    for pick in itertools.product(*choices):
        chosen = [e for group in pick for e in group]
        if len(set(chosen)) < len(chosen):
            continue
        by_part = dict(zip(parts, pick, strict=True))
        if all(link.allows(a, by_part[link.target][0]) for link in problem.links
               for a in by_part[link.source]):
            yield by_part


def meets(problem: AssignmentProblem, found: dict) -> bool:
    chosen = [e for group in found.values() for e in group]
    return (len(set(chosen)) == len(chosen)
            and all(len(found[p]) == problem.needs(p) and set(found[p]) <= set(problem.candidates[p])
                    for p in problem.candidates)
            and all(link.allows(a, found[link.target][0]) for link in problem.links
                    for a in found[link.source]))


@st.composite
def problems(draw, max_parts=4, max_entities=6):
    entities = [f"e{i}" for i in range(draw(st.integers(0, max_entities)))]
    parts = [f"p{i}" for i in range(draw(st.integers(1, max_parts)))]
    candidates = {p: [e for e in entities if draw(st.booleans())] for p in parts}
    capacity = {p: draw(st.sampled_from([1, 1, 1, 2])) for p in parts}
    links = []
    for _ in range(draw(st.integers(0, 3))):
        if len(parts) < 2:
            break
        source, target = draw(st.permutations(parts))[:2]
        capacity[target] = 1
        pairs = frozenset((a, b) for a in entities for b in entities if a != b and draw(st.booleans()))
        links.append(Link(source, target, lambda a, b, pairs=pairs: (a, b) in pairs))
    return AssignmentProblem(candidates, tuple(links), capacity)


@settings(max_examples=400, deadline=None)
@given(problems())
def test_solve_agrees_with_brute_force(problem):
    found = solve(problem)
    exists = next(brute_force(problem), None) is not None
    assert (found is not None) == exists
    if found is not None:
        assert meets(problem, found)


@settings(max_examples=200, deadline=None)
@given(problems())
def test_minimal_conflict_is_minimal(problem):
    conflict = minimal_conflict(problem)
    unlinked = problem.without(problem.links)
    if solve(problem) is not None or next(brute_force(unlinked), None) is None:
        assert conflict == ()
        return
    assert conflict
    restricted = AssignmentProblem(problem.candidates, conflict, problem.capacity)
    assert next(brute_force(restricted), None) is None
    for link in conflict:
        fewer = AssignmentProblem(problem.candidates, tuple(lk for lk in conflict if lk is not link),
                                  problem.capacity)
        assert next(brute_force(fewer), None) is not None


@settings(max_examples=200, deadline=None)
@given(problems())
def test_without_links_it_is_the_matching(problem):
    """No relation: the bipartite matching decides, as it did before relations existed."""
    plain = AssignmentProblem(problem.candidates)
    found = solve(plain)
    matching = maximum_matching(plain.candidates)
    assert (found is not None) == (len(matching) == len(plain.candidates))
    if found is not None:
        assert found == {p: (e,) for p, e in matching.items()}


def test_a_relation_changes_which_entity_is_chosen():
    """The matching alone would give the cup part C1 (first in order); only C2 stands on S."""
    problem = AssignmentProblem({"cup": ["C1", "C2"], "saucer": ["S"]},
                                (Link("cup", "saucer", lambda a, b: (a, b) == ("C2", "S")),))
    assert solve(problem) == {"cup": ("C2",), "saucer": ("S",)}


def test_the_minimal_conflict_leaves_out_a_relation_that_can_hold():
    near = Link("cup", "bowl", lambda a, b: True)
    on = Link("cup", "saucer", lambda a, b: False)
    problem = AssignmentProblem({"cup": ["C"], "bowl": ["B"], "saucer": ["S"]}, (near, on))
    assert minimal_conflict(problem) == (on,)


def test_several_entities_of_one_part_each_meet_the_relation():
    on = Link("cups", "tray", lambda a, b: a in ("C1", "C3") and b == "T")
    problem = AssignmentProblem({"cups": ["C1", "C2", "C3"], "tray": ["T"]}, (on,), {"cups": 2})
    assert solve(problem) == {"cups": ("C1", "C3"), "tray": ("T",)}


@pytest.mark.parametrize(("links", "capacity", "message"), [
    ((Link("a", "a", lambda a, b: True),), None, "related to itself"),
    ((Link("a", "b", lambda a, b: True),), {"b": 2}, "needs 2 entities"),
    ((Link("a", "z", lambda a, b: True),), None, "no candidates list"),
])
def test_bad_problems_are_refused(links, capacity, message):
    with pytest.raises(VariationError, match=message):
        AssignmentProblem({"a": ["x"], "b": ["y"]}, links, capacity)
