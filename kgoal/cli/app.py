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
import contextlib
import logging
import sys
import warnings
from collections.abc import Iterator, Sequence

from kgoal.cli import (
    check,
    demo,
    importing,
    learn,
    observe,
    ontology,
    plan,
    query,
    run,
    serve,
    skills,
    store,
    sweep,
)
from kgoal.cli.options import EXIT_ERROR, EXIT_YES

COMMANDS = (check, plan, learn, run, sweep, observe, demo, query, serve, store, skills, ontology, importing)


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
        with _quiet_libraries(args.debug):
            return args.run(args)
    except SystemExit as exc:  # --help has been printed
        return EXIT_YES if exc.code in (0, None) else EXIT_ERROR
    except BrokenPipeError:  # the reader went away (| head): nothing more to say
        sys.stderr.close()
        return EXIT_YES
    except (Exception, MemoryError) as exc:  # out of memory is an error (2), never "no" (1)
        if args is not None and args.debug:
            raise
        print(f"kgoal: {_one_line(_sentence(exc))}", file=sys.stderr)
        return EXIT_ERROR


@contextlib.contextmanager
def _quiet_libraries(debug: bool) -> Iterator[None]:
    """Library warnings and log records kept off stderr while a command runs (--debug shows
    them): kgoal checks what it uses from its inputs and says so in its own sentence, so what a
    library says besides (NumPy's RuntimeWarnings, imageio's notes, rdflib's literal complaints)
    only buries that sentence."""
    if debug:
        yield
        return
    root = logging.getLogger()
    quiet = logging.NullHandler()  # a handler on the root keeps logging's last resort silent
    root.addHandler(quiet)
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            yield
    finally:
        root.removeHandler(quiet)


LONGEST_SENTENCE = 400  # characters: a parser's list of what it expected can run to pages


def _one_line(message: str) -> str:
    """The message on one line (parsers quote the offending text with its line breaks), cut to
    LONGEST_SENTENCE characters."""
    line = " ".join(message.split())
    return line if len(line) <= LONGEST_SENTENCE else line[:LONGEST_SENTENCE - 3] + "..."


def _sentence(exc: BaseException) -> str:
    from kgoal.model.errors import KGoalError

    if isinstance(exc, KGoalError):
        return str(exc)
    if isinstance(exc, MemoryError):
        return "ran out of memory; the input is too large for this machine"
    first = (str(exc).strip().splitlines() or ["no message"])[0][:200]
    return (f"internal error, a bug in kgoal and not in your files: {first} "
            "(run with --debug for the traceback)")


if __name__ == "__main__":
    sys.exit(main())
