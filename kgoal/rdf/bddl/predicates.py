"""BDDL's predicates and the kgoal terms each one means, in one table.

A predicate's Role says how it maps: a Boolean state property of its one argument, a location
(the subject's kg:location with a kg:relation and kg:reference the object: an entity has one),
a symmetric relation to another entity (kg:nextTo), a substance on or in the subject
(kg:coveredWith; kg:containsSubstance for some of it, kg:contentType with kg:isFilled for
filled with it), or the object's existence (`real`). `inroom` (rooms are not
objects), `insource` (a sink is a source of water) and `future` (not yet in the world) only set
up the initial scene; the importer says what it leaves out.
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import Enum

from rdflib import URIRef

from kgoal.model.terms import KG


class Role(Enum):
    FLAG = "a Boolean state of the object"
    LOCATION = "where the object stands: relation and reference"
    NEIGHBOUR = "a symmetric relation to another object"
    SUBSTANCE = "a substance on the object"
    CONTENT = "the substance a container holds"
    FILLED = "a container filled with a substance"
    EXISTENCE = "the object exists"
    SCENE = "initial scene only"


@dataclass(frozen=True)
class Predicate:
    name: str
    role: Role
    term: URIRef | None = None  # the property, or the kg:SpatialRelation for a location

    @property
    def arity(self) -> int:
        return 1 if self.role in (Role.FLAG, Role.EXISTENCE) or self.name == "future" else 2


PREDICATES: dict[str, Predicate] = {p.name: p for p in (
    Predicate("cooked", Role.FLAG, KG.isCooked),
    Predicate("frozen", Role.FLAG, KG.isFrozen),
    Predicate("hot", Role.FLAG, KG.isHot),
    Predicate("toggled_on", Role.FLAG, KG.isToggledOn),
    Predicate("broken", Role.FLAG, KG.isBroken),
    Predicate("folded", Role.FLAG, KG.isFolded),
    Predicate("unfolded", Role.FLAG, KG.isUnfolded),
    Predicate("on_fire", Role.FLAG, KG.isOnFire),
    Predicate("open", Role.FLAG, KG.isOpen),
    Predicate("ontop", Role.LOCATION, KG.OnTop),
    Predicate("inside", Role.LOCATION, KG.Inside),
    Predicate("under", Role.LOCATION, KG.Under),
    Predicate("attached", Role.LOCATION, KG.Attached),
    Predicate("draped", Role.LOCATION, KG.DrapedOver),
    Predicate("overlaid", Role.LOCATION, KG.OverlaidOn),
    Predicate("nextto", Role.NEIGHBOUR, KG.nextTo),
    Predicate("touching", Role.NEIGHBOUR, KG.touching),
    Predicate("covered", Role.SUBSTANCE, KG.coveredWith),
    Predicate("saturated", Role.SUBSTANCE, KG.saturatedWith),
    Predicate("contains", Role.CONTENT, KG.containsSubstance),
    Predicate("filled", Role.FILLED, KG.contentType),
    Predicate("real", Role.EXISTENCE),
    Predicate("inroom", Role.SCENE),
    Predicate("insource", Role.SCENE),
    Predicate("future", Role.SCENE),
)}

SUBSTANCE_ROLES = frozenset({Role.SUBSTANCE, Role.CONTENT, Role.FILLED})
CONTAINER_ROLES = frozenset({Role.CONTENT, Role.FILLED})
