"""`kgoal learn PRE POST -o GOAL`: a goal learnt from one demonstration and a few questions."""

from __future__ import annotations

import sys
from pathlib import Path

from kgoal.cli import options
from kgoal.cli.options import EXIT_YES

NAME = "learn"
HELP = "learn a goal from one demonstration"
DESCRIPTION = "Learn a goal from the states before and after a demonstration and a few questions."


def add_arguments(parser) -> None:
    parser.add_argument("before_file", metavar="PRE", help="environment before (Turtle)")
    parser.add_argument("after_file", metavar="POST", help="environment after (Turtle)")
    parser.add_argument("-o", "--output", metavar="GOAL", required=True, help="goal file to write")
    parser.add_argument("--answers", metavar="FILE",
                        help="answers keyed by question id (YAML or JSON) instead of asking")
    parser.add_argument("--defaults", action="store_true",
                        help="with --answers: take the default for unanswered questions")
    parser.add_argument("--ask-all", action="store_true",
                        help="ask every question, also those whose answer kgoal would assume")
    options.add_ontology_option(parser, "concepts")


def run(args) -> int:
    from kgoal.check.difference import difference
    from kgoal.learning.learner import learn
    from kgoal.learning.questions import ScriptedAnswers, TerminalAnswers
    from kgoal.model.files import write_text_atomically
    from kgoal.rdf.environment_file import read_environment
    from kgoal.rdf.goals import goal_to_graph
    from kgoal.rdf.ontology import load_knowledge

    output = Path(args.output)
    options.check_outputs([output], args.before_file, args.after_file, args.answers, args.ontology)
    knowledge = load_knowledge(args.ontology)
    before = read_environment(args.before_file, knowledge)
    after = read_environment(args.after_file, knowledge)
    answers = (ScriptedAnswers.read(args.answers, defaults=args.defaults) if args.answers
               else TerminalAnswers(sys.stdin, sys.stdout))
    result = learn(difference(before, after, knowledge), knowledge, answers, ask_all=args.ask_all)
    write_text_atomically(output, goal_to_graph(result.goal).serialize(format="turtle"))
    print(f"asked {len(result.asked)} question{'s' if len(result.asked) != 1 else ''}"
          + (f": {', '.join(result.asked)}" if result.asked else ""))
    for assumption in result.assumed:
        print(f"assumed {assumption}")
    for note in result.noted:
        print(f"note: {note}")
    print(f"wrote {output}")
    return EXIT_YES
