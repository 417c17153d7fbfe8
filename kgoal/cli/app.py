"""The `kgoal` command line, built from its command modules. Exit codes as pyshacl's: 0 yes,
1 no, 2 bad input or error.

Each command module says its NAME, HELP and DESCRIPTION and gives `add_arguments(parser)` and
`run(args)`; COMMANDS lists them in the order `kgoal --help` shows. Command modules import the
library inside `run`, so `kgoal --help` is instant and `kgoal check` on a small kitchen stays
well under half a second. Every error, a usage error included, ends here as one sentence on
stderr and exit 2; `--debug` shows the traceback instead.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence

from kgoal.cli import check, demo, learn, observe, ontology, plan, query, run, serve, skills, store, sweep
from kgoal.cli.options import EXIT_ERROR, EXIT_YES

COMMANDS = (check, plan, learn, run, sweep, observe, demo, query, serve, store, skills, ontology)


class _Parser(argparse.ArgumentParser):
    """argparse, with a usage error raised to `main` as one sentence, not printed with the usage."""

    def error(self, message: str):
        from kgoal.model.errors import KGoalError

        raise KGoalError(f"{message} (see {self.prog} --help)")


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="kgoal", description="Task goal states that allow variation: check, explain, "
                                               "plan, execute, learn.")
    parser.add_argument("--debug", action="store_true", help="show tracebacks on errors")
    commands = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)
    for command in COMMANDS:
        sub = commands.add_parser(command.NAME, help=command.HELP, description=command.DESCRIPTION)
        command.add_arguments(sub)
        sub.set_defaults(run=command.run)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    args = None
    try:
        args = build_parser().parse_args(argv)
        return args.run(args)
    except SystemExit as exc:  # --help has been printed
        return EXIT_YES if exc.code in (0, None) else EXIT_ERROR
    except BrokenPipeError:  # the reader went away (| head): nothing more to say
        sys.stderr.close()
        return EXIT_YES
    except Exception as exc:
        if args is not None and args.debug:
            raise
        print(f"kgoal: {_sentence(exc)}", file=sys.stderr)
        return EXIT_ERROR


def _sentence(exc: Exception) -> str:
    from kgoal.model.errors import KGoalError

    if isinstance(exc, KGoalError):
        return str(exc)
    return f"internal error: {type(exc).__name__}: {exc} (run with --debug for the traceback)"


if __name__ == "__main__":
    sys.exit(main())
