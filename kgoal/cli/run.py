"""`kgoal run ENV GOAL`: plan, execute with a simulated Panda, read back, replan, verify."""

from __future__ import annotations

import json
import sys
from pathlib import Path

from kgoal.cli import options
from kgoal.cli.options import EXIT_NO, EXIT_YES

OUTPUTS = ("final.ttl", "trace.ttl", "trace.json")  # in the output folder, in this order
NAME = "run"
HELP = "plan, execute with a simulated Panda, verify (exit 0 only when the final state is in the goal)"
DESCRIPTION = ("Plan into the goal, execute the plan with a Franka Panda in PyBullet, read the state "
               "back after every skill, replan on failure, and verify the final state.")


def add_arguments(parser) -> None:
    options.add_problem_arguments(parser, "concepts and skills",
                                  "; the final state and the trace go back into it")
    parser.add_argument("-o", "--output", metavar="DIR", default="kgoal-run",
                        help="folder for final.ttl, trace.ttl and trace.json (default: kgoal-run)")
    parser.add_argument("--record", metavar="VIDEO", help="record the run as .mp4 or .gif")
    parser.add_argument("--gui", action="store_true", help="watch in PyBullet's window (needs a screen)")
    parser.add_argument("--realtime", action="store_true", help="run at the speed of the wall clock")
    parser.add_argument("--particles", action="store_true",
                        help="simulate liquid as spheres (10 mL each) and count what arrives (slower)")
    options.add_metric_option(parser)
    parser.add_argument("--max-replans", type=int, default=3, metavar="N",
                        help="plans made again from the state read back after a failure (default 3)")


def run(args) -> int:
    from kgoal.cli.report import TerminalProgress, run_text
    from kgoal.model.errors import KGoalError
    from kgoal.simulation.recording import Recorder
    from kgoal.simulation.run import run as execute

    if args.max_replans < 0:
        raise KGoalError(f"--max-replans must be 0 or more, not {args.max_replans}")
    output = options.output_folder(args.output)
    files = [output / name for name in OUTPUTS] if output.is_dir() else []  # else made at the end
    options.check_outputs(files + ([args.record] if args.record else []), options.problem_inputs(args))
    problem = options.read_problem(args)
    recorder = Recorder(args.record) if args.record else None
    result = execute(problem.environment, problem.goal, problem.knowledge, metric=args.metric, gui=args.gui,
                     realtime=args.realtime, particles=args.particles, max_replans=args.max_replans,
                     progress=TerminalProgress(sys.stderr), observers=(recorder,) if recorder else ())
    # the video encoded first (the output most likely to fail), then written with the rest
    video = {Path(args.record): recorder.encode()} if recorder is not None else {}
    written = _write(args, output, problem, result, video)
    if args.json:
        options.print_json(result.to_json())
    else:
        print(run_text(result))
        print("wrote " + ", ".join(str(p) for p in written))
    return EXIT_YES if result.satisfied else EXIT_NO


def _write(args, output: Path, problem: options.Problem, result, video: dict) -> list:
    """final.ttl, trace.ttl and trace.json in the output folder and the video, all together,
    and with --store the state and trace into the store."""
    from rdflib import URIRef

    from kgoal.model.files import write_together

    output.mkdir(parents=True, exist_ok=True)
    # in a shared store the environment's graph names the run (every kitchen may be env:Kitchen)
    trace_iri = URIRef(f"{args.environment_file}/trace" if args.store else f"{problem.environment.iri}/run")
    final = result.final.turtle(problem.knowledge)
    trace = result.trace_graph(trace_iri, problem.goal.goal.iri).serialize(format="turtle")
    report = json.dumps(result.to_json(), indent=2, ensure_ascii=False)
    written: list = [output / name for name in OUTPUTS]
    write_together({**dict(zip(written, (final, trace, report), strict=True)), **video})
    written += list(video)
    if args.store:
        from kgoal.rdf.store import open_store

        store = open_store(args.store, timeout=args.timeout)
        store.put(f"{args.environment_file}/final", final.encode("utf-8"))
        store.put(f"{args.environment_file}/trace", trace.encode("utf-8"))
        written.append(f"{args.store} graphs {args.environment_file}/final and /trace")
    return written
