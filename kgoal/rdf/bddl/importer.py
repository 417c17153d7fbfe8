"""`kgoal import bddl`: one BDDL problem as three kgoal files, written together.

- `synsets.ttl`: the ontology module (kgoal.rdf.bddl.module);
- `init.ttl`: the `:init` section as one kg:Environment (kgoal.rdf.bddl.scene);
- `goal.ttl`: the `:goal` as a SHACL goal (kgoal.rdf.bddl.goal).

Nothing is written when any of them cannot be made: a goal construct kgoal cannot state
exactly is refused with the construct and its line, never approximated.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path

from rdflib import Graph

from kgoal.model.files import write_together
from kgoal.rdf.bddl.goal import GoalTranslation, goal_graph
from kgoal.rdf.bddl.module import module_graph
from kgoal.rdf.bddl.predicates import Role
from kgoal.rdf.bddl.problem import Problem, read_problem
from kgoal.rdf.bddl.scene import Scene, init_scene, scene_graph
from kgoal.rdf.bddl.semantics import holds, witness
from kgoal.rdf.bddl.synsets import load_synsets
from kgoal.rdf.bddl.terms import ActivityTerms

MODULE, INIT, GOAL = "synsets.ttl", "init.ttl", "goal.ttl"


@dataclass
class ImportedActivity:
    """An activity's three graphs and what the import left out of the init."""

    terms: ActivityTerms
    module: Graph
    init: Graph
    init_scene: Scene
    goal: GoalTranslation
    notes: list[str] = field(default_factory=list)

    @property
    def problem(self) -> Problem:
        return self.terms.problem

    @cached_property
    def goal_scene(self) -> Scene:
        """The init with every goal literal made true in turn (`semantics.witness`), in
        kgoal's model of a state (one location per entity)."""
        return witness(self.terms, self.init_scene)

    @property
    def goal_scene_found(self) -> bool:
        """Whether that scene meets the goal as BDDL means it. When it does not, kgoal's model
        may hold no state meeting the goal (BDDL's goals may ask an object to be inside one
        thing and on another), which the import says instead of keeping quiet."""
        return holds(self.terms, self.goal_scene, self.problem.goal)

    def texts(self) -> dict[str, str]:
        return {MODULE: self.module.serialize(format="turtle"),
                INIT: self.init.serialize(format="turtle"),
                GOAL: self.goal.graph.serialize(format="turtle")}


def import_problem(path: str | Path) -> ImportedActivity:
    return import_parsed(read_problem(path))


def import_parsed(problem: Problem) -> ImportedActivity:
    terms = ActivityTerms(problem, load_synsets())
    module = module_graph(terms)
    scene, notes = init_scene(terms)
    false_flags = {(f.fact.predicate.name, *f.fact.args) for f in problem.init
                   if not f.positive and f.fact.predicate.role is Role.FLAG}
    goal = goal_graph(terms)
    return ImportedActivity(terms, module, scene_graph(terms, scene, false_flags), scene, goal, notes)


def write_activity(activity: ImportedActivity, folder: str | Path) -> list[Path]:
    """The three files into `folder` (created if missing), all or none."""
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    files = {folder / name: text for name, text in activity.texts().items()}
    write_together(files)
    return list(files)
