"""An imported BDDL activity checked three ways: BDDL's own meaning of its goal (the oracle,
kgoal.rdf.bddl.semantics), plain pyshacl on the files, and kgoal where kgoal reads the goal.

Two scenes are checked: the `:init` and the witness in which every goal literal was made true.
The verdicts must agree with BDDL's; the witness must satisfy the goal. Used by the coverage
benchmark and its CI sample.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from enum import Enum
from pathlib import Path

from pyshacl import validate
from rdflib import Graph

from kgoal.check.engines import engine_named
from kgoal.check.verdict import check
from kgoal.model.errors import EnvironmentDataError, KGoalError
from kgoal.model.knowledge import Knowledge
from kgoal.model.resources import ontology_files
from kgoal.rdf.bddl.importer import ImportedActivity, import_problem
from kgoal.rdf.bddl.scene import scene_graph
from kgoal.rdf.bddl.semantics import holds
from kgoal.rdf.bddl.sexpr import NotExpressible
from kgoal.rdf.environment_file import environment_from_graph
from kgoal.rdf.goals import goal_from_graph
from kgoal.rdf.turtle import read_graph


class Outcome(Enum):
    EXPRESSED = "expressed exactly"
    REFUSED = "refused: not expressible"
    MALFORMED = "refused: malformed file"


@dataclass(frozen=True)
class SceneVerdicts:
    """One scene's verdicts: BDDL's, pyshacl's and kgoal's (None: kgoal does not read the goal)."""

    bddl: bool
    pyshacl: bool
    kgoal: bool | None
    pyshacl_seconds: float
    kgoal_seconds: float | None

    @property
    def agree(self) -> bool:
        return self.pyshacl == self.bddl and self.kgoal in (None, self.bddl)


@dataclass
class ActivityCheck:
    name: str
    outcome: Outcome
    construct: str | None = None  # what stopped a refused activity
    message: str | None = None
    kgoal_reads: bool = False  # kgoal's goal reader accepts the file
    kgoal_refusal: str | None = None
    init: SceneVerdicts | None = None
    witness: SceneVerdicts | None = None
    forms: list[str] = field(default_factory=list)

    @property
    def sound(self) -> bool:
        """Expressed, every verdict agreeing with BDDL's, and the witness satisfying the goal."""
        return (self.outcome is Outcome.EXPRESSED and self.init.agree and self.witness.agree
                and self.witness.bddl and self.goal_scene_held)

    @property
    def goal_scene_held(self) -> bool:
        """kgoal's model holds the goal scene (where kgoal reads the goal): BDDL's witness may
        put an object relative to itself, which no kgoal environment does."""
        return not self.kgoal_reads or self.witness.kgoal is not None


_BASE: Graph | None = None


def _base() -> Graph:
    global _BASE
    if _BASE is None:
        _BASE = read_graph(*ontology_files())
    return _BASE


def check_activity(path: str | Path, with_kgoal: bool = True) -> ActivityCheck:
    name = Path(path).parent.name
    try:
        activity = import_problem(path)
    except NotExpressible as exc:
        construct = exc.construct if exc.section == "goal" else f"{exc.construct} in the {exc.section}"
        return ActivityCheck(name, Outcome.REFUSED, construct, str(exc))
    except KGoalError as exc:
        return ActivityCheck(name, Outcome.MALFORMED, "malformed", str(exc))
    result = ActivityCheck(name, Outcome.EXPRESSED, forms=activity.goal.forms)
    knowledge = doc = None
    if with_kgoal:
        knowledge = Knowledge(_base() + activity.module, canonical_terms=True)
        try:
            doc = goal_from_graph(activity.goal.graph, knowledge, source=f"{name}/goal.ttl")
            result.kgoal_reads = True
        except KGoalError as exc:
            result.kgoal_refusal = exc.detail
    terms = activity.terms
    start = activity.init_scene
    result.init = _verdicts(activity, activity.init, holds(terms, start, terms.problem.goal),
                            knowledge, doc)
    goal_scene = activity.goal_scene
    result.witness = _verdicts(activity, scene_graph(terms, goal_scene),
                               holds(terms, goal_scene, terms.problem.goal), knowledge, doc)
    return result


def _verdicts(activity: ImportedActivity, data: Graph, expected: bool, knowledge, doc) -> SceneVerdicts:
    began = time.perf_counter()
    conforms, _, _ = validate(data, shacl_graph=activity.goal.graph, inference="none",
                              advanced=False, allow_warnings=True)
    shacl_seconds = time.perf_counter() - began
    verdict = seconds = None
    if doc is not None:
        began = time.perf_counter()
        try:
            environment = environment_from_graph(data, knowledge,
                                                 source=f"{activity.problem.name}/state")
        except EnvironmentDataError:
            # a goal scene outside kgoal's model (an entity placed relative to itself): no
            # kgoal verdict; the coverage table counts it as "no goal scene found"
            return SceneVerdicts(expected, bool(conforms), None, shacl_seconds, None)
        verdict = check(environment, doc, knowledge, engine_named("native")).satisfied
        seconds = time.perf_counter() - began
    return SceneVerdicts(expected, bool(conforms), verdict, shacl_seconds, seconds)
