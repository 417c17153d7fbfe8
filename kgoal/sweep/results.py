"""A sweep's results: one JSON line per episode, written as episodes finish, and their summary.

The file is the sweep's memory: an interrupted sweep started again with the same folder reads
it, keeps every complete line and runs only what is missing. Summaries never claim more than
the numbers hold: a success rate comes with its 95 % Wilson interval.
"""

from __future__ import annotations

import json
import math
import os
import re
from collections import Counter, defaultdict
from dataclasses import dataclass, field, replace
from decimal import Decimal
from enum import Enum
from pathlib import Path

RESULTS_FILE = "results.jsonl"
Z_95 = 1.959963984540054


class EpisodeStatus(Enum):
    SATISFIED = "satisfied"  # already in the goal
    REACHED = "reached"  # run: the goal was reached in the simulation
    PLANNED = "planned"  # plan: a verified plan exists
    NOT_SATISFIED = "not satisfied"  # check: not in the goal
    NOT_REACHED = "not reached"  # run: executed, the goal is still not met
    UNREACHABLE = "unreachable"  # the planner proves that no plan exists
    GAVE_UP = "gave up"  # the planner found no plan and proved nothing (a budget, an unsearched case)
    ERROR = "error"  # the variant or state could not be evaluated

    @property
    def success(self) -> bool:
        return self in (EpisodeStatus.SATISFIED, EpisodeStatus.REACHED, EpisodeStatus.PLANNED)


@dataclass(frozen=True)
class EpisodeResult:
    status: EpisodeStatus
    key: int | str | None = None  # the variant's index, or the recorded state's name
    satisfied: bool = False  # the (final) state is in the goal
    gap: Decimal | None = None  # the (final) summed distance to the goal
    plan: list[str] = field(default_factory=list)  # the first plan's steps, described
    failed_skill: str | None = None
    reason: str | None = None
    litres_lost: Decimal = Decimal(0)  # the containers' total, before less after
    litres_spilled: Decimal = Decimal(0)  # what the run's liquid ledger says went where
    litres_unaccounted: Decimal = Decimal(0)  # lost and not in the ledger: must stay 0
    replans: int = 0
    simulated: float = 0.0
    wall: float = 0.0
    skill_seconds: dict[str, list[float]] = field(default_factory=dict)
    quantities: dict[str, float] = field(default_factory=dict)
    placed: list = field(default_factory=list)  # [entity, support, x, y] per placed entity

    def with_context(self, key, quantities: dict, placed, wall: float) -> EpisodeResult:
        return replace(self, key=key, quantities=dict(quantities), wall=wall,
                       placed=[[str(p.entity), str(p.support), round(p.x, 4), round(p.y, 4)] for p in placed])

    @property
    def cause(self) -> str:
        """What failed, with the numbers taken out, so that alike failures group together."""
        if self.status.success:
            return ""
        text = _NUMBER.sub("#", self.reason or self.status.value)
        return f"{self.failed_skill}: {text}" if self.failed_skill else f"{self.status.value}: {text}"

    def to_json(self) -> dict:
        return {"variant": self.key, "status": self.status.value, "success": self.status.success,
                "satisfied": self.satisfied, "gap": None if self.gap is None else str(self.gap),
                "plan": self.plan, "failed_skill": self.failed_skill, "reason": self.reason,
                "litres_lost": str(self.litres_lost), "litres_spilled": str(self.litres_spilled),
                "litres_unaccounted": str(self.litres_unaccounted), "replans": self.replans,
                "simulated_seconds": round(self.simulated, 3), "wall_seconds": round(self.wall, 3),
                "skill_seconds": {k: [round(s, 3) for s in v] for k, v in self.skill_seconds.items()},
                "quantities": self.quantities, "placed": self.placed}

    @classmethod
    def from_json(cls, data: dict) -> EpisodeResult:
        return cls(EpisodeStatus(data["status"]), data["variant"], data["satisfied"],
                   None if data["gap"] is None else Decimal(data["gap"]), data["plan"], data["failed_skill"],
                   data["reason"], Decimal(data["litres_lost"]), Decimal(data["litres_spilled"]),
                   Decimal(data["litres_unaccounted"]), data["replans"], data["simulated_seconds"],
                   data["wall_seconds"], data["skill_seconds"], data["quantities"], data["placed"])


_NUMBER = re.compile(r"[-+−]?\d+(?:\.\d+)?")


def comparable(result: dict) -> dict:
    """A result without what depends on the machine (wall time), for comparing two sweeps."""
    return {k: v for k, v in result.items() if k != "wall_seconds"}


class ResultsFile:
    """Appends one line per result and flushes it; reads back what a previous sweep finished."""

    def __init__(self, folder: Path):
        self.path = folder / RESULTS_FILE

    def finished(self) -> dict:
        """The complete lines already there, by variant (a torn last line is dropped and the
        file rewritten without it, so that appending goes on from a clean end)."""
        if not self.path.exists():
            return {}
        done, clean = {}, True
        for line in self.path.read_text(encoding="utf-8").splitlines():
            try:
                data = json.loads(line)
                done[data["variant"]] = data
            except (ValueError, KeyError, TypeError):
                clean = False
        if not clean:
            temporary = self.path.with_suffix(".tmp")
            temporary.write_text("".join(json.dumps(d) + "\n" for d in done.values()), encoding="utf-8")
            os.replace(temporary, self.path)
        return done

    def append(self, results: list[dict]) -> None:
        with self.path.open("a", encoding="utf-8") as out:
            for result in results:
                out.write(json.dumps(result, ensure_ascii=False) + "\n")
            out.flush()
            os.fsync(out.fileno())


@dataclass(frozen=True)
class Summary:
    total: int
    successes: int
    statuses: dict[str, int]
    causes: list[tuple[str, int, list]]  # (cause, count, worst variants by gap)
    litres_lost: Decimal
    episodes_losing_liquid: int
    unaccounted: int = 0  # episodes that lost liquid their ledger does not account for

    @property
    def rate(self) -> float:
        return self.successes / self.total if self.total else 0.0

    @property
    def interval(self) -> tuple[float, float]:
        return wilson_interval(self.successes, self.total)

    def lines(self) -> list[str]:
        low, high = self.interval
        out = [f"{self.successes} of {self.total} succeeded: {self.rate:.1%} "
               f"(95 % interval {low:.1%}–{high:.1%})",
               "  " + ", ".join(f"{n} {s}" for s, n in sorted(self.statuses.items(), key=lambda kv: -kv[1]))]
        if self.episodes_losing_liquid:
            out.append(f"  {self.litres_lost} L of liquid lost in {self.episodes_losing_liquid} episodes, "
                       f"{self.unaccounted} of them with litres the run did not account for")
        for cause, count, _ in self.causes[:8]:
            out.append(f"  {count:5d}  {cause}")
        return out


def summarise(results: list[dict], worst: int = 5) -> Summary:
    episodes = [EpisodeResult.from_json(r) for r in results]
    by_cause: dict[str, list[EpisodeResult]] = defaultdict(list)
    for episode in episodes:
        if not episode.status.success:
            by_cause[episode.cause].append(episode)
    causes = []
    for cause, group in sorted(by_cause.items(), key=lambda kv: (-len(kv[1]), kv[0])):
        ranked = sorted(group, key=lambda e: (-(e.gap or 0), str(e.key)))
        causes.append((cause, len(group), [e.key for e in ranked[:worst]]))
    losing = [e for e in episodes if e.litres_lost > 0]
    return Summary(len(episodes), sum(e.status.success for e in episodes),
                   dict(Counter(e.status.value for e in episodes)), causes,
                   sum((e.litres_lost for e in losing), start=Decimal(0)), len(losing),
                   sum(e.litres_unaccounted != 0 for e in episodes))


def wilson_interval(successes: int, total: int, z: float = Z_95) -> tuple[float, float]:
    """The Wilson score interval of a binomial proportion: it stays inside [0, 1] and is honest
    at 0 or all successes, where the normal approximation says ±0."""
    if total == 0:
        return 0.0, 1.0
    p = successes / total
    denominator = 1 + z * z / total
    centre = (p + z * z / (2 * total)) / denominator
    half = z / denominator * math.sqrt(p * (1 - p) / total + z * z / (4 * total * total))
    return max(0.0, centre - half), min(1.0, centre + half)
