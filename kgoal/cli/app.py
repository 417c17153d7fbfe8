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
STORE_HELP = "ENV is a named graph of this store (a SPARQL store's URL, or a folder)"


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
    _problem_arguments(check, "concepts")
    check.add_argument("--engine", choices=("native", "pyshacl"), default="native",
                       help="native (fast, default) or pyshacl (the reference engine)")
    check.add_argument("--verbose", action="store_true", help="list every failing candidate")
    check.set_defaults(run=_run_check)

    plan = commands.add_parser("plan", help="find the cheapest plan into a goal (exit 0 planned or "
                                            "already there, 1 unreachable)",
                               description="Plan the skills that bring an environment into a goal.")
    _problem_arguments(plan, "concepts and skills")
    plan.add_argument("--metric", default="steps", help="steps (default) or duration")
    plan.add_argument("--strategy", default="joint",
                      help="joint (default, plans all variations together) or paper (the "
                           "paper's per-difference procedure)")
    plan.set_defaults(run=_run_plan)

    learn = commands.add_parser("learn", help="learn a goal from one demonstration",
                                description="Learn a goal from the states before and after a "
                                            "demonstration and a few questions.")
    learn.add_argument("before_file", metavar="PRE", help="environment before (Turtle)")
    learn.add_argument("after_file", metavar="POST", help="environment after (Turtle)")
    learn.add_argument("-o", "--output", metavar="GOAL", required=True, help="goal file to write")
    learn.add_argument("--answers", metavar="FILE",
                       help="answers keyed by question id (YAML or JSON) instead of asking")
    learn.add_argument("--defaults", action="store_true",
                       help="with --answers: take the default for unanswered questions")
    learn.add_argument("--ask-all", action="store_true",
                       help="ask every question, also those whose answer kgoal would assume")
    learn.add_argument("--ontology", metavar="FILE", action="append", default=[],
                       help="an extra ontology module (Turtle) with your own concepts")
    learn.set_defaults(run=_run_learn)

    run = commands.add_parser("run", help="plan, execute with a simulated Panda, verify (exit 0 only "
                                          "when the final state is in the goal)",
                              description="Plan into the goal, execute the plan with a Franka Panda in "
                                          "PyBullet, read the state back after every skill, replan on "
                                          "failure, and verify the final state.")
    _problem_arguments(run, "concepts and skills", "; the final state and the trace go back into it")
    run.add_argument("-o", "--output", metavar="DIR", default="kgoal-run",
                     help="folder for final.ttl, trace.ttl and trace.json (default: kgoal-run)")
    run.add_argument("--record", metavar="VIDEO", help="record the run as .mp4 or .gif")
    run.add_argument("--gui", action="store_true", help="watch in PyBullet's window (needs a screen)")
    run.add_argument("--realtime", action="store_true", help="run at the speed of the wall clock")
    run.add_argument("--particles", action="store_true",
                     help="simulate liquid as spheres (10 mL each) and count what arrives (slower)")
    run.add_argument("--metric", default="steps", help="steps (default) or duration")
    run.add_argument("--max-replans", type=int, default=3, metavar="N",
                     help="plans made again from the state read back after a failure (default 3)")
    run.set_defaults(run=_run_run)

    observe = commands.add_parser("observe", help="observe a recorded demonstration: the states before "
                                                  "and after, and the skills seen",
                                  description="Detect AprilTags in a recording, track the tagged "
                                              "entities, recognise skills and write the states.")
    observe.add_argument("recording", metavar="RECORDING",
                         help="a folder of frames (frames.csv with times, optional depth) or a video")
    observe.add_argument("--camera", metavar="CAM", required=True, help="camera file (YAML or JSON)")
    observe.add_argument("--markers", metavar="MAP", required=True,
                         help="marker map: the environment before, its entities' tags (Turtle)")
    observe.add_argument("-o", "--output", metavar=("BEFORE", "AFTER"), nargs=2, required=True,
                         help="environment files to write")
    observe.add_argument("--skills", metavar="FILE", help="write the recognised skills as JSON")
    observe.add_argument("--fps", type=float, default=10.0,
                         help="frame rate of a folder without frames.csv (default 10)")
    observe.add_argument("--ontology", metavar="FILE", action="append", default=[],
                         help="an extra ontology module (Turtle) with your own concepts")
    observe.set_defaults(run=_run_observe)

    demo = commands.add_parser("demo", help="the whole loop: render a demonstration, observe it, learn "
                                            "a goal, run it on another kitchen",
                               description="Render a demonstration, observe it, learn a goal with "
                                           "scripted answers and execute it on a different kitchen.")
    demo.add_argument("-o", "--output", metavar="DIR", default="kgoal-demo",
                      help="folder for every stage's files (default: kgoal-demo)")
    demo.add_argument("--no-video", action="store_true", help="do not record the run")
    demo.set_defaults(run=_run_demo)

    query = commands.add_parser("query", help="SPARQL over the ontology, the skills and your data",
                                description="Run a SPARQL 1.1 query (a file, or a shipped query's "
                                            "name) over the ontology, the skill shapes and DATA.")
    query.add_argument("query", metavar="QUERY", nargs="?", help="QUERY.rq, or a shipped query's name")
    query.add_argument("data", metavar="DATA", nargs="*", help="Turtle files: environments, goals, traces")
    query.add_argument("--format", default="table", help="table (default), csv or json")
    query.add_argument("--bind", metavar="NAME=VALUE", action="append", default=[],
                       help="give ?NAME a value: kg:term, <IRI>, a number, true/false or text")
    query.add_argument("--list", action="store_true", help="list the shipped queries")
    query.add_argument("--store", metavar="STORE",
                       help="query the union of this store's named graphs instead of DATA")
    query.add_argument("--ontology", metavar="FILE", action="append", default=[],
                       help="an extra ontology module (Turtle)")
    query.set_defaults(run=_run_query)

    serve = commands.add_parser("serve", help="a SPARQL 1.1 endpoint over the ontology and DATA",
                                description="Serve the ontology, the skill shapes and DATA as a SPARQL "
                                            "1.1 endpoint: /query, and /update with the token.")
    serve.add_argument("data", metavar="DATA", nargs="*", help="Turtle files to serve with the ontology")
    serve.add_argument("--host", default="127.0.0.1", help="address to bind (default 127.0.0.1)")
    serve.add_argument("--port", type=int, default=7879, help="port (default 7879)")
    serve.add_argument("--update-token", metavar="TOKEN",
                       help="allow updates from clients sending this token (default: read-only; "
                            "also taken from $KGOAL_UPDATE_TOKEN)")
    serve.add_argument("--timeout", type=float, default=5.0, help="seconds a query may run (default 5)")
    serve.add_argument("--ontology", metavar="FILE", action="append", default=[],
                       help="an extra ontology module")
    serve.set_defaults(run=_run_serve)

    store = commands.add_parser("store", help="named graphs in a shared store: put, get, list, drop",
                                description="Keep environments, goals and traces as named graphs of "
                                            "an embedded (a folder) or remote SPARQL 1.1 store.")
    store.add_argument("action", choices=("put", "get", "list", "drop"))
    store.add_argument("store", metavar="STORE", help="a SPARQL store's URL, or a folder")
    store.add_argument("graph", metavar="GRAPH", nargs="?", help="the named graph's IRI")
    store.add_argument("file", metavar="FILE", nargs="?", help="put: the Turtle file; get: where to write")
    store.add_argument("--timeout", type=float, default=10.0, help="seconds to wait for the store")
    store.set_defaults(run=_run_store)

    skills = commands.add_parser("skills", help="list the skills, or those that change a property")
    skills.add_argument("--property", metavar="IRI", help="e.g. kg:contentLevel")
    skills.add_argument("--ontology", metavar="FILE", action="append", default=[],
                        help="an extra ontology module (Turtle) with your own skills")
    skills.set_defaults(run=_run_skills)
    return parser


def _problem_arguments(command, own: str, store_also: str = "") -> None:
    """ENV and GOAL, and the options that say where they come from, shared by check, plan and run."""
    command.add_argument("environment_file", metavar="ENV", help="environment state (Turtle)")
    command.add_argument("goal_file", metavar="GOAL", help="goal (SHACL shapes in Turtle)")
    command.add_argument("--json", action="store_true", help="print the result as JSON")
    command.add_argument("--environment", metavar="IRI", help="the kg:Environment to use")
    command.add_argument("--store", metavar="STORE", help=STORE_HELP + store_also)
    command.add_argument("--goal", metavar="IRI", help="the kg:Goal to use")
    command.add_argument("--ontology", metavar="FILE", action="append", default=[],
                         help=f"an extra ontology module (Turtle) with your own {own}")


def _environment(args, knowledge):
    """ENV from its file, or from a named graph of --store."""
    from kgoal.model.errors import InputFileError
    from kgoal.rdf.environment_file import read_environment
    from kgoal.rdf.store import open_store

    if not getattr(args, "store", None):
        return read_environment(args.environment_file, knowledge, environment=args.environment)
    data = open_store(args.store).get(args.environment_file)
    if not data.strip():
        raise InputFileError(f"store {args.store} has no graph {args.environment_file}",
                             file=args.environment_file)
    return read_environment(args.environment_file, knowledge, environment=args.environment, data=data)


def _expand(term: str):
    from rdflib import URIRef

    from kgoal.model.terms import KGOAL_NS

    return URIRef(KGOAL_NS + term[3:]) if term.startswith("kg:") else URIRef(term)


def _run_plan(args) -> int:
    from kgoal.planning.planner import PlanStatus, plan
    from kgoal.rdf.goals import read_goal
    from kgoal.rdf.ontology import load_knowledge

    knowledge = load_knowledge(args.ontology)
    env = _environment(args, knowledge)
    doc = read_goal(args.goal_file, knowledge, goal=args.goal)
    result = plan(env, doc, knowledge, metric=args.metric, strategy=args.strategy)
    if args.json:
        print(json.dumps(result.to_json(), indent=2, ensure_ascii=False))
    else:
        from kgoal.cli.report import plan_text

        print(plan_text(result))
    return EXIT_NO if result.status is PlanStatus.UNREACHABLE or not result.verified else EXIT_YES


def _run_run(args) -> int:
    from pathlib import Path

    from rdflib import URIRef

    from kgoal.cli.report import TerminalProgress, run_text
    from kgoal.model.errors import InputFileError, KGoalError
    from kgoal.model.files import write_text_atomically
    from kgoal.planning.planner import METRICS
    from kgoal.rdf.goals import read_goal
    from kgoal.rdf.ontology import load_knowledge
    from kgoal.simulation.recording import Recorder
    from kgoal.simulation.run import run

    if args.metric not in METRICS:
        raise KGoalError(f"unknown metric {args.metric!r}; choose one of {', '.join(METRICS)}")
    if args.max_replans < 0:
        raise KGoalError(f"--max-replans must be 0 or more, not {args.max_replans}")
    output = Path(args.output)
    if output.exists() and not output.is_dir():
        raise InputFileError("cannot be used as the output folder: it is a file", file=output)
    knowledge = load_knowledge(args.ontology)
    env = _environment(args, knowledge)
    doc = read_goal(args.goal_file, knowledge, goal=args.goal)
    recorder = Recorder(args.record) if args.record else None
    progress = TerminalProgress(sys.stderr)
    result = run(env, doc, knowledge, metric=args.metric, gui=args.gui, realtime=args.realtime,
                 particles=args.particles, max_replans=args.max_replans, progress=progress,
                 observers=(recorder,) if recorder else ())
    output.mkdir(parents=True, exist_ok=True)
    result.final.write(output / "final.ttl", knowledge)
    # in a shared store the environment's graph names the run (every kitchen may be env:Kitchen)
    trace_iri = URIRef(f"{args.environment_file}/trace" if args.store else f"{env.iri}/run")
    write_text_atomically(output / "trace.ttl",
                          result.trace_graph(trace_iri, doc.goal.iri).serialize(format="turtle"))
    write_text_atomically(output / "trace.json", json.dumps(result.to_json(), indent=2, ensure_ascii=False))
    written = [output / "final.ttl", output / "trace.ttl", output / "trace.json"]
    if args.store:
        from kgoal.rdf.store import open_store

        store = open_store(args.store)
        store.put(f"{args.environment_file}/final", (output / "final.ttl").read_bytes())
        store.put(f"{args.environment_file}/trace", (output / "trace.ttl").read_bytes())
        written += [f"{args.store} graphs {args.environment_file}/final and /trace"]
    if recorder is not None:
        written.append(recorder.write())
    if args.json:
        print(json.dumps(result.to_json(), indent=2, ensure_ascii=False))
    else:
        print(run_text(result))
        print("wrote " + ", ".join(str(p) for p in written))
    return EXIT_YES if result.satisfied else EXIT_NO


def _run_query(args) -> int:
    from kgoal.model.errors import KGoalError
    from kgoal.rdf import sparql
    from kgoal.rdf.ontology import load_knowledge

    if args.list or args.query is None:
        for name, says in sparql.shipped().items():
            print(f"{name:24s} {says}")
        return EXIT_YES
    if args.format not in sparql.FORMATS:
        raise KGoalError(f"unknown format {args.format!r}; choose one of {', '.join(sparql.FORMATS)}")
    text = sparql.query_text(args.query)
    if args.store:
        from kgoal.rdf.store import open_store

        bound = {variable.value: term for variable, term in map(sparql.binding, args.bind)}
        results = open_store(args.store).select(text.text, bound)
        print(sparql.render_results(results, args.format))
        return EXIT_NO if results.get("boolean") is False else EXIT_YES
    store = sparql.load(load_knowledge(args.ontology), args.data)
    result = sparql.run(text, store, args.bind)
    print(sparql.render(result, args.format))
    return EXIT_NO if sparql.is_false(result) else EXIT_YES


def _run_serve(args) -> int:
    import os

    from kgoal.model.errors import KGoalError
    from kgoal.rdf.ontology import load_knowledge
    from kgoal.rdf.serve import Endpoint, serve

    if args.timeout <= 0:
        raise KGoalError(f"--timeout must be positive, not {args.timeout}")
    token = args.update_token or os.environ.get("KGOAL_UPDATE_TOKEN")
    endpoint = Endpoint(load_knowledge(args.ontology), args.data, token=token, time_limit=args.timeout)

    def ready(server):
        host, port = server.server_address[:2]
        mode = "updates with the token at /update" if token else "read-only"
        print(f"serving SPARQL at http://{host}:{port}/query ({mode}; queries stop after "
              f"{args.timeout:g} s); Ctrl-C stops", flush=True)

    try:
        serve(endpoint, args.host, args.port, ready)
    except OSError as exc:
        raise KGoalError(f"cannot serve on {args.host}:{args.port}: {exc.strerror}") from None
    except KeyboardInterrupt:
        pass
    return EXIT_YES


def _run_store(args) -> int:
    from pathlib import Path

    from kgoal.model.errors import KGoalError
    from kgoal.model.files import read_bytes, write_text_atomically
    from kgoal.rdf.store import open_store

    store = open_store(args.store, timeout=args.timeout)
    if args.action == "list":
        for graph in store.graphs():
            print(graph)
        return EXIT_YES
    if args.graph is None:
        raise KGoalError(f"kgoal store {args.action} needs the GRAPH to act on")
    if args.action == "put":
        if args.file is None:
            raise KGoalError("kgoal store put needs the FILE to store")
        store.put(args.graph, read_bytes(args.file))
        print(f"stored {args.file} as {args.graph}")
    elif args.action == "get":
        text = store.get(args.graph).decode("utf-8")
        if args.file:
            write_text_atomically(Path(args.file), text)
        else:
            print(text, end="")
    else:
        store.drop(args.graph)
    return EXIT_YES


def _run_observe(args) -> int:
    from pathlib import Path

    from kgoal.model.errors import InputFileError
    from kgoal.model.files import write_text_atomically
    from kgoal.model.knowledge import short
    from kgoal.perception.camera import read_camera
    from kgoal.perception.observe import observe
    from kgoal.rdf.environment_file import read_environment
    from kgoal.rdf.ontology import load_knowledge

    outputs = [Path(p) for p in (*args.output, *([args.skills] if args.skills else []))]
    for path in outputs:
        if not path.parent.is_dir():
            raise InputFileError(f"cannot be written: folder {path.parent} does not exist", file=path)
    if args.fps <= 0:
        raise InputFileError(f"--fps must be positive, not {args.fps}", file=args.recording)
    knowledge = load_knowledge(args.ontology)
    camera = read_camera(args.camera)
    env = read_environment(args.markers, knowledge)
    result = observe(args.recording, camera, env, knowledge, args.markers, fps=args.fps)
    result.before.write(outputs[0], knowledge)
    result.after.write(outputs[1], knowledge)
    if args.skills:
        write_text_atomically(outputs[2], json.dumps(result.to_json(), indent=2))
    print(f"observed {result.frames} frames; tags seen in "
          + ", ".join(f"{rate:.0%} (id {i})" for i, rate in
                      ((i, n / result.frames) for i, n in sorted(result.seen.items()))))
    for skill in result.skills:
        print(f"  {skill.start:5.1f}-{skill.end:5.1f} s  {skill.call()}"
              + ("  [inferred]" if skill.inferred else "") + f"\n      {skill.evidence}")
    for entity in result.unseen:
        print(f"  never seen: {short(entity)} (kept where the marker map puts it)")
    print("wrote " + ", ".join(str(p) for p in outputs))
    return EXIT_YES


def _run_demo(args) -> int:
    from kgoal.cli.demo import demo
    from kgoal.rdf.ontology import load_knowledge

    result = demo(args.output, load_knowledge(), video=not args.no_video)
    print(("SATISFIED" if result.satisfied else "NOT SATISFIED") + f": the demonstrated goal, run on "
          f"another kitchen; everything is in {result.folder}")
    return EXIT_YES if result.satisfied else EXIT_NO


def _run_learn(args) -> int:
    from pathlib import Path

    from kgoal.check.difference import difference
    from kgoal.learning.learner import learn
    from kgoal.learning.questions import ScriptedAnswers, TerminalAnswers
    from kgoal.model.errors import InputFileError
    from kgoal.model.files import write_text_atomically
    from kgoal.rdf.environment_file import read_environment
    from kgoal.rdf.goals import goal_to_graph
    from kgoal.rdf.ontology import load_knowledge

    output = Path(args.output)
    if not output.parent.is_dir():
        raise InputFileError(f"cannot be written: folder {output.parent} does not exist", file=output)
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
    print(f"wrote {output}")
    return EXIT_YES


def _run_skills(args) -> int:
    from kgoal.model.knowledge import local, short
    from kgoal.planning.skills import load_skills, skills_for_property
    from kgoal.rdf.ontology import load_knowledge

    knowledge = load_knowledge(args.ontology)
    skills = load_skills(knowledge)
    chosen = list(skills) if args.property is None else skills_for_property(knowledge, _expand(args.property))
    for iri in chosen:
        skill = skills[iri]
        params = ", ".join(f"{p.name}: {short(p.type) if p.type else '?'}" for p in skill.parameters)
        print(f"{short(iri)}({params})  implements {short(skill.action) if skill.action else '-'}")
        for effect in skill.effects:
            how = {"Increase": "+", "Decrease": "-"}.get(local(effect.direction), ":=")
            amount = effect.by or effect.to or effect.value
            print(f"    effect: {effect.parameter}.{local(effect.prop)} {how} {amount}")
        for parameter, shape in skill.preconditions:
            print(f"    precondition on {parameter}: {shape.comment or short(shape.iri)}")
    if not chosen:
        print(f"no skill changes {args.property}")
    return EXIT_YES


def _run_check(args) -> int:
    from kgoal.check.engines import engine_named
    from kgoal.check.verdict import check
    from kgoal.rdf.goals import read_goal
    from kgoal.rdf.ontology import load_knowledge

    knowledge = load_knowledge(args.ontology)
    env = _environment(args, knowledge)
    doc = read_goal(args.goal_file, knowledge, goal=args.goal)
    result = check(env, doc, knowledge, engine_named(args.engine))
    if args.json:
        print(json.dumps(result.to_json(), indent=2, ensure_ascii=False))
    else:
        from kgoal.cli.report import check_text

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
    except BrokenPipeError:  # the reader went away (| head): nothing more to say
        sys.stderr.close()
        return EXIT_YES
    except Exception as exc:
        from kgoal.model.errors import KGoalError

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
