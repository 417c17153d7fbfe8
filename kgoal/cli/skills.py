"""`kgoal skills [--property IRI]`: the skills the ontology declares, or those changing a property."""

from __future__ import annotations

from kgoal.cli import options
from kgoal.cli.options import EXIT_YES

NAME = "skills"
HELP = "list the skills, or those that change a property"
DESCRIPTION = "List the skills with their parameters, effects and preconditions, as the planner reads them."


def add_arguments(parser) -> None:
    parser.add_argument("--property", metavar="IRI", help="e.g. kg:contentLevel")
    options.add_ontology_option(parser, "skills")


def run(args) -> int:
    from kgoal.planning.skills import load_skills, skills_for_property
    from kgoal.rdf.ontology import load_knowledge

    knowledge = load_knowledge(args.ontology)
    skills = load_skills(knowledge)
    chosen = list(skills) if args.property is None else skills_for_property(knowledge, _expand(args.property))
    for iri in chosen:
        _show(skills[iri])
    if not chosen:
        print(f"no skill changes {args.property}")
    return EXIT_YES


def _show(skill) -> None:
    from kgoal.model.knowledge import local, short

    params = ", ".join(f"{p.name}: {short(p.type) if p.type else '?'}" for p in skill.parameters)
    print(f"{short(skill.iri)}({params})  implements {short(skill.action) if skill.action else '-'}")
    for effect in skill.effects:
        how = {"Increase": "+", "Decrease": "-"}.get(local(effect.direction), ":=")
        amount = effect.by or effect.to or effect.value
        print(f"    effect: {effect.parameter}.{local(effect.prop)} {how} {amount}")
    for parameter, shape in skill.preconditions:
        print(f"    precondition on {parameter}: {shape.comment or short(shape.iri)}")


def _expand(term: str):
    """kg:name or a full IRI, as the user wrote it."""
    from rdflib import URIRef

    from kgoal.model.terms import KGOAL_NS

    return URIRef(KGOAL_NS + term[3:]) if term.startswith("kg:") else URIRef(term)
