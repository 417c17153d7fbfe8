"""The ontology module of one activity: the synsets it uses and their hypernyms as OWL classes,
each used synset placed under a kgoal concept so that kgoal's properties apply to its members.

Placement: a substance synset under kg:Substance, any other under kg:Object (kg:Agent for the
agent), a synset whose members hold substances under kg:Container; an obvious kgoal concept
instead where the synset hierarchy agrees (ALIGNED: cup.n.01 under kg:Cup only if cup.n.01 is
an object synset, and a container use keeps to concepts below kg:Container). Only used synsets
are placed, never their hypernyms: a hypernym such as food.n.01 has both substances and solid
objects below it, and placing it would make one of them unsatisfiable.
"""

from __future__ import annotations

from rdflib import OWL, RDF, RDFS, Graph, Literal, URIRef

from kgoal.model.terms import KG, ONTOLOGY_IRI
from kgoal.rdf.bddl.sexpr import BddlError
from kgoal.rdf.bddl.terms import SYN, ActivityTerms

# synset -> kgoal concept, for the synsets whose meaning is plainly the kgoal concept's
ALIGNED: dict[str, URIRef] = {
    "cup.n.01": KG.Cup, "mug.n.04": KG.Mug, "bowl.n.01": KG.Bowl, "wineglass.n.01": KG.Glass,
    "beer_glass.n.01": KG.Glass, "water_glass.n.02": KG.Glass, "bottle.n.01": KG.Bottle,
    "jar.n.01": KG.Jar, "pot.n.01": KG.Pot, "carton.n.02": KG.Carton, "teaspoon.n.02": KG.Spoon,
    "tablespoon.n.02": KG.Spoon, "fork.n.01": KG.Fork, "table_knife.n.01": KG.Knife,
    "carving_knife.n.01": KG.Knife, "table.n.02": KG.Table, "breakfast_table.n.01": KG.Table,
    "coffee_table.n.01": KG.Table, "countertop.n.01": KG.Counter, "shelf.n.01": KG.Shelf,
    "cabinet.n.01": KG.Cupboard, "drawer.n.01": KG.Drawer, "water.n.06": KG.Water,
    "milk.n.01": KG.Milk, "coffee.n.01": KG.Coffee, "orange_juice.n.01": KG.Juice,
    "granulated_sugar.n.01": KG.Sugar, "strawberry_jam.n.01": KG.Jam,
    "agent.n.01": KG.Agent,
}
SUBSTANCE_CONCEPTS = frozenset({KG.Water, KG.Milk, KG.Coffee, KG.Juice, KG.Sugar, KG.Jam})
CONTAINER_CONCEPTS = frozenset({KG.Cup, KG.Mug, KG.Bowl, KG.Glass, KG.Bottle, KG.Jar, KG.Pot,
                                KG.Carton})


def placement(terms: ActivityTerms, synset: str) -> URIRef | None:
    """The kgoal concept a used synset goes under (None: mixed substances and objects)."""
    kind = terms.synsets.is_substance(synset)
    aligned = ALIGNED.get(synset)
    container = synset in terms.container_synsets
    if kind is None:
        if container:
            raise BddlError(f"synset {synset} holds substances, but both substances and objects are "
                            "below it in the hierarchy", file=terms.problem.file)
        return None
    if kind:
        if container:
            raise BddlError(f"synset {synset} is a substance but is used as a container",
                            file=terms.problem.file)
        return aligned if aligned in SUBSTANCE_CONCEPTS else KG.Substance
    if aligned is not None and aligned not in SUBSTANCE_CONCEPTS \
            and (not container or aligned in CONTAINER_CONCEPTS):
        return aligned
    return KG.Container if container else KG.Object


def module_graph(terms: ActivityTerms) -> Graph:
    """OWL 2 DL: a header importing kgoal's ontology, a declaration and label for every synset
    used and every hypernym above it, subclass axioms along the hierarchy and the placements."""
    graph = Graph()
    graph.bind("syn", str(SYN))
    graph.bind("kg", str(KG._NS))
    graph.bind("owl", str(OWL))
    name = terms.problem.name
    graph.add((terms.module, RDF.type, OWL.Ontology))
    graph.add((terms.module, OWL.versionIRI, URIRef(f"{terms.module}/bddl-3.6.0")))
    graph.add((terms.module, OWL.imports, ONTOLOGY_IRI))
    graph.add((terms.module, RDFS.label, Literal(f"BEHAVIOR-1K synsets of {name}", lang="en")))
    graph.add((terms.module, RDFS.comment, Literal(
        f"The WordNet synsets the BDDL activity {name} uses, with their hypernyms from the bddl "
        "package's synset hierarchy, placed under kgoal concepts.", lang="en")))
    synsets = terms.synsets
    declared: set[str] = set()
    for used in terms.used_synsets:
        if not synsets.known(used):
            raise BddlError(f"uses synset {used}, which is not in BEHAVIOR-1K's synset hierarchy",
                            file=terms.problem.file)
        for synset in synsets.ancestors(used) - declared:
            declared.add(synset)
            iri = SYN[synset]
            graph.add((iri, RDF.type, OWL.Class))
            graph.add((iri, RDFS.label, Literal(_label(synset), lang="en")))
            for parent in sorted(synsets.parents[synset]):
                graph.add((iri, RDFS.subClassOf, SYN[parent]))
        concept = placement(terms, used)
        if concept is not None:
            graph.add((SYN[used], RDFS.subClassOf, concept))
    return graph


def _label(synset: str) -> str:
    """`bottle__of__orange_juice.n.01` -> "bottle of orange juice (bottle__of__orange_juice.n.01)"."""
    words = synset.split(".")[0].replace("__", " ").replace("_", " ")
    return f"{words} ({synset})"
