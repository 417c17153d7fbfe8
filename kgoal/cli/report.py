"""Human-readable text of a check: who met what, and for each failure the closest candidates."""

from __future__ import annotations

from kgoal.check.comparison import Comparison, describe, path_text, show
from kgoal.check.verdict import BECAUSE, SHOWN_CANDIDATES, CheckResult, VariationOutcome, short_id
from kgoal.model.knowledge import short


def check_text(result: CheckResult, verbose: bool = False) -> str:
    lines = [f"{short(result.environment.iri)} vs {_goal_name(result)}: "
             + ("SATISFIED" if result.satisfied else "NOT SATISFIED")]
    for outcome in result.outcomes:
        lines.extend(_outcome_lines(result, outcome, verbose))
    for part in result.parts:
        lines.extend(_part_lines(result.reasons.reasons[len(result.outcomes) + part.index], verbose))
    if result.report.shacl_conforms is not None and result.report.shacl_conforms != result.satisfied:
        related = any(o.relations for o in result.outcomes)
        lines.append("  note: plain SHACL " + ("accepts" if result.report.shacl_conforms else "rejects")
                     + " this goal because it does not require distinct entities"
                     + (" nor relations to the very entity matched to the other part" if related else ""))
    return "\n".join(lines)


def _part_lines(reasons: Comparison, verbose: bool) -> list[str]:
    """A counted or universal part: its verdict, then the entities concerned with the
    comparisons that fail on them (the closest few unless `verbose`)."""
    lines = [f"  {reasons.message.split(BECAUSE)[0]}"]
    concerned = [r for r in reasons.reasons if not r.holds and r.kind != "Excluded"]
    shown = concerned if verbose else concerned[:SHOWN_CANDIDATES]
    for entity in shown:
        failing = entity.failing() or [r for c in entity.reasons for r in c.reasons]
        head = f"{short(entity.entity)}:" if entity.kind == "Instance" else entity.message
        lines.append(f"    - {head}")
        for reason in failing:
            lines.extend("      " + line for line in (_reason_lines(reason) if not reason.holds
                                                      else [reason.message]))
    hidden = len(concerned) - len(shown)
    if hidden > 0:
        lines.append(f"    ... and {hidden} more (--verbose shows all)")
    return lines


def _goal_name(result: CheckResult) -> str:
    iri = result.goal.goal.iri
    return short(iri) if iri is not None else "goal"


def _outcome_lines(result: CheckResult, outcome: VariationOutcome, verbose: bool) -> list[str]:
    name = short_id(outcome.id)
    head = f"  {name} ({describe(outcome.variation)})"
    if outcome.entity is not None:
        return [f"{head}\n    met by {short(outcome.entity)}"] + [
            f"      {r.message}" for r in outcome.relations]
    lines = [head]
    unmet = [r for r in outcome.relations if not r.holds]
    if unmet:
        for relation in unmet:
            lines.append(f"    not met: {relation.message}")
            shown = relation.reasons if verbose else relation.reasons[:SHOWN_CANDIDATES]
            lines.extend(f"    - {r.message}" for r in shown)
            hidden = len(relation.reasons) - len(shown)
            if hidden > 0:
                lines.append(f"    ... and {hidden} more candidate{'s' if hidden > 1 else ''} "
                             "(--verbose shows all)")
        return lines
    if outcome.members:
        rivals = ", ".join(short_id(c) for c in outcome.competitors)
        lines.append(f"    not met: {', '.join(short(m) for m in outcome.members)} would satisfy it "
                     f"but {'is' if len(outcome.members) == 1 else 'are'} needed by {rivals}; "
                     "each variation needs a different entity")
        return lines
    unmatched = result.reasons.reasons[outcome.index]
    if unmatched.kind == "Impossible":
        lines.append(f"    not met: {unmatched.message}")
        return lines
    relevant = [c for c in unmatched.reasons if c.kind != "Excluded"]
    excluded = [c for c in unmatched.reasons if c.kind == "Excluded"]
    others = sum(len(c.value) for c in excluded)
    if not relevant:
        lines.append("    not met: no entity has the right concept or identity:")
        lines.extend(f"      {c.message}" for c in excluded)
        return lines
    lines.append("    not met: no entity satisfies it")
    shown = relevant if verbose else relevant[:SHOWN_CANDIDATES]
    for candidate in shown:
        lines.append(f"    - {short(candidate.entity)}:")
        for reason in candidate.failing():
            lines.extend("      " + line for line in _reason_lines(reason))
    hidden = len(relevant) - len(shown)
    if hidden > 0:
        lines.append(f"    ... and {hidden} more candidate{'s' if hidden > 1 else ''} "
                     "(--verbose shows all)")
    if others:
        lines.append(f"    ({others} other entit{'ies have' if others > 1 else 'y has'} the wrong "
                     "concept or identity)")
    return lines


def _distance(reason: Comparison) -> str:
    """The signed distance of a failed comparison; a zero one says why it still fails, since
    "distance 0" alone reads as met."""
    if reason.distance is None:
        return ""
    if reason.distance == 0:
        return f" (distance {reason.distance}: on a bound the goal excludes)"
    return f" (distance {'+' if reason.distance > 0 else ''}{reason.distance})"


def _reason_lines(reason: Comparison) -> list[str]:
    if reason.kind == "Property" and reason.value is not None:
        line = (f"{path_text(reason.path)} {show(reason.value)} is not in "
                f"{describe(reason.target)}{_distance(reason)}")
        return [line] + [f"  because {b}" for b in _because(reason)]
    return [reason.message + _distance(reason)]


def _because(reason: Comparison) -> list[str]:
    """The deepest failing Boolean comparisons (or negation messages) under a reason."""
    out: list[str] = []
    for child in reason.reasons:
        if child.holds:
            continue
        if child.kind == "Negation":
            out.append(child.message)
        elif child.arguments:
            out.append(child.message)
        elif child.reasons:
            nested = _because(child)
            if child.kind == "Union":
                out.append("in none of: " + "; ".join(nested))
            else:
                out.extend(nested)
        else:
            out.append(child.message)
    return out


def plan_text(result) -> str:
    """The plan as a person would say it, with its cost, or why no plan exists."""
    from kgoal.planning.planner import PlanStatus

    if result.status is PlanStatus.SATISFIED:
        return "already in the goal: nothing to do"
    handed = [f"fallback: {result.fallback}"] if result.fallback else []
    if result.gave_up:
        return "\n".join([f"no plan found: {result.explanation}", *handed])
    if result.status is PlanStatus.UNREACHABLE:
        return "\n".join([f"unreachable: {result.explanation}", *handed])
    unit = ("step" if result.cost == 1 else "steps") if result.metric == "steps" else "s"
    count = len(result.steps)
    lines = [f"plan ({result.answered_by}): {count} step{'' if count == 1 else 's'}, "
             f"cost {result.cost} {unit}", *handed]
    lines += [f"  {i}. {step.describe()}" for i, step in enumerate(result.steps, 1)]
    met = ", ".join(f"{short_id(v)} by {short(e)}" if e else f"{short_id(v)} by nothing"
                    for v, e in result.assignment.items())
    if result.verified:
        lines.append(f"verified: after these steps {met}")
    else:
        lines.append(f"NOT verified: {result.explanation}")
    return "\n".join(lines)


def run_text(result) -> str:
    """The verdict of a run, where its liquid went, and its trace: the distance to the goal
    after every step."""
    verdict = ("SATISFIED" if result.satisfied else "NOT SATISFIED") + f": {result.message}"
    last = result.last_failure
    if not result.satisfied and last is not None:
        verdict += f"; the last failure was step {last.index} ({last.description}): {last.reason}"
    lines = [verdict, *liquid_lines(result),
             "trace (distance to the goal after each step):",
             "   #  status   unmet  failing  gap     sim s  step"]
    for entry in result.entries:
        d = entry.distance
        lines.append(f"  {entry.index:2d}  {entry.status:7s}  {d.unmet:5d}  {d.failing:7d}  {str(d.gap):6s} "
                     f"{entry.simulated:6.1f}  {entry.description}"
                     + (f"\n      failed: {entry.reason}" if entry.reason else "")
                     + ("\n      -> replanned from the state read back" if entry.replanned else ""))
    lines.append(f"simulated {result.simulated:.1f} s in {result.wall:.2f} s of wall time "
                 f"({result.real_time_factor:.0f}x real time), {result.replans} replan"
                 f"{'' if result.replans == 1 else 's'}")
    return "\n".join(lines)


def liquid_lines(result) -> list[str]:
    """Every litre that left the containers meant for it, in words, and where the rest is."""
    from kgoal.simulation.liquid.ledger import litres_text

    ledger = result.liquid
    if ledger is None:
        return []
    lines = []
    for event in result.liquid_events:
        step = f"step {event.entry.index} ({event.entry.description})"
        where = "the floor" if event.place is None else short(event.place)
        lines.append(f"{litres_text(event.litres)} L spilled {'into' if event.into else 'onto'} {where} "
                     f"during {step}")
    if ledger.held:
        held = ", ".join(f"{litres_text(v)} L in {short(c)}" for c, v in ledger.in_hand.items())
        lines.append(f"{held} still in the gripper")
    if lines:
        lines.append(f"liquid: {litres_text(ledger.total)} L in all, {litres_text(ledger.in_containers)} L "
                     f"in containers, {litres_text(ledger.spilled)} L spilled, "
                     f"{litres_text(ledger.held)} L in hand")
    return lines


class TerminalProgress:
    """Draws the plan and a progress bar of its skills as they run (on stderr)."""

    WIDTH = 20

    def __init__(self, stream) -> None:
        self.stream = stream
        self.number = self.total = 0

    def _print(self, text: str) -> None:
        print(text, file=self.stream, flush=True)

    def planned(self, result, replanned: bool) -> None:
        self._print(("replanned: " if replanned else "") + plan_text(result).replace("\n", "\n  "))

    def started(self, number: int, total: int, step) -> None:
        self.number, self.total = number, total
        filled = self.WIDTH * (number - 1) // total
        self._print(f"[{'#' * filled}{'.' * (self.WIDTH - filled)}] {number}/{total} {step.describe()} ...")

    def finished(self, entry) -> None:
        filled = self.WIDTH * self.number // max(self.total, 1)
        outcome = "done" if entry.reason is None else f"FAILED: {entry.reason}"
        self._print(f"[{'#' * filled}{'.' * (self.WIDTH - filled)}] {self.number}/{self.total} "
                    f"{outcome} (at {entry.simulated:.1f} s simulated; goal gap {entry.distance.gap})")
