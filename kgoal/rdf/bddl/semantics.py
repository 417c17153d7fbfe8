"""BDDL's own meaning of a goal over a Scene, and a scene that makes every goal literal true.

`holds` follows bddl's evaluation (condition_evaluation.py): quantifiers range over the objects
declared with exactly their synset and present in the scene; `forn` counts at least n; the pair
counts need at least L members of each side with a partner (L = min of the sides' object counts,
or n for fornpairs), a partner being any other object. It is the oracle the coverage benchmark
compares the SHACL verdicts with.

`witness` starts from the init scene and makes the goal true literal by literal: every member of
a `forall`; for an `exists` or `forn` the objects already meeting its body, then those whose
making puts no object relative to itself (kgoal's model has no such state) and keeps most of
the goal's conjuncts true (declaration order breaks ties); the first
disjunct of an `or`; the first L objects paired in order for pairs. A literal made later may
undo an earlier one (one location per entity), so the goal is made true up to PASSES times;
what still fails `holds` reports.
"""

from __future__ import annotations

from kgoal.rdf.bddl.problem import Fact, Formula, Junction, Not, Pairs, Quantified
from kgoal.rdf.bddl.scene import Scene
from kgoal.rdf.bddl.terms import ActivityTerms


def _ground(fact: Fact, binding: dict[str, str]) -> tuple[str, ...]:
    return (fact.predicate.name, *(binding.get(a, a) for a in fact.args))


def _members(terms: ActivityTerms, scene: Scene, synset: str) -> list[str]:
    return [o for o in terms.problem.of_synset(synset) if o in scene.present or terms.is_substance(o)]


def holds(terms: ActivityTerms, scene: Scene, formula: Formula,
          binding: dict[str, str] | None = None) -> bool:
    binding = binding or {}
    if isinstance(formula, Fact):
        return scene.holds(_ground(formula, binding), terms.substances)
    if isinstance(formula, Not):
        return not holds(terms, scene, formula.body, binding)
    if isinstance(formula, Junction):
        test = all if formula.op == "and" else any
        return test(holds(terms, scene, i, binding) for i in formula.items)
    if isinstance(formula, Quantified):
        values = [holds(terms, scene, formula.body, {**binding, formula.var: o})
                  for o in _members(terms, scene, formula.synset)]
        return {"forall": all(values), "exists": any(values), "forn": sum(values) >= formula.n,
                "atmost": sum(values) <= formula.n}[formula.op]
    firsts = terms.problem.of_synset(formula.synset1)
    seconds = terms.problem.of_synset(formula.synset2)
    table = [[a in scene.present and b in scene.present and a != b
              and holds(terms, scene, formula.body, {**binding, formula.var1: a, formula.var2: b})
              for b in seconds] for a in firsts]
    need = formula.n if formula.n is not None else min(len(firsts), len(seconds))
    rows = sum(any(row) for row in table)
    columns = sum(any(row[j] for row in table) for j in range(len(seconds)))
    return rows >= need and columns >= need


PASSES = 3  # a later literal may undo an earlier one; a few passes over the goal settle most


def witness(terms: ActivityTerms, start: Scene) -> Scene:
    """The scene reached from `start` by making each goal literal true, as described above."""
    scene = start.copy()
    for _ in range(PASSES):
        _make(terms, scene, terms.problem.goal, True, {})
        if holds(terms, scene, terms.problem.goal):
            break
    return scene


def _score(terms: ActivityTerms, scene: Scene) -> int:
    goal = terms.problem.goal
    items = goal.items if isinstance(goal, Junction) and goal.op == "and" else (goal,)
    return sum(holds(terms, scene, i) for i in items)


def _choose(terms: ActivityTerms, scene: Scene, formula: Quantified, members: list[str], value: bool,
            binding: dict[str, str], count: int, used: set[str]) -> list[str]:
    """`count` members for an exists/forn, those already meeting the body first, then greedily
    the ones whose making keeps most of the goal's conjuncts true (ties: one not yet chosen as
    a witness, then declaration order)."""
    def meets(m):
        return holds(terms, scene, formula.body, {**binding, formula.var: m}) == value
    chosen = [m for m in members if meets(m)][:count]
    rest = [m for m in members if m not in chosen]
    while len(chosen) < count and rest:
        def after(m):
            trial = scene.copy()
            _make(terms, trial, formula.body, value, {**binding, formula.var: m}, set(used))
            return not trial.self_related(), _score(terms, trial)
        best = max(rest, key=lambda m: (*after(m), m not in used, -rest.index(m)))
        chosen.append(best)
        rest.remove(best)
    used.update(chosen)
    return chosen


def _make(terms: ActivityTerms, scene: Scene, formula: Formula, value: bool, binding: dict[str, str],
          used: set[str] | None = None) -> None:
    used = set() if used is None else used
    objects = terms.problem.objects
    if isinstance(formula, Fact):
        key = _ground(formula, binding)
        if value and key[0] != "real":
            for arg in key[1:]:  # an atom about an object not yet real makes it real
                if arg not in scene.present and not terms.is_substance(arg):
                    scene.make(("real", arg), True, objects)
        scene.make(key, value, objects)
    elif isinstance(formula, Not):
        _make(terms, scene, formula.body, not value, binding, used)
    elif isinstance(formula, Junction):
        if (formula.op == "and") == value:
            for item in formula.items:
                _make(terms, scene, item, value, binding, used)
        elif formula.items:
            _make(terms, scene, formula.items[0], value, binding, used)
    elif isinstance(formula, Quantified):
        members = _members(terms, scene, formula.synset)
        every = (formula.op == "forall") == value
        if formula.op in ("forn", "atmost"):
            every = False
        if formula.op == "forn" and value:
            chosen = _choose(terms, scene, formula, members, True, binding, formula.n, used)
        elif formula.op == "atmost" and value:
            chosen, value = members[formula.n:], False
        elif every:
            chosen = members
        else:
            chosen = _choose(terms, scene, formula, members, value, binding, 1, used)
        for member in chosen:
            _make(terms, scene, formula.body, value, {**binding, formula.var: member}, used)
    elif isinstance(formula, Pairs) and value:
        firsts = terms.problem.of_synset(formula.synset1)
        seconds = [o for o in terms.problem.of_synset(formula.synset2)]
        need = formula.n if formula.n is not None else min(len(firsts), len(seconds))
        for a, b in list(zip(firsts, seconds, strict=False))[:need]:
            _make(terms, scene, formula.body, True, {**binding, formula.var1: a, formula.var2: b}, used)
