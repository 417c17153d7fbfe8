"""Comparisons (paper II-C): a target, a value, whether it holds, and the reasons why not.

Three kinds, as in the paper: value vs value of one ValueDomain (equality, then the sub-data:
a Location's reference and Pose, an Instance's concept and properties, an Environment's
entity collection), value vs variation (membership, down to Boolean comparisons such as
`LessEqual(lower=0.28, value=0.10) = false`, with the signed distance to the nearest member),
and instance-property comparisons that carry the entity and the property, which is what the
action lookup needs. Each variation kind explains membership itself (`Variation.explain`); this
module adds the value-vs-value comparisons and keeps the names callers use.
"""

from __future__ import annotations

from decimal import Decimal
from typing import Any

from rdflib import URIRef

from kgoal.model.environment import Environment, Node
from kgoal.model.knowledge import Knowledge, short
from kgoal.model.terms import KG
from kgoal.variations.base import Variation
from kgoal.variations.comparison import Comparison
from kgoal.variations.instances import InstanceVariation, domain_set
from kgoal.variations.values import path_text, same_value, show, to_json

__all__ = ["Comparison", "compare_values", "describe", "domain_set", "explain_instance",
           "path_text", "same_tuple", "show", "to_json"]


def describe(variation: Variation) -> str:
    """Interval notation for numbers, plain words for the rest (each kind says its own)."""
    return variation.describe()


def explain_instance(node: Node, variation: InstanceVariation, knowledge: Knowledge | None,
                     variation_id: str | None = None) -> Comparison:
    """Why an entity is (not) a member of an instance variation: identity, concept, properties."""
    return variation.explain(node, knowledge, variation_id=variation_id)


# --- value vs value --------------------------------------------------------------------------


def compare_values(target: Any, value: Any, knowledge: Knowledge | None = None,
                   path: tuple[URIRef, ...] = ()) -> Comparison:
    """Equality of two values of one ValueDomain, with comparisons of their sub-data."""
    if isinstance(target, Environment) and isinstance(value, Environment):
        return _compare_environments(target, value, knowledge)
    if isinstance(target, Node) and isinstance(value, Node):
        return _compare_nodes(target, value, knowledge, path)
    if isinstance(target, Node) != isinstance(value, Node):
        return Comparison("Different", False, value=value, target=target, path=path or None,
                          message="values of different ValueDomains")
    holds = same_value(target, value)
    distance = None
    if isinstance(target, Decimal) and isinstance(value, Decimal) and not holds:
        distance = target - value
    return Comparison("Equal", holds, value=value, target=target, distance=distance,
                      path=path or None,
                      message=f"{path_text(path) or 'value'} {show(value)} "
                              f"{'equals' if holds else 'differs from'} {show(target)}")


def _compare_nodes(target: Node, value: Node, knowledge, path) -> Comparison:
    is_location = KG.Location in target.types or KG.reference in target.values
    is_pose = KG.Pose in target.types or KG.x in target.values
    reasons: list[Comparison] = []
    if target.types != value.types and not (is_location or is_pose):
        reasons.append(Comparison("Concept", False, value=value.types, target=target.types,
                                  path=path or None,
                                  message=f"concept {show(value.types)} differs from "
                                          f"{show(target.types)}"))
    for prop in _ordered_union(target.values, value.values):
        a, b = target.values.get(prop, ()), value.values.get(prop, ())
        sub_path = (*path, prop)
        if len(a) == 1 and len(b) == 1:
            reasons.append(compare_values(a[0], b[0], knowledge, sub_path))
        elif not same_tuple(a, b):
            reasons.append(Comparison("Equal", False, value=b or None, target=a or None,
                                      path=sub_path,
                                      message=f"{path_text(sub_path)} "
                                              f"{'added' if not a else 'removed' if not b else 'changed'}"))
    holds = all(r.holds for r in reasons)
    kind = "Location" if is_location else "Pose" if is_pose else "Instance"
    if kind == "Instance":
        message = f"{short(value.id)} " + ("is unchanged" if holds else "changed: " + ", ".join(
            path_text(r.path) for r in reasons if not r.holds and r.path))
    else:
        message = f"{path_text(path) or kind.lower()} {'unchanged' if holds else 'changed'}"
    return Comparison(kind, holds, value=value, target=target,
                      reasons=tuple(r for r in reasons if not r.holds) if not holds else tuple(reasons),
                      entity=value.id if kind == "Instance" else None, path=path or None,
                      message=message)


def same_tuple(a, b) -> bool:
    return len(a) == len(b) and all(
        compare_values(x, y).holds for x, y in zip(sorted(a, key=str), sorted(b, key=str), strict=True))


def _ordered_union(a, b) -> list:
    return list(dict.fromkeys([*a, *b]))


def _compare_environments(target: Environment, value: Environment, knowledge) -> Comparison:
    size = Comparison("Equal", len(target.entities) == len(value.entities),
                      value=Decimal(len(value.entities)), target=Decimal(len(target.entities)),
                      message=f"{len(value.entities)} entities, {len(target.entities)} expected")
    elements = []
    for iri in _ordered_union(target.entities, value.entities):
        if iri not in value.entities:
            elements.append(Comparison("Missing", False, entity=iri, message=f"{short(iri)} is gone"))
        elif iri not in target.entities:
            elements.append(Comparison("Added", False, entity=iri, message=f"{short(iri)} appeared"))
        else:
            elements.append(compare_values(target.entities[iri], value.entities[iri], knowledge))
    collection = Comparison("Collection", size.holds and all(e.holds for e in elements),
                            reasons=(size, *elements), message="entities")
    return Comparison("Environment", collection.holds, value=value.iri, target=target.iri,
                      reasons=(collection,),
                      message="environments are equal" if collection.holds else
                      "environments differ in " + ", ".join(short(e.entity) for e in elements
                                                            if not e.holds and e.entity))

