"""The variation algebra against brute force, its SHACL form both ways, and pyshacl's verdicts."""

from __future__ import annotations

from decimal import Decimal

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from rdflib import BNode, Graph, Literal, URIRef
from rdflib.namespace import RDF, SH, XSD

from kgoal.model.errors import VariationError
from kgoal.model.terms import KG
from kgoal.rdf.shacl import read_variation, write_variation
from kgoal.variations.algebra import (
    ConceptVariation,
    Empty,
    FiniteSet,
    Fixed,
    Intersection,
    Interval,
    Negation,
    Union,
    WholeDomain,
    closed,
    open_interval,
)
from kgoal.variations.intervals import interval_set, normalize, signed_distance

# Bounds and samples on a grid of tenths, with midpoints, so every boundary case is sampled.
BOUNDS = [Decimal(n) / 10 for n in range(0, 11)]
SAMPLES = sorted({Decimal(n) / 20 for n in range(-4, 25)})

bound = st.sampled_from(BOUNDS)


@st.composite
def intervals(draw):
    lower = draw(st.one_of(st.none(), bound))
    upper = draw(st.none() if lower is None else st.one_of(st.none(), bound))
    if lower is None and upper is None:
        upper = draw(bound)
    return Interval(lower, upper, draw(st.booleans()), draw(st.booleans()))


leaves = st.one_of(
    intervals(),
    bound.map(Fixed),
    st.lists(bound, max_size=4).map(FiniteSet),
    st.just(Empty()),
    st.just(WholeDomain()),
)
variations = st.recursive(
    leaves,
    lambda inner: st.one_of(
        st.lists(inner, min_size=1, max_size=3).map(Union),
        st.lists(inner, min_size=1, max_size=3).map(Intersection),
        inner.map(Negation),
    ),
    max_leaves=6,
)


def members(v) -> frozenset:
    """Brute force: the set of samples in v, from the set semantics of each kind."""
    everything = frozenset(SAMPLES)
    if isinstance(v, Empty):
        return frozenset()
    if isinstance(v, WholeDomain):
        return everything
    if isinstance(v, Fixed):
        return frozenset(s for s in SAMPLES if s == v.value)
    if isinstance(v, FiniteSet):
        return frozenset(s for s in SAMPLES if s in v.values)
    if isinstance(v, Interval):
        def ok(s):
            lo = v.lower is None or (s >= v.lower if v.lower_closed else s > v.lower)
            hi = v.upper is None or (s <= v.upper if v.upper_closed else s < v.upper)
            return lo and hi
        return frozenset(s for s in SAMPLES if ok(s))
    if isinstance(v, Union):
        return frozenset().union(*(members(p) for p in v.parts))
    if isinstance(v, Intersection):
        out = everything
        for p in v.parts:
            out &= members(p)
        return out
    if isinstance(v, Negation):
        return everything - members(v.part)
    raise AssertionError(v)


@given(variations)
def test_membership_equals_brute_force(v):
    expected = members(v)
    assert {s for s in SAMPLES if s in v} == expected


@given(variations)
def test_normal_form_has_the_same_members(v):
    canonical = normalize(v)
    assert {s for s in SAMPLES if s in canonical} == members(v)
    # canonical form is a fixed point and its parts are disjoint and sorted
    assert normalize(canonical) == canonical
    spans = interval_set(canonical).spans
    for a, b in zip(spans, spans[1:], strict=False):
        assert a.upper is not None and b.lower is not None and a.upper <= b.lower


@given(variations)
def test_shacl_round_trip_is_exact(v):
    graph = Graph()
    node = write_variation(graph, v)
    assert read_variation(graph, node) == v


@given(variations, st.sampled_from(SAMPLES))
def test_signed_distance_reaches_the_nearest_member(v, x):
    distance = signed_distance(x, v)
    if x in v:
        assert distance == 0
    elif distance is None:
        assert not members(v)
    else:
        # every sampled member is at least |distance| away; the target is a boundary of v
        assert all(abs(m - x) >= abs(distance) for m in members(v))


def test_paper_examples_normalise():
    assert normalize(Union([closed("0.1", "0.3"), closed("0.2", "0.5")])) == closed("0.1", "0.5")
    assert normalize(Intersection([closed(2, 5), closed(6, 9)])) == Empty()
    assert normalize(Intersection([closed(2, 5), closed(4, 9)])) == closed(4, 5)
    assert normalize(Negation(closed("0.28", "0.32"))) == Union(
        [Interval(None, "0.28", False, False), Interval("0.32", None, False, False)])
    assert normalize(Union([Interval(0, 1, True, False), closed(1, 2)])) == closed(0, 2)
    assert normalize(Union([open_interval(0, 1), open_interval(1, 2)])) == Union(
        [open_interval(0, 1), open_interval(1, 2)])
    assert normalize(FiniteSet([1])) == Fixed(Decimal(1))


def test_decimal_arithmetic_is_exact():
    assert Decimal("0.1") + Decimal("0.2") in Fixed(Decimal("0.3"))
    assert closed(0.1, 0.3).lower == Decimal("0.1")  # floats are read by their repr
    assert Decimal("0.3") in closed("0.28", "0.32")
    assert Decimal("0.28") not in Interval("0.28", "0.32", False, True)


def test_kinds_do_not_mix():
    assert True not in Fixed(Decimal(1))
    assert Decimal(1) not in Fixed(True)
    assert URIRef("urn:x") not in closed(0, 1)
    assert "0.5" not in closed(0, 1)


@pytest.mark.parametrize("bad", ["nan", "inf", float("nan"), True])
def test_bounds_must_be_finite_numbers(bad):
    with pytest.raises(VariationError):
        Interval(bad, 1)


def test_interval_unbounded_on_both_sides_is_refused():
    with pytest.raises(VariationError, match="whole domain"):
        Interval(None, None)


def test_interval_kinds_name_ontology_terms():
    assert closed(0, 1).kind == KG.ClosedIntervalVariation
    assert open_interval(0, 1).kind == KG.OpenIntervalVariation
    assert Interval(0, 1, False, True).kind == KG.LeftOpenIntervalVariation
    assert Interval(0, 1, True, False).kind == KG.RightOpenIntervalVariation
    assert Interval(0, None).kind == KG.UnboundedIntervalVariation


def test_concept_variations(knowledge):
    bowl = frozenset({KG.Bowl})
    assert ConceptVariation(KG.LiquidContainer).contains(bowl, knowledge)
    assert not ConceptVariation(KG.LiquidContainer, include_subconcepts=False).contains(bowl, knowledge)
    assert ConceptVariation([KG.Bowl, KG.Cup], include_subconcepts=False).contains(bowl, knowledge)
    assert ConceptVariation([KG.Mug, KG.Bowl]).kind == KG.ConceptSetVariation
    assert not ConceptVariation(KG.Mug).contains(frozenset({KG.Cup}), knowledge)
    assert ConceptVariation(KG.Cup).contains(frozenset({KG.Mug}), knowledge)
    assert Negation(ConceptVariation(KG.Cup)).contains(bowl, knowledge)


@pytest.mark.parametrize("variation", [
    ConceptVariation(KG.LiquidContainer),
    ConceptVariation(KG.Bowl, include_subconcepts=False),
    ConceptVariation([KG.Bowl, KG.Cup]),
    ConceptVariation([KG.Bowl, KG.Cup], include_subconcepts=False),
    Negation(ConceptVariation(KG.Cup)),
    Union([ConceptVariation(KG.Cup), ConceptVariation(KG.Bowl, include_subconcepts=False)]),
    Fixed(URIRef("https://w3id.org/kgoal#Milk")),
    Fixed(True),
    FiniteSet(["red", "green"]),
])
def test_non_numeric_round_trip(variation):
    graph = Graph()
    assert read_variation(graph, write_variation(graph, variation)) == variation


# --- pyshacl's verdict on the SHACL form equals the Python verdict -----------------------------

def _pyshacl_member(variation, value) -> bool:
    import pyshacl

    data = Graph()
    focus = URIRef("urn:kgoal:test:thing")
    data.add((focus, RDF.type, URIRef("urn:kgoal:test:Thing")))
    data.add((focus, KG.contentLevel, Literal(value, datatype=XSD.decimal)))
    shapes = Graph()
    shape = BNode()
    shapes.add((URIRef("urn:kgoal:test:Shape"), RDF.type, SH.NodeShape))
    shapes.add((URIRef("urn:kgoal:test:Shape"), SH.targetClass, URIRef("urn:kgoal:test:Thing")))
    shapes.add((URIRef("urn:kgoal:test:Shape"), SH.property, shape))
    shapes.add((shape, SH.path, KG.contentLevel))
    write_variation(shapes, variation, shape)
    conforms, _, _ = pyshacl.validate(data, shacl_graph=shapes, inference="none")
    return conforms


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(variations, st.sampled_from(SAMPLES))
def test_pyshacl_agrees_with_python(v, x):
    assert _pyshacl_member(v, x) == (x in v)


def test_unbounded_helpers():
    from kgoal.variations.algebra import at_least, at_most

    assert Decimal("0.5") in at_least("0.5") and Decimal("0.49") not in at_least("0.5")
    assert Decimal("-3") in at_most(0) and Decimal("0.01") not in at_most(0)
    assert normalize(Union([at_most(0), at_least(0)])) == WholeDomain()


def test_values_of_different_kinds_are_different_variations():
    from kgoal.variations.intervals import is_numeric

    assert Fixed(True) != Fixed(Decimal(1)) and FiniteSet([True]) != FiniteSet([Decimal(1)])
    assert Fixed(Decimal("1.0")) == Fixed(Decimal(1))
    assert is_numeric(Fixed(Decimal(1))) and not is_numeric(Fixed(True))  # a cache must not mix them
    assert Fixed(URIRef("urn:x")) != Fixed("urn:x")
