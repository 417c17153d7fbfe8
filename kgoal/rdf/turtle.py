"""Reading and writing Turtle: fast parsing, exact numbers, clear errors.

pyoxigraph parses Turtle about 20x faster than rdflib and reports the line of a syntax error,
so every Turtle file kgoal reads goes through it; the triples are handed on as rdflib terms
because pyshacl and the rest of the Python RDF world speak rdflib.
"""

from __future__ import annotations

import re
from collections.abc import Iterator
from pathlib import Path

import pyoxigraph as ox
from rdflib import BNode, Graph, Literal, URIRef
from rdflib.term import Identifier

from kgoal.model.errors import TurtleSyntaxError
from kgoal.model.files import read_bytes
from kgoal.model.terms import VOCABULARY
from kgoal.model.values import _XSD_STRING, NUMERIC_DATATYPES, literal_value, quiet_literals

Triple = tuple[Identifier, Identifier, Identifier]


RDF_FORMATS = {".owl": ox.RdfFormat.RDF_XML, ".rdf": ox.RdfFormat.RDF_XML, ".xml": ox.RdfFormat.RDF_XML,
               ".nt": ox.RdfFormat.N_TRIPLES}


def rdf_format(path: str | Path):
    """Turtle, unless the suffix says RDF/XML (.owl, .rdf, .xml: what Protégé and owlready2
    save) or N-Triples (.nt)."""
    return RDF_FORMATS.get(Path(path).suffix.lower(), ox.RdfFormat.TURTLE)


def parse_turtle(path: str | Path, data: bytes | None = None, format=ox.RdfFormat.TURTLE) -> Iterator[Triple]:
    """The file's triples as rdflib terms; a syntax error names the line."""
    data = read_bytes(path) if data is None else data
    base = Path(path).resolve().as_uri()
    try:
        quads = list(ox.parse(input=data, format=format, base_iri=base))
    except SyntaxError as exc:
        raise _syntax_error(exc, path, _kind(format)) from None
    except ValueError as exc:
        raise TurtleSyntaxError(f"malformed {_kind(format)}: {exc}", file=path) from None
    with quiet_literals():
        triples = [(_term(q.subject), _term(q.predicate), _term(q.object)) for q in quads]
    yield from triples


def parse_turtle_values(path: str | Path, data: bytes | None = None) -> list[tuple]:
    """The file's (or `data`'s) triples with literals already turned into exact Python values.

    This is the fast path for environment states (10 000 entities are ~170 000 triples): no
    rdflib Literal is built, and each IRI object is made once.
    """
    if data is None:
        data = read_bytes(path)
        base = Path(path).resolve().as_uri()
    else:
        base = str(path) if "://" in str(path) else Path(path).resolve().as_uri()
    try:
        quads = ox.parse(input=data, format=ox.RdfFormat.TURTLE, base_iri=base)
        iris: dict[str, URIRef] = dict(VOCABULARY)
        blanks: dict[str, BNode] = {}  # one object per node, so lookups hit on identity
        out = []
        named, blank = ox.NamedNode, ox.BlankNode
        for quad in quads:
            s, p, o = quad.subject, quad.predicate, quad.object
            subject = _iri(iris, s.value) if type(s) is named else _blank(blanks, s.value)
            if type(o) is named:
                obj = _iri(iris, o.value)
            elif type(o) is blank:
                obj = _blank(blanks, o.value)
            else:
                obj = literal_value(o.value, o.datatype.value, o.language)
            out.append((subject, _iri(iris, p.value), obj))
        return out
    except SyntaxError as exc:
        raise _syntax_error(exc, path) from None


def _iri(cache: dict[str, URIRef], text: str) -> URIRef:
    iri = cache.get(text)
    if iri is None:
        iri = cache[text] = URIRef(text)
    return iri


def _blank(cache: dict[str, BNode], label: str) -> BNode:
    node = cache.get(label)
    if node is None:
        node = cache[label] = BNode(label)
    return node


def _kind(format) -> str:
    return {ox.RdfFormat.RDF_XML: "RDF/XML", ox.RdfFormat.N_TRIPLES: "N-Triples"}.get(format, "Turtle")


def _syntax_error(exc: SyntaxError, path, kind: str = "Turtle") -> TurtleSyntaxError:
    line, column = exc.lineno, exc.offset
    message = re.sub(r"^Parser error (at|between) .*?: ", "", exc.msg or str(exc))
    message = re.sub(r" \(line \d+\)$", "", message)
    where = f" at line {line}, column {column}" if line else ""
    return TurtleSyntaxError(f"malformed {kind}{where}: {message}", file=path, line=line)


def read_graph(*paths: str | Path) -> Graph:
    """An rdflib Graph of one or more RDF files, each in the format its suffix names."""
    graph = Graph()
    for path in paths:
        graph.addN((s, p, o, graph) for s, p, o in parse_turtle(path, format=rdf_format(path)))
    return graph


def _term(term) -> Identifier:
    if isinstance(term, ox.NamedNode):
        return VOCABULARY.get(term.value) or URIRef(term.value)
    if isinstance(term, ox.BlankNode):
        return BNode(term.value)
    if isinstance(term, ox.Literal):
        if term.language:
            return Literal(term.value, lang=term.language)
        datatype = term.datatype.value
        if datatype in NUMERIC_DATATYPES:
            # Keep the lexical form exactly: "0.1E0" must stay 0.1, not 0.1000000000000000055.
            return Literal(term.value, datatype=URIRef(datatype), normalize=False)
        if datatype == _XSD_STRING:
            return Literal(term.value)
        return Literal(term.value, datatype=URIRef(datatype))
    raise TypeError(f"unsupported RDF term {term!r}")


