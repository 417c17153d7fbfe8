"""Environment files: Turtle (or a graph, or triples) in, checked `Environment` out; and back.

Reading goes straight from pyoxigraph's triples to `Node`s with exact Python values, the fast
path for states of 10 000 entities; the result is checked against the ontology before it is
returned.
"""

from __future__ import annotations

from collections import defaultdict
from collections.abc import Mapping
from pathlib import Path

from rdflib import RDF, BNode, Graph, URIRef
from rdflib.term import Identifier

from kgoal.model.environment import Environment, Node, Value, validate_environment
from kgoal.model.errors import EnvironmentDataError
from kgoal.model.files import read_bytes
from kgoal.model.knowledge import Knowledge, short
from kgoal.model.terms import KG, canonical
from kgoal.model.values import python_value
from kgoal.rdf.turtle import parse_turtle_values

_RDF_TYPE = RDF.type


def read_environment(path: str | Path, knowledge: Knowledge, environment: str | None = None,
                     data: bytes | None = None) -> Environment:
    """Read and check an environment Turtle file (or `data`, Turtle from elsewhere such as a
    store's named graph, with `path` naming where it came from).

    The file must hold exactly one kg:Environment, or `environment` names the one to use.
    """
    data = read_bytes(path) if data is None else data  # read once: the triples and the prefixes
    triples = parse_turtle_values(path, data)
    lines = data.decode("utf-8", "replace").splitlines()
    return environment_from_triples(triples, knowledge, source=str(path), environment=environment,
                                    prefixes=_declared_prefixes(lines))


def environment_from_graph(graph: Graph, knowledge: Knowledge, source: str | None = None,
                           environment: str | None = None) -> Environment:
    triples = [(canonical(s), canonical(p), canonical(python_value(o))) for s, p, o in graph]
    return environment_from_triples(triples, knowledge, source=source, environment=environment,
                                    prefixes={p: str(n) for p, n in graph.namespaces()
                                              if p not in ("", "brick", "csvw")})


def environment_from_triples(triples: list, knowledge: Knowledge, source: str | None = None,
                             environment: str | None = None,
                             prefixes: Mapping[str, str] | None = None) -> Environment:
    """An environment from (subject, predicate, value) triples whose vocabulary IRIs are the
    shared objects of `terms.VOCABULARY` (as `parse_turtle_values` and `canonical` give)."""
    by_subject: dict[Identifier, list[tuple[URIRef, Identifier]]] = defaultdict(list)
    envs = []
    rdf_type, environment_class = _RDF_TYPE, KG.Environment
    for s, p, o in triples:
        by_subject[s].append((p, o))
        if p is rdf_type and o is environment_class:
            envs.append(s)
    if environment is not None:
        env_iri = URIRef(environment)
        if env_iri not in by_subject:
            raise EnvironmentDataError(f"no environment {environment} in the file", file=source)
        if env_iri not in envs:
            raise EnvironmentDataError(f"{environment} is not a kg:Environment (it has no rdf:type "
                                       "kg:Environment)", file=source, term=environment)
    elif len(envs) == 1:
        env_iri = envs[0]
    elif not envs:
        raise EnvironmentDataError("holds no kg:Environment (an environment state needs one "
                                   "node typed kg:Environment)", file=source)
    else:
        names = ", ".join(sorted(short(e) for e in envs))
        raise EnvironmentDataError(f"holds several kg:Environment nodes ({names}); "
                                   "choose one with --environment", file=source)
    if not isinstance(env_iri, URIRef):
        raise EnvironmentDataError("the kg:Environment node must be an IRI, not a blank node",
                                   file=source)
    entity_iris = [o for p, o in by_subject[env_iri] if p == KG.hasEntity]
    reader = _NodeReader(by_subject, set(entity_iris), knowledge, source)
    entities: dict[URIRef, Node] = {}
    for iri in entity_iris:
        if not isinstance(iri, URIRef):
            raise EnvironmentDataError("kg:hasEntity must link to entity IRIs, not blank nodes",
                                       file=source)
        entities[iri] = reader.node(iri, ())
    env = Environment(env_iri, entities, source=source, prefixes=dict(prefixes or {}))
    validate_environment(env, knowledge)
    return env


class _NodeReader:
    """Turns grouped triples into nested Nodes, converting literals to exact Python values."""

    def __init__(self, by_subject, entity_iris, knowledge: Knowledge, source):
        self.by_subject = by_subject
        self.entity_iris = entity_iris
        self.knowledge = knowledge
        self.source = source

    def node(self, subject: Identifier, trail: tuple) -> Node:
        if subject in trail:
            raise EnvironmentDataError(f"{short(subject)} contains itself", file=self.source)
        types: set[URIRef] = set()
        values: dict[URIRef, list[Value]] = defaultdict(list)
        rdf_type = _RDF_TYPE
        for p, o in self.by_subject.get(subject, ()):
            if p is rdf_type:
                types.add(o)
            else:
                values[p].append(self.value(subject, p, o, (*trail, subject)))
        return Node(subject, frozenset(types), {p: tuple(v) for p, v in values.items()})

    def value(self, subject, prop: URIRef, obj: Value, trail: tuple) -> Value:
        if isinstance(obj, BNode) or (isinstance(obj, URIRef) and obj in self.by_subject
                                      and obj not in self.entity_iris):
            return self.node(obj, trail)
        return obj


def _declared_prefixes(lines: list[str]) -> dict[str, str]:
    """The prefixes a Turtle document declares before its first statement."""
    prefixes = {}
    for line in lines:
        stripped = line.strip()
        if stripped.lower().startswith(("@prefix", "prefix")):
            parts = stripped.split()
            if len(parts) >= 3 and parts[1].endswith(":"):
                prefixes[parts[1][:-1]] = parts[2].strip("<>")
        elif stripped and not stripped.startswith("#"):
            break
    return prefixes
