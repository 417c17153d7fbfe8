"""`kgoal check ENV GOAL`: is an environment in a goal, and if not, why not."""

from __future__ import annotations

from kgoal.cli import options
from kgoal.cli.options import EXIT_NO, EXIT_YES

NAME = "check"
HELP = "is an environment in a goal? (exit 0 yes, 1 no)"
DESCRIPTION = "Compare an environment state with a goal and explain every difference."


def add_arguments(parser) -> None:
    options.add_problem_arguments(parser, "concepts")
    options.add_choice(parser, "--engine", options.ENGINES, "native",
                       "native (fast, default) or pyshacl (the reference engine)")
    parser.add_argument("--verbose", "--all-reasons", dest="verbose", action="store_true",
                        help="explain every failing candidate (by default the closest few; the "
                             "rest are counted by kind of failure)")


def run(args) -> int:
    from kgoal.check.engines import engine_named
    from kgoal.check.verdict import SHOWN_CANDIDATES, check
    from kgoal.cli.report import check_text
    from kgoal.model.collection import paused_collection

    with paused_collection():  # one read and one check, whose objects all live to the end
        problem = options.read_problem(args)
        result = check(problem.environment, problem.goal, problem.knowledge, engine_named(args.engine))
    if args.json:
        options.print_json(result.to_json(shown=None if args.verbose else SHOWN_CANDIDATES))
    else:
        print(check_text(result, verbose=args.verbose))
    return EXIT_YES if result.satisfied else EXIT_NO
