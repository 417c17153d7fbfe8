"""What a sweep varies: a small YAML/JSON spec, read, completed from the default and checked.

A spec names entities and concepts the way people write them (`B`, `kg:Cup`); they are resolved
against the environment and the ontology here, so that a typo or a range the ontology forbids
(a negative volume, a level above the capacity) stops the sweep before any variant is drawn.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from decimal import Decimal
from pathlib import Path
from typing import Any

import yaml
from rdflib import URIRef

from kgoal.model.environment import Environment
from kgoal.model.errors import KGoalError
from kgoal.model.knowledge import Knowledge, short
from kgoal.model.terms import KG, KGOAL_NS

DEFAULT_SPEC = Path(__file__).with_name("default_vary.yaml")
BLOCKS = ("placement", "contents", "volumes", "physics")


class SweepSpecError(KGoalError):
    """A --vary spec names what does not exist or asks for a range that cannot hold."""


@dataclass(frozen=True)
class Range:
    low: float
    high: float

    def draw(self, rng) -> float:
        return float(rng.uniform(self.low, self.high)) if self.high > self.low else self.low


@dataclass(frozen=True)
class Placement:
    entities: tuple[URIRef, ...] | None  # None: every movable entity
    margin: float
    spacing: float
    base_clearance: float
    reach_share: float
    yaw: Range | None  # degrees


@dataclass(frozen=True)
class Contents:
    level_share: Range | None
    open_probability: dict[URIRef, float] = field(default_factory=dict)
    keep_goal_reachable: bool = False


@dataclass(frozen=True)
class Physics:
    friction: Range | None
    mass_factor: Range | None


@dataclass(frozen=True)
class VarySpec:
    placement: Placement | None
    contents: Contents | None
    volumes: dict[URIRef, Range]
    physics: Physics | None
    source: str

    def to_json(self) -> dict:
        """The resolved spec, as the report shows it."""
        def plain(value):
            if isinstance(value, Range):
                return [value.low, value.high]
            if isinstance(value, dict):
                return {short(k): plain(v) for k, v in value.items()}
            if isinstance(value, tuple):
                return [short(v) for v in value]
            if hasattr(value, "__dataclass_fields__"):
                return {k: plain(getattr(value, k)) for k in value.__dataclass_fields__ if k != "source"}
            return value
        return plain(self)


def read_spec(path: str | Path | None, env: Environment, knowledge: Knowledge) -> VarySpec:
    """The spec in `path` (YAML or JSON) over the default, resolved against `env`."""
    raw = _load(DEFAULT_SPEC)
    source = str(DEFAULT_SPEC)
    if path is not None:
        source = str(path)
        own = _load(Path(path))
        unknown = sorted(set(own) - set(BLOCKS))
        if unknown:
            raise SweepSpecError(f"unknown block {unknown[0]!r}; a spec has {', '.join(BLOCKS)}", file=path)
        raw.update(own)
    return _Resolver(env, knowledge, source).spec(raw)


def _load(path: Path) -> dict:
    try:
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise SweepSpecError("no such file", file=path) from None
    except (OSError, UnicodeDecodeError) as exc:
        raise SweepSpecError(f"cannot be read ({exc})", file=path) from None
    try:
        data = json.loads(text) if path.suffix.lower() == ".json" else yaml.safe_load(text)
    except (ValueError, yaml.YAMLError) as exc:
        raise SweepSpecError(f"is not valid {'JSON' if path.suffix == '.json' else 'YAML'}: "
                             f"{str(exc).splitlines()[0]}", file=path) from None
    if data is None:
        return {}
    if not isinstance(data, dict):
        raise SweepSpecError("must be a mapping of blocks (placement, contents, volumes, physics)", file=path)
    return data


class _Resolver:
    """Turns the raw mapping into a VarySpec, naming the file and the entry that is wrong."""

    def __init__(self, env: Environment, knowledge: Knowledge, source: str):
        self.env, self.knowledge, self.source = env, knowledge, source

    def fail(self, message: str):
        raise SweepSpecError(message, file=self.source)

    def spec(self, raw: dict) -> VarySpec:
        volumes = raw.get("volumes") or {}
        if not isinstance(volumes, dict):
            self.fail("volumes must map concepts to [low, high] litres")
        return VarySpec(self.placement(raw.get("placement")), self.contents(raw.get("contents")),
                        {self.concept(c, KG.Container): self.range(f"volumes.{c}", r, KG.contentVolume)
                         for c, r in volumes.items()},
                        self.physics(raw.get("physics")), self.source)

    def placement(self, raw) -> Placement | None:
        if raw is None:
            return None
        raw = self.block("placement", raw, {"entities", "margin", "spacing", "base_clearance",
                                            "reach_share", "yaw"})
        names = raw.get("entities", "movable")
        entities = None if names in (None, "movable") else tuple(self.entity(n) for n in self.listed(names))
        share = self.number("placement.reach_share", raw.get("reach_share", 0.8))
        if not 0 < share <= 1:
            self.fail(f"placement.reach_share must be in (0, 1], not {share}")
        yaw = raw.get("yaw")
        return Placement(entities, self.number("placement.margin", raw.get("margin", 0.05)),
                         self.number("placement.spacing", raw.get("spacing", 0.04)),
                         self.number("placement.base_clearance", raw.get("base_clearance", 0.2)), share,
                         None if yaw is None else self.range("placement.yaw", yaw, None))

    def contents(self, raw) -> Contents | None:
        if raw is None:
            return None
        raw = self.block("contents", raw, {"level_share", "open_probability", "keep_goal_reachable"})
        share = raw.get("level_share")
        level = None if share is None else self.range("contents.level_share", share, None)
        if level is not None and level.high > 1:
            self.fail(f"contents.level_share [{level.low}, {level.high}] goes above 1: the ontology "
                      "forbids a contentLevel above the container's contentVolume")
        chances = raw.get("open_probability") or {}
        if not isinstance(chances, dict):
            self.fail("contents.open_probability must map concepts to a probability")
        opened = {}
        for concept, chance in chances.items():
            value = self.number(f"contents.open_probability.{concept}", chance)
            if value > 1:
                self.fail(f"contents.open_probability.{concept} must be in [0, 1], not {value}")
            opened[self.concept(concept, KG.Container)] = value
        keep = raw.get("keep_goal_reachable", False)
        if not isinstance(keep, bool):
            self.fail(f"contents.keep_goal_reachable must be true or false, not {keep!r}")
        return Contents(level, opened, keep)

    def physics(self, raw) -> Physics | None:
        if raw is None:
            return None
        raw = self.block("physics", raw, {"friction", "mass_factor"})
        friction, factor = raw.get("friction"), raw.get("mass_factor")
        factor_range = None if factor is None else self.range("physics.mass_factor", factor, None)
        if factor_range is not None and factor_range.low == 0:
            self.fail("physics.mass_factor must stay above 0: the ontology's kg:mass is a positive amount")
        return Physics(None if friction is None else self.range("physics.friction", friction, KG.friction),
                       factor_range)

    # --- pieces -------------------------------------------------------------------------------

    def block(self, name: str, raw, keys: set[str]) -> dict:
        if not isinstance(raw, dict):
            self.fail(f"{name} must be a mapping")
        unknown = sorted(set(raw) - keys)
        if unknown:
            self.fail(f"{name} has no setting {unknown[0]!r}; it has {', '.join(sorted(keys))}")
        return raw

    def listed(self, names) -> list:
        return names if isinstance(names, list) else [names]

    def number(self, what: str, value: Any) -> float:
        number = _finite(value)
        if number is None:
            self.fail(f"{what} must be a finite number, not {value!r}")
        if number < 0:
            self.fail(f"{what} must not be negative, not {value!r}")
        return number

    def range(self, what: str, raw: Any, prop: URIRef | None) -> Range:
        if not (isinstance(raw, list) and len(raw) == 2):
            self.fail(f"{what} must be a range [low, high], not {raw!r}")
        values = [_finite(bound) for bound in raw]
        if None in values:
            self.fail(f"{what} must hold two finite numbers, not {raw!r}")
        low, high = values
        if low > high:
            self.fail(f"{what} [{low}, {high}] is empty: its low end is above its high end")
        if prop is not None and low < 0 and self.non_negative(prop):
            self.fail(f"{what} [{low}, {high}] goes below 0, which the ontology forbids for "
                      f"{short(prop)} (a {short(self.knowledge.properties[prop].value_domain)})")
        return Range(low, high)

    def non_negative(self, prop: URIRef) -> bool:
        info = self.knowledge.properties.get(prop)
        return info is not None and info.value_domain == KG.NonNegativeNumber

    def entity(self, name: Any) -> URIRef:
        text = str(name)
        for iri in self.env.entities:
            if text in (str(iri), short(iri)):
                return iri
        self.fail(f"placement.entities names {text!r}, which is no entity of {short(self.env.iri)}")

    def concept(self, name: Any, under: URIRef) -> URIRef:
        text = str(name)
        iri = URIRef(KGOAL_NS + text[3:]) if text.startswith("kg:") else URIRef(text)
        if iri not in self.knowledge.classes:
            self.fail(f"{text!r} is not a concept of the ontology")
        if under not in self.knowledge.ancestors_of_all([iri]):
            self.fail(f"{text!r} is not a {short(under)} or a subconcept of it")
        return iri


def _finite(value: Any) -> float | None:
    """The value as a float if it is a finite number (YAML's .nan and .inf are not; nor a bool)."""
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        return None
    return float(value)


def share_of(volume: Decimal, share: float) -> Decimal:
    """A level at `share` of `volume`, to the millilitre, never above the volume."""
    return min(volume, (volume * Decimal(repr(share))).quantize(Decimal("0.001")))
