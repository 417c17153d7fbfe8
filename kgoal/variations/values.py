"""Values as the algebra sees them: exact numbers, kind-safe equality, a location's parts, text.

Numbers are `Decimal` and compared exactly, so 0.1 + 0.2 is 0.3; True is not 1, and the IRI "x"
is not the text "x". One place says how a value reads in a sentence (`show`) and in JSON.
"""

from __future__ import annotations

from decimal import Decimal
from typing import Any

from rdflib import URIRef

from kgoal.model.environment import Node
from kgoal.model.errors import VariationError
from kgoal.model.knowledge import local, short
from kgoal.model.terms import KG

AXES = (KG.x, KG.y, KG.z)


def as_decimal(value: Any, what: str = "value") -> Decimal:
    """An exact Decimal from an int, str, Decimal or float (floats read by their repr)."""
    if isinstance(value, bool):
        raise VariationError(f"{what} {value!r} is a Boolean, not a number")
    if isinstance(value, Decimal):
        number = value
    elif isinstance(value, int | str):
        number = Decimal(value)
    elif isinstance(value, float):
        number = Decimal(repr(value))
    else:
        raise VariationError(f"{what} {value!r} is not a number")
    if not number.is_finite():
        raise VariationError(f"{what} {value!r} is not a finite number")
    return number


def is_number(value: Any) -> bool:
    return isinstance(value, Decimal) and not isinstance(value, bool)


def same_value(a: Any, b: Any) -> bool:
    """Equality that never mixes kinds: True is not 1, and the IRI "x" is not the text "x"."""
    if isinstance(a, bool) or isinstance(b, bool):
        return type(a) is type(b) and a == b
    if isinstance(a, Decimal) or isinstance(b, Decimal):
        return isinstance(a, Decimal) and isinstance(b, Decimal) and a == b
    return type(a) is type(b) and a == b


def as_term(value: Any) -> Any:
    """A value as sh:hasValue and sh:in compare it: an entity's node is its IRI (the focus
    node itself, for an instance-level sh:hasValue or a resolved reference)."""
    return value.id if isinstance(value, Node) else value


def tagged(value: Any) -> tuple[str, Any]:
    """A value with its kind, for equality and hashing: in Python True == 1 == Decimal(1), and
    the IRI "x" equals the text "x"; as values of a ValueDomain they differ."""
    if isinstance(value, bool):
        return ("boolean", value)
    if isinstance(value, Decimal):
        return ("number", value)
    if isinstance(value, URIRef):
        return ("iri", str(value))
    return (type(value).__name__, value)


def location_parts(value: Any) -> tuple[URIRef | None, dict[URIRef, Decimal]]:
    """(reference, {axis: coordinate}) of a location node; empty for anything else."""
    values = getattr(value, "values", None)
    if values is None:
        return None, {}
    references = values.get(KG.reference, ())
    reference = references[0] if references and isinstance(references[0], URIRef) else None
    poses = values.get(KG.pose, ())
    position: dict[URIRef, Decimal] = {}
    if poses and hasattr(poses[0], "values"):
        for axis in AXES:
            coords = poses[0].values.get(axis, ())
            if coords and is_number(coords[0]):
                position[axis] = coords[0]
    return reference, position


def show(value: Any) -> str:
    """A value as it reads in a reason."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, URIRef):
        return short(value)
    if isinstance(value, Node):
        reference, position = location_parts(value)
        if reference is not None or position:
            coords = ", ".join(f"{local(a)}={position[a]}" for a in AXES if a in position)
            return f"on {short(reference) if reference else '?'} at ({coords})"
        return short(value.id)
    if isinstance(value, frozenset | set | tuple | list):
        return "{" + ", ".join(show(v) for v in sorted(value, key=str)) + "}"
    if isinstance(value, str):
        return repr(value)
    return str(value)


def to_json(value: Any) -> Any:
    """A value as the JSON of a reasons tree holds it (numbers as exact strings)."""
    if isinstance(value, bool):
        return value
    if isinstance(value, Decimal):
        return str(value)
    if isinstance(value, URIRef):
        return str(value)
    if isinstance(value, Node):
        return {"id": str(value.id), "types": sorted(map(str, value.types)),
                "values": {str(p): [to_json(v) for v in vs] for p, vs in value.values.items()}}
    if isinstance(value, frozenset | set | tuple | list):
        return [to_json(v) for v in sorted(value, key=str)]
    return str(value)


def path_text(path: tuple[URIRef, ...] | None) -> str:
    if not path:
        return ""
    return "/".join(("^" if type(p) is not URIRef and hasattr(p, "prop") else "") + local(p)
                    for p in path)
