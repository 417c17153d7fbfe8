"""Environment states: build, read, change, write, and every way the ontology rejects one."""

from __future__ import annotations

from decimal import Decimal

import pytest
from helpers import ENV_NS, KITCHEN_ENV, run_cli
from rdflib import URIRef

from kgoal.check.comparison import compare_values
from kgoal.model.environment import build_environment, entity, location
from kgoal.model.errors import (
    EnvironmentDataError,
    InputFileError,
    KGoalError,
    TurtleSyntaxError,
    UnknownTermError,
)
from kgoal.model.terms import KG
from kgoal.rdf.environment_file import read_environment

B = URIRef(ENV_NS + "B")


def test_kitchen_reads_exactly(kitchen):
    assert len(kitchen.entities) == 8
    bowl = kitchen.entity(B)
    assert bowl.types == {KG.Bowl}
    assert bowl.value(KG.contentLevel) == Decimal("0.10")
    assert bowl.value(KG.isOpen) is True
    assert bowl.values_at((KG.location, KG.reference)) == [URIRef(ENV_NS + "FrontTable")]
    assert bowl.values_at((KG.location, KG.pose, KG.x)) == [Decimal("0.10")]


def test_build_change_write_and_read_back(tmp_path, knowledge):
    env = build_environment("urn:test:env", [
        entity("urn:test:table", KG.Table),
        entity("urn:test:bowl", KG.Bowl, contentVolume="0.5", contentLevel=0.1, isOpen=True,
               contentType=KG.Milk, location=location("urn:test:table", x="0.1", y=0.2)),
    ], knowledge)
    changed = env.with_value("urn:test:bowl", KG.contentLevel, Decimal("0.3"))
    assert env.entity("urn:test:bowl").value(KG.contentLevel) == Decimal("0.1")
    assert changed.entity("urn:test:bowl").value(KG.contentLevel) == Decimal("0.3")
    path = tmp_path / "env.ttl"
    changed.write(path, knowledge)
    again = read_environment(path, knowledge)
    assert compare_values(changed, again, knowledge).holds
    difference = compare_values(env, again, knowledge)
    assert not difference.holds
    (collection,) = difference.reasons
    assert [e.entity for e in collection.reasons if not e.holds] == [URIRef("urn:test:bowl")]
    assert difference.message == "environments differ in bowl"


def test_kitchen_round_trips_through_turtle(tmp_path, knowledge, kitchen):
    path = tmp_path / "kitchen.ttl"
    kitchen.write(path, knowledge)
    assert compare_values(kitchen, read_environment(path, knowledge), knowledge).holds
    assert 'kg:markerId "1"^^xsd:nonNegativeInteger' in path.read_text()  # range kept


def test_doubles_are_read_as_written(tmp_path, knowledge):
    text = KITCHEN_ENV.read_text().replace("kg:contentLevel 0.10 ;", "kg:contentLevel 1.0E-1 ;", 1)
    path = tmp_path / "doubles.ttl"
    path.write_text(text)
    assert read_environment(path, knowledge).entity(B).value(KG.contentLevel) == Decimal("0.1")


def test_location_changes_name_the_sub_data(knowledge, kitchen):
    moved = kitchen.with_value(B, KG.location, location(ENV_NS + "BackTable", x="0.10", y="0.05"))
    comparison = compare_values(kitchen.entity(B), moved.entity(B), knowledge)
    assert not comparison.holds
    loc = next(r for r in comparison.reasons if r.kind == "Location")
    kinds = {tuple(str(p) for p in r.path): r for r in loc.reasons}
    assert not kinds[(str(KG.location), str(KG.reference))].holds
    pose = kinds[(str(KG.location), str(KG.pose))]
    changed = {str(r.path[-1]): r.distance for r in pose.reasons}
    assert changed == {str(KG.y): Decimal("0.07")}


BAD = [
    # (what, replace this, with that, error class, words in the message)
    ("unknown concept", "env:B a kg:Bowl", "env:B a kg:Bowll", UnknownTermError, "kg:Bowll"),
    ("unknown property", "kg:contentVolume 0.5", "kg:contentVolum 0.5", UnknownTermError,
     "kg:contentVolum"),
    ("foreign property", "kg:contentVolume 0.5", "<urn:x:volume> 0.5", UnknownTermError, "volume"),
    ("level above volume", "kg:contentLevel 0.10 ; kg:contentType kg:Milk ;\n    kg:isOpen true ; "
     "kg:mass 0.35", "kg:contentLevel 0.70 ; kg:contentType kg:Milk ;\n    kg:isOpen true ; "
     "kg:mass 0.35", EnvironmentDataError, "contentLevel 0.70 above its contentVolume 0.5"),
    ("negative", "kg:mass 0.35", "kg:mass -0.35", EnvironmentDataError, "cannot be negative"),
    ("NaN", "kg:mass 0.35", 'kg:mass "NaN"^^<http://www.w3.org/2001/XMLSchema#double>',
     EnvironmentDataError, "not a finite number"),
    ("infinite", "kg:mass 0.35", 'kg:mass "INF"^^<http://www.w3.org/2001/XMLSchema#double>',
     EnvironmentDataError, "not a finite number"),
    ("non-unit quaternion", "kg:qz 0.7071068 ; kg:qw 0.7071068 ] ] .\n\nenv:Person",
     "kg:qz 0.5 ; kg:qw 0.5 ] ] .\n\nenv:Person", EnvironmentDataError, "not 1"),
    ("wrong domain", "env:FrontTable a kg:Table ;", "env:FrontTable a kg:Table ; kg:contentLevel 0.1 ;",
     EnvironmentDataError, "defined for kg:Container"),
    ("not a Boolean", "kg:isOpen true ; kg:mass 0.35", 'kg:isOpen "yes" ; kg:mass 0.35',
     EnvironmentDataError, "not a Boolean"),
    ("not a number", "kg:mass 0.35", 'kg:mass "heavy"', EnvironmentDataError, "not a number"),
    ("unknown substance", "kg:contentType kg:Milk ;\n    kg:isOpen true ; kg:mass 0.35",
     "kg:contentType kg:Mlik ;\n    kg:isOpen true ; kg:mass 0.35", UnknownTermError, "kg:Mlik"),
    ("two values", "kg:mass 0.35", "kg:mass 0.35, 0.4", EnvironmentDataError, "takes one"),
    ("no environment", "env:Kitchen a kg:Environment ;", "env:Kitchen a kg:Table ;",
     EnvironmentDataError, "no kg:Environment"),
    ("malformed", "env:B a kg:Bowl ;", "env:B a kg:Bowl ;;; (", TurtleSyntaxError, "line 21, column 21"),
]


@pytest.mark.parametrize("what, old, new, error, words", BAD, ids=[b[0] for b in BAD])
def test_bad_environments_are_rejected(tmp_path, knowledge, what, old, new, error, words):
    text = KITCHEN_ENV.read_text()
    assert old in text, what
    path = tmp_path / "bad.ttl"
    path.write_text(text.replace(old, new, 1))
    with pytest.raises(error) as caught:
        read_environment(path, knowledge)
    assert words in str(caught.value)
    assert str(path) in str(caught.value)
    # the command line says the same in one line on stderr, exit 2, no traceback
    code, out, err = run_cli("check", path, KITCHEN_ENV.parent / "goals" / "interval.ttl")
    assert code == 2 and out == ""
    assert err.count("\n") == 1 and words in err and str(path) in err
    assert "Traceback" not in err


def test_missing_file(knowledge, tmp_path):
    with pytest.raises(InputFileError, match="no such file"):
        read_environment(tmp_path / "nope.ttl", knowledge)


def test_two_environments_need_a_choice(tmp_path, knowledge):
    # B stands on the front table, so env:Other lists it too (a location must refer to an entity)
    text = KITCHEN_ENV.read_text() + "\nenv:Other a kg:Environment ; kg:hasEntity env:B, env:FrontTable .\n"
    path = tmp_path / "two.ttl"
    path.write_text(text)
    with pytest.raises(EnvironmentDataError, match="--environment"):
        read_environment(path, knowledge)
    other = read_environment(path, knowledge, environment=ENV_NS + "Other")
    assert list(other.entities) == [B, URIRef(ENV_NS + "FrontTable")]


def test_build_checks_too(knowledge):
    with pytest.raises(EnvironmentDataError, match="above its contentVolume"):
        build_environment("urn:e", [entity("urn:b", KG.Bowl, contentVolume="0.2", contentLevel="0.3")],
                          knowledge)


def test_write_is_atomic(tmp_path, knowledge, kitchen):
    with pytest.raises(InputFileError, match="cannot be written"):
        kitchen.write(tmp_path / "missing-folder" / "out.ttl", knowledge)
    assert not (tmp_path / "missing-folder").exists()
    assert issubclass(InputFileError, KGoalError)


def test_environment_from_an_rdflib_graph(knowledge, kitchen):
    from kgoal.rdf.environment_file import environment_from_graph

    again = environment_from_graph(kitchen.to_graph(knowledge), knowledge, source="graph")
    assert compare_values(kitchen, again, knowledge).holds
