"""The trace of a run: the distance to the goal after every step, as JSON and as Turtle.

Entry 0 is the state the simulation started in; every executed step (done or failed) adds one.
The Turtle form uses the ontology's trace vocabulary (kg:ExecutionTrace, kg:TraceStep), so the
traces of many runs can be loaded into one store and queried with SPARQL. Every entry says where
the liquid was when it ended (`liquid.ledger`): litres in containers, in the hand, spilled and
where (kg:litresInContainers, kg:litresInHand, kg:litresSpilled, kg:hasSpill).
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass
from decimal import Decimal

from rdflib import BNode, Graph, Literal, URIRef
from rdflib.namespace import RDF, XSD

from kgoal.check.verdict import GoalDistance
from kgoal.model.environment import Node, add_node
from kgoal.model.terms import KG
from kgoal.planning.steps import Step
from kgoal.simulation.liquid.ledger import FLOOR, LiquidLedger, litres_text, tidy

START, DONE, FAILED = "start", "done", "failed"


@dataclass(frozen=True)
class TraceEntry:
    index: int
    status: str  # START, DONE or FAILED
    step: Step | None
    satisfied: bool
    distance: GoalDistance
    simulated: float  # seconds since the run started
    reason: str | None = None
    replanned: bool = False  # a new plan was made after this entry
    measured: Decimal | None = None  # litres that arrived, for a pour
    liquid: LiquidLedger | None = None  # where every litre was when the step ended

    @property
    def description(self) -> str:
        return "initial state" if self.step is None else self.step.describe()

    def to_json(self) -> dict:
        out = {"index": self.index, "status": self.status, "description": self.description,
               "satisfied": self.satisfied, "distance": self.distance.to_json(),
               "simulated_seconds": round(self.simulated, 3), "replanned": self.replanned}
        if self.step is not None:
            out.update(self.step.to_json())
        if self.reason is not None:
            out["reason"] = self.reason
        if self.measured is not None:
            out["measured_litres"] = str(self.measured)
        if self.liquid is not None:
            out["liquid"] = self.liquid.to_json()
        return out


def trace_graph(iri: URIRef, entries: list[TraceEntry], environment: URIRef,
                goal: URIRef | None) -> Graph:
    """The trace as RDF: one kg:TraceStep per entry, each step's arguments as kg:StepArgument."""
    graph = Graph()
    graph.bind("kg", KG._NS)
    graph.add((iri, RDF.type, KG.ExecutionTrace))
    graph.add((iri, KG.tracedEnvironment, environment))
    if goal is not None:
        graph.add((iri, KG.tracedGoal, goal))
    for entry in entries:
        node = URIRef(f"{iri}/step/{entry.index}")
        graph.add((iri, KG.hasTraceStep, node))
        facts = [(RDF.type, KG.TraceStep),
                 (KG.stepIndex, Literal(entry.index, datatype=XSD.nonNegativeInteger)),
                 (KG.stepDescription, Literal(entry.description)),
                 (KG.stepStatus, Literal(entry.status)),
                 (KG.satisfiesGoal, Literal(entry.satisfied)),
                 (KG.unmetVariations, Literal(entry.distance.unmet, datatype=XSD.nonNegativeInteger)),
                 (KG.failingChecks, Literal(entry.distance.failing, datatype=XSD.nonNegativeInteger)),
                 (KG.goalGap, Literal(entry.distance.gap, datatype=XSD.decimal)),
                 (KG.simulatedTime, Literal(Decimal(f"{entry.simulated:.3f}"), datatype=XSD.decimal))]
        if entry.reason is not None:
            facts.append((KG.failureReason, Literal(entry.reason)))
        if entry.liquid is not None:
            facts += _liquid_facts(graph, entry.liquid)
        if entry.step is not None:
            facts.append((KG.executedSkill, entry.step.skill.iri))
            for name, value in entry.step.arguments:
                facts.append((KG.hasArgument, _argument(graph, name, value)))
        for prop, value in facts:
            graph.add((node, prop, value))
    return graph


def _liquid_facts(graph: Graph, ledger: LiquidLedger) -> list:
    """The litres in containers, in the hand and spilled, and one kg:LiquidSpill per place."""
    facts = [(KG.litresInContainers, Literal(tidy(ledger.in_containers), datatype=XSD.decimal)),
             (KG.litresInHand, Literal(tidy(ledger.held), datatype=XSD.decimal)),
             (KG.litresSpilled, Literal(tidy(ledger.spilled), datatype=XSD.decimal))]
    for place, litres in ledger.spilled_where.items():
        spill = BNode()
        graph.add((spill, RDF.type, KG.LiquidSpill))
        graph.add((spill, KG.spillLitres, Literal(tidy(litres), datatype=XSD.decimal)))
        if place is not None:  # no kg:spilledOnto: the floor
            graph.add((spill, KG.spilledOnto, place))
        facts.append((KG.hasSpill, spill))
    return facts


def _argument(graph: Graph, name: str, value) -> BNode:
    node = BNode()
    graph.add((node, RDF.type, KG.StepArgument))
    graph.add((node, KG.argumentName, Literal(name)))
    if isinstance(value, URIRef):
        graph.add((node, KG.argumentEntity, value))
    elif isinstance(value, Decimal):
        graph.add((node, KG.argumentValue, Literal(value, datatype=XSD.decimal)))
    elif isinstance(value, Node):  # a destination, written as environments write locations
        graph.add((node, KG.argumentLocation, add_node(graph, value)))
    return node


@dataclass(frozen=True)
class LiquidEvent:
    """Litres that left the containers meant for them during one step: spilled onto a place
    (None: the floor), or `into` a container no skill was pouring into (a fallen cup's milk
    that ran into the bowl beside it; it is counted in that container)."""

    entry: TraceEntry
    place: URIRef | None
    litres: Decimal
    into: bool = False

    def to_json(self) -> dict:
        return {"step": self.entry.index, "description": self.entry.description,
                "place": FLOOR if self.place is None else str(self.place),
                "litres": litres_text(self.litres), "kind": "into" if self.into else "onto"}


def liquid_events(entries: list[TraceEntry]) -> list[LiquidEvent]:
    """Each step's new spills and astray pours, from the difference of consecutive ledgers."""
    events = []
    for earlier, entry in itertools.pairwise(entries):
        if earlier.liquid is None or entry.liquid is None:
            continue
        events += [LiquidEvent(entry, place, litres) for place, litres in
                   entry.liquid.spilled_since(earlier.liquid).items()]
        events += [LiquidEvent(entry, place, litres, into=True) for place, litres in
                   entry.liquid.astray_since(earlier.liquid).items()]
    return events
