"""What the default planner does with a problem outside its fragment: ask Kairos, and say so.

`fragment.outside_joint` names what the joint search does not model; for such a problem its
answer would miss plans or prove too much. Kairos (the `kairos` strategy) plans it instead, and
its answer is returned when it decides: unsolvability proven with every skill encoded, or a
verified plan (unless the joint search, asked for a cheaper one only, finds one: Kairos
satisfices). When it cannot decide (it leaves a skill out, refuses a precondition, or is not
installed), the joint search still looks, and its plan is returned verified but not claimed
cheapest; its failure is never a proof. With neither a plan nor Kairos, the planner says it
cannot decide in one sentence rather than answer "unreachable".
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import replace
from decimal import Decimal

from kgoal.model.errors import KGoalError
from kgoal.planning.kairos import EXTRA, KairosMissing, OutsideFragment, kairos_plan
from kgoal.planning.results import PlanRequest, PlanResult, PlanStatus

SHOWN_REASONS = 3  # reasons a fallback sentence names at most


def fall_back(request: PlanRequest, reasons: tuple[str, ...],
              search: Callable[[PlanRequest, Decimal | None], PlanResult]) -> PlanResult:
    """The answer to a problem outside the joint fragment (`reasons`); `search(request,
    ceiling)` is the joint search itself, looking only for plans cheaper than `ceiling`."""
    outside = ("outside the joint planner's fragment (" + "; ".join(reasons[:SHOWN_REASONS])
               + (f"; and {len(reasons) - SHOWN_REASONS} more" if len(reasons) > SHOWN_REASONS else "")
               + ")")
    missing = False
    try:
        kairos = kairos_plan(request)
    except KairosMissing:
        kairos, missing, why_not = None, True, "Kairos is not installed"
    except OutsideFragment as exc:
        kairos, why_not = None, f"Kairos cannot encode it either: {exc.detail}"
    else:
        why_not = f"Kairos did not decide: {kairos.explanation}"
        decided = (kairos.status is PlanStatus.PLANNED and kairos.verified) \
            or (kairos.status is PlanStatus.UNREACHABLE and kairos.proven)
        if kairos.status is PlanStatus.UNREACHABLE and decided:
            return replace(kairos, strategy="joint", planner="kairos",
                           fallback=f"{outside}: decided by Kairos instead")
        if decided:
            # Kairos satisfices: the joint search may know a cheaper plan, and looks only below
            # the cost of Kairos's
            cheaper = search(request, kairos.cost)
            if cheaper.status is PlanStatus.PLANNED and cheaper.cost < kairos.cost:
                return replace(cheaper, planner="joint", fallback=(
                    f"{outside}: Kairos's plan costs {kairos.cost}, the joint search found this "
                    "cheaper one, verified, not proven the cheapest"))
            return replace(kairos, strategy="joint", planner="kairos",
                           fallback=f"{outside}: planned by Kairos instead")
    joint = search(request, None)
    if joint.status is PlanStatus.PLANNED:
        return replace(joint, planner="joint", fallback=(
            f"{outside}; {why_not}: the joint planner's plan, verified, not proven the cheapest"))
    if missing:
        raise KGoalError(f"the problem is {outside} and the joint search found no plan, which "
                         f"proves nothing; deciding it needs Kairos: {EXTRA.split(': ', 1)[1]}")
    explanation = "; ".join(p for p in (kairos.explanation if kairos else why_not,
                                        joint.explanation) if p)
    return PlanResult(PlanStatus.UNREACHABLE, metric=request.metric, explanation=explanation,
                      expanded=joint.expanded, proven=False, planner="joint",
                      fallback=f"{outside}; no plan found, none proven impossible")
