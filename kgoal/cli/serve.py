"""`kgoal serve [DATA ...]`: a SPARQL 1.1 endpoint over the ontology, the skills and DATA."""

from __future__ import annotations

import os

from kgoal.cli import options
from kgoal.cli.options import EXIT_YES

NAME = "serve"
HELP = "a SPARQL 1.1 endpoint over the ontology and DATA"
DESCRIPTION = ("Serve the ontology, the skill shapes and DATA as a SPARQL 1.1 endpoint: /query, and "
               "/update with the token.")


def add_arguments(parser) -> None:
    parser.add_argument("data", metavar="DATA", nargs="*", help="Turtle files to serve with the ontology")
    parser.add_argument("--host", default="127.0.0.1", help="address to bind (default 127.0.0.1)")
    parser.add_argument("--port", type=int, default=7879, help="port (default 7879)")
    parser.add_argument("--update-token", metavar="TOKEN",
                        help="allow updates from clients sending this token (default: read-only; "
                             "also taken from $KGOAL_UPDATE_TOKEN)")
    parser.add_argument("--timeout", type=float, default=5.0, help="seconds a query may run (default 5)")
    options.add_ontology_option(parser)


def run(args) -> int:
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
