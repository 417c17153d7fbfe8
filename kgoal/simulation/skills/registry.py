"""Executors by skill IRI, each with the check of whether it can be carried out in a given scene.
The bundled ones are named here and imported on first use (a bundled module's `feasible`
function, when it has one, is its check); others are added with `register`."""

from __future__ import annotations

import importlib
from collections.abc import Callable
from dataclasses import dataclass

from rdflib import URIRef

from kgoal.model.terms import KG

Executor = Callable[..., None]  # executor(run: Execution, step: Step)
# feasible(scene, panda, step) -> why the step cannot be carried out there, or None if it can:
# poses computed and checked by inverse kinematics, without stepping the physics
Feasibility = Callable[..., "str | None"]


@dataclass(frozen=True)
class Registration:
    executor: Executor
    carries: tuple[str, ...]  # the parameters naming the entities it may move
    check: Feasibility | None = None  # None: the executor declares no feasibility check

    def feasible(self, scene, panda, step) -> str | None:
        """Why the step cannot be carried out in `scene` (in words), or None when it can or
        when the executor has no check (`checked` tells the two apart)."""
        return None if self.check is None else self.check(scene, panda, step)

    @property
    def checked(self) -> bool:
        return self.check is not None


# skill IRI -> ("module:function", carries)
BUNDLED: dict[URIRef, tuple[str, tuple[str, ...]]] = {
    KG.PickAndPlace: ("kgoal.simulation.skills.pick_and_place:pick_and_place", ("object",)),
    KG.OpeningContainer: ("kgoal.simulation.skills.opening:open_container", ()),
    KG.Pouring: ("kgoal.simulation.skills.pouring:pour", ("source",)),
    KG.Scooping: ("kgoal.simulation.skills.scooping:scoop", ("utensil",)),
}
FEASIBILITY = "feasible"  # the name of a bundled module's feasibility check
_REGISTERED: dict[URIRef, Registration] = {}


def register(skill: URIRef, executor: Executor, carries: tuple[str, ...] = (),
             feasible: Feasibility | None = None) -> None:
    """Make `executor` carry out `skill`; `carries` names the parameters whose entities it may
    move (every other object must stay where it is); `feasible` checks a step beforehand."""
    _REGISTERED[skill] = Registration(executor, tuple(carries), feasible)


def executor_for(skill: URIRef) -> Registration | None:
    """The executor registered for the skill (a bundled one is imported now), or None."""
    if skill not in _REGISTERED and skill in BUNDLED:
        target, carries = BUNDLED[skill]
        module, function = target.split(":")
        loaded = importlib.import_module(module)
        register(skill, getattr(loaded, function), carries, getattr(loaded, FEASIBILITY, None))
    return _REGISTERED.get(skill)
