"""The liquid-model interface: what the scene and the pouring skill ask of liquid."""

from __future__ import annotations

from abc import ABC, abstractmethod
from decimal import Decimal

from rdflib import URIRef

from kgoal.simulation.liquid.ledger import LiquidLedger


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

    @abstractmethod
    def ledger(self, scene, held: frozenset[URIRef] = frozenset()) -> LiquidLedger:
        """Where every litre is now: in each container, in the containers or utensils in
        `held` (the gripper's), or spilled and where."""

    def observers(self) -> list:
        """Observers of the scene a run adds for this model (see Scene.observers)."""
        return []
