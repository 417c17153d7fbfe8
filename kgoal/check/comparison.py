"""Comparisons (paper II-C): a target, a value, whether it holds, and the reasons why not.

Three kinds, as in the paper: value vs value of one ValueDomain (equality, then the sub-data:
a Location's reference and Pose, an Instance's concept and properties, an Environment's
entity collection), value vs variation (membership, down to Boolean comparisons such as
`LessEqual(lower=0.28, value=0.10) = false`, with the signed distance to the nearest member),
and instance-property comparisons that carry the entity and the property, which is what the
action lookup needs.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from decimal import Decimal
from typing import Any

from rdflib import URIRef

from kgoal.model.environment import Environment, Node
from kgoal.model.knowledge import Knowledge, local, short
from kgoal.model.terms import KG
from kgoal.variations.algebra import (
    AXES,
    BallZone,
    BoxZone,
    ConceptVariation,
    Empty,
    FiniteSet,
    Fixed,
    InstanceVariation,
    Intersection,
    Interval,
    Negation,
    PropertyVariation,
    Union,
    Variation,
    WholeDomain,
    location_parts,
    same_value,
)
from kgoal.variations.intervals import IntervalSet, Span, interval_set, is_numeric


@dataclass(frozen=True)
class Comparison:
    """One node of a reasons tree.

    `kind` names the comparison (`LessEqual`, `Interval`, `Union`, `Property`, `Instance`,
    `Location`, ...); `arguments` are the named operands of a Boolean comparison; `distance` is
    the signed change that reaches the target (numeric domains only).
    """

    kind: str
    holds: bool
    value: Any = None
    target: Any = None
    reasons: tuple[Comparison, ...] = ()
    arguments: tuple[tuple[str, Any], ...] = ()
    distance: Decimal | None = None
    entity: URIRef | None = None
    path: tuple[URIRef, ...] | None = None
    variation: str | None = None
    component: URIRef | None = None
    message: str = ""

    def failing(self) -> list[Comparison]:
        return [r for r in self.reasons if not r.holds]

    def walk(self):
        yield self
        for reason in self.reasons:
            yield from reason.walk()

    def to_dict(self) -> dict:
        out: dict[str, Any] = {"kind": self.kind, "holds": self.holds}
        if self.message:
            out["message"] = self.message
        if self.value is not None:
            out["value"] = to_json(self.value)
        if self.target is not None:
            out["target"] = describe(self.target) if isinstance(self.target, Variation) \
                else to_json(self.target)
        if self.arguments:
            out["arguments"] = {k: to_json(v) for k, v in self.arguments}
        if self.distance is not None:
            out["distance"] = str(self.distance)
        if self.entity is not None:
            out["entity"] = str(self.entity)
        if self.path is not None:
            out["property"] = [str(p) for p in self.path]
        if self.variation is not None:
            out["variation"] = self.variation
        if self.component is not None:
            out["component"] = str(self.component)
        if self.reasons:
            out["reasons"] = [r.to_dict() for r in self.reasons]
        return out


def to_json(value: Any) -> Any:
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


# --- text ------------------------------------------------------------------------------------


def show(value: Any) -> str:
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


def describe(variation: Variation) -> str:
    """Interval notation for numbers, plain words for the rest."""
    if isinstance(variation, Empty):
        return "∅ (nothing)"
    if isinstance(variation, WholeDomain):
        return "anything"
    if isinstance(variation, Fixed):
        return show(variation.value)
    if isinstance(variation, Interval):
        lower = "(-∞" if variation.lower is None else ("[" if variation.lower_closed else "(") + \
            str(variation.lower)
        upper = "∞)" if variation.upper is None else str(variation.upper) + \
            ("]" if variation.upper_closed else ")")
        return f"{lower}, {upper}"
    if isinstance(variation, FiniteSet):
        return show(variation.values)
    if isinstance(variation, Union):
        return " ∪ ".join(_grouped(p) for p in variation.parts) if variation.parts else "∅ (empty union)"
    if isinstance(variation, Intersection):
        return " ∩ ".join(_grouped(p) for p in variation.parts) if variation.parts else "anything"
    if isinstance(variation, Negation):
        if is_numeric(variation.part):
            return f"ℝ ∖ {_grouped(variation.part)}"
        return f"anything but {_grouped(variation.part)}"
    if isinstance(variation, ConceptVariation):
        names = sorted(short(c) for c in variation.concepts)
        if variation.include_subconcepts:
            if len(names) == 1:
                return f"{names[0]} or a subconcept"
            return "one of " + ", ".join(names) + " (or subconcepts)"
        return f"exactly {names[0]}" if len(names) == 1 else "exactly one of " + ", ".join(names)
    if isinstance(variation, BoxZone):
        axes = ", ".join(f"{local(a)} ∈ {describe(v)}" for a, v in variation.axes())
        where = f"on {short(variation.reference)}" if variation.reference else "anywhere"
        return f"{where} with {axes}" if axes else where
    if isinstance(variation, BallZone):
        where = f"on {short(variation.reference)}" if variation.reference else "anywhere"
        centre = ", ".join(map(str, variation.center))
        return f"{where} within {variation.radius} m of ({centre})"
    if isinstance(variation, InstanceVariation):
        parts = [describe(variation.concept)] if variation.concept else []
        if variation.entity is not None:
            parts.append(f"the entity {short(variation.entity)}")
        parts += [f"{path_text(p.path)} {'=' if isinstance(p.variation, Fixed) else '∈'} "
                  f"{describe(p.variation)}" for p in variation.properties]
        return "; ".join(parts) or "any entity"
    return type(variation).__name__


def _grouped(variation: Variation) -> str:
    text = describe(variation)
    return f"({text})" if isinstance(variation, Union | Intersection | Negation) else text


def path_text(path: tuple[URIRef, ...] | None) -> str:
    if not path:
        return ""
    return "/".join(local(p) for p in path)


# --- value vs variation ------------------------------------------------------------------------


def _boolean(kind: str, holds: bool, **arguments) -> Comparison:
    args = tuple(arguments.items())
    shown = ", ".join(f"{k}={show(v)}" for k, v in args)
    return Comparison(kind, holds, arguments=args,
                      message=f"{kind}({shown}) is {'true' if holds else 'false'}")


NON_NEGATIVE = IntervalSet.of([Span(Decimal(0), None, True, False)])


def domain_set(prop: URIRef, knowledge: Knowledge | None) -> IntervalSet | None:
    """The numbers a property can hold, from its ValueDomain (None: all reals)."""
    info = knowledge.properties.get(prop) if knowledge is not None else None
    if info is not None and info.value_domain == KG.NonNegativeNumber:
        return NON_NEGATIVE
    return None


def _numeric_distance(value: Any, variation: Variation, domain: IntervalSet | None) -> Decimal | None:
    if isinstance(value, Decimal) and not isinstance(value, bool) and is_numeric(variation):
        members = interval_set(variation)
        return (members.intersection(domain) if domain is not None else members).nearest(value)
    return None


def explain(value: Any, variation: Variation, knowledge: Knowledge | None = None,
            domain: IntervalSet | None = None) -> Comparison:
    """Why `value` is (not) a member of `variation`, as a tree down to Boolean comparisons.

    `domain` (the property's ValueDomain as numbers) keeps the distance to reachable members:
    the nearest level outside [0, 0.2] is 0.2+, not a negative volume.
    """
    holds = variation.contains(value, knowledge)
    kind = type(variation).__name__
    distance = None if holds else _numeric_distance(value, variation, domain)
    reasons: tuple[Comparison, ...] = ()
    message = ""
    if isinstance(variation, Interval):
        if not isinstance(value, Decimal) or isinstance(value, bool):
            message = f"{show(value)} is not a number"
        else:
            checks = []
            if variation.lower is not None:
                name = "LessEqual" if variation.lower_closed else "Less"
                ok = value >= variation.lower if variation.lower_closed else value > variation.lower
                checks.append(_boolean(name, ok, lower=variation.lower, value=value))
            if variation.upper is not None:
                name = "LessEqual" if variation.upper_closed else "Less"
                ok = value <= variation.upper if variation.upper_closed else value < variation.upper
                checks.append(_boolean(name, ok, value=value, upper=variation.upper))
            reasons = tuple(checks)
    elif isinstance(variation, Fixed):
        reasons = (_boolean("Equal", holds, target=variation.value, value=value),)
    elif isinstance(variation, FiniteSet):
        reasons = (_boolean("In", holds, value=value, set=variation.values),)
    elif isinstance(variation, Union | Intersection):
        reasons = tuple(explain(value, p, knowledge) for p in variation.parts)
        if isinstance(variation, Union) and not holds:
            message = "in none of the alternatives"
    elif isinstance(variation, Negation):
        inner = explain(value, variation.part, knowledge)
        reasons = (inner,)
        if not holds:
            message = f"{show(value)} is in the excluded {describe(_excluding_part(inner))}"
    elif isinstance(variation, Empty):
        message = "nothing is a member of the empty variation"
    elif isinstance(variation, ConceptVariation):
        reasons = _concept_reasons(value, variation, knowledge)
    elif isinstance(variation, BoxZone | BallZone):
        reasons = _zone_reasons(value, variation)
    if not message:
        message = (f"{show(value)} is in {describe(variation)}" if holds
                   else f"{show(value)} is not in {describe(variation)}")
    return Comparison(kind, holds, value=value, target=variation, reasons=reasons,
                      distance=distance, message=message)


def _excluding_part(inner: Comparison) -> Variation:
    """The innermost alternative of a negated union that the value is in."""
    if inner.kind == "Union":
        for reason in inner.reasons:
            if reason.holds:
                return _excluding_part(reason)
    return inner.target


def _concept_reasons(value, variation: ConceptVariation, knowledge) -> tuple[Comparison, ...]:
    types = frozenset(value) if not isinstance(value, URIRef) else frozenset((value,))
    if not variation.include_subconcepts:
        return tuple(_boolean("In", t in variation.concepts, value=t, set=variation.concepts)
                     for t in sorted(types))
    return tuple(
        _boolean("SubConceptOf", any(knowledge.is_subconcept(t, c) for t in types),
                 value=types if len(types) != 1 else next(iter(types)), concept=c)
        for c in sorted(variation.concepts)
    )


def _zone_reasons(value, zone: BoxZone | BallZone) -> tuple[Comparison, ...]:
    reference, position = location_parts(value)
    reasons = []
    if zone.reference is not None:
        reasons.append(Comparison(
            "Reference", reference == zone.reference, value=reference, target=zone.reference,
            path=(KG.reference,),
            message=f"reference {show(reference)} {'is' if reference == zone.reference else 'is not'} "
                    f"{show(zone.reference)}"))
    if isinstance(zone, BoxZone):
        for axis, variation in zone.axes():
            coordinate = position.get(axis)
            if coordinate is None:
                reasons.append(Comparison("Missing", False, path=(KG.pose, axis),
                                          message=f"the pose has no {short(axis)}"))
            else:
                reasons.append(_with_path(explain(coordinate, variation), (KG.pose, axis)))
    else:
        squared = zone.squared_distance(position)
        if squared is None:
            reasons.append(Comparison("Missing", False, path=(KG.pose,),
                                      message="the pose lacks x, y or z"))
        else:
            distance = squared.sqrt()
            reasons.append(_boolean("LessEqual", squared <= zone.radius**2,
                                    distance=distance.quantize(Decimal("0.0001")), radius=zone.radius))
    return tuple(reasons)


def _with_path(comparison: Comparison, path) -> Comparison:
    return replace(comparison, path=path)


# --- instances -------------------------------------------------------------------------------


def explain_property(node: Node, prop: PropertyVariation, knowledge: Knowledge | None,
                     variation_id: str | None = None) -> Comparison:
    """An instance-property comparison: carries the entity and the property path."""
    values = node.values_at(prop.path)
    name = path_text(prop.path)
    if not values:
        holds = prop.contains(node, knowledge)
        return Comparison("Property", holds, target=prop.variation, entity=node.id, path=prop.path,
                          variation=variation_id,
                          message=f"{short(node.id)} has no {name}" if not holds else
                          f"{short(node.id)} has no {name}, which is allowed")
    domain = domain_set(prop.path[-1], knowledge)
    reasons = tuple(explain(v, prop.variation, knowledge, domain) for v in values)
    holds = all(r.holds for r in reasons)
    distance = reasons[0].distance if len(reasons) == 1 else None
    shown = ", ".join(show(v) for v in values)
    verb = "is" if holds else "is not"
    message = f"{short(node.id)} {name} {shown} {verb} in {describe(prop.variation)}"
    if not holds and reasons:
        because = "; ".join(r.message for r in reasons[0].failing()) or reasons[0].message
        message += f" because {because}"
    return Comparison("Property", holds, value=values[0] if len(values) == 1 else tuple(values),
                      target=prop.variation, reasons=reasons, distance=distance, entity=node.id,
                      path=prop.path, variation=variation_id, message=message)


def explain_instance(node: Node, variation: InstanceVariation, knowledge: Knowledge | None,
                     variation_id: str | None = None) -> Comparison:
    """Why an entity is (not) a member of an instance variation: identity, concept, properties."""
    reasons: list[Comparison] = []
    if variation.entity is not None:
        same = node.id == variation.entity
        reasons.append(Comparison("Identity", same, value=node.id, target=variation.entity,
                                  entity=node.id, variation=variation_id,
                                  message=f"{short(node.id)} {'is' if same else 'is not'} "
                                          f"{short(variation.entity)}"))
    if variation.concept is not None:
        concept = explain(node.types, variation.concept, knowledge)
        reasons.append(replace(
            concept, kind="Concept", entity=node.id, variation=variation_id,
            message=f"{short(node.id)} is a {show(node.types)[1:-1]}, "
                    f"{'' if concept.holds else 'not '}{describe(variation.concept)}"))
    reasons += [explain_property(node, p, knowledge, variation_id) for p in variation.properties]
    holds = all(r.holds for r in reasons)
    failing = [r for r in reasons if not r.holds]
    message = (f"{short(node.id)} satisfies {variation_id or 'the variation'}" if holds else
               f"{short(node.id)} fails {variation_id or 'the variation'}: "
               + "; ".join(r.message for r in failing))
    return Comparison("Instance", holds, value=node.id, target=variation, reasons=tuple(reasons),
                      entity=node.id, variation=variation_id, message=message)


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

