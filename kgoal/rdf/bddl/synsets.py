"""BEHAVIOR-1K's synset hierarchy, read from the installed `bddl` package's data files.

Only the data is used, never the package's code: `generated_data/output_hierarchy.json` (a tree
in which a synset with several hypernyms appears under each) gives the parents, and
`generated_data/synsets.csv` the kind of each leaf (rigid body, cloth, liquid, a substance...).
A synset is a substance when every leaf below it is one, and an object when none is.
"""

from __future__ import annotations

import csv
import importlib.util
import json
from dataclasses import dataclass
from functools import cache, cached_property
from pathlib import Path

from kgoal.model.errors import InputFileError

SUBSTANCE_KINDS = frozenset({"liquid", "macroPhysicalSubstance", "microPhysicalSubstance",
                             "visualSubstance"})
INSTALL_HINT = "install it with pip install 'kgoal[bench]' (or pip install bddl==3.6.0)"


def bddl_data() -> Path:
    """The folder of the installed `bddl` package (found without importing it)."""
    spec = importlib.util.find_spec("bddl")
    if spec is None or not spec.submodule_search_locations:
        raise InputFileError(f"the bddl package is not installed; {INSTALL_HINT}")
    return Path(next(iter(spec.submodule_search_locations)))


def activity_files() -> list[Path]:
    """Every `activity_definitions/*/problem0.bddl` of the installed package, sorted by name."""
    return sorted((bddl_data() / "activity_definitions").glob("*/problem0.bddl"))


@dataclass(frozen=True)
class Synsets:
    parents: dict[str, frozenset[str]]
    leaf_kinds: dict[str, str]

    @cached_property
    def children(self) -> dict[str, frozenset[str]]:
        found: dict[str, set[str]] = {}
        for child, parents in self.parents.items():
            for parent in parents:
                found.setdefault(parent, set()).add(child)
        return {k: frozenset(v) for k, v in found.items()}

    def known(self, synset: str) -> bool:
        return synset in self.parents

    def ancestors(self, synset: str) -> set[str]:
        """The synset and every hypernym above it."""
        seen, todo = {synset}, [synset]
        while todo:
            for parent in self.parents.get(todo.pop(), ()):
                if parent not in seen:
                    seen.add(parent)
                    todo.append(parent)
        return seen

    def is_substance(self, synset: str) -> bool | None:
        """True when every leaf kind at or below the synset is a substance, False when none is,
        None when both occur (such a synset is neither kg:Substance nor kg:Object)."""
        kinds = self._kinds_below(synset)
        if kinds and kinds <= SUBSTANCE_KINDS:
            return True
        if not kinds & SUBSTANCE_KINDS:
            return False
        return None

    def _kinds_below(self, synset: str) -> frozenset[str]:
        seen, todo, kinds = {synset}, [synset], set()
        while todo:
            node = todo.pop()
            if node in self.leaf_kinds:
                kinds.add(self.leaf_kinds[node])
            for child in self.children.get(node, ()):
                if child not in seen:
                    seen.add(child)
                    todo.append(child)
        return frozenset(kinds)


@cache
def load_synsets() -> Synsets:
    data = bddl_data() / "generated_data"
    tree = json.loads((data / "output_hierarchy.json").read_text(encoding="utf-8"))
    parents: dict[str, set[str]] = {}
    todo = [(tree, None)]
    while todo:
        node, parent = todo.pop()
        parents.setdefault(node["name"], set())
        if parent is not None:
            parents[node["name"]].add(parent)
        todo.extend((child, node["name"]) for child in node.get("children", ()))
    with open(data / "synsets.csv", encoding="utf-8", newline="") as handle:
        kinds = {row["synset"]: row["objectType"] for row in csv.DictReader(handle)}
    return Synsets({k: frozenset(v) for k, v in parents.items()}, kinds)
