"""`kgoal serve [DATA ...]`: a SPARQL 1.1 endpoint over the ontology, the skills and DATA."""

from __future__ import annotations

import math
import os
import sys

from kgoal.cli import options
from kgoal.cli.options import EXIT_YES
from kgoal.rdf.serve_settings import PORT, REQUEST_TIMEOUT, TIME_LIMIT, WORKERS

NAME = "serve"
HELP = "a SPARQL 1.1 endpoint over the ontology and DATA"
DESCRIPTION = ("Serve the ontology, the skill shapes and DATA as a SPARQL 1.1 endpoint: /query, and "
               "/update with the token.")


def add_arguments(parser) -> None:
    parser.add_argument("data", metavar="DATA", nargs="*", help="Turtle files to serve with the ontology")
    parser.add_argument("--host", default="127.0.0.1", help="address to bind (default 127.0.0.1)")
    parser.add_argument("--allow-remote", action="store_true",
                        help="allow a --host other than loopback (the token then travels in plain HTTP)")
    parser.add_argument("--port", type=int, default=PORT, help=f"port (default {PORT})")
    parser.add_argument("--update-token", metavar="TOKEN",
                        help="allow updates from clients sending 'Authorization: Bearer TOKEN' "
                             "(default: read-only; also taken from $KGOAL_UPDATE_TOKEN)")
    parser.add_argument("--timeout", type=float, default=TIME_LIMIT,
                        help=f"seconds a query or an update may run (default {TIME_LIMIT:g})")
    parser.add_argument("--request-timeout", type=float, default=REQUEST_TIMEOUT,
                        help=f"seconds a client has to send its whole request (default {REQUEST_TIMEOUT:g})")
    parser.add_argument("--workers", type=int, default=WORKERS,
                        help=f"requests served at once; more wait in the listen queue (default {WORKERS})")
    parser.add_argument("--allow-service", metavar="PREFIX", action="append", default=[],
                        help="let SERVICE call IRIs under PREFIX (repeatable; default: no SERVICE)")
    parser.add_argument("--allow-load", metavar="PREFIX", action="append", default=[],
                        help="let LOAD read IRIs under PREFIX (repeatable; default: no LOAD)")
    options.add_ontology_option(parser)


def run(args) -> int:
    from kgoal.model.errors import KGoalError
    from kgoal.rdf.ontology import load_knowledge
    from kgoal.rdf.serve import Endpoint, Policy, is_loopback, serve

    for flag, value in (("--timeout", args.timeout), ("--request-timeout", args.request_timeout)):
        if not (math.isfinite(value) and value > 0):
            raise KGoalError(f"{flag} must be a positive number of seconds, not {value}")
    if not 0 <= args.port <= 65535:
        raise KGoalError(f"--port must be between 0 and 65535, not {args.port}")
    if not 1 <= args.workers <= 1024:
        raise KGoalError(f"--workers must be between 1 and 1024, not {args.workers}")
    remote = not is_loopback(args.host)
    if remote and not args.allow_remote:
        raise KGoalError(f"--host {args.host} is reachable from other machines; pass --allow-remote "
                         "to serve there (queries and the update token then travel in plain HTTP)")
    token = args.update_token or os.environ.get("KGOAL_UPDATE_TOKEN")
    policy = Policy(token=token, time_limit=args.timeout, allow_service=tuple(args.allow_service),
                    allow_load=tuple(args.allow_load))
    endpoint = Endpoint(load_knowledge(args.ontology), args.data, policy)

    def ready(server):
        host, port = server.server_address[:2]
        mode = "read-only" if endpoint.read_only else "updates with the token at /update"
        print(f"serving SPARQL at http://{host}:{port}/query ({mode}; queries and updates stop after "
              f"{args.timeout:g} s); Ctrl-C stops", flush=True)
        if remote:
            print(f"kgoal serve: warning: serving on {host}, beyond this machine, over plain HTTP: "
                  "queries, answers and the update token travel unencrypted (put a TLS proxy in "
                  "front)", file=sys.stderr, flush=True)
        if not endpoint.offline and not (args.allow_service or args.allow_load):
            print("kgoal serve: note: this system does not let query processes cut themselves off "
                  "the network; SERVICE and LOAD are still refused by the query check",
                  file=sys.stderr, flush=True)

    try:
        serve(endpoint, args.host, args.port, ready, workers=args.workers,
              request_timeout=args.request_timeout)
    except OSError as exc:
        raise KGoalError(f"cannot serve on {args.host}:{args.port}: {exc.strerror or exc}") from None
    except KeyboardInterrupt:
        pass
    return EXIT_YES
