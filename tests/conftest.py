"""Shared fixtures: the ontology and the bundled kitchen."""

from __future__ import annotations

import pytest
from helpers import KITCHEN_ENV
from store_servers import oxigraph_server, server, virtuoso_server  # noqa: F401 - the store tests' fixtures

from kgoal.rdf.environment_file import read_environment
from kgoal.rdf.ontology import load_knowledge


@pytest.fixture(scope="session")
def knowledge():
    return load_knowledge()


@pytest.fixture(scope="session")
def kitchen(knowledge):
    return read_environment(KITCHEN_ENV, knowledge)
