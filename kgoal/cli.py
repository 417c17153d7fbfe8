"""The `kgoal` command line. Exit codes as pyshacl's: 0 yes, 1 no, 2 bad input or error.

Heavy modules (rdflib, pyshacl) are imported inside the commands, so `kgoal --help` is instant
and `kgoal check` on a small kitchen stays well under half a second.
"""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Sequence

EXIT_YES, EXIT_NO, EXIT_ERROR = 0, 1, 2


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="kgoal",
        description="Task goal states that allow variation: check, explain, plan, execute, learn.",
    )
    parser.add_argument("--debug", action="store_true", help="show tracebacks on errors")
    commands = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)

    check = commands.add_parser("check", help="is an environment in a goal? (exit 0 yes, 1 no)",
                                description="Compare an environment state with a goal and "
                                            "explain every difference.")
    check.add_argument("environment_file", metavar="ENV", help="environment state (Turtle)")
    check.add_argument("goal_file", metavar="GOAL", help="goal (SHACL shapes in Turtle)")
    check.add_argument("--json", action="store_true", help="print the result as JSON")
    check.add_argument("--engine", choices=("native", "pyshacl"), default="native",
                       help="native (fast, default) or pyshacl (the reference engine)")
    check.add_argument("--environment", metavar="IRI", help="the kg:Environment to use")
    check.add_argument("--goal", metavar="IRI", help="the kg:Goal to use")
    check.add_argument("--ontology", metavar="FILE", action="append", default=[],
                       help="an extra ontology module (Turtle) with your own concepts")
    check.add_argument("--verbose", action="store_true", help="list every failing candidate")
    check.set_defaults(run=_run_check)
    return parser


def _run_check(args) -> int:
    from kgoal.check import check
    from kgoal.engines import engine_named
    from kgoal.environment import read_environment
    from kgoal.goal import read_goal
    from kgoal.knowledge import load_knowledge

    knowledge = load_knowledge(args.ontology)
    env = read_environment(args.environment_file, knowledge, environment=args.environment)
    doc = read_goal(args.goal_file, knowledge, goal=args.goal)
    result = check(env, doc, knowledge, engine_named(args.engine))
    if args.json:
        print(json.dumps(result.to_json(), indent=2, ensure_ascii=False))
    else:
        from kgoal.report import check_text

        print(check_text(result, verbose=args.verbose))
    return EXIT_YES if result.satisfied else EXIT_NO


def main(argv: Sequence[str] | None = None) -> int:
    parser = _parser()
    try:
        args = parser.parse_args(argv)
    except SystemExit as exc:  # argparse has printed its message
        return EXIT_ERROR if exc.code not in (0, None) else EXIT_YES
    try:
        return args.run(args)
    except Exception as exc:
        from kgoal.errors import KGoalError

        if args.debug:
            raise
        if isinstance(exc, KGoalError):
            print(f"kgoal: {exc}", file=sys.stderr)
        else:
            print(f"kgoal: internal error: {type(exc).__name__}: {exc} (run with --debug for the "
                  "traceback)", file=sys.stderr)
        return EXIT_ERROR


if __name__ == "__main__":
    sys.exit(main())
