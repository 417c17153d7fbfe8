"""The kgoal vocabulary as a closed rdflib namespace.

`KG.contentLevel` is a term; `KG.contentLevle` raises AttributeError, so a typo fails where it
is written instead of producing an IRI that silently matches nothing. The list below and the
declarations in `ontology/kgoal.ttl` are kept equal by a test.
"""

from rdflib import URIRef
from rdflib.namespace import RDF, RDFS, DefinedNamespace, Namespace

KGOAL_NS = "https://w3id.org/kgoal#"
ONTOLOGY_IRI = URIRef("https://w3id.org/kgoal/ontology")


class KG(DefinedNamespace):
    """Every class, property and annotation property that `ontology/kgoal.ttl` declares."""

    _NS = Namespace(KGOAL_NS)
    _fail = True

    # --- concepts: environment and entities -------------------------------------------------
    Environment: URIRef
    PhysicalEntity: URIRef
    Agent: URIRef
    Person: URIRef
    Robot: URIRef
    Object: URIRef
    Furniture: URIRef
    Table: URIRef
    Counter: URIRef
    Shelf: URIRef
    Cupboard: URIRef
    Drawer: URIRef
    Container: URIRef
    LiquidContainer: URIRef
    Bowl: URIRef
    Cup: URIRef
    Mug: URIRef
    Glass: URIRef
    Carton: URIRef
    Bottle: URIRef
    Jar: URIRef
    Pot: URIRef
    Utensil: URIRef
    Spoon: URIRef
    Fork: URIRef
    Knife: URIRef
    Substance: URIRef
    Liquid: URIRef
    Milk: URIRef
    Water: URIRef
    Juice: URIRef
    Coffee: URIRef
    Spread: URIRef
    Jam: URIRef
    Granular: URIRef
    Sugar: URIRef
    SpatialRelation: URIRef
    OnTop: URIRef
    Inside: URIRef
    Under: URIRef
    Attached: URIRef
    DrapedOver: URIRef
    OverlaidOn: URIRef

    # --- value domains ----------------------------------------------------------------------
    ValueDomain: URIRef
    Number: URIRef
    NonNegativeNumber: URIRef
    Integer: URIRef
    Boolean: URIRef
    Text: URIRef
    ConceptValue: URIRef
    Pose: URIRef
    Location: URIRef
    InstanceValue: URIRef
    Collection: URIRef
    EnvironmentData: URIRef

    # --- variations (subsets of a value domain) ---------------------------------------------
    Variation: URIRef
    EmptyVariation: URIRef
    FixedVariation: URIRef
    IntervalVariation: URIRef
    ClosedIntervalVariation: URIRef
    OpenIntervalVariation: URIRef
    LeftOpenIntervalVariation: URIRef
    RightOpenIntervalVariation: URIRef
    UnboundedIntervalVariation: URIRef
    FiniteSetVariation: URIRef
    UnionVariation: URIRef
    IntersectionVariation: URIRef
    NegationVariation: URIRef
    WholeDomainVariation: URIRef
    ExactConceptVariation: URIRef
    SubconceptVariation: URIRef
    ConceptSetVariation: URIRef
    InstanceVariation: URIRef
    LocationZoneVariation: URIRef
    BoxZoneVariation: URIRef
    BallZoneVariation: URIRef
    RelationVariation: URIRef
    MatchedReferenceVariation: URIRef
    NextToVariation: URIRef
    CollectionVariationTypeA: URIRef
    EnvironmentVariation: URIRef
    Goal: URIRef

    # --- actions and skills (what changes / how) --------------------------------------------
    Action: URIRef
    TransferringContents: URIRef
    Opening: URIRef
    Moving: URIRef
    Skill: URIRef
    Pouring: URIRef
    Scooping: URIRef
    OpeningContainer: URIRef
    PickAndPlace: URIRef

    # --- skill descriptions: parameters, effects, change directions ------------------------
    ChangeDirection: URIRef
    Effect: URIRef
    SkillParameter: URIRef
    Increase: URIRef
    Decrease: URIRef
    Assign: URIRef
    MovingRelocates: URIRef
    OpeningContainerOpens: URIRef
    OpeningContainerTarget: URIRef
    OpeningOpens: URIRef
    PickAndPlaceDestination: URIRef
    PickAndPlaceMoves: URIRef
    PickAndPlaceObject: URIRef
    PouringAmount: URIRef
    PouringLowersSource: URIRef
    PouringRaisesTarget: URIRef
    PouringSource: URIRef
    PouringTarget: URIRef
    ScoopingAmount: URIRef
    ScoopingDirtiesUtensil: URIRef
    ScoopingLowersSource: URIRef
    ScoopingRaisesTarget: URIRef
    ScoopingSource: URIRef
    ScoopingTarget: URIRef
    ScoopingUtensil: URIRef
    TransferringContentsLowers: URIRef
    TransferringContentsRaises: URIRef

    # --- annotation properties describing actions and skills -------------------------------
    byParameter: URIRef
    direction: URIRef
    durationBase: URIRef
    durationPerLitre: URIRef
    durationPerMetre: URIRef
    forParameter: URIRef
    hasEffect: URIRef
    hasParameter: URIRef
    implements: URIRef
    onParameter: URIRef
    onProperty: URIRef
    parameterName: URIRef
    parameterOrder: URIRef
    parameterType: URIRef
    withinReach: URIRef
    grasped: URIRef
    disturbanceTolerance: URIRef
    placementTolerance: URIRef
    recognitionTilt: URIRef
    precondition: URIRef
    recognitionCheck: URIRef
    toParameter: URIRef
    toValue: URIRef

    # --- execution traces --------------------------------------------------------------------
    ExecutionTrace: URIRef
    TraceStep: URIRef
    StepArgument: URIRef
    hasTraceStep: URIRef
    tracedGoal: URIRef
    tracedEnvironment: URIRef
    hasArgument: URIRef
    argumentEntity: URIRef
    argumentLocation: URIRef
    executedSkill: URIRef
    argumentName: URIRef
    argumentValue: URIRef
    stepIndex: URIRef
    stepDescription: URIRef
    stepStatus: URIRef
    failureReason: URIRef
    satisfiesGoal: URIRef
    unmetVariations: URIRef
    failingChecks: URIRef
    goalGap: URIRef
    LiquidSpill: URIRef
    litresInContainers: URIRef
    litresInHand: URIRef
    litresSpilled: URIRef
    hasSpill: URIRef
    spillLitres: URIRef
    spilledOnto: URIRef
    scoopVolume: URIRef
    simulatedTime: URIRef

    # --- object properties ------------------------------------------------------------------
    hasEntity: URIRef
    location: URIRef
    reference: URIRef
    relation: URIRef
    pose: URIRef
    contentType: URIRef
    coveredWith: URIRef
    containsSubstance: URIRef
    saturatedWith: URIRef
    nextTo: URIRef
    touching: URIRef

    # --- datatype properties ----------------------------------------------------------------
    contentLevel: URIRef
    contentVolume: URIRef
    isOpen: URIRef
    isDirty: URIRef
    isCooked: URIRef
    isFrozen: URIRef
    isHot: URIRef
    isToggledOn: URIRef
    isBroken: URIRef
    isFolded: URIRef
    isUnfolded: URIRef
    isOnFire: URIRef
    isFilled: URIRef
    mass: URIRef
    friction: URIRef
    color: URIRef
    markerId: URIRef
    markerSize: URIRef
    markerPose: URIRef
    reach: URIRef
    gripperOpening: URIRef
    width: URIRef
    depth: URIRef
    height: URIRef
    x: URIRef
    y: URIRef
    z: URIRef
    qx: URIRef
    qy: URIRef
    qz: URIRef
    qw: URIRef

    # --- annotation properties --------------------------------------------------------------
    valueDomain: URIRef
    subData: URIRef
    supportsVariation: URIRef
    unit: URIRef
    center: URIRef
    radius: URIRef
    nextToPart: URIRef
    within: URIRef
    partsMayShare: URIRef
    atLeastShareOf: URIRef
    moreThanShareOf: URIRef
    atMostShareOf: URIRef
    lessThanShareOf: URIRef
    share: URIRef


# DefinedNamespace resolves every attribute through a slow metaclass __getattr__; binding the
# terms as plain class attributes makes `KG.x` a dictionary lookup (unknown names still raise).
for _name in KG.__annotations__:
    type.__setattr__(KG, _name, URIRef(KGOAL_NS + _name))

# One object per vocabulary IRI. Parsers hand out these very objects, so the dictionaries keyed
# by terms hit on identity instead of calling rdflib's Python-level __eq__ (a 10 000-entity
# kitchen makes a million such comparisons).
VOCABULARY: dict[str, URIRef] = {str(getattr(KG, n)): getattr(KG, n) for n in KG.__annotations__}
VOCABULARY.update({str(t): t for t in (RDF.type, RDFS.label, RDFS.comment, RDFS.subClassOf)})


def canonical(term):
    """The shared object for a vocabulary IRI (registering it); other terms pass through."""
    if isinstance(term, URIRef) and type(term) is URIRef:
        return VOCABULARY.setdefault(str(term), term)
    return term
