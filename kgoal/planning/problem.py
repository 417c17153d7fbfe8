"""The joint planner's view of a goal: each variation's candidates, the skills, the metric.

Computed once per plan and shared by the search, its moves and its heuristic, so that each of
them reads the goal test, the step costs and the level sets the same way. A goal with counted
or universal parts is tested as the check decides it (`parts.decide` on the members of every
evaluated shape); its moves aim at the rows of `quantified.aims`.
"""

from __future__ import annotations

from decimal import Decimal

from rdflib import URIRef

from kgoal.check.relations import assign_related, related_decision
from kgoal.model.environment import Environment, Node
from kgoal.model.knowledge import Knowledge
from kgoal.model.terms import KG
from kgoal.planning.avoid import Avoided, avoided_entities
from kgoal.planning.effects import assumptions
from kgoal.planning.grasp import robot_gripper, width_across
from kgoal.planning.quantified import Aim, aims, row_properties
from kgoal.planning.skills import SkillDefinition, transfer_effects
from kgoal.planning.steps import Step, failed_preconditions, robot_base
from kgoal.planning.targets import LevelSets, admitted, aim_points
from kgoal.variations.algebra import InstanceVariation
from kgoal.variations.anchors import decide_anchored, reference_in, universal_anchors
from kgoal.variations.intervals import IntervalSet, is_numeric
from kgoal.variations.matching import maximum_matching
from kgoal.variations.relations import part_relations


class JointProblem:
    """The variations with their admitted entities, the skills and the metric of one plan."""

    def __init__(self, env: Environment, variations: tuple[InstanceVariation, ...],
                 knowledge: Knowledge, skills: dict[URIRef, SkillDefinition], metric: str = "steps",
                 avoid: frozenset[Avoided] = frozenset(), levels: LevelSets | None = None,
                 parts: tuple = ()):
        self.knowledge = knowledge
        self.elements = len(variations)  # the goal's one-entity parts
        # which part's location reference is the entity matched to which other part, and
        # which universals' requirements name the entity matched to a part
        self.relations = part_relations(variations)
        self.anchors = universal_anchors(variations, parts)
        self._names = [f"part {i + 1}" for i in range(len(variations))]
        self.parts = parts  # its counted and universal parts
        self.evaluated = variations + tuple(s for p in parts for s in p.shapes)
        self._shapes = [f"shape {i + 1}" for i in range(len(self.evaluated))]
        # what the moves aim at: row i < elements is element i, then the parts' rows
        self.rows: list[Aim] = aims(variations, parts)
        self.variations = tuple(row.shape for row in self.rows)
        # a skill with an entity parameter that nothing in the environment fits is never called
        # (scooping without a spoon), and leaving it out keeps the heuristic's bounds tight
        self.skills = [s for s in skills.values() if bindable(s, env, knowledge)]
        self.metric = metric
        self.avoid = avoid
        # what the skills can do, which the estimate's counts rest on
        self.assumptions = assumptions(self.skills)
        # the properties some skill changes: all that tells two states apart
        self.changed = tuple(sorted(self.assumptions.changed, key=str))
        self.gripper = robot_gripper(env)  # no skill changes a robot's gripper or an entity's size
        self._across: dict[URIRef, Decimal | None] = {}
        self.evaluated_admitted = [tuple(n.id for n in admitted(v, env, knowledge))
                                   for v in self.evaluated]
        self.evaluated_sets = [frozenset(a) for a in self.evaluated_admitted]
        self.admitted = [_admitted_row(row, env, knowledge) for row in self.rows]
        self.admitted_sets = [frozenset(a) for a in self.admitted]
        self.robot = robot_base(env)  # no skill moves a robot, so its base stays where it is
        self.location_matters = metric == "duration" or self.robot is not None or any(
            p.path[0] == KG.location for v in self.evaluated for p in v.properties)
        # entities a goal names, or an avoided step binds, are told apart from their twins
        self.pinned = {v.entity for v in self.evaluated if v.entity is not None} | avoided_entities(avoid)
        # what the moves leave out for the parts' rows (a search that misses it proves nothing)
        self.incomplete: set[str] = set()
        self._row_properties: dict[tuple[int, URIRef], tuple] = {}
        # for each entity, the level sets of the variations it could meet (amounts aim at them)
        self.aims: dict[URIRef, list] = {}
        for i in range(len(self.rows)):
            for iri in self.admitted[i]:
                for p in self.properties(i, env.entities[iri]):
                    if p.path == (KG.contentLevel,) and is_numeric(p.variation):
                        self.aims.setdefault(iri, []).append(p)
        # skills that move a quantity from one parameter's entity to another's, with their effects
        self.transfers = [(s, transfer_effects(s)) for s in self.skills if transfer_effects(s) is not None]
        self.width = max((len({e.parameter for e in s.effects if e.parameter}) for s in self.skills),
                         default=1) or 1
        self.min_cost = min((self.unit_cost(s) for s in self.skills), default=Decimal(1))
        self._level_sets = levels or LevelSets(knowledge)
        self._aims: dict[tuple[int, URIRef], list[Decimal]] = {}
        # membership by node identity: entity nodes are immutable and shared between states
        # until a step replaces them, so most children ask about nodes already asked about
        self._per_node: dict[tuple, tuple[Node, object]] = {}

    def properties(self, row: int, node: Node) -> tuple:
        """The property variations row `row` aims at for this entity (`quantified.row_properties`),
        cached: they depend on the entity's own values of properties no skill changes."""
        key = (row, node.id)
        found = self._row_properties.get(key)
        if found is None:
            found = self._row_properties[key] = row_properties(self.rows[row], node, self.changed,
                                                               self.incomplete)
        return found

    def aimed(self, row: int, node: Node) -> bool:
        """Whether the moves aim this row at the entity now (its guard holds, its spare not)."""
        aim = self.rows[row]
        return (aim.guard is None or self.conforms(aim.guard, node)) and \
            (aim.spare is None or not self.conforms(aim.spare, node))

    def per_node(self, key, node: Node, compute):
        """`compute(node)` cached per `key` and node (the cache keeps the node alive, so its id
        stays its own): for what depends on one entity's values alone."""
        cache_key = (key, id(node))
        found = self._per_node.get(cache_key)
        if found is None or found[0] is not node:
            found = self._per_node[cache_key] = (node, compute(node))
        return found[1]

    def conforms(self, shape: InstanceVariation, node: Node) -> bool:
        """`shape.contains(node)` cached per shape and node."""
        return self.per_node(id(shape), node, lambda n: shape.contains(n, self.knowledge))

    def failed_preconditions(self, env: Environment, step: Step) -> list[tuple[str, URIRef]]:
        """`steps.failed_preconditions`, with each shape's verdict on a node cached."""
        return failed_preconditions(env, step, self.knowledge, self.conforms)

    def level_set(self, prop, node: Node) -> IntervalSet:
        return self._level_sets.of(prop, node)

    def aim_points(self, prop, node: Node) -> list[Decimal]:
        """`targets.aim_points` of the entity's level set, cached with it."""
        key = (id(prop), node.id)
        found = self._aims.get(key)
        if found is None:
            found = self._aims[key] = aim_points(self.level_set(prop, node))
        return found

    def across(self, node: Node) -> Decimal | None:
        """`width_across` cached per entity: sizes, volumes and concepts never change."""
        if node.id not in self._across:
            self._across[node.id] = width_across(node, self.knowledge)
        return self._across[node.id]

    def unit_cost(self, skill: SkillDefinition) -> Decimal:
        return Decimal(1) if self.metric == "steps" else skill.duration_base

    def step_cost(self, env: Environment, step: Step) -> Decimal:
        return Decimal(1) if self.metric == "steps" else step.duration(env)

    def members(self, env: Environment) -> list[list[URIRef]]:
        """The members of every evaluated shape (the one-entity parts first)."""
        return [[e for e in self.evaluated_admitted[i] if self.conforms(v, env.entities[e])]
                for i, v in enumerate(self.evaluated)]

    def satisfied(self, env: Environment) -> bool:
        return self.matched(self.members(env), env)

    def matched(self, members: list[list[URIRef]], env: Environment) -> bool:
        """The goal test on the members of `env`: the check's own decision (with relations
        between parts, the check's assignment under them)."""
        if self.parts:  # as the check decides such a goal (`check.verdict._check_parts`)
            decision, _, _ = decide_anchored(
                self.elements, self.parts, members, False, self.anchors, reference_in(env.entities),
                lambda trial: related_decision(env, self.knowledge, self.elements, self.parts,
                                               self.relations, trial, False, self._shapes, self._shapes))
            return decision.holds
        if self.relations:
            related = assign_related(env, self.knowledge, dict(enumerate(members)), self.relations,
                                     self._names, self._names, 0)
            return related is not None and len(related.matching) == self.elements
        return len(maximum_matching(dict(enumerate(members)))) == self.elements

    def members_after(self, members: list[list[URIRef]], env: Environment, macro) -> list[list[URIRef]]:
        """The members after a macro, from those before it: only the entities it names change."""
        touched = {v for step in macro for _, v in step.arguments if isinstance(v, URIRef)}
        return [[e for e in before if e not in touched]
                + [e for e in touched if e in self.evaluated_sets[i]
                   and self.conforms(variation, env.entities[e])]
                for i, (variation, before) in enumerate(zip(self.evaluated, members, strict=True))]


def _admitted_row(row: Aim, env: Environment, knowledge: Knowledge) -> tuple[URIRef, ...]:
    """The entities a row could aim at: admitted by its shape and, if it has one, its guard."""
    guarded = None if row.guard is None else {n.id for n in admitted(row.guard, env, knowledge)}
    return tuple(n.id for n in admitted(row.shape, env, knowledge)
                 if guarded is None or n.id in guarded)


def fits(node: Node, concept: URIRef | None, knowledge: Knowledge) -> bool:
    """Whether an entity can be bound to a parameter of this type (None: anything)."""
    return concept is None or concept in knowledge.ancestors_of_all(node.types)


def entity_parameters(skill: SkillDefinition, knowledge: Knowledge) -> list:
    """The parameters that take an entity of the environment (a concept of physical things)."""
    return [p for p in skill.parameters if p.type is not None
            and knowledge.is_subconcept(p.type, KG.PhysicalEntity)]


def bindable(skill: SkillDefinition, env: Environment, knowledge: Knowledge) -> bool:
    return all(any(fits(n, p.type, knowledge) for n in env.entities.values())
               for p in entity_parameters(skill, knowledge))


def ways(members, level: Decimal) -> tuple[Decimal | None, Decimal | None]:
    """How far a level outside the members must rise to the nearest member above it and fall to
    the nearest one below (None where there is none); 0 on an open bound: a hair, one step."""
    up = down = None
    for span in members.spans:
        if span.lower is not None and span.lower >= level:
            up = span.lower - level if up is None else min(up, span.lower - level)
        elif span.upper is not None and span.upper <= level:
            down = level - span.upper if down is None else min(down, level - span.upper)
    return up, down
