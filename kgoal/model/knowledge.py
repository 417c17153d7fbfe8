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
    """Read-only view of the ontology with the lookups the rest of kgoal needs.

    The lookups are computed from the triples themselves; the rdflib Graph of them is built
    only when something asks for it (SPARQL, pyshacl, Turtle out), since building it costs
    more than a `kgoal check` on a small kitchen spends on everything else but imports."""

    def __init__(self, graph: Graph, sources: tuple[Path, ...] = (), canonical_terms: bool = False):
        """`canonical_terms`: the graph's vocabulary IRIs are already the shared objects of
        `terms.VOCABULARY` (as `rdf.turtle` parses them), so the copy that makes them so is
        skipped (it was half the cost of loading the ontology); its IRIs are still registered."""
        if not canonical_terms:
            graph = _canonical_graph(graph)
        self.__dict__["graph"] = graph
        self._index(list(graph), sources, register=canonical_terms)

    @classmethod
    def from_triples(cls, triples: Iterable[tuple], sources: tuple[Path, ...] = ()) -> Knowledge:
        """The knowledge of (subject, predicate, object) rdflib terms, as `rdf.turtle` parses
        them (vocabulary IRIs shared); the Graph is made from them when first asked for."""
        knowledge = cls.__new__(cls)
        knowledge._index(list(dict.fromkeys(triples)), sources, register=True)
        return knowledge

    def _index(self, triples: list[tuple], sources: tuple[Path, ...], register: bool) -> None:
        if register:
            for triple in triples:
                for term in triple:
                    canonical(term)  # registered, as the copy would
        self._triples = triples
        self.sources = sources
        statements: dict = {}
        for s, p, o in triples:
            statements.setdefault(s, {}).setdefault(p, []).append(o)
        self._statements = statements

        def typed(kind: URIRef) -> list[URIRef]:
            return [s for s, facts in statements.items()
                    if isinstance(s, URIRef) and kind in facts.get(RDF.type, ())]

        self.classes = frozenset(typed(OWL.Class))
        self._parents: dict[URIRef, frozenset[URIRef]] = {
            c: frozenset(p for p in self._objects(c, RDFS.subClassOf) if isinstance(p, URIRef))
            for c in self.classes
        }
        self.properties = {
            p: self._property_info(p, is_datatype)
            for kind, is_datatype in ((OWL.DatatypeProperty, True), (OWL.ObjectProperty, False))
            for p in typed(kind)
        }
        self.annotation_properties = frozenset(typed(OWL.AnnotationProperty))
        self._ancestors: dict[URIRef, frozenset[URIRef]] = {}

    def _objects(self, subject, predicate) -> list:
        return self._statements.get(subject, {}).get(predicate, [])

    def _value(self, subject, predicate):
        found = self._objects(subject, predicate)
        return found[0] if found else None

    @cached_property
    def graph(self) -> Graph:
        """The ontology as an rdflib Graph (built on first use)."""
        graph = Graph()
        graph.addN((s, p, o, graph) for s, p, o in self._triples)
        return graph

    def _property_info(self, p: URIRef, is_datatype: bool) -> PropertyInfo:
        unit = self._value(p, KG.unit)
        return PropertyInfo(
            iri=p,
            is_datatype=is_datatype,
            domains=frozenset(d for d in self._objects(p, RDFS.domain) if isinstance(d, URIRef)),
            range=self._value(p, RDFS.range),
            value_domain=self._value(p, KG.valueDomain),
            functional=OWL.FunctionalProperty in self._objects(p, RDF.type),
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
            or term in self._statements
        )

    def is_known_term(self, term: URIRef) -> bool:
        """Declared here, or from a standard vocabulary that needs no declaration."""
        return self.is_declared(term) or str(term).startswith(STANDARD_NAMESPACES)

    def label(self, term: URIRef) -> str:
        label = self._value(term, RDFS.label)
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
