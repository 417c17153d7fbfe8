"""`kgoal store put|get|list|drop|collect STORE [GRAPH] [FILE]`: named graphs in a shared store.

A put to a remote store ends at the switch and leaves emptying the old version (already
invisible, and slower than the load in Oxigraph) to a `kgoal store collect` it starts detached,
as git leaves its automatic gc to a process of its own: the writer waits for its bulk load alone,
and whatever that process does not finish, the next write's collection does. An embedded store
is held by one process at a time, so it collects within the put, by copying where that pays
(`kgoal.rdf.store.EmbeddedStore`).
"""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

from kgoal.cli import options
from kgoal.cli.options import EXIT_YES

NAME = "store"
HELP = "named graphs in a shared store: put, get, list, drop, collect"
DESCRIPTION = ("Keep environments, goals and traces as named graphs of an embedded (a folder) or "
               "remote SPARQL 1.1 store.")


def _graph(args) -> str:
    from kgoal.model.errors import KGoalError

    if args.graph is None:
        raise KGoalError(f"kgoal store {args.action} needs the GRAPH to act on")
    return args.graph


def _list(store, args) -> None:
    for graph in store.graphs():
        print(graph)


def _put(store, args) -> None:
    from kgoal.model.errors import KGoalError
    from kgoal.model.files import checked_input

    graph = _graph(args)
    if args.file is None:
        raise KGoalError("kgoal store put needs the FILE to store")
    from kgoal.rdf.store import RemoteStore

    remote = isinstance(store, RemoteStore)
    detached = remote and not (args.collect_later or args.collect_now)
    replaced = store.put(graph, checked_input(args.file), collect=not (args.collect_later or detached))
    if detached and replaced:
        _collect_detached(args.store, graph, args.timeout)
    elif args.collect_now and not remote:
        store.collect(graph)  # what the put left to wait for a copy that pays
    print(f"stored {args.file} as {graph}" + ("; its old version is collected in the background"
                                             if detached and replaced else ""))


def _collect_detached(store: str, graph: str, timeout: float | None) -> None:
    """`kgoal store collect STORE GRAPH` in a session of its own, which outlives this process."""
    command = [sys.executable, "-m", "kgoal.cli", "store", "collect", store, graph]
    command += ["--timeout", f"{timeout:g}"] if timeout is not None else []
    subprocess.Popen(command, stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL,
                     stderr=subprocess.DEVNULL, start_new_session=True)


def _get(store, args) -> None:
    from kgoal.model.files import check_outputs, decode_text, write_text_atomically

    if args.file:
        check_outputs([args.file])
    text = decode_text(store.get(_graph(args)), f"{args.store} graph {_graph(args)}")
    if args.file:
        write_text_atomically(Path(args.file), text)
    else:
        print(text, end="")


def _drop(store, args) -> None:
    store.drop(_graph(args))


def _collect(store, args) -> None:
    removed = store.collect(args.graph)
    print(f"removed {removed} graph{'s' * (removed != 1)} no reader resolves any more")


ACTIONS = {"put": _put, "get": _get, "list": _list, "drop": _drop, "collect": _collect}


def add_arguments(parser) -> None:
    parser.add_argument("action", choices=tuple(ACTIONS))
    parser.add_argument("store", metavar="STORE", help="a SPARQL store's URL, or a folder")
    parser.add_argument("graph", metavar="GRAPH", nargs="?", help="the named graph's IRI")
    parser.add_argument("file", metavar="FILE", nargs="?", help="put: the Turtle file; get: where to write")
    when = parser.add_mutually_exclusive_group()
    when.add_argument("--collect-later", action="store_true",
                      help="put: leave the old version (already invisible) for `kgoal store collect`, "
                           "so the write costs its bulk load alone")
    when.add_argument("--collect-now", action="store_true",
                      help="put: return only once the old version is removed (a remote store's is "
                           "otherwise removed by a detached `kgoal store collect`; an embedded "
                           "store's waits until copying it pays)")
    options.add_timeout_option(parser)


def run(args) -> int:
    from kgoal.rdf.store import open_store

    ACTIONS[args.action](open_store(args.store, timeout=args.timeout), args)
    return EXIT_YES
