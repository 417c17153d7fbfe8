"""A BDDL `:goal` as a kgoal goal file in the SHACL forms of issue 18, or a refusal naming the
construct that cannot be said exactly.

The formula is first put in negation normal form (`imply` is `or (not a) b`; `not` goes down to
the facts, turning `forall` into `exists` and `not forn n` into "at most n-1"). Each top-level
conjunct then becomes goal parts (kg:hasEntity qualified shapes):

- facts about a named object `c` are gathered into one instance variation `sh:hasValue env:c`;
  when they ask for `c` to exist it is a part (qualifiedMinCount 1), and when they hold of an
  absent `c` (all negative) it is "no entity c such that not ...", qualifiedMaxCount 0;
- `forall` is the universal form (spec 5), or "none" (spec 4) when its body is a negation;
- `exists` is a part (spec 1); `forn n` at least n (spec 2); a negated `forn` at most (spec 3);
- `forpairs`/`fornpairs` are BDDL's count of pairs: at least L members of each side have a
  partner, L = min of the two sides' object counts (or n), as bddl evaluates them;
- a variable of an `exists` that only ever stands as the reference of one object's location
  (`exists ?sack (inside ?egg_1 ?sack)`) is nested in that object's variation, because a
  location has one reference; one that other objects' facts name is a part of its own, and
  those facts point to it with `sh:node` (spec 6).

Quantifiers range over the objects declared with exactly their synset (bddl's object map), so a
scope is the exact concept (`sh:path rdf:type ; sh:in ( syn:C )`). kgoal meets its goal parts
with distinct entities while BDDL's witnesses may coincide: a goal with two parts one entity
could meet (two `exists` of the same synset, or one of a named object's synset) says
`kg:partsMayShare true`, so that kgoal, like SHACL, lets one entity meet both. Such a goal whose
parts also name another part (spec 6: "the entity matched to it") is refused: shared parts have
no one matched entity, and SHACL's own reading ("some entity satisfying that shape") would not
say that two facts are about the same object, nor negate one exactly.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

from rdflib import OWL, RDF, RDFS, BNode, Graph, Literal, URIRef
from rdflib.collection import Collection
from rdflib.namespace import SH

from kgoal.model.terms import KG
from kgoal.rdf.bddl.predicates import SUBSTANCE_ROLES, Role
from kgoal.rdf.bddl.problem import Fact, Formula, Junction, Not, Pairs, Quantified
from kgoal.rdf.bddl.scene import check_roles
from kgoal.rdf.bddl.sexpr import NotExpressible
from kgoal.rdf.bddl.terms import SYN, ActivityTerms

LOCATION_REFERENCE = (KG.location, KG.reference)
LOCATION_RELATION = (KG.location, KG.relation)
_FLAT = frozenset({SH.property, SH.hasValue})


# --- negation normal form -------------------------------------------------------------------------


def nnf(formula: Formula, negated: bool = False) -> Formula:
    """`not` only on facts; `atmost` (a Quantified op) is a negated forn."""
    if isinstance(formula, Fact):
        return Not(formula, formula.line) if negated else formula
    if isinstance(formula, Not):
        return nnf(formula.body, not negated)
    if isinstance(formula, Junction):
        op = {"and": "or", "or": "and"}[formula.op] if negated else formula.op
        return Junction(op, tuple(nnf(i, negated) for i in formula.items), formula.line)
    if isinstance(formula, Quantified):
        if not negated:
            return replace(formula, body=nnf(formula.body))
        if formula.op == "forn":
            return replace(formula, op="atmost", n=formula.n - 1, body=nnf(formula.body))
        op = {"forall": "exists", "exists": "forall", "atmost": "forn"}[formula.op]
        n = formula.n + 1 if formula.op == "atmost" else formula.n
        return replace(formula, op=op, n=n, body=nnf(formula.body, True))
    if negated:
        raise _refusal(formula, "a negated pair count says at most L pairs, which bddl does not define")
    return replace(formula, body=nnf(formula.body))


def conjuncts(formula: Formula) -> list[Formula]:
    if isinstance(formula, Junction) and formula.op == "and":
        return [c for item in formula.items for c in conjuncts(item)]
    return [formula]


def _construct(formula: Formula) -> str:
    if isinstance(formula, Fact):
        return formula.predicate.name
    if isinstance(formula, Not):
        return "not"
    if isinstance(formula, Junction):
        return formula.op
    return formula.op if formula.op != "atmost" else "not (forn"


def _refusal(formula: Formula, why: str, file: str = "") -> NotExpressible:
    return NotExpressible(_construct(formula), formula.line, why, file)


def subjects(formula: Formula, bound: frozenset[str] = frozenset(), prefer: str | None = None) -> set[str]:
    """The first arguments of the formula's facts, inner variables left out: whom the formula is
    about. A symmetric fact (nextto) is about `prefer` when it names it."""
    if isinstance(formula, Fact):
        args = formula.args
        if formula.predicate.role is Role.NEIGHBOUR and prefer in args:
            return {prefer}
        return {a for a in args[:1] if a not in bound}
    if isinstance(formula, Not):
        return subjects(formula.body, bound, prefer)
    if isinstance(formula, Junction):
        return set().union(*(subjects(i, bound, prefer) for i in formula.items)) if formula.items else set()
    if isinstance(formula, Quantified):
        return subjects(formula.body, bound | {formula.var}, prefer)
    return subjects(formula.body, bound | {formula.var1, formula.var2}, prefer)


def _own(item: Formula, var: str) -> bool:
    """Whether a conjunct of a quantifier's body describes its variable: facts about it, or a
    nested quantifier that reaches it (`exists ?cork (attached ?cork ?bottle)`)."""
    if not isinstance(item, Quantified):
        return var in subjects(item, prefer=var)
    if var not in mentions(item) or subjects(item) - {var}:
        return False
    if item.op in ("exists", "forn"):
        return True
    # a universal reaches var only as "none stands so to it": its negation links positively
    negation = conjuncts(nnf(item.body, item.op == "forall"))
    return any(isinstance(i, Fact) and var in i.args and item.var in i.args for i in negation)


def mentions(formula: Formula) -> set[str]:
    if isinstance(formula, Fact):
        return set(formula.args)
    if isinstance(formula, Not | Quantified | Pairs):
        return mentions(formula.body)
    return set().union(*(mentions(i) for i in formula.items)) if formula.items else set()


# --- the translation --------------------------------------------------------------------------------


@dataclass
class _Part:
    shape: URIRef
    minimum: int | None
    maximum: int | None
    scope: tuple[str, object] | None  # ("named", {objects}) / ("synset", synset): who may meet it
    line: int
    construct: str


@dataclass
class GoalTranslation:
    """The goal graph and what it is made of (for the report)."""

    graph: Graph
    goal: URIRef
    forms: list[str] = field(default_factory=list)  # one per goal part, in order
    implied: list[str] = field(default_factory=list)  # goal facts implied by the parts


class GoalWriter:
    def __init__(self, terms: ActivityTerms):
        self.terms = terms
        self.file = terms.problem.file
        self.graph = Graph()
        for prefix, ns in (("sh", SH), ("kg", KG._NS), ("syn", SYN), ("env", terms.env),
                           ("goal", terms.goal_ns), ("owl", OWL)):
            self.graph.bind(prefix, str(ns))
        self.parts: list[_Part] = []
        self.named: dict[str, list[tuple[Formula, dict[str, URIRef]]]] = {}
        self.forms: list[str] = []
        self.implied: list[str] = []
        self.shared = False  # kg:partsMayShare: two parts one entity may meet

    def fail(self, formula: Formula, why: str):
        raise _refusal(formula, why, self.file)

    # --- graph helpers
    def node(self, *pairs) -> BNode:
        node = BNode()
        for p, o in pairs:
            self.graph.add((node, p, o))
        return node

    def rdf_list(self, items) -> BNode:
        head = BNode()
        Collection(self.graph, head, list(items))
        return head

    def path(self, path) -> URIRef | BNode:
        if isinstance(path, URIRef | BNode):
            return path
        return path[0] if len(path) == 1 else self.rdf_list(path)

    def prop(self, path, *pairs) -> BNode:
        """A node shape holding one property shape."""
        return self.node((SH.property, self.node((SH.path, self.path(path)), *pairs)))

    def both(self, shapes: list) -> URIRef | BNode:
        """All of `shapes`: one node holding all their property shapes where each is only
        property shapes (and at most one sh:hasValue), the flat form of an instance variation;
        else `sh:and`."""
        shapes = [s for s in shapes if (s, None, None) in self.graph or isinstance(s, URIRef)] or shapes[:1]
        if len(shapes) == 1:
            return shapes[0]
        flat = all(isinstance(s, BNode) and set(self.graph.predicates(s, None)) <= _FLAT for s in shapes)
        if flat and sum(1 for s in shapes for _ in self.graph.objects(s, SH.hasValue)) <= 1:
            merged = self.node()
            for shape in shapes:
                for p, o in list(self.graph.predicate_objects(shape)):
                    self.graph.remove((shape, p, o))
                    self.graph.add((merged, p, o))
            return merged
        return self.node((SH["and"], self.rdf_list(shapes)))

    def exact(self, synset: str) -> BNode:
        return self.prop(RDF.type, (SH.minCount, Literal(1)), (SH["in"], self.rdf_list([SYN[synset]])))

    def add_part(self, shape, minimum: int | None, maximum: int | None, scope, formula: Formula,
                 form: str) -> URIRef:
        iri = self.terms.goal_ns[f"Part{len(self.parts) + 1}"]
        self.graph.add((iri, RDF.type, SH.NodeShape))
        self.graph.add((iri, RDF.type, KG.InstanceVariation))
        self.graph.add((iri, RDFS.comment, Literal(f"BDDL goal line {formula.line}: {form}")))
        if isinstance(shape, BNode):  # the shape itself becomes the named part
            for p, o in list(self.graph.predicate_objects(shape)):
                self.graph.remove((shape, p, o))
                self.graph.add((iri, p, o))
        else:
            self.graph.add((iri, SH.node, shape))
        self.parts.append(_Part(iri, minimum, maximum, scope, formula.line, _construct(formula)))
        self.forms.append(form)
        return iri

    # --- the goal
    def translate(self) -> GoalTranslation:
        problem = self.terms.problem
        for item in conjuncts(nnf(problem.goal)):
            self.top(item, {})
        for obj, items in self.named.items():
            self.named_part(obj, items)
        self.check_distinct()
        if not self.parts:
            self.fail(problem.goal, "it asks for nothing a goal part can state, and a kgoal goal "
                      "has at least one part")
        goal = self.terms.goal_ns["Goal"]
        g = self.graph
        g.add((goal, RDF.type, SH.NodeShape))
        g.add((goal, RDF.type, KG.Goal))
        g.add((goal, RDFS.label, Literal(f"the goal of BEHAVIOR-1K's {problem.name}", lang="en")))
        g.add((goal, SH.targetClass, KG.Environment))
        if self.shared:
            g.add((goal, KG.partsMayShare, Literal(True)))
        for part in self.parts:
            pairs = [(SH.path, KG.hasEntity), (SH.qualifiedValueShape, part.shape)]
            if part.minimum is not None:
                pairs.append((SH.qualifiedMinCount, Literal(part.minimum)))
            if part.maximum is not None:
                pairs.append((SH.qualifiedMaxCount, Literal(part.maximum)))
            g.add((goal, SH.property, self.node(*pairs)))
        return GoalTranslation(g, goal, self.forms, self.implied)

    def top(self, item: Formula, bindings: dict[str, URIRef]) -> None:
        if isinstance(item, Quantified):
            return self.top_quantified(item, bindings)
        if isinstance(item, Pairs):
            return self.top_pairs(item, bindings)
        fact = item.body if isinstance(item, Not) else item
        if isinstance(fact, Fact) and fact.predicate.role is Role.EXISTENCE \
                and self.terms.is_substance(fact.args[0]):
            return self.substance_exists(fact, isinstance(item, Not))
        if isinstance(item, Junction) and self.substances_exist(item):
            return
        about = subjects(item) - set(bindings)
        named = {s for s in about if s in self.terms.problem.objects}
        if len(about) > 1 and named == about and isinstance(item, Junction) and item.op == "or":
            return self.either(item, bindings)
        if len(about) != 1 or named != about:
            self.fail(item, "it relates several objects in one formula ("
                      + ", ".join(sorted(about)) + "); a kgoal goal part describes one entity")
        self.named.setdefault(next(iter(about)), []).append((item, bindings))

    def substance_exists(self, fact: Fact, negated: bool) -> None:
        """`(real ?water_1)`: some of the substance is somewhere. In kgoal a substance is only
        ever some entity's content or covering, so `real` holds exactly when another goal fact
        that must hold puts it there, and `not real` is "no entity holds or is covered with it"."""
        substance = SYN[self.terms.problem.objects[fact.args[0]]]
        if not negated:
            if self.implies_substance({fact.args[0]}):
                self.implied.append(f"{fact} (line {fact.line}): a content or covering the goal "
                                    "requires puts it somewhere")
                return
            self.fail(fact, f"some entity must hold or be covered with {fact.args[0]}, and an entity "
                      "the goal does not name would be met apart from the goal's other parts in kgoal")
        holding = self.node((SH["or"], self.rdf_list(
            [self.prop(p, (SH.hasValue, substance)) for p in (KG.containsSubstance, KG.coveredWith,
                                                              KG.saturatedWith)])))
        self.add_part(holding, None, 0, None, Not(fact, fact.line), "none (spec 4)")

    def implies_substance(self, substances: set[str]) -> bool:
        """A conjunct every goal state meets puts one of the substances in or on an entity: a
        fact naming one, or an `or` each of whose disjuncts is such a fact."""
        def places(item) -> bool:
            return isinstance(item, Fact) and item.predicate.role in SUBSTANCE_ROLES \
                and item.args[1] in substances
        todo = conjuncts(nnf(self.terms.problem.goal))
        while todo:
            item = todo.pop()
            if places(item) or (isinstance(item, Junction) and item.op == "or" and item.items
                                and all(places(i) for i in item.items)):
                return True
            if isinstance(item, Quantified) and item.op in ("exists", "forn") and item.n >= 1:
                todo.extend(conjuncts(item.body))
        return False

    def substances_exist(self, item: Junction) -> bool:
        """`(or (real ?salt_1) (real ?cooked__salt_1))`, implied as `real` alone is."""
        reals = [i for i in item.items if isinstance(i, Fact) and i.predicate.role is Role.EXISTENCE
                 and self.terms.is_substance(i.args[0])]
        if item.op != "or" or len(reals) != len(item.items):
            return False
        if not self.implies_substance({r.args[0] for r in reals}):
            self.fail(item, "some entity must hold or be covered with one of its substances, and an "
                      "entity the goal does not name would be met apart from the goal's other parts")
        self.implied.append(f"(or (real ...) ...) (line {item.line}): a content or covering the goal "
                            "requires puts one of them somewhere")
        return True

    def either(self, item: Junction, bindings: dict[str, URIRef]) -> None:
        """An `or` whose disjuncts are each about one named object: one part some entity meets
        by meeting one disjunct (each asks for its object to exist, or this is refused)."""
        options, objects = [], set()
        for disjunct in item.items:
            about = subjects(disjunct) - set(bindings)
            if len(about) != 1 or _when_absent(disjunct, next(iter(about))) is not False:
                self.fail(item, "a disjunct is about several objects, or holds when its object is absent")
            obj = next(iter(about))
            objects.add(obj)
            options.append(self.both([self.node((SH.hasValue, self.terms.entity(obj))),
                                      self.shape(obj, disjunct, bindings)]))
        self.add_part(self.node((SH["or"], self.rdf_list(options))), 1, None,
                      ("named", frozenset(objects)), item, "one of several named objects")

    def top_quantified(self, item: Quantified, bindings: dict[str, URIRef]) -> None:
        var, synset = item.var, item.synset
        if self.terms.synsets.is_substance(synset):
            self.fail(item, f"it quantifies over the substance {synset}; kgoal names a substance by its "
                      "concept, not as entities")
        if item.op == "forall":
            body = item.body
            if isinstance(body, Not):
                shape = self.both([self.exact(synset), self.shape(var, body.body, bindings)])
                self.add_part(shape, None, 0, None, item, "none (spec 4)")
            else:
                scope = self.exact(synset)
                fails = self.node((SH["not"], self.shape(var, body, bindings)))
                self.add_part(self.both([scope, fails]), None, 0, None, item, "every (spec 5)")
            return
        if item.op in ("exists", "forn") and var not in mentions(item.body):
            # its body does not name the variable: "some C exists" beside the body
            self.add_part(self.exact(synset), item.n, None, ("synset", synset), item,
                          "some (spec 1)" if item.n == 1 else "at least n (spec 2)")
            for other in conjuncts(item.body):
                self.top(other, bindings)
            return
        items = conjuncts(item.body)
        own = [i for i in items if _own(i, var)]
        others = [i for i in items if not _own(i, var)]
        if item.op == "exists" and not own:
            targets = {s for i in others for s in subjects(i)} - set(bindings)
            if len(targets) == 1 and targets <= set(self.terms.problem.objects):
                self.named.setdefault(next(iter(targets)), []).append((item, bindings))
                return
        shape = self.both([self.exact(synset), *(self.shape(var, i, bindings) for i in own)])
        if item.op == "atmost":
            if others:
                self.fail(item, f"other objects' facts name {var}, which a count of at most "
                          f"{item.n} cannot point to")
            self.add_part(shape, None, item.n, None, item,
                          "none (spec 4)" if item.n == 0 else "at most n (spec 3)")
            return
        if others and item.op == "forn" and item.n != 1:
            self.fail(item, f"other objects' facts name {var}, one of {item.n} entities, which "
                      "kgoal cannot point to (spec 6 points to one matched entity)")
        form = "some (spec 1)" if item.n == 1 else "at least n (spec 2)"
        part = self.add_part(shape, item.n, None, ("synset", synset), item, form)
        for other in others:
            self.top(other, {**bindings, var: part})

    def top_pairs(self, item: Pairs, bindings: dict[str, URIRef]) -> None:
        if item.synset1 == item.synset2:
            self.fail(item, f"both sides are {item.synset1}, and bddl pairs an object with any other "
                      "of its synset")
        problem = self.terms.problem
        count = item.n if item.n is not None else min(len(problem.of_synset(item.synset1)),
                                                      len(problem.of_synset(item.synset2)))
        if count == 0:
            self.fail(item, "one side has no objects, for which bddl defines no value")
        for var, synset, other, other_synset in ((item.var1, item.synset1, item.var2, item.synset2),
                                                 (item.var2, item.synset2, item.var1, item.synset1)):
            partner = Quantified("exists", other, other_synset, item.body, item.line)
            self.top_quantified(Quantified("forn", var, synset, partner, item.line, count), bindings)
            self.forms[-1] = f"{item.op}: at least {count} with a partner (spec 2)"

    def named_part(self, obj: str, items: list[tuple[Formula, dict[str, URIRef]]]) -> None:
        formula = items[0][0] if len(items) == 1 else Junction("and", tuple(i for i, _ in items),
                                                               items[0][0].line)
        self.one_value_each(obj, [c for f, _ in items for c in conjuncts(f)])
        shapes = [self.shape(obj, f, b) for f, b in items]
        entity = self.node((SH.hasValue, self.terms.entity(obj)))
        absent = _when_absent(formula, obj)
        if absent is None:
            self.fail(formula, f"kgoal cannot tell whether it asks for {obj} to exist")
        if absent is False:
            self.add_part(self.both([entity, *shapes]), 1, None, ("named", frozenset({obj})), formula,
                          f"the named object {obj}")
        else:
            fails = self.node((SH["not"], self.both(shapes)))
            self.add_part(self.both([entity, fails]), None, 0, None, formula,
                          f"no entity {obj} failing it (it holds when {obj} is absent)")

    def check_distinct(self) -> None:
        """Two matched parts one entity could meet make the parts shareable; refused when a
        part also names another part (spec 6, see the module's docstring)."""
        matched = [p for p in self.parts if p.scope is not None]
        objects = self.terms.problem.objects
        iris = {p.shape for p in self.parts}
        points = any(o in iris for o in self.graph.objects(None, SH.node))
        for later_index, later in enumerate(matched):
            for earlier in matched[:later_index]:
                if not _overlap(earlier.scope, later.scope, objects):
                    continue
                if points:
                    first, second = sorted((earlier, later), key=lambda p: p.line)
                    raise NotExpressible(second.construct, second.line, "one entity may meet both it "
                                         f"and the part from goal line {first.line}, as BDDL allows, "
                                         "and a part names the entity matched to another, which "
                                         "only distinct parts have", self.file)
                self.shared = True

    # --- instance variations
    def shape(self, focus: str, formula: Formula, bindings: dict[str, URIRef]):
        """The instance variation saying `formula` of the entity `focus`."""
        if isinstance(formula, Junction):
            if not formula.items:
                return self.node()
            if formula.op == "and":
                self.one_value_each(focus, formula.items)
            shapes = [self.shape(focus, i, bindings) for i in formula.items]
            if formula.op == "and" or len(shapes) == 1:
                return self.both(shapes)
            return self.node((SH["or"], self.rdf_list(shapes)))
        if isinstance(formula, Not):
            return self.node((SH["not"], self.shape(focus, formula.body, bindings)))
        if isinstance(formula, Fact):
            return self.fact(focus, formula, bindings)
        if isinstance(formula, Quantified) and formula.op in ("exists", "forn"):
            return self.related(focus, formula, bindings)
        if isinstance(formula, Quantified):  # forall y phi = not exists y (not phi); at most n likewise
            negation = replace(formula, op="exists" if formula.op == "forall" else "forn",
                               n=1 if formula.op == "forall" else formula.n + 1,
                               body=nnf(formula.body, formula.op == "forall"))
            try:
                return self.node((SH["not"], self.related(focus, negation, bindings)))
            except NotExpressible:
                self.fail(formula, f"inside a formula about {focus}, kgoal can say of its "
                          f"{formula.synset} only that none stands in one relation to {focus}, and "
                          "this universal says more")
        where = "a universal" if isinstance(formula, Quantified) and formula.op == "forall" else "it"
        self.fail(formula, f"{where} stands inside a formula about {focus}, and a goal part can only "
                  "reach the entities its location, its neighbours or what stands on it name")

    def one_value_each(self, focus: str, items) -> None:
        """Refuse a conjunction asking one entity for two locations or two content types at
        once: kgoal's kg:location and kg:contentType take one value, BDDL's facts may hold
        together (a pot filled with water and with broth)."""
        seen: dict[str, Fact] = {}
        for item in items:
            if not isinstance(item, Fact) or not item.args or item.args[0] != focus:
                continue
            role = item.predicate.role
            kind = ("location" if role is Role.LOCATION else
                    "content type" if role is Role.FILLED else None)
            if kind is None:
                continue
            earlier = seen.setdefault(kind, item)
            differs = (earlier.args[1] != item.args[1] if kind == "content type"
                       else (earlier.predicate, earlier.args) != (item.predicate, item.args))
            if differs:
                self.fail(item, f"it asks {focus} for a second {kind} beside {earlier} (line "
                          f"{earlier.line}), and a kgoal entity has one {kind}")

    def fact(self, focus: str, fact: Fact, bindings: dict[str, URIRef]):
        check_roles(self.terms, fact, "goal")
        role, term = fact.predicate.role, fact.predicate.term
        args = fact.args
        if role is Role.NEIGHBOUR and args[1] == focus and args[0] != focus:
            args = (args[1], args[0])
        if role is Role.EXISTENCE:
            if args[0] != focus:
                self.fail(fact, f"it stands in a formula about {focus}")
            return self.node()
        if role is Role.LOCATION and args[1] == focus and args[0] in self.terms.problem.objects:
            return self.stands_on(focus, fact)
        if args[0] != focus:
            self.fail(fact, f"it is about {args[0]}, inside a formula about {focus}")
        if role is Role.FLAG:
            return self.prop(term, (SH.hasValue, Literal(True)))
        if role in SUBSTANCE_ROLES:
            if args[1] not in self.terms.problem.objects:
                self.fail(fact, f"it quantifies over the substance {args[1]}")
            value = (SH.hasValue, SYN[self.terms.problem.objects[args[1]]])
            if role is Role.FILLED:
                return self.both([self.prop(KG.contentType, value),
                                  self.prop(KG.isFilled, (SH.hasValue, Literal(True)))])
            return self.prop(term, value)
        other = args[1]
        if other == focus:
            self.fail(fact, f"it relates {focus} to itself")
        if other in bindings:
            if role is Role.LOCATION:
                return self.both([self.prop(LOCATION_REFERENCE, (SH.node, bindings[other])),
                                  self.prop(LOCATION_RELATION, (SH.hasValue, term))])
            self.fail(fact, f"{other} is the entity matched to another goal part, which kgoal relates "
                      "to only as a location's reference")
        if other not in self.terms.problem.objects:
            self.fail(fact, f"{other} is a variable bound outside the formula about {focus}")
        value = (SH.hasValue, self.terms.entity(other))
        if role is Role.LOCATION:
            return self.both([self.prop(LOCATION_REFERENCE, value),
                              self.prop(LOCATION_RELATION, (SH.hasValue, term))])
        return self.prop(term, value)

    def stands_on(self, focus: str, fact: Fact):
        """`(ontop ?feta_1 ?eggplant)` in a formula about the eggplant: the named object's
        location is the one whose reference is the focus (an inverse path), with the relation."""
        standing = self.both([self.prop(KG.relation, (SH.hasValue, fact.predicate.term)),
                              self.prop(self.node((SH.inversePath, KG.location)),
                                        (SH.hasValue, self.terms.entity(fact.args[0])))])
        return self.prop(self.node((SH.inversePath, KG.reference)), (SH.qualifiedValueShape, standing),
                         (SH.qualifiedMinCount, Literal(1)))

    def related(self, focus: str, formula: Quantified, bindings: dict[str, URIRef]):
        """`exists`/`forn` nested in a formula about `focus`: the variable is reached from the
        focus through one link fact (its location's reference, a neighbour, or what stands on
        it), the other facts describe the variable alone."""
        var = formula.var
        items = conjuncts(formula.body)
        links = [i for i in items if isinstance(i, Fact) and focus in i.args and var in i.args]
        # facts about the focus alone stand outside: at least n y (phi(x) and psi(x, y)) is
        # phi(x) and at least n y psi(x, y), for n >= 1
        own = [i for i in items if i not in links and var not in mentions(i)]
        rest = [i for i in items if i not in links and i not in own]
        if len(links) != 1 or any(focus in mentions(i) for i in rest):
            self.fail(formula, f"kgoal reaches {var} from {focus} through exactly one fact naming both "
                      f"(found {len(links)}) with the other facts about {var} alone")
        link = links[0]
        check_roles(self.terms, link, "goal")
        inner = self.both([self.exact(formula.synset), *(self.shape(var, i, bindings) for i in rest)])
        outside = [self.shape(focus, i, bindings) for i in own]
        return self.both([*outside, self.link(focus, formula, link, inner)])

    def link(self, focus: str, formula: Quantified, link: Fact, inner):
        """The focus's side of the link fact to the quantified variable described by `inner`."""
        role, term, n = link.predicate.role, link.predicate.term, formula.n
        count = (SH.qualifiedMinCount, Literal(n))
        if role is Role.NEIGHBOUR:
            return self.prop(term, (SH.qualifiedValueShape, inner), count)
        if role is not Role.LOCATION:
            self.fail(link, "it links two objects, and only locations and neighbours do in kgoal")
        if link.args[0] == focus:
            if n != 1:
                self.fail(formula, f"{focus} has one location, so it cannot stand {link.predicate.name} "
                          f"{n} entities")
            return self.both([self.prop(LOCATION_REFERENCE, (SH.node, inner)),
                              self.prop(LOCATION_RELATION, (SH.hasValue, term))])
        standing = self.both([self.prop(KG.relation, (SH.hasValue, term)),
                              self.prop(self.node((SH.inversePath, KG.location)), (SH.node, inner))])
        return self.prop(self.node((SH.inversePath, KG.reference)),
                         (SH.qualifiedValueShape, standing), count)


def _overlap(a: tuple[str, object], b: tuple[str, object], objects: dict[str, str]) -> bool:
    """Whether one entity could meet parts of both scopes."""
    def synsets(scope):
        return {objects[o] for o in scope[1]} if scope[0] == "named" else {scope[1]}
    if a[0] == "named" and b[0] == "named":
        return bool(a[1] & b[1])
    return bool(synsets(a) & synsets(b))


def _when_absent(formula: Formula, obj: str) -> bool | None:
    """The formula's value when `obj` is not in the world (its facts are then false), or None
    when it depends on other objects."""
    if isinstance(formula, Fact):
        return False if obj in formula.args else None
    if isinstance(formula, Not):
        inner = _when_absent(formula.body, obj)
        return None if inner is None else not inner
    if isinstance(formula, Junction):
        values = [_when_absent(i, obj) for i in formula.items]
        if formula.op == "and":
            return False if False in values else (True if all(v is True for v in values) else None)
        return True if True in values else (False if all(v is False for v in values) else None)
    if isinstance(formula, Quantified) and formula.op in ("exists", "forn"):
        return False if _when_absent(formula.body, obj) is False else None
    return None


def goal_graph(terms: ActivityTerms) -> GoalTranslation:
    return GoalWriter(terms).translate()
