"""Liquid models by name: the bundled ones, and any registered with `register`."""

from __future__ import annotations

from kgoal.model.errors import KGoalError
from kgoal.simulation.liquid.flow import FlowModel
from kgoal.simulation.liquid.model import LiquidModel
from kgoal.simulation.liquid.particles import ParticleModel

MODELS: dict[str, type[LiquidModel]] = {model.name: model for model in (FlowModel, ParticleModel)}


class UnknownLiquidModel(KGoalError):
    """No liquid model has the name asked for."""


def register(model: type[LiquidModel]) -> None:
    """Make `model` available as `liquid_model(model.name)`."""
    MODELS[model.name] = model


def liquid_model(name: str) -> LiquidModel:
    """A fresh model of the given name; UnknownLiquidModel naming the known ones otherwise."""
    if name not in MODELS:
        raise UnknownLiquidModel(f"there is no liquid model {name!r} (known: {', '.join(sorted(MODELS))})")
    return MODELS[name]()
