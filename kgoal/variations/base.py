"""The Variation ABC and the registry of kinds: one class per kind, each complete in itself.

A kind supplies membership, its canonical spans, its SHACL form both ways, its description and
its explanation; an abstract piece left out makes the class impossible to instantiate or
register, so nothing falls back silently. SHACL reading is dispatched the way pySHACL maps each
SHACL parameter to its constraint component: every `ShaclForm` names the parameters it owns,
and a `KindRegistry` finds the forms for the parameters a shape node uses. The SHACL reader and
writer live in `kgoal.rdf.shacl`; kinds see them only through the protocols below (rdflib terms).
"""

from __future__ import annotations

import inspect
from abc import ABC, abstractmethod
from collections.abc import Callable, Iterable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from decimal import Decimal
from typing import TYPE_CHECKING, Any, ClassVar, Protocol

from rdflib import Graph, URIRef
from rdflib.namespace import SH
from rdflib.term import Identifier

from kgoal.model.errors import GoalFormatError, VariationError
from kgoal.model.knowledge import short
from kgoal.model.terms import KG
from kgoal.variations.comparison import Comparison, Why
from kgoal.variations.spans import IntervalSet, interval_set, is_numeric
from kgoal.variations.values import is_number, show

if TYPE_CHECKING:
    from kgoal.model.knowledge import Knowledge


class ShapeSource(Protocol):
    """What a kind's SHACL reader may ask of the shapes graph (see `rdf.shacl.ShapeReader`)."""

    graph: Graph

    def fail(self, message: str, term=None): ...
    def items(self, head: Identifier, key: URIRef) -> list[Identifier]: ...
    def single(self, node: Identifier, key: URIRef) -> Identifier | None: ...
    def number(self, node: Identifier, key: URIRef) -> Decimal | None: ...
    def count(self, node: Identifier, key: URIRef) -> int | None: ...
    def scalar(self, term: Identifier) -> Any: ...
    def path(self, shape: Identifier) -> tuple[URIRef, ...]: ...
    def types(self, node: Identifier) -> set[URIRef]: ...
    def variation(self, node: Identifier) -> Variation: ...
    def parts(self, node: Identifier, only: frozenset[URIRef] | None = None) -> list[Variation]: ...


class ShapeSink(Protocol):
    """What a kind's SHACL writer may do (see `rdf.shacl.ShapeWriter`)."""

    graph: Graph

    def add(self, subject: Identifier, predicate: URIRef, obj: Identifier) -> None: ...
    def term(self, value: Any) -> Identifier: ...
    def list(self, items: Iterable[Identifier]) -> Identifier: ...
    def variation(self, variation: Variation, node: Identifier | None = None) -> Identifier: ...
    def property_shape(self, owner: Identifier, path: tuple[URIRef, ...], variation: Variation,
                       required: bool, comment: str | None = None) -> Identifier: ...


# SHACL keys that describe a shape without constraining it; kgoal keeps and ignores them.
META_PARAMETERS = frozenset({SH.name, SH.description, SH.message, SH.order, SH.group, SH.severity})


def sh_name(term: URIRef) -> str:
    """`sh:in` rather than the bare local name in messages."""
    text = str(term)
    return "sh:" + text[len(str(SH)):] if text.startswith(str(SH)) else short(term)


Reader = Callable[[ShapeSource, Identifier], list["Variation"]]


@dataclass(frozen=True)
class ShaclForm:
    """How some SHACL parameters read back into variations.

    A node using any of `parameters` is read by this form; so is a node typed `marker` (the
    `rdf:type kg:<Kind>Variation` the writer adds). A form reading a node also takes `claims`
    from their usual owner: a node typed kg:ConceptSetVariation reads its `sh:or` as one set of
    concepts, not as a union, and a ball zone's `kg:radius` brings its `sh:node` along.
    """

    parameters: tuple[URIRef, ...]
    read: Reader
    marker: URIRef | None = None
    claims: tuple[URIRef, ...] = ()


class Variation(ABC):
    """A subset of a ValueDomain; each subclass names the ontology term it implements in `kind`."""

    kind: URIRef = KG.Variation
    shacl_forms: ClassVar[tuple[ShaclForm, ...]] = ()
    relation: ClassVar[str] = "∈"  # how a property's value relates to it in a sentence
    compound: ClassVar[bool] = False  # its description needs brackets inside another
    # Whether its members may be entities (a property variation then resolves the entity IRIs
    # it reaches, kgoal.variations.entities), and whether it judges an entity's whole node
    # rather than its concepts alone (an instance variation then passes it the node).
    entity_valued: ClassVar[bool] = False
    node_level: ClassVar[bool] = False
    counts_values: ClassVar[bool] = False  # judges a property's values together (qualified)

    @abstractmethod
    def contains(self, value: Any, knowledge: Knowledge | None = None) -> bool:
        """Whether `value` is a member."""

    @abstractmethod
    def spans(self) -> IntervalSet:
        """The canonical numeric form; VariationError when the kind is not numeric."""

    @abstractmethod
    def describe(self) -> str:
        """Interval notation for numbers, plain words for the rest."""

    @abstractmethod
    def why(self, value: Any, holds: bool, knowledge: Knowledge | None) -> Why:
        """The reasons below this kind's comparison with `value`."""

    @abstractmethod
    def components(self, value: Any, knowledge: Knowledge | None) -> tuple[URIRef, ...]:
        """The SHACL constraint components a non-member violates, as `write_shacl` writes it."""

    @abstractmethod
    def write_shacl(self, sink: ShapeSink, node: Identifier) -> None:
        """Add this variation's SHACL parameters to `node`."""

    @property
    def demands_a_value(self) -> bool:
        """Whether its SHACL form (sh:hasValue) fails on a property with no value at all."""
        return False

    def __contains__(self, value: Any) -> bool:
        return self.contains(value)

    def grouped(self) -> str:
        """The description, bracketed when it is a compound inside another."""
        text = self.describe()
        return f"({text})" if self.compound else text

    def explain(self, value: Any, knowledge: Knowledge | None = None,
                domain: IntervalSet | None = None) -> Comparison:
        """Why `value` is (not) a member, as a tree down to Boolean comparisons.

        `domain` (the property's ValueDomain as numbers) keeps the distance to reachable members:
        the nearest level outside [0, 0.2] is 0.2+, not a negative volume.
        """
        holds = self.contains(value, knowledge)
        distance = None if holds else numeric_distance(value, self, domain)
        why = self.why(value, holds, knowledge)
        message = why.message or (f"{show(value)} is in {self.describe()}" if holds
                                  else f"{show(value)} is not in {self.describe()}")
        return Comparison(type(self).__name__, holds, value=value, target=self, reasons=why.reasons,
                          distance=distance, message=message)


def numeric_distance(value: Any, variation: Variation, domain: IntervalSet | None) -> Decimal | None:
    if is_number(value) and is_numeric(variation):
        members = interval_set(variation)
        return (members.intersection(domain) if domain is not None else members).nearest(value)
    return None


def not_numeric(variation: Variation) -> VariationError:
    return VariationError(f"{type(variation).__name__} is not a numeric variation")


class KindRegistry:
    """The variation kinds whose SHACL kgoal reads, by the parameters and markers they own."""

    def __init__(self, kinds: Iterable[type[Variation]] = ()):
        self._kinds: list[type[Variation]] = []
        for kind in kinds:
            self.register(kind)

    def register(self, kind: type[Variation]) -> type[Variation]:
        """Add a kind; refuses an incomplete kind or a parameter another kind already owns."""
        if inspect.isabstract(kind):
            missing = ", ".join(sorted(kind.__abstractmethods__))
            raise VariationError(f"variation kind {kind.__name__} is incomplete: it lacks {missing}")
        if kind in self._kinds:
            raise VariationError(f"variation kind {kind.__name__} is already registered")
        owned = {p: k for k in self._kinds for f in k.shacl_forms for p in f.parameters}
        markers = {f.marker: k for k in self._kinds for f in k.shacl_forms if f.marker}
        for form in kind.shacl_forms:
            for key in form.parameters:
                if key in owned:
                    raise VariationError(f"{kind.__name__} reads {key}, which "
                                         f"{owned[key].__name__} already owns")
            if form.marker in markers:
                raise VariationError(f"{kind.__name__} is marked {form.marker}, which "
                                     f"{markers[form.marker].__name__} already uses")
        self._kinds.append(kind)
        return kind

    def unregister(self, kind: type[Variation]) -> None:
        if kind not in self._kinds:
            raise VariationError(f"variation kind {kind.__name__} is not registered")
        self._kinds.remove(kind)

    @contextmanager
    def registered(self, kind: type[Variation]) -> Iterator[type[Variation]]:
        """A kind registered for the duration of a `with` block (tests, plug-ins)."""
        self.register(kind)
        try:
            yield kind
        finally:
            self.unregister(kind)

    def knows(self, kind: type) -> bool:
        return kind in self._kinds

    @property
    def forms(self) -> list[ShaclForm]:
        return [form for kind in self._kinds for form in kind.shacl_forms]

    @property
    def parameters(self) -> frozenset[URIRef]:
        return frozenset(p for f in self.forms for p in (*f.parameters, *f.claims))

    def forms_for(self, present: set[URIRef], types: set[URIRef]) -> list[ShaclForm]:
        """The forms that read a node using `present` parameters and typed `types`, in order."""
        active = [f for f in self.forms if f.marker in types or present & set(f.parameters)]
        claimed: dict[URIRef, ShaclForm] = {}
        for form in active:
            for key in present & set(form.claims):
                if key in claimed:
                    raise GoalFormatError(f"a shape uses two kinds that both read {key}")
                claimed[key] = form
        return [f for f in active if f.marker in types
                or any(claimed.get(p, f) is f for p in present & set(f.parameters))]
