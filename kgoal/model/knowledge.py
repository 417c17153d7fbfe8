"""The ontology as kgoal uses it: which terms exist, the concept hierarchy, property facts.

Loaded once per process from `ontology/*.ttl` plus any modules a user adds (their own concepts
and properties are then as good as the built-in ones). Only plain RDFS/OWL reading is done here;
consistency and profile checks with HermiT and the OWL API live in `owl_checks`.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass
from functools import cached_property
from pathlib import Path

from rdflib import OWL, RDF, RDFS, Graph, URIRef
from rdflib.namespace import XSD

from kgoal.model.terms import KG, KGOAL_NS, canonical

# Terms of these vocabularies may appear in data without being declared in kgoal's ontology.
STANDARD_NAMESPACES = (
    str(RDF), str(RDFS), str(OWL), str(XSD),
    "http://purl.org/dc/terms/", "http://purl.org/dc/elements/1.1/",
    "http://www.w3.org/2004/02/skos/core#", "http://www.w3.org/ns/prov#",
)


@dataclass(frozen=True)
class PropertyInfo:
    """What the ontology says about one property."""

    iri: URIRef
    is_datatype: bool
    domains: frozenset[URIRef]
    range: URIRef | None
    value_domain: URIRef | None
    functional: bool
    unit: str | None


class Knowledge:
    """Read-only view of the ontology graph with the lookups the rest of kgoal needs."""

    def __init__(self, graph: Graph, sources: tuple[Path, ...] = (), canonical_terms: bool = False):
        """`canonical_terms`: the graph's vocabulary IRIs are already the shared objects of
        `terms.VOCABULARY` (as `rdf.turtle` parses them), so the copy that makes them so is
        skipped (it was half the cost of loading the ontology); its IRIs are still registered."""
        if canonical_terms:
            for triple in graph:
                for term in triple:
                    canonical(term)  # registered, as the copy would
        else:
            graph = _canonical_graph(graph)
        self.graph = graph
        self.sources = sources
        self.classes = frozenset(
            c for c in graph.subjects(RDF.type, OWL.Class) if isinstance(c, URIRef)
        )
        self._parents: dict[URIRef, frozenset[URIRef]] = {
            c: frozenset(
                p for p in graph.objects(c, RDFS.subClassOf) if isinstance(p, URIRef)
            )
            for c in self.classes
        }
        self.properties = {
            p: self._property_info(p, is_datatype)
            for kind, is_datatype in ((OWL.DatatypeProperty, True), (OWL.ObjectProperty, False))
            for p in graph.subjects(RDF.type, kind)
            if isinstance(p, URIRef)
        }
        self.annotation_properties = frozenset(
            p for p in graph.subjects(RDF.type, OWL.AnnotationProperty) if isinstance(p, URIRef)
        )
        self._ancestors: dict[URIRef, frozenset[URIRef]] = {}

    def _property_info(self, p: URIRef, is_datatype: bool) -> PropertyInfo:
        g = self.graph
        unit = g.value(p, KG.unit)
        return PropertyInfo(
            iri=p,
            is_datatype=is_datatype,
            domains=frozenset(d for d in g.objects(p, RDFS.domain) if isinstance(d, URIRef)),
            range=g.value(p, RDFS.range),
            value_domain=g.value(p, KG.valueDomain),
            functional=(p, RDF.type, OWL.FunctionalProperty) in g,
            unit=str(unit) if unit is not None else None,
        )

    @cached_property
    def hierarchy_graph(self) -> Graph:
        """Only the concept hierarchy: what a SHACL engine's `sh:class` needs as `ont_graph`.

        pyshacl copies the ontology graph node by node, following every annotation; with the
        skill descriptions that costs seconds per validation, the hierarchy alone milliseconds.
        """
        graph = Graph()
        for concept, parents in self._parents.items():
            graph.add((concept, RDF.type, OWL.Class))
            for parent in parents:
                graph.add((concept, RDFS.subClassOf, parent))
        return graph

    # --- terms ------------------------------------------------------------------------------
    def is_declared(self, term: URIRef) -> bool:
        return (
            term in self.classes
            or term in self.properties
            or term in self.annotation_properties
            or (term, None, None) in self.graph
        )

    def is_known_term(self, term: URIRef) -> bool:
        """Declared here, or from a standard vocabulary that needs no declaration."""
        return self.is_declared(term) or str(term).startswith(STANDARD_NAMESPACES)

    def label(self, term: URIRef) -> str:
        label = self.graph.value(term, RDFS.label)
        return str(label) if label is not None else short(term)

    # --- concepts ---------------------------------------------------------------------------
    def ancestors(self, concept: URIRef) -> frozenset[URIRef]:
        """The concept and every superconcept (reflexive, transitive)."""
        cached = self._ancestors.get(concept)
        if cached is None:
            seen = {concept}
            stack = [concept]
            while stack:
                for parent in self._parents.get(stack.pop(), ()):
                    if parent not in seen:
                        seen.add(parent)
                        stack.append(parent)
            cached = self._ancestors[concept] = frozenset(seen)
        return cached

    def ancestors_of_all(self, concepts: Iterable[URIRef]) -> frozenset[URIRef]:
        out: set[URIRef] = set()
        for c in concepts:
            out |= self.ancestors(c)
        return frozenset(out)

    def is_subconcept(self, concept: URIRef, of: URIRef) -> bool:
        return of in self.ancestors(concept)

    def generalisations(self, concept: URIRef) -> list[URIRef]:
        """Superconcepts from the most specific up, as a questionnaire offers them."""
        order: list[URIRef] = []
        frontier = [concept]
        while frontier:
            nxt = []
            for c in frontier:
                if c not in order:
                    order.append(c)
                    nxt.extend(sorted(self._parents.get(c, ())))
            frontier = nxt
        return order

    def property_applies(self, prop: PropertyInfo, concepts: Iterable[URIRef]) -> bool:
        """Whether an entity of these concepts may carry the property (its domain)."""
        if not prop.domains:
            return True
        ancestors = self.ancestors_of_all(concepts)
        return bool(prop.domains & ancestors)


def local(term: URIRef | str) -> str:
    """`contentLevel` for kgoal's own terms, the last IRI segment for others: the name people
    type in question ids, answers and messages."""
    text = short(term)
    return text[3:] if text.startswith("kg:") else text


def _canonical_graph(graph: Graph) -> Graph:
    """The same graph with every IRI replaced by its shared vocabulary object (see terms)."""
    out = Graph()
    for prefix, namespace in graph.namespaces():
        out.bind(prefix, namespace, override=True)
    out.addN((canonical(s), canonical(p), canonical(o), out) for s, p, o in graph)
    return out


def short(term: URIRef | str) -> str:
    """`kg:contentLevel` for kgoal terms, the last IRI segment for others."""
    text = str(term)
    if text.startswith(KGOAL_NS):
        return "kg:" + text[len(KGOAL_NS):]
    for sep in ("#", "/", ":"):
        if sep in text:
            head, tail = text.rsplit(sep, 1)
            if tail:
                return tail
    return text
