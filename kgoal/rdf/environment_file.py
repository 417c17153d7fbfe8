"""Environment files: Turtle (or a graph, or triples) in, checked `Environment` out; and back.

Reading goes straight from pyoxigraph's quads to `Node`s with exact Python values, the fast
path for states of 10 000 entities: one pass groups the statements by subject while each IRI,
blank node and literal is converted once (a kitchen repeats the same few thousand terms a
hundred thousand times), then the entities' nodes are built. Measured at 10 000 entities
(165 000 triples): the parse alone 0.25 s, building the parsed triples and grouping them in
two passes 0.75 s, in this one pass 0.40 s; with the cyclic collector paused while it runs
(`model.collection`) 0.32 s, and 0.08 s more for the nodes. Iterating the parser's quads and
reading their terms is already 0.24 s of that: the rest is one dictionary lookup per term. The
result is checked against the ontology before it is returned, exactly as strictly as triples
from elsewhere.
"""

from __future__ import annotations

import io
from collections import defaultdict
from collections.abc import Iterator, Mapping
from pathlib import Path

import pyoxigraph as ox
from rdflib import RDF, BNode, Graph, URIRef
from rdflib.term import Identifier

from kgoal.model.collection import paused_collection
from kgoal.model.environment import Environment, Node, Value, validate_environment
from kgoal.model.errors import EnvironmentDataError
from kgoal.model.files import read_bytes
from kgoal.model.knowledge import Knowledge, short
from kgoal.model.terms import KG, VOCABULARY, canonical
from kgoal.model.values import literal_value, python_value
from kgoal.rdf.turtle import parse_turtle_values

_RDF_TYPE = RDF.type


def read_environment(path: str | Path, knowledge: Knowledge, environment: str | None = None,
                     data: bytes | None = None) -> Environment:
    """Read and check an environment Turtle file (or `data`, Turtle from elsewhere such as a
    store's named graph, with `path` naming where it came from).

    The file must hold exactly one kg:Environment, or `environment` names the one to use.
    """
    data = read_bytes(path) if data is None else data  # read once: the triples and the prefixes
    with paused_collection():
        try:
            by_subject, envs = _grouped(path, data)
        except SyntaxError:
            parse_turtle_values(path, data)  # raises the error that names the line, as for any file
            raise
        return _environment(by_subject, envs, knowledge, source=str(path), environment=environment,
                            prefixes=_declared_prefixes(data))


def _grouped(path: str | Path, data: bytes) -> tuple[dict, list]:
    """(predicate, value) pairs by subject in one pass over the parser's quads, each term made
    once (vocabulary IRIs are the shared objects of `terms.VOCABULARY`), and the subjects typed
    kg:Environment."""
    base = str(path) if "://" in str(path) else Path(path).resolve().as_uri()
    iris: dict[str, URIRef] = dict(VOCABULARY)
    blanks: dict[str, BNode] = {}
    literals: dict[str, object] = {}
    by_subject: dict[Identifier, list] = {}
    envs = []
    last = pairs = None
    named, blank = ox.NamedNode, ox.BlankNode
    rdf_type, environment_class = _RDF_TYPE, KG.Environment
    for quad in ox.parse(input=data, format=ox.RdfFormat.TURTLE, base_iri=base):
        s, p, o = quad.subject, quad.predicate, quad.object
        text = s.value
        if type(s) is named:
            subject = iris.get(text)
            if subject is None:
                subject = iris[text] = URIRef(text)
        else:
            subject = blanks.get(text)
            if subject is None:
                subject = blanks[text] = BNode(text)
        text = p.value
        predicate = iris.get(text)
        if predicate is None:
            predicate = iris[text] = URIRef(text)
        kind = type(o)
        if kind is named:
            text = o.value
            value = iris.get(text)
            if value is None:
                value = iris[text] = URIRef(text)
        elif kind is blank:
            text = o.value
            value = blanks.get(text)
            if value is None:
                value = blanks[text] = BNode(text)
        else:
            key = str(o)  # its N-Triples form: lexical form, datatype and language in one call
            value = literals.get(key)
            if value is None:
                value = literals[key] = literal_value(o.value, o.datatype.value, o.language)
        if subject is not last:  # Turtle's `;` gives a subject's statements one after another
            last = subject
            pairs = by_subject.get(subject)
            if pairs is None:
                pairs = by_subject[subject] = []
        pairs.append((predicate, value))
        if predicate is rdf_type and value is environment_class:
            envs.append(subject)
    return by_subject, envs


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
    return _environment(by_subject, envs, knowledge, source, environment, prefixes)


def _environment(by_subject: Mapping, envs: list, knowledge: Knowledge, source: str | None,
                 environment: str | None, prefixes: Mapping[str, str] | None) -> Environment:
    """The environment from statements grouped by subject, checked against the ontology."""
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
    has_entity = KG.hasEntity
    entity_iris = [o for p, o in by_subject[env_iri] if p == has_entity]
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
        self.roles: dict[type, str] = {}

    def node(self, subject: Identifier, trail: tuple) -> Node:
        """The subject's node; an object that is a blank node, or an IRI with statements of
        its own that is not an entity, becomes a nested node (a location, its pose)."""
        if subject in trail:
            raise EnvironmentDataError(f"{short(subject)} contains itself", file=self.source)
        inner = (*trail, subject)
        types: list[URIRef] = []
        values: dict[URIRef, tuple[Value, ...]] = {}
        more: dict[URIRef, list[Value]] = {}  # the values of properties given more than once
        rdf_type, by_subject, entities, roles = _RDF_TYPE, self.by_subject, self.entity_iris, self.roles
        for p, o in by_subject.get(subject, ()):
            if p is rdf_type:
                types.append(o)
                continue
            kind = o.__class__
            role = roles.get(kind)
            if role is None:
                role = roles[kind] = _role(kind)
            if role is _BLANK or (role is _IRI and o in by_subject and o not in entities):
                o = self.node(o, inner)
            found = values.get(p)
            if found is None:
                values[p] = (o,)
            else:
                several = more.get(p)
                if several is None:
                    several = more[p] = list(found)
                several.append(o)
        for p, several in more.items():
            values[p] = tuple(several)
        return Node(subject, frozenset(types), values)


_BLANK, _IRI, _VALUE = "blank", "iri", "value"


def _role(kind: type) -> str:
    """What an object of this class is to the reader, decided once per class: rdflib's terms
    are abstract-base-class instances, whose isinstance checks cost more than the rest of the
    reading of a value."""
    if issubclass(kind, BNode):
        return _BLANK
    return _IRI if issubclass(kind, URIRef) else _VALUE


def _declared_prefixes(data: bytes) -> dict[str, str]:
    """The prefixes a Turtle document declares before its first statement."""
    prefixes = {}
    for line in _lines(data):
        stripped = line.strip()
        if stripped.lower().startswith(("@prefix", "prefix")):
            parts = stripped.split()
            if len(parts) >= 3 and parts[1].endswith(":"):
                prefixes[parts[1][:-1]] = parts[2].strip("<>")
        elif stripped and not stripped.startswith("#"):
            break
    return prefixes


def _lines(data: bytes) -> Iterator[str]:
    """The document's lines (universal newlines) decoded as they are read: the prefixes are
    declared in the first few, and a 28 MB file need not be decoded and split whole for them."""
    yield from io.TextIOWrapper(io.BytesIO(data), encoding="utf-8", errors="replace", newline=None)
