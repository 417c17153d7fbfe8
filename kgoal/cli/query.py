"""`kgoal query QUERY [DATA ...]`: SPARQL over the ontology, the skills and your data or a store."""

from __future__ import annotations

from kgoal.cli import options
from kgoal.cli.options import EXIT_NO, EXIT_YES

NAME = "query"
HELP = "SPARQL over the ontology, the skills and your data"
DESCRIPTION = "Run a SPARQL 1.1 query (a file or a shipped query) over the ontology, skill shapes and DATA."


def add_arguments(parser) -> None:
    parser.add_argument("query", metavar="QUERY", nargs="?", help="QUERY.rq, or a shipped query's name")
    parser.add_argument("data", metavar="DATA", nargs="*", help="Turtle files: environments, goals, traces")
    options.add_choice(parser, "--format", options.FORMATS, "table", "table (default), csv or json")
    parser.add_argument("--bind", metavar="NAME=VALUE", action="append", default=[],
                        help="give ?NAME a value: kg:term, <IRI>, a number, true/false or text")
    parser.add_argument("--list", action="store_true", help="list the shipped queries")
    parser.add_argument("--store", metavar="STORE",
                        help="query the union of this store's named graphs instead of DATA")
    options.add_timeout_option(parser)
    options.add_ontology_option(parser)


def run(args) -> int:
    from kgoal.rdf import sparql
    from kgoal.rdf.ontology import load_knowledge

    if args.list or args.query is None:
        for name, says in sparql.shipped().items():
            print(f"{name:24s} {says}")
        return EXIT_YES
    text = sparql.query_text(args.query)
    if args.store:
        from kgoal.rdf.store import open_store

        bound = {variable.value: term for variable, term in map(sparql.binding, args.bind)}
        results = open_store(args.store, timeout=args.timeout).select(text.text, bound)
        print(sparql.render_results(results, args.format))
        return EXIT_NO if results.get("boolean") is False else EXIT_YES
    store = sparql.load(load_knowledge(args.ontology), args.data)
    result = sparql.run(text, store, args.bind)
    print(sparql.render(result, args.format))
    return EXIT_NO if sparql.is_false(result) else EXIT_YES
