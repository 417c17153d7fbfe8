"""`kgoal import bddl PROBLEM.bddl -o DIR`: a BEHAVIOR-1K activity as kgoal files.

Writes DIR/synsets.ttl (the synset hierarchy as an ontology module), DIR/init.ttl (the `:init`
as an environment) and DIR/goal.ttl (the `:goal` as a SHACL goal), all or none. A goal construct
kgoal cannot state exactly is refused in one sentence naming it and its line (exit 2).
"""

from __future__ import annotations

from kgoal.cli import options
from kgoal.cli.options import EXIT_YES

NAME = "import"
HELP = "turn another format's task into kgoal files (BEHAVIOR-1K's BDDL)"
DESCRIPTION = "Import a task written in another format as kgoal's ontology module, environment and goal."


def add_arguments(parser) -> None:
    formats = parser.add_subparsers(dest="format", metavar="FORMAT", required=True)
    bddl = formats.add_parser(
        "bddl", help="a BEHAVIOR-1K activity (problem0.bddl)",
        description="Read a BDDL problem and write DIR/synsets.ttl (its synsets as an OWL module "
                    "importing kgoal's ontology), DIR/init.ttl (its :init as one kg:Environment) and "
                    "DIR/goal.ttl (its :goal as a SHACL goal). Check them with: kgoal check "
                    "DIR/init.ttl DIR/goal.ttl --ontology DIR/synsets.ttl")
    bddl.add_argument("problem", metavar="PROBLEM.bddl", help="the BDDL problem file")
    bddl.add_argument("-o", "--output", metavar="DIR", required=True,
                      help="the folder to write into (created if missing)")


def run(args) -> int:
    from kgoal.rdf.bddl.importer import GOAL, INIT, MODULE, import_problem, write_activity

    folder = options.output_folder(args.output)
    activity = import_problem(args.problem)
    if folder.exists():
        options.check_outputs([folder / n for n in (MODULE, INIT, GOAL)], args.problem)
    written = write_activity(activity, folder)
    scene = activity.init_scene
    print(f"{activity.problem.name}: {len(scene.present)} entities, "
          f"{len(activity.goal.forms)} goal part(s): " + "; ".join(activity.goal.forms))
    for fact in activity.goal.implied:
        print(f"implied: {fact}")
    for note in activity.notes:
        print(note)
    if not activity.goal_scene_found:
        print("note: making each goal literal true in turn reached no state that meets the goal in "
              "kgoal's model (one location per entity, none relative to itself); kgoal may find none")
    print("wrote " + ", ".join(str(p) for p in written))
    return EXIT_YES
