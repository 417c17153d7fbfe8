"""`kgoal ontology check [FILE ...]`: is a user's ontology module, read with the bundled ontology,
consistent and in OWL 2 DL? For ontology editors, before a Protégé module is used with kgoal."""

from __future__ import annotations

from kgoal.cli import options
from kgoal.cli.options import EXIT_NO, EXIT_YES

NAME = "ontology"
HELP = "check your ontology modules with the bundled ontology (HermiT, OWL 2 DL)"
DESCRIPTION = "Check ontology modules together with kgoal's ontology."


def add_arguments(parser) -> None:
    actions = parser.add_subparsers(dest="action", metavar="ACTION", required=True)
    check = actions.add_parser(
        "check", help="consistent, every class satisfiable, and in OWL 2 DL? (exit 0 yes, 1 no)",
        description="Read the modules with the bundled ontology as one ontology, check it against the "
                    "OWL 2 DL profile (OWL API) and, when it is in the profile, reason over it with "
                    "HermiT: name each profile violation, an inconsistency, and each unsatisfiable class.")
    check.add_argument("modules", metavar="FILE", nargs="*",
                       help="an ontology module: Turtle, or RDF/XML (.owl, .rdf) as Protégé saves it")
    options.add_json_option(check)


def run(args) -> int:
    from kgoal.rdf.owl_checks import check_modules

    report = check_modules(args.modules)
    if args.json:
        options.print_json(report.to_json())
    else:
        print("\n".join(findings(report)))
    return EXIT_YES if report.sound else EXIT_NO


def findings(report) -> list[str]:
    """One line per thing to fix, or one line saying all is well."""
    what = " + ".join(["the bundled ontology", *report.modules])
    reasoned = report.reasoned
    if report.sound:
        return [f"consistent, every class satisfiable, and in OWL 2 DL: {what}"]
    lines = [f"not OWL 2 DL: {violation}" for violation in report.violations]
    if reasoned is None:
        return [*lines, "not reasoned over: HermiT's answers hold for OWL 2 DL only"]
    if not reasoned.consistent:
        lines.append(f"inconsistent: no model satisfies {what} (HermiT); look for an individual in "
                     "disjoint classes or a value a restriction rules out")
    return lines + [f"unsatisfiable class: {_name(iri)}" for iri in reasoned.unsatisfiable]


def _name(iri: str) -> str:
    from kgoal.model.knowledge import short

    return short(iri) if short(iri).startswith("kg:") else f"<{iri}>"
