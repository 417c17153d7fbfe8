"""The variation extension point: a kind defined only here is read, checked, explained and written.

`WithinTolerance` ("a number within a tolerance of a target") lives in this module and nowhere
else. Registering it is all it takes for goal files to use `ex:target` / `ex:tolerance`, for the
native engine to check it, for the reasons tree to explain it and for goals to be written back.
It also writes the bounds it implies, so pyshacl (which ignores `ex:` parameters) agrees.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from decimal import Decimal

import pytest
from helpers import ENV_NS, KITCHEN_ENV, run_cli
from rdflib import Graph, Namespace, URIRef

from kgoal.check.engines import NativeEngine, PyShaclEngine
from kgoal.check.verdict import check
from kgoal.model.errors import GoalFormatError, VariationError
from kgoal.rdf.goals import goal_to_graph, read_goal
from kgoal.rdf.shacl import read_variation, write_variation
from kgoal.variations.algebra import KINDS, ShaclForm, Variation
from kgoal.variations.bounds import BOUND_PARAMETERS, admitted, bounds_of
from kgoal.variations.comparison import Why, boolean
from kgoal.variations.intervals import IntervalSet, Span, normalize, signed_distance
from kgoal.variations.values import as_decimal, is_number, show

EX = Namespace("https://example.org/tolerance#")


def _read(reader, node) -> list[Variation]:
    target, tolerance = reader.number(node, EX.target), reader.number(node, EX.tolerance)
    if target is None or tolerance is None:
        reader.fail("a tolerance variation needs ex:target and ex:tolerance", EX.target)
    return [WithinTolerance(target, tolerance)]


@dataclass(frozen=True)
class WithinTolerance(Variation):
    """ex:ToleranceVariation — numbers at most `tolerance` away from `target`."""

    target: Decimal
    tolerance: Decimal
    kind = EX.ToleranceVariation
    # Owns its two parameters and takes the implied bounds it also writes from the interval kind.
    shacl_forms = (ShaclForm((EX.target, EX.tolerance), _read, claims=BOUND_PARAMETERS),)

    def __post_init__(self):
        object.__setattr__(self, "target", as_decimal(self.target, "target"))
        object.__setattr__(self, "tolerance", as_decimal(self.tolerance, "tolerance"))

    @property
    def bounds(self):
        return bounds_of(self.target - self.tolerance, self.target + self.tolerance, True, True)

    def contains(self, value, knowledge=None) -> bool:
        return is_number(value) and abs(value - self.target) <= self.tolerance

    def spans(self) -> IntervalSet:
        return IntervalSet.of([Span(self.target - self.tolerance, self.target + self.tolerance,
                                    True, True)])

    def describe(self) -> str:
        return f"{self.target} ± {self.tolerance}"

    def why(self, value, holds, knowledge) -> Why:
        if not is_number(value):
            return Why(message=f"{show(value)} is not a number")
        return Why((boolean("LessEqual", holds, distance=abs(value - self.target),
                            tolerance=self.tolerance),))

    def components(self, value, knowledge):
        return tuple(b.component for b in self.bounds if not is_number(value) or not b.admits(value))

    def write_shacl(self, sink, node) -> None:
        sink.add(node, EX.target, sink.term(self.target))
        sink.add(node, EX.tolerance, sink.term(self.tolerance))
        for bound in self.bounds:
            sink.add(node, bound.parameter, sink.term(bound.value))


@pytest.fixture
def tolerance_kind():
    with KINDS.registered(WithinTolerance):
        yield WithinTolerance
    assert not KINDS.knows(WithinTolerance)


GOAL = """@prefix sh: <http://www.w3.org/ns/shacl#> .
@prefix kg: <https://w3id.org/kgoal#> .
@prefix ex: <https://example.org/tolerance#> .
ex:Goal a sh:NodeShape, kg:Goal ; sh:targetClass kg:Environment ;
    sh:property [ sh:path kg:hasEntity ; sh:qualifiedValueShape ex:V ; sh:qualifiedMinCount 1 ] .
ex:V a sh:NodeShape, kg:InstanceVariation ; sh:class kg:{concept} ;
    sh:property [ sh:path kg:contentLevel ; sh:minCount 1 ; ex:target {target} ; ex:tolerance 0.02 ] .
"""


def goal_file(tmp_path, concept: str, target: str):
    path = tmp_path / "goal.ttl"
    path.write_text(GOAL.format(concept=concept, target=target))
    return path


def test_read_from_a_goal_file_and_checked(tmp_path, knowledge, kitchen, tolerance_kind):
    doc = read_goal(goal_file(tmp_path, "Cup", "0.11"), knowledge)
    (cup,) = doc.goal.instance_variations
    assert cup.properties[0].variation == WithinTolerance(Decimal("0.11"), Decimal("0.02"))
    result = check(kitchen, doc, knowledge)
    assert result.satisfied
    assert result.assignment == {str(EX.V): ENV_NS + "C1"}  # C1 holds 0.10, C2 holds 0.0


def test_explained_down_to_the_failing_comparison(tmp_path, knowledge, kitchen, tolerance_kind):
    doc = read_goal(goal_file(tmp_path, "Bowl", "0.3"), knowledge)
    result = check(kitchen, doc, knowledge)
    assert not result.satisfied and result.assignment == {str(EX.V): None}
    (level,) = [c for c in result.reasons.walk() if c.kind == "WithinTolerance"]
    assert not level.holds and level.value == Decimal("0.10")
    assert level.distance == Decimal("0.18")  # up to 0.28, the nearest member
    (failing,) = level.failing()
    assert failing.kind == "LessEqual"
    assert dict(failing.arguments) == {"distance": Decimal("0.20"), "tolerance": Decimal("0.02")}
    assert "0.10 is not in 0.3 ± 0.02" in level.message
    code, out, _ = run_cli("check", KITCHEN_ENV, goal_file(tmp_path, "Bowl", "0.3"), "--json")
    assert code == 1 and "LessEqual(distance=0.20, tolerance=0.02) is false" in out
    assert json.loads(out)["variations"][0]["description"].endswith("contentLevel ∈ 0.3 ± 0.02")


def test_written_back_and_checked_alike_by_pyshacl(tmp_path, knowledge, kitchen, tolerance_kind):
    doc = read_goal(goal_file(tmp_path, "Bowl", "0.3"), knowledge)
    graph = goal_to_graph(doc.goal)
    assert (None, EX.tolerance, None) in graph
    path = tmp_path / "written.ttl"
    graph.serialize(path, format="turtle")
    again = read_goal(path, knowledge)
    assert again.goal == doc.goal
    native = check(kitchen, again, knowledge, NativeEngine(complete=True))
    reference = check(kitchen, again, knowledge, PyShaclEngine())
    assert native.report.keys() == reference.report.keys()
    assert native.assignment == reference.assignment


def test_the_algebra_treats_it_as_any_numeric_kind(tolerance_kind):
    variation = WithinTolerance("0.3", "0.02")
    graph = Graph()
    assert read_variation(graph, write_variation(graph, variation)) == variation
    assert normalize(variation) == normalize(WithinTolerance("0.30", "0.020"))
    assert signed_distance(Decimal("0.5"), variation) == Decimal("-0.18")
    assert admitted(Decimal("0.32"), variation.bounds)


def test_without_registration_it_is_refused(tolerance_kind):
    KINDS.unregister(WithinTolerance)
    try:
        with pytest.raises(GoalFormatError, match="WithinTolerance is not a registered"):
            write_variation(Graph(), WithinTolerance("0.3", "0.02"))
    finally:
        KINDS.register(WithinTolerance)


def test_an_incomplete_kind_cannot_be_registered():
    pieces = {name: getattr(WithinTolerance, name)
              for name in Variation.__abstractmethods__ if name != "describe"}
    NoDescription = type("NoDescription", (Variation,), pieces)  # noqa: N806
    with pytest.raises(VariationError, match="NoDescription is incomplete: it lacks describe"):
        KINDS.register(NoDescription)
    assert not KINDS.knows(NoDescription)


def test_a_parameter_has_one_owner(tolerance_kind):
    @dataclass(frozen=True)
    class Rival(WithinTolerance):
        shacl_forms = (ShaclForm((EX.target,), _read),)

    with pytest.raises(VariationError, match="already owns"):
        KINDS.register(Rival)
    assert URIRef(EX.target) in KINDS.parameters
