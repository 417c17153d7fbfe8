"""The paper's planning experiment as data (III-D and its result table).

Bowl B (0.5 L), milk carton M (1.0 L), cups C1 and C2 (0.3 L). Criteria: C1 the variation type
(fixed, interval, union of intervals); C2 the target t relative to B's content level cL and
volume cV (t < cL <= cV; cL < t < cV; cL < t containing cV; cL <= cV < t); C3 whether the
environment can reach it (yes, no): each "no" cell is built in an environment where no plan
exists (the brute force in the tests confirms it), as the paper's table says. C2.4 with C3 yes
is impossible, so the upper table has 21 cells. The lower table adds open intervals and two
instance variations, where the paper's independent per-variation planning fails.
`examples/paper_experiment.py` prints the table; the outcomes each cell is expected to have are
the tests' (`tests/paper_expectations.py`).
"""

from __future__ import annotations

from dataclasses import dataclass
from decimal import Decimal
from itertools import product

from rdflib import URIRef

from kgoal.model.environment import Environment, build_environment, entity, location
from kgoal.model.knowledge import Knowledge
from kgoal.model.terms import KG
from kgoal.rdf.goals import GoalDocument, goal_from_graph, goal_to_graph
from kgoal.variations.algebra import (
    CollectionTypeA,
    ConceptVariation,
    EnvironmentVariation,
    Fixed,
    InstanceVariation,
    Interval,
    PropertyVariation,
    Union,
    Variation,
    closed,
    open_interval,
)

NS = "https://w3id.org/kgoal/examples/experiment#"

# level of B, M, C1, C2 in each environment (volumes 0.5, 1.0, 0.3, 0.3; all open, all milk)
ENVIRONMENTS = {
    "enough": ("0.20", "0.10", "0.10", "0.10"),  # the others hold 0.30 L, with room to spare
    "scarce": ("0.20", "0.05", "0.05", "0.00"),  # the others hold only 0.10 L
    "scant": ("0.20", "0.05", "0.02", "0.00"),  # 0.07 L: too little for 0.28 L in B as well
    "full": ("0.20", "1.0", "0.3", "0.3"),  # the others are full: nowhere to pour out
}
VOLUMES = ("0.5", "1.0", "0.3", "0.3")
NAMES = ("B", "M", "C1", "C2")
CONCEPTS = (KG.Bowl, KG.Carton, KG.Cup, KG.Cup)


def kitchen(name: str, knowledge: Knowledge) -> Environment:
    levels = ENVIRONMENTS[name]
    table = entity(NS + "Table", KG.Table)
    containers = [
        entity(NS + n, c, contentVolume=v, contentLevel=lv, isOpen=True, contentType=KG.Milk,
               location=location(NS + "Table", x=Decimal(i) / 5))
        for i, (n, c, v, lv) in enumerate(zip(NAMES, CONCEPTS, VOLUMES, levels, strict=True))
    ]
    return build_environment(NS + name, [table, *containers], knowledge)


@dataclass(frozen=True)
class Cell:
    """One experiment: the environment and the goal's (concept, level variation) per instance
    variation."""

    name: str
    environment: str
    variations: tuple[tuple[URIRef, Variation], ...]

    def goal(self, knowledge: Knowledge) -> GoalDocument:
        elements = [
            InstanceVariation(iri=URIRef(f"{NS}V{i + 1}"), concept=ConceptVariation(concept),
                              properties=(PropertyVariation(KG.contentLevel, level),))
            for i, (concept, level) in enumerate(self.variations)
        ]
        goal = EnvironmentVariation(URIRef(NS + "Goal"), CollectionTypeA(elements))
        return goal_from_graph(goal_to_graph(goal), knowledge, source=f"experiment {self.name}")


def _d(text: str) -> Decimal:
    return Decimal(text)


FIXED = {"C2.1": Fixed(_d("0.10")), "C2.2": Fixed(_d("0.35")), "C2.3": Fixed(_d("0.5")),
         "C2.4": Fixed(_d("0.6"))}
INTERVAL = {"C2.1": closed("0.05", "0.15"), "C2.2": closed("0.28", "0.32"),
            "C2.3": closed("0.45", "0.5"), "C2.4": closed("0.55", "0.7")}
UNION = {"C2.1": Union([closed("0.02", "0.05"), closed("0.10", "0.15")]),
         "C2.2": Union([closed("0.28", "0.32"), Interval("0.45", "0.5", True, False)]),
         "C2.3": Union([closed("0.42", "0.44"), closed("0.48", "0.5")]),
         "C2.4": Union([closed("0.55", "0.6"), closed("0.8", "0.9")])}
TYPES = {"C1.1": FIXED, "C1.2": INTERVAL, "C1.3": UNION}
# which environment makes a C2 case reachable (C3.1) or not (C3.2)
REACHABLE = {"C2.1": ("enough", "full"), "C2.2": ("enough", "scant"), "C2.3": ("enough", "scarce"),
             "C2.4": (None, "enough")}

C3 = ("C3.1", "C3.2")  # reachable, unreachable


def upper_table() -> list[Cell]:
    """The 21 cells of C1 x C2 x C3 (C2.4 cannot be reachable)."""
    cells = []
    for c1, c2, c3 in product(TYPES, REACHABLE, C3):
        env = REACHABLE[c2][C3.index(c3)]
        if env is not None:
            cells.append(Cell(f"{c1} {c2} {c3}", env, ((KG.Bowl, TYPES[c1][c2]),)))
    return cells


def lower_table() -> list[Cell]:
    """Open intervals, and two instance variations whose independent plans interfere."""
    return [
        Cell("open interval", "enough", ((KG.Bowl, open_interval("0.28", "0.32")),)),
        Cell("half-open at the volume", "enough", ((KG.Bowl, Interval("0.45", "0.5", False, True)),)),
        Cell("two variations, shared source", "enough",
             ((KG.Bowl, closed("0.30", "0.32")), (KG.Cup, closed("0.18", "0.20")))),
        Cell("two variations, one pour serves both", "enough",
             ((KG.Bowl, closed("0.05", "0.10")), (KG.Cup, closed("0.18", "0.22")))),
    ]
