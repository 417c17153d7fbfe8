"""Reading and writing Turtle: fast parsing, exact numbers, clear errors, atomic writes.

pyoxigraph parses Turtle about 20x faster than rdflib and reports the line of a syntax error,
so every Turtle file kgoal reads goes through it; the triples are handed on as rdflib terms
because pyshacl and the rest of the Python RDF world speak rdflib.
"""

from __future__ import annotations

import os
import re
import tempfile
from collections.abc import Iterator
from decimal import Decimal, InvalidOperation
from pathlib import Path

import pyoxigraph as ox
from rdflib import BNode, Graph, Literal, URIRef
from rdflib.namespace import XSD
from rdflib.term import Identifier

from kgoal.errors import InputFileError, TurtleSyntaxError
from kgoal.terms import VOCABULARY

Triple = tuple[Identifier, Identifier, Identifier]

NUMERIC_DATATYPES = frozenset(
    str(t)
    for t in (
        XSD.decimal, XSD.double, XSD.float, XSD.integer, XSD.int, XSD.long, XSD.short,
        XSD.byte, XSD.nonNegativeInteger, XSD.positiveInteger, XSD.negativeInteger,
        XSD.nonPositiveInteger, XSD.unsignedInt, XSD.unsignedLong, XSD.unsignedShort,
        XSD.unsignedByte,
    )
)
_XSD_STRING = str(XSD.string)
INTEGER_DATATYPES = NUMERIC_DATATYPES - {str(XSD.decimal), str(XSD.double), str(XSD.float)}


def read_bytes(path: str | Path) -> bytes:
    """The file's content, or an InputFileError naming it."""
    try:
        return Path(path).read_bytes()
    except FileNotFoundError:
        raise InputFileError("no such file", file=path) from None
    except IsADirectoryError:
        raise InputFileError("is a directory, not a Turtle file", file=path) from None
    except OSError as exc:
        raise InputFileError(f"cannot be read ({exc.strerror})", file=path) from None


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
    for quad in quads:
        yield _term(quad.subject), _term(quad.predicate), _term(quad.object)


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


_XSD_BOOLEAN = str(XSD.boolean)
_BOOLEANS = {"true": True, "1": True, "false": False, "0": False}


def literal_value(lexical: str, datatype: str | None, language: str | None = None):
    """An exact Python value for a literal: Decimal (as written; NaN and INF stay visible so
    the caller can say what is wrong), bool, str; an rdflib Literal for anything else."""
    if language:
        return Literal(lexical, lang=language)
    if datatype in NUMERIC_DATATYPES:
        try:
            return Decimal(lexical.strip())
        except InvalidOperation:
            return Decimal("NaN")
    if datatype == _XSD_BOOLEAN:
        value = _BOOLEANS.get(lexical.strip())
        return value if value is not None else Literal(lexical, datatype=XSD.boolean)
    if datatype is None or datatype == _XSD_STRING:
        return lexical
    return Literal(lexical, datatype=URIRef(datatype))


def python_value(term):
    """The same conversion for an rdflib term (IRIs and blank nodes pass through)."""
    if isinstance(term, Literal):
        return literal_value(str(term), str(term.datatype) if term.datatype else None, term.language)
    return term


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


def exact_number(literal: Literal) -> Decimal | None:
    """The literal's number as an exact Decimal (doubles read as written), or None."""
    if str(literal.datatype) not in NUMERIC_DATATYPES:
        return None
    try:
        return Decimal(str(literal).strip())
    except InvalidOperation:
        return Decimal("NaN")


def write_text_atomically(path: str | Path, text: str) -> None:
    """Write through a temporary file in the same folder and rename, so no half file is left."""
    path = Path(path)
    folder = path.parent if str(path.parent) else Path(".")
    try:
        handle, tmp = tempfile.mkstemp(prefix=f".{path.name}.", dir=folder)
    except OSError as exc:
        raise InputFileError(f"cannot be written ({exc.strerror})", file=path) from None
    try:
        with os.fdopen(handle, "w", encoding="utf-8") as out:
            out.write(text)
        os.chmod(tmp, ordinary_mode())
        os.replace(tmp, path)
    except OSError as exc:
        os.unlink(tmp)
        raise InputFileError(f"cannot be written ({exc.strerror})", file=path) from None


def ordinary_mode() -> int:
    """The permissions a newly created file gets under the umask (mkstemp's are 0600)."""
    mask = os.umask(0)
    os.umask(mask)
    return 0o666 & ~mask


def write_graph(graph: Graph, path: str | Path) -> None:
    """Serialise as Turtle, atomically."""
    write_text_atomically(path, graph.serialize(format="turtle"))
