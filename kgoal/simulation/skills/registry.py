"""Executors by skill IRI. The bundled ones are named here and imported on first use; others
are added with `register`."""

from __future__ import annotations

import importlib
from collections.abc import Callable
from dataclasses import dataclass

from rdflib import URIRef

from kgoal.model.terms import KG

Executor = Callable[..., None]  # executor(run: Execution, step: Step)


@dataclass(frozen=True)
class Registration:
    executor: Executor
    carries: tuple[str, ...]  # the parameters naming the entities it may move


# skill IRI -> ("module:function", carries)
BUNDLED: dict[URIRef, tuple[str, tuple[str, ...]]] = {
    KG.PickAndPlace: ("kgoal.simulation.skills.pick_and_place:pick_and_place", ("object",)),
    KG.OpeningContainer: ("kgoal.simulation.skills.opening:open_container", ()),
    KG.Pouring: ("kgoal.simulation.skills.pouring:pour", ("source",)),
    KG.Scooping: ("kgoal.simulation.skills.scooping:scoop", ("utensil",)),
}
_REGISTERED: dict[URIRef, Registration] = {}


def register(skill: URIRef, executor: Executor, carries: tuple[str, ...] = ()) -> None:
    """Make `executor` carry out `skill`; `carries` names the parameters whose entities it may
    move (every other object must stay where it is)."""
    _REGISTERED[skill] = Registration(executor, tuple(carries))


def executor_for(skill: URIRef) -> Registration | None:
    """The executor registered for the skill (a bundled one is imported now), or None."""
    if skill not in _REGISTERED and skill in BUNDLED:
        target, carries = BUNDLED[skill]
        module, function = target.split(":")
        register(skill, getattr(importlib.import_module(module), function), carries)
    return _REGISTERED.get(skill)
