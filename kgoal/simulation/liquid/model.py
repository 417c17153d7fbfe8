"""The liquid-model interface and its registry by name."""

from __future__ import annotations

import importlib
from abc import ABC, abstractmethod
from decimal import Decimal

from rdflib import URIRef

from kgoal.model.errors import KGoalError

# name -> "module:Class", imported when first chosen
BUNDLED = {
    "flow": "kgoal.simulation.liquid.flow:FlowModel",
    "particles": "kgoal.simulation.liquid.particles:ParticleModel",
}
_REGISTERED: dict[str, type[LiquidModel]] = {}


class LiquidModel(ABC):
    """What the scene and the pouring skill ask of liquid. `scene` is a
    kgoal.simulation.scene.Scene (not imported here: the scene imports this)."""

    name: str

    @property
    def bodies(self) -> list[int]:
        """The bodies standing for liquid, if the model simulates any."""
        return []

    def container_shapes(self, client: int, solid) -> tuple[int, int] | None:
        """(collision, visual) shapes for a container, or None for the plain solid."""
        return None

    @abstractmethod
    def fill(self, scene, container: URIRef, litres: Decimal) -> None:
        """Put the container's contents into the new scene."""

    @abstractmethod
    def measured(self, scene) -> dict[URIRef, Decimal]:
        """Litres in every container now, as read back."""

    def observers(self) -> list:
        """Observers of the scene a run adds for this model (see Scene.observers)."""
        return []


class UnknownLiquidModel(KGoalError):
    """No liquid model has the name asked for."""


def register(name: str, model: type[LiquidModel]) -> None:
    """Make `model` available as `liquid_model(name)`."""
    _REGISTERED[name] = model


def liquid_model(name: str) -> LiquidModel:
    """A fresh model of the given name; UnknownLiquidModel naming the known ones otherwise."""
    if name not in _REGISTERED and name in BUNDLED:
        module, cls = BUNDLED[name].split(":")
        register(name, getattr(importlib.import_module(module), cls))
    if name not in _REGISTERED:
        known = ", ".join(sorted({*BUNDLED, *_REGISTERED}))
        raise UnknownLiquidModel(f"there is no liquid model {name!r} (known: {known})")
    return _REGISTERED[name]()
