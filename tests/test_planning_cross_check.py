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

The second half widens this to goals of every variation kind the planner supports (intervals
closed, open, half-open and unbounded, unions, intersections, negations, finite sets, fixed
values; concept variations exact, with subconcepts and sets; a specific entity; isOpen fixed;
a zone; a clean spoon) and user skills of all seven effect forms, each form with another or
alone: joint, Kairos and the breadth-first oracle answer each problem, seeded and bounded
(`derandomize`, a few examples per form).
"""

from __future__ import annotations

import importlib.util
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
    BoxZone,
    CollectionTypeA,
    ConceptVariation,
    EnvironmentVariation,
    FiniteSet,
    Fixed,
    InstanceVariation,
    Intersection,
    Interval,
    Negation,
    PropertyVariation,
    Union,
    closed,
)
from kgoal.variations.intervals import interval_set

GRID = Decimal("0.05")  # litres
CAPACITY = 6  # grid units: 0.3 L cups
DEPTH = 3  # steps the oracle searches

# the user skills, one of each effect form (test_planning_effects declares them)
FORMS = {"tap": "increase only", "drain": "decrease only", "ladle": "transfer",
         "empty": "assignment to a constant", "fill to": "assignment to a parameter",
         "slide": "relocation", "wipe": "side effect"}
USER = ("tap", "drain", "empty", "fill to")  # those the first oracle models


@pytest.fixture(scope="module")
def modules(tmp_path_factory):
    folder = tmp_path_factory.mktemp("cross")
    out = {}
    for name, form in FORMS.items():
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


# ---- every variation kind, every effect form: joint, Kairos and breadth-first search together ----
#
# Three containers of three concepts (a cup, a mug, which is a cup, and a bowl), each open or
# closed, a spoon that is clean or dirty and a rag; goals of one or two variations, each with a
# concept variation (exact, with subconcepts, a set, or none), sometimes a specific entity, a
# level of any numeric kind, sometimes isOpen fixed, sometimes a zone on the table; and a
# spoon that must be clean. The skills: the built-in ones (pour, open, pick and place, scoop,
# which dirties the spoon) and up to two user skills of the seven effect forms. The oracle's
# state is what the goal can see: levels on the grid, which containers are open, which stand
# in the zone, whether the spoon is dirty.

KINDS_OF_CONTAINER = (KG.Cup, KG.Mug, KG.Bowl)
ZONE_X = (Decimal("0.6"), Decimal("0.8"))  # the zone: a box on the table, away from where things stand
SPOON = URIRef("urn:x:S")
JOINT_STATES, JOINT_SECONDS = 400, 5.0  # the joint search's budget here
COVERED: set = set()  # (joint's status, Kairos's, the user forms) of every example, for the last test


def _grid_friendly(variation) -> bool:
    """Every stretch of levels the variation admits in a container has a grid level that a plan
    on the grid can land on, as far inside an open bound as a millilitre is (so the oracle's
    grid loses no plan): an open end only on a stretch at least two grid steps wide."""
    from kgoal.variations.intervals import IntervalSet, Span

    within = interval_set(variation).intersection(
        IntervalSet.of([Span(Decimal(0), GRID * CAPACITY, True, True)]))
    for span in within.spans:
        opened = not (span.lower_closed and span.upper_closed)
        if opened and span.upper - span.lower < 2 * GRID:
            return False
    return True


def _grid_interval(draw):
    low = draw(st.integers(0, CAPACITY))
    high = draw(st.integers(low, CAPACITY))
    lower, upper = GRID * low, GRID * high
    kind = draw(st.sampled_from(["closed", "open", "half-open", "half-open left", "at least",
                                 "above", "at most", "below"]))
    return {"closed": lambda: Interval(lower, upper, True, True),
            "open": lambda: Interval(lower, upper, False, False),
            "half-open": lambda: Interval(lower, upper, True, False),
            "half-open left": lambda: Interval(lower, upper, False, True),
            "at least": lambda: Interval(lower, None, True, False),
            "above": lambda: Interval(lower, None, False, False),
            "at most": lambda: Interval(None, upper, False, True),
            "below": lambda: Interval(None, upper, False, False)}[kind]()


def _level_variation(draw):
    kind = draw(st.sampled_from(["interval", "union", "intersection", "negation", "finite set",
                                 "fixed"]))
    if kind == "interval":
        return _grid_interval(draw)
    if kind == "union":
        return Union([_grid_interval(draw), _grid_interval(draw)])
    if kind == "intersection":
        return Intersection([_grid_interval(draw), _grid_interval(draw)])
    if kind == "negation":
        return Negation(_grid_interval(draw))
    if kind == "finite set":
        return FiniteSet([GRID * k for k in draw(st.sets(st.integers(0, CAPACITY), min_size=1, max_size=3))])
    return Fixed(GRID * draw(st.integers(0, CAPACITY)))


def _concept(draw):
    kind = draw(st.sampled_from(["with subconcepts", "exact", "set"]))
    if kind == "set":
        return ConceptVariation(draw(st.sets(st.sampled_from(KINDS_OF_CONTAINER), min_size=2, max_size=2)))
    return ConceptVariation(draw(st.sampled_from((KG.Cup, KG.LiquidContainer, KG.Bowl))),
                            include_subconcepts=kind == "with subconcepts")


@st.composite
def every_kind(draw):
    levels = tuple(draw(st.lists(st.integers(0, CAPACITY), min_size=3, max_size=3)))
    opened = tuple(draw(st.lists(st.booleans(), min_size=3, max_size=3)))
    dirty = draw(st.booleans())
    variations = []
    zone_used = False
    for _ in range(draw(st.integers(1, 2))):
        properties = []
        if draw(st.integers(0, 9)) < 9:
            level = _level_variation(draw)
            if not _grid_friendly(level):
                level = _grid_interval(draw)
                if not _grid_friendly(level):
                    level = Fixed(GRID * draw(st.integers(0, CAPACITY)))
            properties.append(PropertyVariation(KG.contentLevel, level))
        if not properties or draw(st.integers(0, 3)) == 0:
            properties.append(PropertyVariation(KG.isOpen, Fixed(draw(st.booleans()))))
        if not zone_used and draw(st.integers(0, 4)) == 0:
            zone_used = True
            properties.append(PropertyVariation(KG.location, BoxZone(URIRef("urn:x:T"), x=closed(*ZONE_X))))
        entity = URIRef(f"urn:x:C{draw(st.integers(0, 2))}") if draw(st.integers(0, 4)) == 0 else None
        variations.append((_concept(draw), entity, tuple(properties)))
    spoon_clean = draw(st.integers(0, 4)) == 0
    return levels, opened, dirty, tuple(variations), spoon_clean


def _every_kind_kitchen(knowledge, levels, opened, dirty):
    nodes = [entity("urn:x:T", KG.Table, width="2.0", depth="1.0", height="0.75")]
    nodes += [entity(f"urn:x:C{i}", concept, contentVolume=str(GRID * CAPACITY), contentLevel=str(GRID * lv),
                     isOpen=is_open, location=location("urn:x:T", x=Decimal(i) / 10))
              for i, (concept, lv, is_open)
              in enumerate(zip(KINDS_OF_CONTAINER, levels, opened, strict=True))]
    nodes += [entity(str(SPOON), KG.Spoon, isDirty=dirty, location=location("urn:x:T", x="0.4")),
              entity("urn:x:R", KG.Utensil, isDirty=False, location=location("urn:x:T", x="0.5"))]
    return build_environment("urn:x:env", nodes, knowledge)


def _every_kind_goal(knowledge, variations, spoon_clean):
    elements = [InstanceVariation(iri=URIRef(f"urn:x:V{i}"), concept=concept, entity=pinned, properties=props)
                for i, (concept, pinned, props) in enumerate(variations)]
    if spoon_clean:
        elements.append(InstanceVariation(iri=URIRef("urn:x:Clean"), concept=ConceptVariation(KG.Spoon),
                                          properties=(PropertyVariation(KG.isDirty, Fixed(False)),)))
    graph = goal_to_graph(EnvironmentVariation(URIRef("urn:x:G"), CollectionTypeA(elements)))
    return goal_from_graph(graph, knowledge)


class Oracle:
    """Breadth-first search over what the goal sees, with every amount on the grid."""

    def __init__(self, env, doc, knowledge, skills):
        self.skills = skills
        self.variations = doc.goal.instance_variations
        self.nodes = [env.entities[URIRef(f"urn:x:C{i}")] for i in range(3)]
        self.spoon = env.entities[SPOON]
        self.zone_wanted = any(p.path == (KG.location,) for v in self.variations for p in v.properties)
        # which (variation, container) pairs concept and entity allow
        self.admits = [[(v.entity is None or v.entity == n.id)
                        and (v.concept is None or v.concept.contains(n.types, knowledge)) for n in self.nodes]
                       for v in self.variations]
        self.spoon_variation = [v.concept is not None and v.concept.contains(self.spoon.types, knowledge)
                                for v in self.variations]

    def _holds(self, variation, level, is_open, inside) -> bool:
        for prop in variation.properties:
            if prop.path == (KG.contentLevel,):
                ok = prop.variation.contains(GRID * level)
            elif prop.path == (KG.isOpen,):
                ok = prop.variation.contains(is_open)
            else:
                ok = inside
            if not ok:
                return False
        return True

    def meets(self, state) -> bool:
        levels, opened, inside, dirty = state
        choices = []
        for i, variation in enumerate(self.variations):
            row = [c for c in range(3) if self.admits[i][c]
                   and self._holds(variation, levels[c], opened[c], inside[c])]
            if self.spoon_variation[i] and not dirty and all(
                    p.path == (KG.isDirty,) for p in variation.properties):
                row.append("spoon")
            choices.append(row)
        return any(len(set(pick)) == len(pick) for pick in itertools.product(*choices))

    def moves(self, state):
        levels, opened, inside, dirty = state
        skills = self.skills

        def with_level(c, k):
            return tuple(k if j == c else lv for j, lv in enumerate(levels)), opened, inside, dirty

        for s, t in itertools.permutations(range(3), 2):
            for k in range(1, min(levels[s], CAPACITY - levels[t]) + 1):
                moved = tuple(lv - k if j == s else lv + k if j == t else lv for j, lv in enumerate(levels))
                if opened[s] and opened[t]:
                    yield moved, opened, inside, dirty  # pouring
                    yield moved, opened, inside, True  # scooping dirties the spoon
                if "ladle" in skills:
                    yield moved, opened, inside, dirty
        for c in range(3):
            if not opened[c]:
                yield levels, tuple(True if j == c else o for j, o in enumerate(opened)), inside, dirty
            if self.zone_wanted and not inside[c]:  # pick and place (and sliding) carry it in
                yield levels, opened, tuple(True if j == c else z for j, z in enumerate(inside)), dirty
            if "tap" in skills:
                yield from (with_level(c, levels[c] + k) for k in range(1, CAPACITY - levels[c] + 1))
            if "drain" in skills:
                yield from (with_level(c, levels[c] - k) for k in range(1, levels[c] + 1))
            if "empty" in skills and levels[c]:
                yield with_level(c, 0)
            if "fill to" in skills:
                yield from (with_level(c, k) for k in range(CAPACITY + 1) if k != levels[c])
        if "wipe" in skills and dirty:
            yield levels, opened, inside, False

    def fewest_steps(self, start, depth: int) -> int | None:
        frontier, seen = [start], {start}
        for steps in range(depth + 1):
            if any(self.meets(s) for s in frontier):
                return steps
            if steps == depth:
                return None
            frontier = [n for s in frontier for n in self.moves(s) if not (n in seen or seen.add(n))]
        return None


@pytest.mark.parametrize("form", [None, *FORMS])
@settings(max_examples=9, deadline=None, derandomize=True,
          suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow])
@given(problem=every_kind(), other=st.sampled_from([None, *FORMS]))
def test_every_variation_kind_and_effect_form_joint_kairos_and_breadth_first_agree(modules, form,
                                                                                  problem, other):
    """Each user form (with another one, or alone), and none: the same answers."""
    from kgoal.planning.fragment import outside_joint
    from kgoal.planning.skills import load_skills

    levels, opened, dirty, variations, spoon_clean = problem
    skills = frozenset(f for f in (form, other) if f is not None)
    knowledge = load_knowledge([modules[s] for s in sorted(skills)])
    env = _every_kind_kitchen(knowledge, levels, opened, dirty)
    doc = _every_kind_goal(knowledge, variations, spoon_clean)
    # the joint search itself is what is checked here, not the fallback
    assert outside_joint(env, doc.goal.instance_variations, knowledge, load_skills(knowledge).values()) == ()
    depth = 3 if len(skills) <= 1 else 2
    oracle = Oracle(env, doc, knowledge, skills)
    best = oracle.fewest_steps((levels, opened, (False,) * 3, dirty), depth)
    # bounded: where the oracle finds a plan it is a few steps long, found in a few states
    joint = plan(env, doc, knowledge, max_expansions=JOINT_STATES, timeout=JOINT_SECONDS)
    if best is None:
        assert joint.status is PlanStatus.UNREACHABLE or len(joint.steps) > depth, \
            [s.describe() for s in joint.steps]
    else:
        assert joint.status is (PlanStatus.SATISFIED if best == 0 else PlanStatus.PLANNED), joint.explanation
        assert len(joint.steps) == best and joint.verified is True, [s.describe() for s in joint.steps]
    if importlib.util.find_spec("up_kairos") is None:
        return
    kairos = plan(env, doc, knowledge, strategy="kairos", timeout=10)
    COVERED.add((joint.status, kairos.status, *sorted(skills)))
    if kairos.status is PlanStatus.PLANNED:
        assert kairos.verified is True and joint.status is PlanStatus.PLANNED and joint.cost <= kairos.cost
    elif oracle.zone_wanted:  # pick-and-place is left out of Kairos's encoding: no plan, no proof
        assert kairos.proven is False
    elif not joint.gave_up:
        assert kairos.status is joint.status, (kairos.explanation, joint.explanation)



def test_the_cross_check_covers_every_status_and_form():
    """The examples above (same run, same order) planned and proved, with each user form."""
    if not COVERED:
        pytest.skip("runs after the cross-check, with Kairos installed")
    statuses = {c[0] for c in COVERED}
    assert {PlanStatus.PLANNED, PlanStatus.UNREACHABLE} <= statuses
    planned_forms = {f for c in COVERED if c[0] is PlanStatus.PLANNED for f in c[2:]}
    assert planned_forms == set(FORMS), set(FORMS) - planned_forms
