"""`kgoal sweep ENV GOAL --variants N`: how often a goal succeeds over randomized environments
(or over recorded states: `kgoal sweep GOAL --environments GLOB` or `--store STORE`)."""

from __future__ import annotations

import sys
import time

from kgoal.cli import options
from kgoal.cli.options import EXIT_NO, EXIT_YES

NAME = "sweep"
HELP = "check, plan or run a goal over many randomized variants or recorded states, with a report"
DESCRIPTION = ("Draw N variants of ENV (positions, yaw, contents, open states, sizes, friction, mass; "
               "see --vary), check, plan or run each exactly as `kgoal check|plan|run` does, on a "
               "local Dask cluster or a remote one, and write DIR/results.jsonl and DIR/report.html. "
               "Exit 0 when every episode succeeded, 1 when some did not.")
MODES = ("check", "plan", "run")


def add_arguments(parser) -> None:
    parser.add_argument("files", nargs="+", metavar="ENV GOAL",
                        help="the environment to vary and the goal; only GOAL with --environments or --store")
    parser.add_argument("-o", "--output", metavar="DIR", default="kgoal-sweep",
                        help="folder for results.jsonl and report.html; a sweep started again with the "
                             "same folder goes on where it stopped (default: kgoal-sweep)")
    parser.add_argument("--variants", type=int, default=100, metavar="N",
                        help="variants to draw (default 100)")
    parser.add_argument("--seed", type=int, default=0, metavar="S",
                        help="the same seed gives the same variants and results (default 0)")
    parser.add_argument("--vary", metavar="FILE",
                        help="YAML or JSON spec of what varies and how much "
                             "(default: kgoal/sweep/default_vary.yaml)")
    parser.add_argument("--mode", choices=MODES, default="run",
                        help="how far each episode goes (default run)")
    parser.add_argument("--environments", metavar="GLOB", help="check or plan these recorded states instead")
    parser.add_argument("--store", metavar="STORE", help="check or plan every named graph of this store")
    parser.add_argument("--prefix", default="", help="with --store: only the graphs whose names start so")
    parser.add_argument("--workers", type=int, default=2, metavar="N",
                        help="local Dask worker processes; 0 runs in this process (default 2)")
    parser.add_argument("--scheduler", metavar="tcp://HOST:PORT",
                        help="send the sweep to this Dask scheduler")
    parser.add_argument("--batch", type=int, metavar="N", help="episodes per task (default: by mode)")
    parser.add_argument("--particles", action="store_true", help="run: liquid as spheres (slower)")
    parser.add_argument("--max-replans", type=int, default=3, metavar="N",
                        help="run: plans made again after a failure (default 3)")
    options.add_ontology_option(parser, "concepts and skills")
    parser.add_argument("--goal", dest="goal_iri", metavar="IRI",
                        help="the kg:Goal to use when the file holds several")
    parser.add_argument("--environment", dest="environment_iri", metavar="IRI",
                        help="the kg:Environment to vary when the file holds several")
    options.add_metric_option(parser)


MOST = 1_000_000  # variants, workers, batch or replans: past this a number is a typo, not a plan


def run(args) -> int:
    from kgoal.model.errors import KGoalError
    from kgoal.sweep.episode import Mode
    from kgoal.sweep.fanout import Workers
    from kgoal.sweep.job import states_job, variant_job
    from kgoal.sweep.report import write_report

    recorded = args.environments or args.store
    wanted = 1 if recorded else 2
    if len(args.files) != wanted:
        raise KGoalError("sweep takes ENV and GOAL, or only GOAL with --environments or --store"
                         f" (got {len(args.files)} file{'s' if len(args.files) != 1 else ''})")
    if args.workers < 0 or (args.batch is not None and args.batch < 1) or args.max_replans < 0:
        raise KGoalError("--workers and --max-replans must be 0 or more, --batch 1 or more")
    for flag, value in (("--variants", args.variants), ("--workers", args.workers),
                        ("--batch", args.batch or 1), ("--max-replans", args.max_replans)):
        if value > MOST:
            raise KGoalError(f"{flag} {value} is more than kgoal sweeps ({MOST})")
    options.output_folder(args.output)
    common = {"mode": Mode(args.mode), "ontology": args.ontology, "metric": args.metric,
              "particles": args.particles, "max_replans": args.max_replans, "goal_iri": args.goal_iri,
              "workers": Workers(args.workers, args.scheduler), "batch": args.batch}
    if recorded:
        job = states_job(args.files[0], args.output, pattern=args.environments, store=args.store,
                         prefix=args.prefix, **common)
    else:
        job = variant_job(args.files[0], args.files[1], args.output, variants=args.variants, seed=args.seed,
                          spec_file=args.vary, environment_iri=args.environment_iri, **common)
    bar = ProgressBar(sys.stderr)
    started = time.perf_counter()
    results, summary, already = job.run(bar.update)
    wall = time.perf_counter() - started
    bar.close()
    report = write_report(job.output, job.context, results, summary, wall, job.workers.describe())
    if already:
        print(f"resumed: {already} episodes were already done in {job.output}")
    print("\n".join(summary.lines()))
    print(f"wrote {job.output / 'results.jsonl'}, {report}")
    return EXIT_YES if summary.successes == summary.total else EXIT_NO


class ProgressBar:
    """One line on a terminal, redrawn as episodes finish; every tenth on a plain stream."""

    WIDTH = 30

    def __init__(self, stream):
        self.stream = stream
        self.tty = stream.isatty()
        self.successes = 0
        self.shown = -1

    def update(self, done: int, total: int, result: dict) -> None:
        self.successes += bool(result.get("success"))
        filled = self.WIDTH * done // total
        line = (f"[{'#' * filled}{'.' * (self.WIDTH - filled)}] {done}/{total} "
                f"({self.successes} succeeded)")
        if self.tty:
            self.stream.write("\r" + line)
        elif done * 10 // total != self.shown:
            self.shown = done * 10 // total
            self.stream.write(line + "\n")
        self.stream.flush()

    def close(self) -> None:
        if self.tty:
            self.stream.write("\n")
