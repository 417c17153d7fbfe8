"""What several commands share: exit codes, options declared once, and reading ENV and GOAL.

Nothing here imports more than the standard library at module level, so building the parser
(and `kgoal --help`) stays instant; the library is imported when a command runs.
"""

from __future__ import annotations

import argparse
import importlib
import json
from collections.abc import Sequence
from dataclasses import dataclass
from functools import cached_property
from pathlib import Path
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from kgoal.model.environment import Environment
    from kgoal.model.knowledge import Knowledge
    from kgoal.rdf.goals import GoalDocument

EXIT_YES, EXIT_NO, EXIT_ERROR = 0, 1, 2
STORE_HELP = "ENV is a named graph of this store (a SPARQL store's URL, or a folder)"


class Choices(Sequence[str]):
    """The names an enumerated option allows, imported by name from the module that defines them
    the first time argparse asks, so the parser is built without importing the library. Also
    argparse's `type`: a wrong name is one sentence, "unknown KIND 'x'; choose one of ...", as
    the library says it."""

    def __init__(self, kind: str, module: str, attribute: str):
        self.kind = kind
        self._where = module, attribute

    @cached_property
    def names(self) -> tuple[str, ...]:
        module, attribute = self._where
        return tuple(getattr(importlib.import_module(module), attribute))

    def __getitem__(self, index):
        return self.names[index]

    def __len__(self) -> int:
        return len(self.names)

    def __call__(self, text: str) -> str:
        if text not in self.names:
            raise argparse.ArgumentTypeError(
                f"unknown {self.kind} {text!r}; choose one of {', '.join(self.names)}")
        return text


ENGINES = Choices("engine", "kgoal.check.engines", "ENGINES")
METRICS = Choices("metric", "kgoal.planning.planner", "METRICS")
STRATEGIES = Choices("strategy", "kgoal.planning.planner", "STRATEGIES")
FORMATS = Choices("format", "kgoal.rdf.sparql", "FORMATS")


def add_choice(parser: argparse.ArgumentParser, flag: str, choices: Choices, default: str,
               help: str, aliases: tuple[str, ...] = ()) -> None:
    """An option taking one of `choices`; the metavar keeps argparse from listing them early."""
    parser.add_argument(flag, *aliases, choices=choices, type=choices, default=default,
                        metavar=choices.kind.upper(), help=help)


def add_metric_option(parser: argparse.ArgumentParser) -> None:
    add_choice(parser, "--metric", METRICS, "steps", "steps (default) or duration")


def add_ontology_option(parser: argparse.ArgumentParser, own: str | None = None) -> None:
    """--ontology FILE, repeatable: the user's own modules, read with the bundled ontology."""
    parser.add_argument("--ontology", metavar="FILE", action="append", default=[],
                        help="an extra ontology module (Turtle)" + (f" with your own {own}" if own else ""))


STORE_TIMEOUT_HELP = ("seconds the store may take for each request, in total (default: grows with the size "
                      "sent or received)")


def add_timeout_option(parser: argparse.ArgumentParser, help: str = STORE_TIMEOUT_HELP) -> None:
    """--timeout SECONDS, declared once for every command that waits on a store: a total
    deadline for each exchange with it, however slowly it answers (default: a deadline that
    grows with the size of what is sent or received). Adding it twice to a parser is a no-op,
    so a command may add it for its own wait as well."""
    if "--timeout" in parser._option_string_actions:
        return
    parser.add_argument("--timeout", type=_seconds, default=None, metavar="SECONDS", help=help)


def _seconds(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"--timeout wants a number of seconds, not {text!r}") from None
    if not value > 0 or value == float("inf"):
        raise argparse.ArgumentTypeError(f"--timeout wants a positive finite number of seconds, not {text!r}")
    return value


def add_json_option(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--json", action="store_true", help="print the result as JSON")


def add_problem_arguments(parser: argparse.ArgumentParser, own: str, store_also: str = "",
                          timeout_help: str = STORE_TIMEOUT_HELP) -> None:
    """ENV and GOAL, and the options that say where they come from, shared by check, plan and run."""
    parser.add_argument("environment_file", metavar="ENV", help="environment state (Turtle)")
    parser.add_argument("goal_file", metavar="GOAL", help="goal (SHACL shapes in Turtle)")
    add_json_option(parser)
    parser.add_argument("--environment", metavar="IRI", help="the kg:Environment to use")
    parser.add_argument("--store", metavar="STORE", help=STORE_HELP + store_also)
    add_timeout_option(parser, timeout_help)
    parser.add_argument("--goal", metavar="IRI", help="the kg:Goal to use")
    add_ontology_option(parser, own)


@dataclass(frozen=True)
class Problem:
    """What check, plan and run work on: the knowledge, ENV and GOAL, read as the options say."""

    knowledge: Knowledge
    environment: Environment
    goal: GoalDocument


def read_problem(args: argparse.Namespace) -> Problem:
    from kgoal.rdf.goals import read_goal
    from kgoal.rdf.ontology import load_knowledge

    knowledge = load_knowledge(args.ontology)
    environment = read_environment_option(args, knowledge)
    return Problem(knowledge, environment, read_goal(args.goal_file, knowledge, goal=args.goal))


def read_environment_option(args: argparse.Namespace, knowledge: Knowledge) -> Environment:
    """ENV from its file, or from a named graph of --store."""
    from kgoal.model.errors import InputFileError
    from kgoal.rdf.environment_file import read_environment

    if not args.store:
        return read_environment(args.environment_file, knowledge, environment=args.environment)
    from kgoal.rdf.store import open_store

    data = open_store(args.store, timeout=args.timeout).get(args.environment_file)
    if not data.strip():
        raise InputFileError(f"store {args.store} has no graph {args.environment_file}",
                             file=args.environment_file)
    return read_environment(args.environment_file, knowledge, environment=args.environment, data=data)


def check_outputs(outputs, *inputs) -> None:
    """Every file the command will write, checked before any work (kgoal.model.files); inputs
    are the command's input files (None for an option not given; lists are flattened)."""
    from kgoal.model.files import check_outputs as check

    flat = [p for i in inputs for p in (i if isinstance(i, list | tuple) else [i]) if p is not None]
    check(outputs, flat)


def output_folder(path: str) -> Path:
    """The folder a command writes into: it may not exist yet, but it must not be a file."""
    from kgoal.model.errors import InputFileError

    folder = Path(path)
    if folder.exists() and not folder.is_dir():
        raise InputFileError("cannot be used as the output folder: it is a file", file=folder)
    return folder


def problem_inputs(args: argparse.Namespace) -> list:
    """The files check, plan and run read (ENV is a graph name with --store, not a file)."""
    return [None if args.store else args.environment_file, args.goal_file, *args.ontology]


def print_json(data) -> None:
    print(json.dumps(data, indent=2, ensure_ascii=False))
