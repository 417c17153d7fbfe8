"""ontology/kgoal.ttl: OWL 2 DL, consistent, documented, and equal to `kgoal.terms.KG`."""

from __future__ import annotations

import os
import subprocess
from pathlib import Path

import pytest
from rdflib import RDF, RDFS, Graph, Literal, Namespace, URIRef
from rdflib.namespace import OWL

from kgoal.model.terms import KG, KGOAL_NS, ONTOLOGY_IRI
from kgoal.rdf import owl_checks

ONTOLOGY = Path(__file__).resolve().parents[1] / "ontology" / "kgoal.ttl"
VERSION_IRI = URIRef("https://w3id.org/kgoal/ontology/0.1.0")
SH = "http://www.w3.org/ns/shacl#"
ENV = Namespace("https://example.org/env#")
# a plain Namespace: pytest probes module attributes, and rdflib's XSD warns on unknown names
XSD = Namespace("http://www.w3.org/2001/XMLSchema#")
BUILTIN = (
    "http://www.w3.org/1999/02/22-rdf-syntax-ns#",
    "http://www.w3.org/2000/01/rdf-schema#",
    "http://www.w3.org/2002/07/owl#",
    str(XSD),
)

DECLARATION_TYPES = {
    OWL.Class,
    OWL.ObjectProperty,
    OWL.DatatypeProperty,
    OWL.AnnotationProperty,
    OWL.NamedIndividual,
}

# superclass -> its direct subclasses, as the rest of kgoal relies on them
SUBCLASSES = {
    "PhysicalEntity": "Agent Object",
    "Agent": "Person Robot",
    "Object": "Furniture Container Utensil",
    "Furniture": "Table Counter Shelf Cupboard Drawer",
    "Container": "LiquidContainer",
    "LiquidContainer": "Bowl Cup Glass Carton Bottle Jar Pot",
    "Cup": "Mug",
    "Utensil": "Spoon Fork Knife",
    "Substance": "Liquid Spread Granular",
    "Liquid": "Milk Water Juice Coffee",
    "Spread": "Jam",
    "Granular": "Sugar",
    "SpatialRelation": "OnTop Inside Under Attached DrapedOver OverlaidOn",
    "ValueDomain": "Number Boolean Text ConceptValue Pose Location InstanceValue Collection "
    "EnvironmentData",
    "Number": "NonNegativeNumber Integer",
    "Variation": "EmptyVariation FixedVariation IntervalVariation FiniteSetVariation "
    "UnionVariation IntersectionVariation NegationVariation WholeDomainVariation "
    "ExactConceptVariation SubconceptVariation ConceptSetVariation InstanceVariation "
    "LocationZoneVariation RelationVariation CollectionVariationTypeA EnvironmentVariation",
    "IntervalVariation": "ClosedIntervalVariation OpenIntervalVariation "
    "LeftOpenIntervalVariation RightOpenIntervalVariation UnboundedIntervalVariation",
    "LocationZoneVariation": "BoxZoneVariation BallZoneVariation",
    "RelationVariation": "MatchedReferenceVariation NextToVariation",
    "EnvironmentVariation": "Goal",
    "Action": "TransferringContents Opening Moving",
    "Skill": "Pouring Scooping OpeningContainer PickAndPlace",
}
HIERARCHY = [(sub, sup) for sup, subs in SUBCLASSES.items() for sub in subs.split()]

# property -> (domain, range, value domain, unit or None)
PROPERTIES = {
    "hasEntity": ("Environment", KG.PhysicalEntity, "Collection", None),
    "location": ("PhysicalEntity", KG.Location, "Location", None),
    "reference": ("Location", KG.PhysicalEntity, "InstanceValue", None),
    "relation": ("Location", KG.SpatialRelation, "ConceptValue", None),
    "pose": ("Location", KG.Pose, "Pose", None),
    "contentType": ("Container", KG.Substance, "ConceptValue", None),
    # the sets of BEHAVIOR-1K's state: several substances on or in an object, several neighbours
    "coveredWith": ("Object", KG.Substance, "Collection", None),
    "containsSubstance": ("Container", KG.Substance, "Collection", None),
    "saturatedWith": ("Object", KG.Substance, "Collection", None),
    "nextTo": ("PhysicalEntity", KG.PhysicalEntity, "Collection", None),
    "touching": ("PhysicalEntity", KG.PhysicalEntity, "Collection", None),
    "contentLevel": ("Container", XSD.decimal, "NonNegativeNumber", "litre"),
    "contentVolume": ("Container", XSD.decimal, "NonNegativeNumber", "litre"),
    "isOpen": ("Object", XSD.boolean, "Boolean", None),
    "isCooked": ("Object", XSD.boolean, "Boolean", None),
    "isFrozen": ("Object", XSD.boolean, "Boolean", None),
    "isHot": ("Object", XSD.boolean, "Boolean", None),
    "isToggledOn": ("Object", XSD.boolean, "Boolean", None),
    "isBroken": ("Object", XSD.boolean, "Boolean", None),
    "isFolded": ("Object", XSD.boolean, "Boolean", None),
    "isUnfolded": ("Object", XSD.boolean, "Boolean", None),
    "isOnFire": ("Object", XSD.boolean, "Boolean", None),
    "isFilled": ("Container", XSD.boolean, "Boolean", None),
    "isDirty": ("Object", XSD.boolean, "Boolean", None),
    "mass": ("Object", XSD.decimal, "NonNegativeNumber", "kilogram"),
    "friction": ("Object", XSD.decimal, "NonNegativeNumber", None),
    "color": ("PhysicalEntity", XSD.string, "Text", None),
    "markerId": ("PhysicalEntity", XSD.nonNegativeInteger, "Integer", None),
    "reach": ("Robot", XSD.decimal, "NonNegativeNumber", "metre"),
    "gripperOpening": ("Robot", XSD.decimal, "NonNegativeNumber", "metre"),
    "markerSize": ("PhysicalEntity", XSD.decimal, "NonNegativeNumber", "metre"),
    "markerPose": ("PhysicalEntity", KG.Pose, "Pose", None),
    "width": ("Object", XSD.decimal, "NonNegativeNumber", "metre"),
    "depth": ("Object", XSD.decimal, "NonNegativeNumber", "metre"),
    "height": ("Object", XSD.decimal, "NonNegativeNumber", "metre"),
    **{axis: ("Pose", XSD.decimal, "Number", "metre") for axis in ("x", "y", "z")},
    **{q: ("Pose", XSD.decimal, "Number", None) for q in ("qx", "qy", "qz", "qw")},
    # execution traces
    "hasTraceStep": ("ExecutionTrace", KG.TraceStep, "Collection", None),
    "tracedGoal": ("ExecutionTrace", KG.Goal, "InstanceValue", None),
    "tracedEnvironment": ("ExecutionTrace", KG.Environment, "InstanceValue", None),
    "hasArgument": ("TraceStep", KG.StepArgument, "Collection", None),
    "argumentEntity": ("StepArgument", KG.PhysicalEntity, "InstanceValue", None),
    "argumentLocation": ("StepArgument", KG.Location, "Location", None),
    "argumentName": ("StepArgument", XSD.string, "Text", None),
    "argumentValue": ("StepArgument", XSD.decimal, "Number", None),
    "stepIndex": ("TraceStep", XSD.nonNegativeInteger, "Integer", None),
    "stepDescription": ("TraceStep", XSD.string, "Text", None),
    "stepStatus": ("TraceStep", XSD.string, "Text", None),
    "failureReason": ("TraceStep", XSD.string, "Text", None),
    "satisfiesGoal": ("TraceStep", XSD.boolean, "Boolean", None),
    "unmetVariations": ("TraceStep", XSD.nonNegativeInteger, "Integer", None),
    "failingChecks": ("TraceStep", XSD.nonNegativeInteger, "Integer", None),
    "goalGap": ("TraceStep", XSD.decimal, "NonNegativeNumber", None),
    "litresInContainers": ("TraceStep", XSD.decimal, "NonNegativeNumber", "litre"),
    "litresInHand": ("TraceStep", XSD.decimal, "NonNegativeNumber", "litre"),
    "litresSpilled": ("TraceStep", XSD.decimal, "NonNegativeNumber", "litre"),
    "hasSpill": ("TraceStep", KG.LiquidSpill, "Collection", None),
    "spillLitres": ("LiquidSpill", XSD.decimal, "NonNegativeNumber", "litre"),
    "spilledOnto": ("LiquidSpill", KG.PhysicalEntity, "InstanceValue", None),
    "simulatedTime": ("TraceStep", XSD.decimal, "NonNegativeNumber", 'second'),
}

# annotation properties that goal files use on shapes (SHACL engines ignore them; kgoal reads them)
GOAL_FILE_ANNOTATIONS = "center radius atLeastShareOf moreThanShareOf atMostShareOf lessThanShareOf share"

KITCHEN = """
@prefix kg: <https://w3id.org/kgoal#> .
@prefix env: <https://example.org/env#> .
env:Kitchen a kg:Environment ;
    kg:hasEntity env:Table1 , env:Bowl1 , env:Carton1 , env:Mug1 , env:Jar1 , env:Spoon1 ,
        env:Panda , env:Alice .
env:Panda a kg:Robot .
env:Alice a kg:Person ; kg:markerId 9 .
env:Table1 a kg:Table ; kg:markerId 0 ; kg:width 1.2 ; kg:depth 0.8 ; kg:height 0.75 .
env:Bowl1 a kg:Bowl ; kg:contentLevel 0.0 ; kg:contentVolume 0.5 ; kg:isOpen true ;
    kg:color "white" ; kg:mass 0.3 ; kg:markerId 1 ; kg:isDirty false ;
    kg:location [ a kg:Location ; kg:reference env:Table1 ;
                  kg:pose [ a kg:Pose ; kg:x 0.1 ; kg:y -0.2 ; kg:z 0.0 ;
                            kg:qx 0.0 ; kg:qy 0.0 ; kg:qz 0.0 ; kg:qw 1.0 ] ] .
env:Carton1 a kg:Carton ; kg:contentType kg:Milk ; kg:contentLevel 1.0 ;
    kg:contentVolume 1.0 ; kg:isOpen false ; kg:markerId 2 .
env:Mug1 a kg:Mug ; kg:contentType kg:Coffee ; kg:contentLevel 0.2 ; kg:contentVolume 0.3 .
env:Jar1 a kg:Jar ; kg:contentType kg:Jam ; kg:contentLevel 0.25 ; kg:isOpen false .
env:Spoon1 a kg:Spoon ; kg:isDirty false ;
    kg:location [ a kg:Location ; kg:reference env:Table1 ;
                  kg:pose [ a kg:Pose ; kg:x 0.3 ; kg:y 0.1 ; kg:z 0.0 ;
                            kg:qx 0.0 ; kg:qy 0.0 ; kg:qz 0.0 ; kg:qw 1.0 ] ] .
"""


def kg(name: str) -> URIRef:
    return URIRef(KGOAL_NS + name)


def vocabulary() -> set[URIRef]:
    """The terms of the closed namespace `KG`."""
    return {kg(name) for name in KG.__annotations__ if not name.startswith("_")}


@pytest.fixture(scope="module")
def graph() -> Graph:
    return Graph().parse(ONTOLOGY, format="turtle")


@pytest.fixture(scope="session")
def checker() -> tuple[Path, Path]:
    """Compile the OWL API profile checker once per session (cached across sessions too)."""
    return owl_checks.compiled_checker()


def declared(graph: Graph) -> dict[URIRef, set[URIRef]]:
    """kg: subjects that have a declaration type -> those declaration types."""
    out: dict[URIRef, set[URIRef]] = {}
    for subject, kind in graph.subject_objects(RDF.type):
        if isinstance(subject, URIRef) and subject.startswith(KGOAL_NS):
            if kind in DECLARATION_TYPES:
                out.setdefault(subject, set()).add(kind)
    return out


def superclasses(graph: Graph, cls: URIRef) -> set[URIRef]:
    return set(graph.transitive_objects(cls, RDFS.subClassOf))


def write(graph: Graph, path: Path) -> Path:
    graph.serialize(destination=str(path), format="turtle")
    return path


def with_data(graph: Graph, turtle: str) -> Graph:
    merged = Graph()
    for triple in graph:
        merged.add(triple)
    merged.parse(data=turtle, format="turtle")
    return merged


# --- the Turtle file ------------------------------------------------------------------------


def test_header_has_version_iri_label_and_comment(graph: Graph) -> None:
    assert (ONTOLOGY_IRI, RDF.type, OWL.Ontology) in graph
    assert set(graph.subjects(RDF.type, OWL.Ontology)) == {ONTOLOGY_IRI}
    assert graph.value(ONTOLOGY_IRI, OWL.versionIRI) == VERSION_IRI
    assert graph.value(ONTOLOGY_IRI, OWL.versionInfo) is not None
    assert graph.value(ONTOLOGY_IRI, RDFS.label) is not None
    assert graph.value(ONTOLOGY_IRI, RDFS.comment) is not None


def test_declared_terms_equal_the_closed_namespace(graph: Graph) -> None:
    terms = vocabulary()
    assert set(dir(KG)) == terms  # the DefinedNamespace lists the same terms
    found = set(declared(graph))
    assert not terms - found, f"in kgoal.terms but not declared: {sorted(terms - found)}"
    assert not found - terms, f"declared but not in kgoal.terms: {sorted(found - terms)}"


def test_every_term_has_one_type_an_english_label_and_a_comment(graph: Graph) -> None:
    for term, kinds in declared(graph).items():
        assert len(kinds) == 1, f"{term} has declaration types {kinds}"
        labels = list(graph.objects(term, RDFS.label))
        comments = list(graph.objects(term, RDFS.comment))
        assert len(labels) == 1 and labels[0].language == "en", f"{term}: label {labels}"
        assert len(comments) == 1 and comments[0].language == "en", f"{term}: comment {comments}"
        assert str(comments[0]).strip().endswith("."), f"{term}: comment is not a sentence"


def test_goal_file_terms_are_annotation_properties(graph: Graph) -> None:
    for name in GOAL_FILE_ANNOTATIONS.split():
        assert set(graph.objects(kg(name), RDF.type)) == {OWL.AnnotationProperty}, name


def test_every_kg_iri_used_is_declared(graph: Graph) -> None:
    used = {
        node
        for triple in graph
        for node in triple
        if isinstance(node, URIRef) and node.startswith(KGOAL_NS)
    }
    assert used - set(declared(graph)) == set()


def test_every_other_iri_used_is_declared(graph: Graph) -> None:
    """Also dcterms: etc.; only the built-in vocabularies and plain annotation values are exempt."""
    declared_any = set(graph.subjects(RDF.type, None))
    values = set(graph.objects(ONTOLOGY_IRI, None))  # version IRI, licence document
    values |= set(graph.objects(None, KG.precondition))  # IRIs of SHACL shapes in shapes/
    for triple in graph:
        for node in triple:
            if not isinstance(node, URIRef) or str(node).startswith(BUILTIN) or node in values:
                continue
            assert node in declared_any, f"{node} is used but not declared"


def test_no_shacl_inside(graph: Graph) -> None:
    assert not [t for t in graph if any(str(n).startswith(SH) for n in t)]
    assert SH not in ONTOLOGY.read_text(encoding="utf-8")


@pytest.mark.parametrize(("sub", "sup"), HIERARCHY)
def test_concept_hierarchy(graph: Graph, sub: str, sup: str) -> None:
    assert (kg(sub), RDFS.subClassOf, kg(sup)) in graph


def test_substance_environment_and_value_domains_are_not_physical(graph: Graph) -> None:
    for name in ("Substance", "Environment", "ValueDomain", "Variation", "Action", "Skill"):
        assert superclasses(graph, kg(name)) == {kg(name)}, f"{name} is not top-level"


@pytest.mark.parametrize("name", sorted(PROPERTIES))
def test_property_domain_range_value_domain_and_unit(graph: Graph, name: str) -> None:
    domain, rng, value_domain, unit = PROPERTIES[name]
    prop = kg(name)
    assert graph.value(prop, RDFS.domain) == kg(domain)
    assert graph.value(prop, RDFS.range) == rng
    assert graph.value(prop, KG.valueDomain) == kg(value_domain)
    assert graph.value(prop, KG.unit) == (None if unit is None else Literal(unit))
    literal = str(rng).startswith(str(XSD))
    expected_type = OWL.DatatypeProperty if literal else OWL.ObjectProperty
    assert (prop, RDF.type, expected_type) in graph
    if value_domain != "Collection":  # a collection holds many: hasEntity, hasTraceStep, hasArgument
        assert (prop, RDF.type, OWL.FunctionalProperty) in graph


def test_all_object_and_datatype_properties_are_described(graph: Graph) -> None:
    props = set(graph.subjects(RDF.type, OWL.ObjectProperty)) | set(
        graph.subjects(RDF.type, OWL.DatatypeProperty)
    )
    assert {p for p in props if p.startswith(KGOAL_NS)} == {kg(n) for n in PROPERTIES}
    for prop in props:
        assert graph.value(prop, RDFS.domain) is not None, prop
        assert graph.value(prop, RDFS.range) is not None, prop
        value_domain = graph.value(prop, KG.valueDomain)
        assert value_domain is not None, prop
        assert KG.ValueDomain in superclasses(graph, value_domain), (prop, value_domain)
    for prop in graph.subjects(RDF.type, OWL.DatatypeProperty):
        assert (prop, RDF.type, OWL.FunctionalProperty) in graph, prop


def test_value_domains_name_sub_data_and_supported_variations(graph: Graph) -> None:
    value_domains = {
        c for c in graph.subjects(RDF.type, OWL.Class) if KG.ValueDomain in superclasses(graph, c)
    } - {KG.ValueDomain}
    properties = set(graph.subjects(RDF.type, OWL.ObjectProperty)) | set(
        graph.subjects(RDF.type, OWL.DatatypeProperty)
    )
    for domain in value_domains:
        variations = set(graph.objects(domain, KG.supportsVariation))
        assert variations, f"{domain} supports no variation"
        for variation in variations:
            assert KG.Variation in superclasses(graph, variation), (domain, variation)
        assert set(graph.objects(domain, KG.subData)) <= properties, domain
    assert set(graph.objects(KG.Location, KG.subData)) == {KG.reference, KG.relation, KG.pose}
    pose = {KG.x, KG.y, KG.z, KG.qx, KG.qy, KG.qz, KG.qw}
    assert set(graph.objects(KG.Pose, KG.subData)) == pose
    numbers = set(graph.objects(KG.Number, KG.supportsVariation))
    assert {KG.ClosedIntervalVariation, KG.NegationVariation, KG.UnionVariation} <= numbers
    for sub in (KG.NonNegativeNumber, KG.Integer):
        assert set(graph.objects(sub, KG.supportsVariation)) == numbers
    assert KG.SubconceptVariation in set(graph.objects(KG.ConceptValue, KG.supportsVariation))
    assert KG.BallZoneVariation in set(graph.objects(KG.Location, KG.supportsVariation))
    assert set(graph.objects(KG.Collection, KG.supportsVariation)) == {KG.CollectionVariationTypeA}
    assert set(graph.objects(KG.EnvironmentData, KG.supportsVariation)) == {KG.EnvironmentVariation}


# --- owlready2 and HermiT ------------------------------------------------------------------


def test_owlready2_loads_the_rdfxml_conversion(tmp_path: Path) -> None:
    import owlready2

    rdfxml = owl_checks.to_rdfxml(ONTOLOGY, tmp_path / "kgoal.owl")
    world = owlready2.World()
    try:
        world.get_ontology(rdfxml.as_uri()).load()
        assert world[str(KG.Bowl)] in set(world[str(KG.LiquidContainer)].descendants())
        assert world[str(KG.Mug)] in set(world[str(KG.PhysicalEntity)].descendants())
        expected = {
            owlready2.ObjectPropertyClass: OWL.ObjectProperty,
            owlready2.DataPropertyClass: OWL.DatatypeProperty,
            owlready2.AnnotationPropertyClass: OWL.AnnotationProperty,
        }
        graph = Graph().parse(ONTOLOGY, format="turtle")
        for kind, owl_type in expected.items():
            for term in graph.subjects(RDF.type, owl_type):
                if term.startswith(KGOAL_NS):
                    assert isinstance(world[str(term)], kind), (term, world[str(term)])
    finally:
        world.close()


def test_hermit_finds_the_ontology_consistent() -> None:
    assert owl_checks.hermit_consistent(ONTOLOGY)


def test_hermit_finds_an_agent_object_inconsistent(graph: Graph, tmp_path: Path) -> None:
    bad = with_data(graph, "")
    bad.add((ENV.Thing, RDF.type, KG.Agent))
    bad.add((ENV.Thing, RDF.type, KG.Object))
    assert not owl_checks.hermit_consistent(write(bad, tmp_path / "bad.ttl"))


def test_every_class_can_have_members(graph: Graph, tmp_path: Path) -> None:
    """One individual per class: consistent only if no class is unsatisfiable."""
    data = with_data(graph, "")
    for i, cls in enumerate(sorted(graph.subjects(RDF.type, OWL.Class))):
        if isinstance(cls, URIRef):
            data.add((ENV[f"member{i}"], RDF.type, cls))
    assert owl_checks.hermit_consistent(write(data, tmp_path / "members.ttl"))


def test_a_kitchen_environment_is_consistent(graph: Graph, tmp_path: Path) -> None:
    """Environment data as kgoal writes it (locations, poses, punned content types)."""
    path = write(with_data(graph, KITCHEN), tmp_path / "kitchen.ttl")
    assert owl_checks.hermit_consistent(path)


# --- OWL 2 DL profile ---------------------------------------------------------------------


def test_ontology_is_owl2_dl(checker: tuple[Path, Path]) -> None:
    assert owl_checks.dl_profile_violations(ONTOLOGY) == []


def test_ontology_with_kitchen_data_is_owl2_dl(
    checker: tuple[Path, Path], graph: Graph, tmp_path: Path
) -> None:
    path = write(with_data(graph, KITCHEN), tmp_path / "kitchen.ttl")
    assert owl_checks.dl_profile_violations(path) == []


def test_owl_api_reads_the_turtle_as_written(checker: tuple[Path, Path]) -> None:
    """The OWL API's own Turtle parser (as in Protégé) reads the file with no violation."""
    classes, jar = checker
    done = subprocess.run(
        ["java", "-cp", os.pathsep.join([str(classes), str(jar)]), "DLProfileCheck", str(ONTOLOGY)],
        capture_output=True,
        text=True,
        check=True,
    )
    assert done.stdout.splitlines() == [f"{ONTOLOGY}\t0"]


def test_profile_check_reports_illegal_punning(
    checker: tuple[Path, Path], graph: Graph, tmp_path: Path
) -> None:
    bad = with_data(graph, "")
    bad.add((KG.contentLevel, RDF.type, OWL.ObjectProperty))
    violations = owl_checks.dl_profile_violations(write(bad, tmp_path / "punned.ttl"))
    assert violations
    assert any("contentLevel" in v for v in violations)


def test_profile_check_reports_undeclared_terms(
    checker: tuple[Path, Path], graph: Graph, tmp_path: Path
) -> None:
    bad = with_data(graph, "")
    bad.add((KG.Bowl, RDFS.subClassOf, kg("Undeclared")))
    bad.add((KG.Bowl, kg("undeclaredProperty"), KG.Cup))
    violations = owl_checks.dl_profile_violations(write(bad, tmp_path / "undeclared.ttl"))
    assert any("Undeclared" in v for v in violations)
    assert any("undeclaredProperty" in v for v in violations)


def test_missing_java_is_a_clear_error(monkeypatch: pytest.MonkeyPatch, tmp_path: Path) -> None:
    monkeypatch.setenv("PATH", str(tmp_path))
    with pytest.raises(owl_checks.OwlToolError, match="java"):
        owl_checks.dl_profile_violations(ONTOLOGY)
    with pytest.raises(owl_checks.OwlToolError, match="java"):
        owl_checks.hermit_consistent(ONTOLOGY)
