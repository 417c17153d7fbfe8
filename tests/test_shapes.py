"""The reusable value-domain shapes agree with kgoal's own environment checks."""

from __future__ import annotations

import pyshacl
import pytest
from helpers import KITCHEN_ENV
from rdflib import Graph

from kgoal.model.errors import EnvironmentDataError
from kgoal.model.resources import data_dir
from kgoal.rdf.environment_file import read_environment
from kgoal.rdf.ontology import load_knowledge

SHAPES = data_dir("shapes") / "value_domains.ttl"


def shapes_conform(path) -> bool:
    data = Graph().parse(path, format="turtle")
    conforms, _, _ = pyshacl.validate(data, shacl_graph=Graph().parse(SHAPES, format="turtle"),
                                      ont_graph=load_knowledge().hierarchy_graph)
    return conforms


def test_the_kitchen_conforms():
    assert shapes_conform(KITCHEN_ENV)


@pytest.mark.parametrize("old, new", [
    ("kg:contentLevel 0.60", "kg:contentLevel 1.60"),
    ("kg:mass 0.35", "kg:mass -0.35"),
    ("kg:qz 0.7071068 ; kg:qw 0.7071068 ] ] .\n\nenv:Person", "kg:qz 0.5 ; kg:qw 0.5 ] ] .\n\nenv:Person"),
    ("kg:isOpen true ; kg:mass 0.35", "kg:isOpen 1.0 ; kg:mass 0.35"),
], ids=["level above volume", "negative mass", "non-unit quaternion", "number for a Boolean"])
def test_shapes_and_reader_reject_the_same_kitchens(tmp_path, knowledge, old, new):
    text = KITCHEN_ENV.read_text()
    assert old in text
    path = tmp_path / "bad.ttl"
    path.write_text(text.replace(old, new, 1))
    assert not shapes_conform(path)
    with pytest.raises(EnvironmentDataError):
        read_environment(path, knowledge)
