"""Nested entity shapes (issue 18, what `kgoal import bddl` writes): a concept or a shape of the
entity a reference names, instance-level sh:or / sh:and / sh:not of shapes that constrain
properties, and sh:hasValue on a property with several values. Verdicts and report results
against pyshacl, membership against a brute-force reading of SHACL's rules, the reasons."""

from __future__ import annotations

import itertools

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from rdflib import Graph, URIRef

from kgoal.check.engines import NativeEngine, PyShaclEngine
from kgoal.check.verdict import check
from kgoal.model.environment import build_environment, entity, location
from kgoal.model.errors import GoalFormatError, VariationError
from kgoal.model.terms import KG
from kgoal.rdf.goals import goal_from_graph
from kgoal.variations.entities import EntityShape, linked

ENV = "https://example.org/nested-env#"
HEAD = """@prefix sh: <http://www.w3.org/ns/shacl#> .
@prefix kg: <https://w3id.org/kgoal#> .
@prefix rdf: <http://www.w3.org/1999/02/22-rdf-syntax-ns#> .
@prefix ex: <https://example.org/goal#> .
@prefix env: <https://example.org/nested-env#> .
ex:Goal a sh:NodeShape, kg:Goal ; sh:targetClass kg:Environment ;
    sh:property [ sh:path kg:hasEntity ; sh:qualifiedValueShape ex:Part ; {counts} ] .
ex:Part a sh:NodeShape ; {part} .
"""
EXACTLY_A_TABLE = "[ sh:property [ sh:path rdf:type ; sh:minCount 1 ; sh:in ( kg:Table ) ] ]"
ON_A_TABLE = f"sh:property [ sh:path ( kg:location kg:reference ) ; sh:node {EXACTLY_A_TABLE} ]"
DIRTY = "[ sh:property [ sh:path kg:isDirty ; sh:hasValue true ] ]"
MILK = "[ sh:property [ sh:path kg:contentType ; sh:hasValue kg:Milk ] ]"


def goal(knowledge, part: str, counts: str = "sh:qualifiedMinCount 1"):
    text = HEAD.replace("{counts}", counts).replace("{part}", part)
    return goal_from_graph(Graph().parse(data=text, format="turtle"), knowledge)


def scene(cups: dict[str, dict], dirty_table: bool = False):
    """A table T, a bowl B on it, and cups on T or on B with the given values."""
    nodes = [entity(ENV + "T", KG.Table, **({"isDirty": True} if dirty_table else {})),
             entity(ENV + "B", KG.Bowl, location=location(ENV + "T"))]
    for name, values in cups.items():
        values = dict(values)
        on = values.pop("on", "T")
        nodes.append(entity(ENV + name, KG.Cup, location=location(ENV + on), **values))
    return build_environment(ENV + "Kitchen", nodes)


def verdicts(env, doc, knowledge) -> tuple[bool, bool | None]:
    """kgoal's verdict, after checking that both engines report the same failures."""
    native = NativeEngine(complete=True).evaluate(env, doc, knowledge)
    reference = PyShaclEngine().evaluate(env, doc, knowledge)
    assert native.keys() == reference.keys()
    return check(env, doc, knowledge).satisfied, reference.shacl_conforms


# --- the cause of the 7 BEHAVIOR-1K disagreements ------------------------------------------


EVERY_CUP_ON_A_TABLE = f"sh:and ( [ sh:class kg:Cup ] [ sh:not [ {ON_A_TABLE} ] ] )"


def test_a_concept_on_a_reference_is_the_concept_of_the_entity_it_names(knowledge):
    """putting_away_toys and six more: "every toy is inside a toy box" was read as "the IRI of
    the box is itself the concept toy box", so kgoal said no where BDDL and pyshacl said yes."""
    doc = goal(knowledge, EVERY_CUP_ON_A_TABLE, "sh:qualifiedMaxCount 0")
    assert verdicts(scene({"C1": {}, "C2": {}}), doc, knowledge) == (True, True)
    env = scene({"C1": {}, "C2": {"on": "B"}})
    assert verdicts(env, doc, knowledge) == (False, False)
    result = check(env, doc, knowledge)
    text = result.reasons.reasons[0].message
    assert "C2" in text and "C1" not in text.split("because", 1)[0].replace("C1,", "")


def test_a_subconcept_on_a_reference_uses_the_hierarchy(knowledge):
    doc = goal(knowledge, "sh:class kg:Cup ; sh:property [ sh:path ( kg:location kg:reference ) ; "
                          "sh:class kg:Container ]")
    assert verdicts(scene({"C1": {}}), doc, knowledge) == (False, False)
    assert verdicts(scene({"C1": {"on": "B"}}), doc, knowledge) == (True, True)


def test_a_nested_reference_must_satisfy_its_shape(knowledge):
    """The reference is any entity satisfying the nested shape (existential, no matching)."""
    part = ("sh:class kg:Cup ; sh:property [ sh:path ( kg:location kg:reference ) ; "
            "sh:node [ sh:class kg:Table ; sh:property [ sh:path kg:isDirty ; sh:hasValue true ] ] ]")
    doc = goal(knowledge, part)
    assert verdicts(scene({"C1": {}}), doc, knowledge) == (False, False)
    env = scene({"C1": {}}, dirty_table=True)
    assert verdicts(env, doc, knowledge) == (True, True)
    [outcome] = check(env, doc, knowledge).outcomes
    assert outcome.entity == URIRef(ENV + "C1")
    failing = check(scene({"C1": {}}), doc, knowledge).instance_comparison(0, URIRef(ENV + "C1"))
    assert not failing.holds and "isDirty" in failing.message


def test_an_unlinked_node_cannot_judge_a_nested_shape(knowledge):
    doc = goal(knowledge, "sh:class kg:Cup ; sh:property [ sh:path ( kg:location kg:reference ) ; "
                          f"sh:node {DIRTY} ]")
    [part] = doc.goal.instance_variations
    env = scene({"C1": {}})
    with pytest.raises(VariationError, match="environment"):
        part.contains(env.entities[URIRef(ENV + "C1")], knowledge)
    assert not part.contains(linked(env.entities)[URIRef(ENV + "C1")], knowledge)


# --- instance-level combinations of shapes with properties ---------------------------------


def test_an_instance_level_or_of_property_shapes(knowledge):
    doc = goal(knowledge, f"sh:class kg:Cup ; sh:or ( {DIRTY} {MILK} )")
    assert isinstance(doc.goal.instance_variations[0].concept.parts[1].parts[0], EntityShape)
    assert verdicts(scene({"C1": {}}), doc, knowledge) == (False, False)
    assert verdicts(scene({"C1": {"isDirty": True}}), doc, knowledge) == (True, True)
    assert verdicts(scene({"C1": {"contentType": KG.Milk}}), doc, knowledge) == (True, True)
    reason = check(scene({"C1": {}}), doc, knowledge).instance_comparison(0, URIRef(ENV + "C1"))
    assert not reason.holds and "isDirty" in reason.message and "contentType" in reason.message


def test_the_focus_itself_in_an_instance_level_and(knowledge):
    """`sh:and ( [ sh:hasValue e ] [ sh:or ( ... ) ] )`: sh:hasValue on the focus is the entity."""
    doc = goal(knowledge, f"sh:and ( [ sh:hasValue env:C1 ] [ sh:or ( {DIRTY} {MILK} ) ] )")
    assert verdicts(scene({"C1": {"isDirty": True}, "C2": {}}), doc, knowledge) == (True, True)
    assert verdicts(scene({"C1": {}, "C2": {"isDirty": True}}), doc, knowledge) == (False, False)


def test_a_nested_shape_of_exact_concepts_still_reads_as_concepts(knowledge):
    doc = goal(knowledge, f"sh:node {EXACTLY_A_TABLE}")
    concept = doc.goal.instance_variations[0].concept
    assert not concept.node_level and concept.describe() == "exactly kg:Table"


# --- several values --------------------------------------------------------------------------


@pytest.mark.parametrize("covered, holds", [((), False), ((KG.Water,), False),
                                            ((KG.Water, KG.Sugar), True),
                                            ((KG.Sugar, KG.Water, KG.Milk), True)])
def test_has_value_on_a_collection_is_one_of_the_values(knowledge, covered, holds):
    doc = goal(knowledge, "sh:class kg:Cup ; sh:property [ sh:path kg:coveredWith ; sh:hasValue kg:Water ] , "
                          "[ sh:path kg:coveredWith ; sh:hasValue kg:Sugar ]")
    env = scene({"C1": {}}) if not covered else scene({"C1": {}})
    if covered:
        node = env.entities[URIRef(ENV + "C1")]
        values = dict(node.values)
        values[KG.coveredWith] = tuple(covered)
        env = env.with_entity(type(node)(node.id, node.types, values))
    assert verdicts(env, doc, knowledge) == (holds, holds)


@pytest.mark.parametrize("level, holds", [("0.05", False), ("0.15", True), ("0.25", False)])
def test_two_shapes_on_one_path_both_hold(knowledge, level, holds):
    """Two property shapes on one path: each holds on its own, as in SHACL."""
    doc = goal(knowledge, "sh:class kg:Cup ; sh:property [ sh:path kg:contentLevel ; sh:minInclusive 0.1 ] , "
                          "[ sh:path kg:contentLevel ; sh:maxInclusive 0.2 ]")
    assert len(doc.goal.instance_variations[0].properties) == 2
    assert verdicts(scene({"C1": {"contentLevel": level}}), doc, knowledge) == (holds, holds)


def test_exact_concepts_beside_a_class_both_hold(knowledge):
    doc = goal(knowledge, "sh:class kg:Container ; sh:property [ sh:path rdf:type ; sh:minCount 1 ; "
                          "sh:in ( kg:Cup kg:Table ) ]")
    assert verdicts(scene({"C1": {}}), doc, knowledge) == (True, True)
    doc = goal(knowledge, "sh:class kg:Bowl ; sh:property [ sh:path rdf:type ; sh:minCount 1 ; "
                          "sh:in ( kg:Cup kg:Table ) ]")
    assert verdicts(scene({"C1": {}}), doc, knowledge) == (False, False)


# --- brute force: random shapes over random small scenes -----------------------------------


ATOMS = {  # a shape, and SHACL's reading of it on a cup (values: the cup's facts)
    "dirty": (DIRTY, lambda c: c["isDirty"]),
    "milk": (MILK, lambda c: c["contentType"] == KG.Milk),
    "water on it": ("[ sh:property [ sh:path kg:coveredWith ; sh:hasValue kg:Water ] ]",
                    lambda c: KG.Water in c["coveredWith"]),
    "on a table": (f"[ {ON_A_TABLE} ]", lambda c: c["on"] == "T"),
    "on a dirty thing": (f"[ sh:property [ sh:path ( kg:location kg:reference ) ; sh:node {DIRTY} ] ]",
                         lambda c: c["on_dirty"]),
}


def _shape(tree):
    if isinstance(tree, str):
        return ATOMS[tree][0]
    op, *args = tree
    if op == "not":
        return f"[ sh:not {_shape(args[0])} ]"
    return f"[ sh:{op} ( {' '.join(_shape(a) for a in args)} ) ]"


def _holds(tree, cup) -> bool:
    if isinstance(tree, str):
        return ATOMS[tree][1](cup)
    op, *args = tree
    if op == "not":
        return not _holds(args[0], cup)
    return (any if op == "or" else all)(_holds(a, cup) for a in args)


trees = st.recursive(st.sampled_from(sorted(ATOMS)),
                     lambda inner: st.one_of(st.tuples(st.just("not"), inner),
                                             st.tuples(st.sampled_from(["or", "and"]), inner, inner)),
                     max_leaves=4)
cups = st.fixed_dictionaries({"isDirty": st.booleans(), "contentType": st.sampled_from([KG.Milk, KG.Water]),
                              "coveredWith": st.sets(st.sampled_from([KG.Water, KG.Sugar])),
                              "on": st.sampled_from(["T", "B"])})


@settings(max_examples=20, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(tree=trees, cup_values=st.lists(cups, min_size=1, max_size=3), dirty_table=st.booleans(),
       quantifier=st.sampled_from(["sh:qualifiedMinCount 1", "sh:qualifiedMaxCount 0"]))
def test_membership_agrees_with_shacls_rules_and_pyshacl(knowledge, tree, cup_values, dirty_table,
                                                           quantifier):
    nodes = {}
    for i, values in enumerate(cup_values):
        facts = {"isDirty": values["isDirty"], "contentType": values["contentType"],
                 "location": location(ENV + values["on"])}
        node = entity(ENV + f"C{i}", KG.Cup, **facts)
        if values["coveredWith"]:
            node = type(node)(node.id, node.types, {**node.values,
                                                    KG.coveredWith: tuple(sorted(values["coveredWith"]))})
        nodes[node.id] = node
    env = scene({}, dirty_table)
    for node in nodes.values():
        env = env.with_entity(node)
    doc = goal(knowledge, f"sh:class kg:Cup ; sh:node {_shape(tree)}", quantifier)
    expected_members = {URIRef(ENV + f"C{i}") for i, values in enumerate(cup_values)
                        if _holds(tree, {**values, "on_dirty": values["on"] == "T" and dirty_table})}
    report = NativeEngine().evaluate(env, doc, knowledge)
    assert set(report.members(0)) == expected_members
    ours, shacl = verdicts(env, doc, knowledge)
    assert ours is shacl is (bool(expected_members) if "Min" in quantifier else not expected_members)


def test_brute_force_covers_every_atom_both_ways():
    """The oracle's atoms each hold and fail on some cup, so the property test can fail."""
    cup_space = itertools.product([False, True], [KG.Milk, KG.Water], [set(), {KG.Water}], ["T", "B"],
                                  [False, True])
    seen = {name: set() for name in ATOMS}
    for dirty, content, covered, on, on_dirty in cup_space:
        cup = {"isDirty": dirty, "contentType": content, "coveredWith": covered, "on": on,
               "on_dirty": on_dirty}
        for name, (_, reading) in ATOMS.items():
            seen[name].add(reading(cup))
    assert all(values == {False, True} for values in seen.values())


# --- goals whose parts may share an entity (kg:partsMayShare) -------------------------------


SHARED_HEAD = HEAD.split("    sh:property")[0]


def shared_goal_text(may_share: str | None, *parts: str) -> str:
    text = SHARED_HEAD + (f"    kg:partsMayShare {may_share} ;\n" if may_share else "")
    text += "    sh:property " + " ,\n        ".join(
        f"[ sh:path kg:hasEntity ; sh:qualifiedValueShape {shape} ; {counts} ]"
        for shape, counts in parts) + " .\n"
    return text + ("ex:Cup a sh:NodeShape ; sh:class kg:Cup .\n"
                   f"ex:DirtyCup a sh:NodeShape ; sh:class kg:Cup ; {DIRTY[2:-2]} .\n")


def test_parts_that_may_share_are_met_by_one_entity(knowledge):
    env = scene({"C1": {"isDirty": True}})
    parts = [("ex:Cup", "sh:qualifiedMinCount 1"), ("ex:DirtyCup", "sh:qualifiedMinCount 1")]
    distinct = goal_from_graph(Graph().parse(data=shared_goal_text(None, *parts), format="turtle"),
                               knowledge)
    shared = goal_from_graph(Graph().parse(data=shared_goal_text("true", *parts), format="turtle"),
                             knowledge)
    assert shared.goal.shared and not distinct.goal.shared
    assert verdicts(env, distinct, knowledge) == (False, True)  # kgoal's distinctness bites
    assert verdicts(env, shared, knowledge) == (True, True)  # pyshacl's verdict is kgoal's
    result = check(env, shared, knowledge)
    assert result.assignment == {"https://example.org/goal#Cup": ENV + "C1",
                                 "https://example.org/goal#DirtyCup": ENV + "C1"}
    assert "parts may share entities" in result.reasons.message
    assert shared.goal.contains(env, knowledge) and not distinct.goal.contains(env, knowledge)
    # and false is the default, written out
    spelled = goal_from_graph(Graph().parse(data=shared_goal_text("false", *parts), format="turtle"),
                              knowledge)
    assert spelled.goal == distinct.goal


def test_shared_counted_parts_count_apart(knowledge):
    """"at least 2 cups" beside "some dirty cup": two cups do when parts may share."""
    env = scene({"C1": {"isDirty": True}, "C2": {}})
    parts = [("ex:Cup", "sh:qualifiedMinCount 2"), ("ex:DirtyCup", "sh:qualifiedMinCount 1")]
    for may_share, holds in ((None, False), ("true", True)):
        doc = goal_from_graph(Graph().parse(data=shared_goal_text(may_share, *parts), format="turtle"),
                              knowledge)
        assert verdicts(env, doc, knowledge) == (holds, True)


def test_a_shared_goal_round_trips(knowledge):
    from kgoal.rdf.goals import goal_to_graph

    parts = [("ex:Cup", "sh:qualifiedMinCount 1"), ("ex:DirtyCup", "sh:qualifiedMinCount 1")]
    doc = goal_from_graph(Graph().parse(data=shared_goal_text("true", *parts), format="turtle"),
                          knowledge)
    again = goal_from_graph(goal_to_graph(doc.goal), knowledge)
    assert again.goal == doc.goal and again.goal.shared


@pytest.mark.parametrize("value, message", [('"yes"', "takes true or false"),
                                            ("kg:Cup", "takes true or false")])
def test_parts_may_share_takes_a_boolean(knowledge, value, message):
    text = shared_goal_text(value, ("ex:Cup", "sh:qualifiedMinCount 1"))
    with pytest.raises(GoalFormatError, match=message):
        goal_from_graph(Graph().parse(data=text, format="turtle"), knowledge)
