"""`kgoal plan ENV GOAL`: the cheapest verified plan into a goal, or why there is none."""

from __future__ import annotations

from kgoal.cli import options
from kgoal.cli.options import EXIT_NO, EXIT_YES

NAME = "plan"
HELP = ("find the cheapest plan into a goal (exit 0 planned or already there, 1 unreachable or "
        "no plan found within the budget)")
DEFAULT_TIMEOUT = "20"  # seconds, as kgoal.planning.results.TIMEOUT (a test keeps them equal)
DESCRIPTION = "Plan the skills that bring an environment into a goal."


def add_arguments(parser) -> None:
    options.add_problem_arguments(
        parser, "concepts and skills",
        timeout_help=f"seconds the search may take; past them it stops and says that it proved nothing "
                     f"(default {DEFAULT_TIMEOUT}); with --store, also each request's total deadline")
    options.add_metric_option(parser)
    options.add_choice(parser, "--strategy", options.STRATEGIES, "joint",
                       "joint (default, plans all variations together), paper (the paper's "
                       "per-difference procedure) or kairos (the problem compiled for the Kairos "
                       "planner; pip install 'kgoal[kairos]'); --planner is the same option",
                       aliases=("--planner",))


def run(args) -> int:
    from kgoal.cli.report import plan_text
    from kgoal.planning.planner import PlanStatus, plan

    problem = options.read_problem(args)
    result = plan(problem.environment, problem.goal, problem.knowledge, metric=args.metric,
                  strategy=args.strategy,
                  timeout=float(DEFAULT_TIMEOUT) if args.timeout is None else args.timeout)
    if args.json:
        options.print_json(result.to_json())
    else:
        print(plan_text(result))
    return EXIT_NO if result.status is PlanStatus.UNREACHABLE or not result.verified else EXIT_YES
