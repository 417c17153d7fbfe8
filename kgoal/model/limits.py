"""The sizes kgoal accepts from its inputs, named once, and the checks that enforce them.

Each limit is far beyond any real kitchen yet small enough that an input past it fails with a
sentence before any library is handed something that can exhaust memory, overflow a float or
recurse past Python's stack (a Turtle file of 1 000 nested shapes, a number 1e999999999, a query
of 3 000 nested groups).
"""

from __future__ import annotations

from decimal import Decimal

MAX_FILE_BYTES = 512 * 1024 * 1024
"""An input file larger than this is refused before it is read (10 000 entities are ~10 MB)."""

MAX_NESTING = 64
"""How deeply shapes (sh:not, sh:and, sh:or, sh:node, lists) and query groups may nest."""

MAX_DIGITS = 40
"""Significant digits a number may have; a double needs 17."""

MAX_EXPONENT = 15
"""Numbers must be smaller than 1e15 in size: metres, litres, seconds and kilograms never come
near it, and its square still fits a float."""

MIN_EXPONENT = -40
"""A non-zero number must be at least 1e-40 in size; smaller ones are noise, not data."""


def number_problem(number: Decimal) -> str | None:
    """Why kgoal cannot use `number` (a Decimal read as written), or None when it can."""
    if not number.is_finite():
        return "is not a finite number"
    if number.is_zero():
        return None
    digits = len(number.as_tuple().digits)
    if digits > MAX_DIGITS:
        return f"has {digits} digits (at most {MAX_DIGITS})"
    if number.adjusted() >= MAX_EXPONENT:  # compared by exponent: abs() of 1e999999999 overflows
        return f"is too large (numbers must be below 1e{MAX_EXPONENT} in size)"
    if number.adjusted() < MIN_EXPONENT:
        return f"is too small (non-zero numbers must be at least 1e{MIN_EXPONENT} in size)"
    return None
