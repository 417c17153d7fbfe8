"""One value codec: RDF literals to exact Python values (Decimal, bool, str) and back.

Numbers are compared exactly, so every numeric literal becomes a Decimal; doubles are accepted
on input and read through their shortest decimal form.
"""

from __future__ import annotations

import contextlib
import logging
import warnings
from collections.abc import Iterator
from decimal import Decimal, InvalidOperation

from rdflib import Literal, URIRef
from rdflib.namespace import XSD

from kgoal.model.limits import number_problem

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


@contextlib.contextmanager
def quiet_literals() -> Iterator[None]:
    """Build rdflib Literals without rdflib's own complaints about ill-typed lexical forms.

    rdflib converts every literal it builds and logs a traceback ("Failed to convert Literal
    lexical form") or warns ("Parsing weird boolean") when the form is ill-typed, even for an
    rdfs:label kgoal never reads. kgoal converts the values it uses itself, through this codec,
    and says what is wrong with them, so rdflib's noise says nothing a user could act on.
    """
    logger = logging.getLogger("rdflib.term")
    level, logger.disabled = logger.disabled, True
    try:
        with warnings.catch_warnings():
            warnings.filterwarnings("ignore", module="rdflib")
            yield
    finally:
        logger.disabled = level


def raw_literal(lexical: str, datatype: str) -> Literal:
    """A Literal with its lexical form kept exactly as written, built quietly."""
    with quiet_literals():
        return Literal(lexical, datatype=URIRef(datatype), normalize=False)


def literal_value(lexical: str, datatype: str | None, language: str | None = None):
    """An exact Python value for a literal: a Decimal (as written), bool or str; an rdflib
    Literal, kept as written, for anything else, including numbers and booleans kgoal cannot
    use (ill-typed, non-finite or past kgoal.model.limits), so that only a caller that needs
    the value complains (`value_problem` says why) and an unused annotation never does."""
    if language:
        return Literal(lexical, lang=language)
    if datatype in NUMERIC_DATATYPES:
        number = _decimal(lexical)
        if number is None or number_problem(number) is not None:
            return raw_literal(lexical, datatype)
        return number
    if datatype == _XSD_BOOLEAN:
        value = _BOOLEANS.get(lexical.strip())
        return value if value is not None else raw_literal(lexical, datatype)
    if datatype is None or datatype == _XSD_STRING:
        return lexical
    return raw_literal(lexical, datatype)


def _decimal(lexical: str) -> Decimal | None:
    if len(lexical) > _LONGEST_NUMBER:
        return None
    try:
        return Decimal(lexical.strip())
    except InvalidOperation:
        return None


_LONGEST_NUMBER = 200  # characters; past this no number is usable, so none is parsed


def value_problem(value) -> str | None:
    """Why a value read from a literal is not a number kgoal can use, or None if it is one.

    Say "ENTITY PROPERTY is VALUE, which REASON" with it."""
    if isinstance(value, Decimal):
        return number_problem(value)
    if isinstance(value, Literal) and str(value.datatype) in NUMERIC_DATATYPES:
        number = _decimal(str(value))
        if number is None and len(str(value)) > _LONGEST_NUMBER:
            return f"is too long to be a number ({len(str(value))} characters)"
        if number is None:
            return f"is not a valid {short_datatype(value.datatype)}"
        return number_problem(number)
    return "is not a number"


def short_datatype(datatype) -> str:
    return "xsd:" + str(datatype).rsplit("#", 1)[-1] if str(datatype).startswith(str(XSD)) else str(datatype)


def show_literal(value) -> str:
    """A literal as a person wrote it: "maybe"^^xsd:boolean, a long one cut short."""
    text = str(value)
    if len(text) > 40:
        text = text[:20] + "..." + text[-8:]
    if isinstance(value, Literal) and value.datatype is not None:
        return f'"{text}"^^{short_datatype(value.datatype)}'
    return repr(text) if isinstance(value, str) else text


def python_value(term):
    """The same conversion for an rdflib term (IRIs and blank nodes pass through)."""
    if isinstance(term, Literal):
        return literal_value(str(term), str(term.datatype) if term.datatype else None, term.language)
    return term


def exact_number(literal: Literal) -> Decimal | None:
    """The literal's number as an exact Decimal (doubles read as written; NaN when it is not a
    number or past kgoal.model.limits, so the caller can say what is wrong), or None when its
    datatype is not numeric."""
    if str(literal.datatype) not in NUMERIC_DATATYPES:
        return None
    number = _decimal(str(literal))
    return Decimal("NaN") if number is None or number_problem(number) is not None else number
