"""A search that stops at its budget says so: not `unreachable` as a proof, exit 1, no `verified`.

Many interacting variations over twenty cups finish or stop within a small time budget; a
budget of states or of time reached is reported as "gave up after N states: not proven
unreachable", distinct from a proof, in the Python API, the JSON and the text.
"""

from __future__ import annotations

import json
import random
import time
from decimal import Decimal

import pytest
from helpers import GOALS, KITCHEN_ENV, run_cli
from test_planning import _cups, _goal

from kgoal.model.terms import KG
from kgoal.planning.planner import PlanStatus, plan
from kgoal.planning.results import TIMEOUT
from kgoal.variations.algebra import closed

BUDGET = 0.5  # seconds
SLACK = 10.0  # seconds past the budget that would mean the search ignored it (a loaded machine)


@pytest.mark.parametrize("variations", [5, 10])
def test_many_interacting_variations_over_twenty_cups_stop_within_the_budget(knowledge, variations):
    rng = random.Random(3)
    env = _cups(knowledge, [str(Decimal(rng.randint(0, 20)) / 100) for _ in range(20)])
    wanted = [(KG.Cup, [(KG.contentLevel, closed("0.27", "0.29"))])] * (variations - 1)
    doc = _goal(knowledge, *wanted, (KG.Cup, [(KG.contentLevel, closed("0", "0"))]))
    start = time.monotonic()
    result = plan(env, doc, knowledge, timeout=BUDGET)
    assert time.monotonic() - start < BUDGET + SLACK
    if result.status is PlanStatus.PLANNED:
        assert result.verified is True and result.proven is None
    else:
        assert result.gave_up and result.proven is False and result.verified is None
        assert "not proven unreachable" in result.explanation


def test_a_budget_of_states_is_not_a_proof(knowledge, kitchen):
    from kgoal.rdf.goals import read_goal

    result = plan(kitchen, read_goal(GOALS / "interval.ttl", knowledge), knowledge, max_expansions=0)
    assert result.status is PlanStatus.UNREACHABLE and result.gave_up
    assert result.explanation.startswith("gave up after 1 state at its budget of 0 expanded states: "
                                         "not proven unreachable")


def test_the_command_line_says_it_gave_up_and_exits_1():
    code, out, _ = run_cli("plan", "--json", "--timeout", "1e-9", KITCHEN_ENV, GOALS / "interval.ttl")
    data = json.loads(out)
    assert code == 1 and data["status"] == "unreachable" and data["proven"] is False
    assert "verified" not in data and "not proven unreachable" in data["explanation"]
    code, out, _ = run_cli("plan", "--timeout", "1e-9", KITCHEN_ENV, GOALS / "interval.ttl")
    assert code == 1 and out.startswith("no plan found: gave up after") and "unreachable:" not in out


def test_a_proof_is_marked_proven():
    code, out, _ = run_cli("plan", "--json", KITCHEN_ENV, GOALS / "empty.ttl")
    data = json.loads(out)
    assert code == 1 and data["proven"] is True and "verified" not in data


@pytest.mark.parametrize("value", ["0", "-1", "nan"])
def test_a_timeout_that_is_not_a_positive_number_is_refused(value):
    code, out, err = run_cli("plan", "--timeout", value, KITCHEN_ENV, GOALS / "interval.ttl")
    assert code == 2 and out == "" and "timeout" in err and err.count("\n") == 1


def test_the_default_timeout_is_the_planners():
    from kgoal.cli.plan import DEFAULT_TIMEOUT

    assert float(DEFAULT_TIMEOUT) == TIMEOUT
