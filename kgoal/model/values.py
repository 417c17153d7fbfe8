"""One value codec: RDF literals to exact Python values (Decimal, bool, str) and back.

Numbers are compared exactly, so every numeric literal becomes a Decimal; doubles are accepted
on input and read through their shortest decimal form.
"""

from __future__ import annotations

from decimal import Decimal, InvalidOperation

from rdflib import Literal, URIRef
from rdflib.namespace import XSD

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


def exact_number(literal: Literal) -> Decimal | None:
    """The literal's number as an exact Decimal (doubles read as written), or None."""
    if str(literal.datatype) not in NUMERIC_DATATYPES:
        return None
    try:
        return Decimal(str(literal).strip())
    except InvalidOperation:
        return Decimal("NaN")
