"""The trace of a run: the distance to the goal after every step, as JSON and as Turtle.

Entry 0 is the state the simulation started in; every executed step (done or failed) adds one.
The Turtle form uses the ontology's trace vocabulary (kg:ExecutionTrace, kg:TraceStep), so the
traces of many runs can be loaded into one store and queried with SPARQL.
"""

from __future__ import annotations

from dataclasses import dataclass
from decimal import Decimal

from rdflib import BNode, Graph, Literal, URIRef
from rdflib.namespace import RDF, XSD

from kgoal.check.verdict import GoalDistance
from kgoal.model.environment import Node, add_node
from kgoal.model.terms import KG
from kgoal.planning.steps import Step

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
        if entry.step is not None:
            facts.append((KG.executedSkill, entry.step.skill.iri))
            for name, value in entry.step.arguments:
                facts.append((KG.hasArgument, _argument(graph, name, value)))
        for prop, value in facts:
            graph.add((node, prop, value))
    return graph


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
