"""A BDDL problem file read into plain data: objects, initial facts and the goal formula.

Names keep BDDL's spelling without the leading `?` (`cup.n.01_1`); a goal argument is an
object when `:objects` declares it and a variable when a quantifier binds it. Every error names
the file and line (BddlError).
"""

from __future__ import annotations

from dataclasses import dataclass
from decimal import Decimal
from pathlib import Path

from kgoal.model.files import read_text
from kgoal.model.limits import number_problem
from kgoal.rdf.bddl.predicates import PREDICATES, Predicate
from kgoal.rdf.bddl.sexpr import Atom, BddlError, Expr, SList, read_sexpr


@dataclass(frozen=True)
class Fact:
    """One atom: a predicate and its arguments (object or variable names)."""

    predicate: Predicate
    args: tuple[str, ...]
    line: int

    def __str__(self) -> str:
        return f"({self.predicate.name} {' '.join(self.args)})"


@dataclass(frozen=True)
class Not:
    body: Formula
    line: int


@dataclass(frozen=True)
class Junction:
    """`and` / `or` (op) over items."""

    op: str
    items: tuple[Formula, ...]
    line: int


@dataclass(frozen=True)
class Quantified:
    """`forall`, `exists`, `forn` (with n) over one variable of one synset."""

    op: str
    var: str
    synset: str
    body: Formula
    line: int
    n: int = 1


@dataclass(frozen=True)
class Pairs:
    """`forpairs` / `fornpairs` (with n) over two variables."""

    op: str
    var1: str
    synset1: str
    var2: str
    synset2: str
    body: Formula
    line: int
    n: int | None = None


Formula = Fact | Not | Junction | Quantified | Pairs


@dataclass(frozen=True)
class InitFact:
    fact: Fact
    positive: bool


@dataclass(frozen=True)
class Problem:
    name: str
    file: str
    objects: dict[str, str]  # object name -> synset, in file order
    init: tuple[InitFact, ...]
    goal: Formula
    goal_line: int

    def of_synset(self, synset: str) -> list[str]:
        """The objects declared with exactly this synset (BDDL's scope of a quantifier)."""
        return [o for o, s in self.objects.items() if s == synset]


def read_problem(path: str | Path) -> Problem:
    return parse_problem(read_text(path, "a BDDL file"), str(path))


def parse_problem(text: str, file: str) -> Problem:
    return _Reader(file).problem(read_sexpr(text, file))


class _Reader:
    def __init__(self, file: str):
        self.file = file
        self.objects: dict[str, str] = {}

    def fail(self, message: str, line: int | None):
        where = f" at line {line}" if line is not None else ""
        raise BddlError(f"{message}{where}", file=self.file, line=line)

    def problem(self, top: SList) -> Problem:
        if top.head != "define" or len(top.items) < 2 or not isinstance(top.items[1], SList) \
                or top.items[1].head != "problem" or len(top.items[1].items) != 2:
            self.fail("is not a BDDL problem: it must start (define (problem NAME)", top.line)
        name = self.atom(top.items[1].items[1], "a problem name")
        sections = {s.head: s for s in top.items[2:] if isinstance(s, SList)}
        for part in top.items[2:]:
            if not isinstance(part, SList) or part.head not in (":domain", ":objects", ":init", ":goal"):
                self.fail(f"unknown section {_show(part)} (expected :domain, :objects, :init, :goal)",
                          part.line)
        for needed in (":objects", ":init", ":goal"):
            if needed not in sections:
                self.fail(f"has no {needed} section", top.line)
        self.read_objects(sections[":objects"])
        init = tuple(self.init_fact(f) for f in sections[":init"].items[1:])
        goal = sections[":goal"]
        if len(goal.items) != 2:
            self.fail("the :goal section must hold one formula", goal.line)
        return Problem(name, self.file, dict(self.objects), init, self.formula(goal.items[1], {}),
                       goal.line)

    def atom(self, expr: Expr, what: str) -> str:
        if not isinstance(expr, Atom):
            self.fail(f"expected {what}, found a list", expr.line)
        return expr.text

    def read_objects(self, section: SList) -> None:
        pending: list[Atom] = []
        items = list(section.items[1:])
        while items:
            item = items.pop(0)
            text = self.atom(item, "an object name")
            if text != "-":
                pending.append(item)
                continue
            if not items or not pending:
                self.fail("'-' must stand between object names and their synset", item.line)
            synset = self.atom(items.pop(0), "a synset")
            for obj in pending:
                if obj.text in self.objects:
                    self.fail(f"object {obj.text} is declared twice", obj.line)
                self.objects[obj.text] = synset
            pending = []
        if pending:
            self.fail(f"object {pending[0].text} has no type (write '{pending[0].text} - SYNSET')",
                      pending[0].line)

    def init_fact(self, expr: Expr) -> InitFact:
        if isinstance(expr, SList) and expr.head == "not":
            if len(expr.items) != 2:
                self.fail("(not ...) takes one fact", expr.line)
            return InitFact(self.fact(expr.items[1], {}, init=True), False)
        return InitFact(self.fact(expr, {}, init=True), True)

    def fact(self, expr: Expr, bound: dict[str, str], init: bool = False) -> Fact:
        if not isinstance(expr, SList) or not expr.items:
            self.fail(f"expected a fact (predicate arguments), found {_show(expr)}", expr.line)
        name = self.atom(expr.items[0], "a predicate")
        predicate = PREDICATES.get(name)
        if predicate is None:
            self.fail(f"unknown predicate {name}", expr.line)
        args = []
        for arg in expr.items[1:]:
            text = self.atom(arg, f"an argument of {name}")
            plain = text[1:] if text.startswith("?") else text
            if predicate.name == "inroom" and len(args) == 1:
                args.append(plain)  # a room, not an object
                continue
            if plain not in self.objects and plain not in bound:
                self.fail(f"({name} ...) names {text}, which is neither an object of :objects nor a "
                          "bound variable", arg.line)
            args.append(plain)
        if len(args) != predicate.arity:
            self.fail(f"({name} ...) takes {predicate.arity} argument(s), not {len(args)}", expr.line)
        return Fact(predicate, tuple(args), expr.line)

    def formula(self, expr: Expr, bound: dict[str, str]) -> Formula:
        if not isinstance(expr, SList) or not expr.items:
            self.fail(f"expected a formula, found {_show(expr)}", expr.line)
        head, items, line = expr.head, expr.items, expr.line
        if head in ("and", "or"):
            return Junction(head, tuple(self.formula(i, bound) for i in items[1:]), line)
        if head == "not":
            if len(items) != 2:
                self.fail("(not ...) takes one formula", line)
            return Not(self.formula(items[1], bound), line)
        if head == "imply":
            if len(items) != 3:
                self.fail("(imply ...) takes two formulas", line)
            return Junction("or", (Not(self.formula(items[1], bound), line),
                                   self.formula(items[2], bound)), line)
        if head in ("forall", "exists", "forn"):
            n, rest = (self.count(items[1]), items[2:]) if head == "forn" else (1, items[1:])
            if len(rest) != 2:
                self.fail(f"({head} ...) takes a (?var - synset) and a formula", line)
            var, synset = self.parameter(rest[0])
            return Quantified(head, var, synset, self.formula(rest[1], {**bound, var: synset}), line, n)
        if head in ("forpairs", "fornpairs"):
            n, rest = (self.count(items[1]), items[2:]) if head == "fornpairs" else (None, items[1:])
            if len(rest) != 3:
                self.fail(f"({head} ...) takes two (?var - synset) and a formula", line)
            (v1, s1), (v2, s2) = self.parameter(rest[0]), self.parameter(rest[1])
            body = self.formula(rest[2], {**bound, v1: s1, v2: s2})
            return Pairs(head, v1, s1, v2, s2, body, line, n)
        return self.fact(expr, bound)

    def count(self, expr: Expr) -> int:
        inner = expr.items[0] if isinstance(expr, SList) and len(expr.items) == 1 else expr
        text = self.atom(inner, "a count")
        if not (text.isascii() and text.isdigit()):
            self.fail(f"the count {text!r} is not a whole number", expr.line)
        if problem := number_problem(Decimal(text)):
            self.fail(f"the count {text} {problem}", expr.line)
        if int(text) == 0:
            self.fail("the count 0 asks for nothing (every state has at least 0 such objects); "
                      "leave the formula out", expr.line)
        return int(text)

    def parameter(self, expr: Expr) -> tuple[str, str]:
        if not isinstance(expr, SList) or len(expr.items) != 3 \
                or not all(isinstance(i, Atom) for i in expr.items) or expr.items[1].text != "-" \
                or not expr.items[0].text.startswith("?"):
            self.fail(f"a quantifier's variable must read (?name - synset), not {_show(expr)}", expr.line)
        return expr.items[0].text[1:], expr.items[2].text


def _show(expr: Expr) -> str:
    if isinstance(expr, Atom):
        return repr(expr.text)
    return f"({expr.head or ''} ...)"
