"""Comparisons (paper II-C): a target, a value, whether it holds, and the reasons why not.

Every variation kind explains membership as a `Comparison` tree down to Boolean comparisons
such as `LessEqual(lower=0.28, value=0.10) = false`; the check layer adds engine results.
"""

from __future__ import annotations

from dataclasses import dataclass
from decimal import Decimal
from typing import Any

from rdflib import URIRef

from kgoal.variations.values import show, to_json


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
            describe = getattr(self.target, "describe", None)
            out["target"] = describe() if callable(describe) else to_json(self.target)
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


def boolean(kind: str, holds: bool, **arguments) -> Comparison:
    """A leaf of the reasons tree: a named Boolean comparison with its operands."""
    args = tuple(arguments.items())
    shown = ", ".join(f"{k}={show(v)}" for k, v in args)
    return Comparison(kind, holds, arguments=args,
                      message=f"{kind}({shown}) is {'true' if holds else 'false'}")


@dataclass(frozen=True)
class Why:
    """What a kind says about a value: the reasons below its comparison, and a message when
    the plain "x is (not) in V" would not say enough."""

    reasons: tuple[Comparison, ...] = ()
    message: str = ""
