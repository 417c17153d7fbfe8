"""`check --json` stays bounded on a big environment: the closest candidates explained, the rest
counted by kind of failure; `--all-reasons` gives every candidate."""

from __future__ import annotations

import json

import pytest
from helpers import GOALS, run_cli

CUPS, TABLES = 400, 600  # 1 000 entities: 400 candidates, 600 excluded by concept

PREFIXES = ("@prefix kg: <https://w3id.org/kgoal#> .\n"
            "@prefix env: <https://w3id.org/kgoal/examples/kitchen#> .\n")


def _kitchen(path):
    """CUPS cups whose levels all miss [0.28, 0.32] (every third one 0.08 L too full, the rest
    0.09 L or more too empty), and TABLES tables."""
    lines = [PREFIXES, "env:Kitchen a kg:Environment ."]
    for i in range(CUPS):
        level = "0.40" if i % 3 == 0 else f"0.{10 + i % 10:02d}"
        lines.append(f"env:Kitchen kg:hasEntity env:C{i} . env:C{i} a kg:Cup ; "
                     f"kg:contentVolume 0.5 ; kg:contentLevel {level} .")
    for i in range(TABLES):
        lines.append(f"env:Kitchen kg:hasEntity env:T{i} . env:T{i} a kg:Table .")
    path.write_text("\n".join(lines) + "\n")
    return path


@pytest.fixture(scope="module")
def big_kitchen(tmp_path_factory):
    return _kitchen(tmp_path_factory.mktemp("big") / "kitchen.ttl")


def _unmatched(data):
    (variation,) = data["reasons"]["reasons"]
    assert variation["kind"] == "Unmatched"
    return variation["reasons"]


def test_json_explains_the_closest_candidates_and_counts_the_rest(big_kitchen):
    code, out, err = run_cli("check", "--json", big_kitchen, GOALS / "interval.ttl")
    assert code == 1 and err == ""
    reasons = _unmatched(json.loads(out))
    kinds = [r["kind"] for r in reasons]
    assert kinds == ["Instance", "Instance", "Instance", "Excluded", "Omitted"]
    # the closest first: 0.40 is 0.08 above the interval, 0.19 is 0.09 below it
    assert [r["reasons"][-1].get("distance") for r in reasons[:3]] == ["-0.08", "-0.08", "-0.08"]
    excluded, omitted = reasons[3], reasons[4]
    assert excluded["count"] == TABLES and len(excluded["value"]) == 3
    assert omitted["count"] == CUPS - 3
    assert omitted["failures"] == {"Property contentLevel": CUPS - 3}
    assert "397 more candidates" in omitted["message"]
    assert len(out) < 20_000


@pytest.mark.parametrize("flag", ["--all-reasons", "--verbose"])
def test_all_reasons_explains_every_candidate(big_kitchen, flag):
    code, out, _ = run_cli("check", "--json", flag, big_kitchen, GOALS / "interval.ttl")
    assert code == 1
    reasons = _unmatched(json.loads(out))
    assert sum(r["kind"] == "Instance" for r in reasons) == CUPS
    assert len([r for r in reasons if r["kind"] == "Excluded"][0]["value"]) == TABLES
    assert not [r for r in reasons if r["kind"] == "Omitted"]


def test_text_and_json_show_the_same_candidates(big_kitchen):
    _, text, _ = run_cli("check", big_kitchen, GOALS / "interval.ttl")
    _, out, _ = run_cli("check", "--json", big_kitchen, GOALS / "interval.ttl")
    shown = [r["entity"].rsplit("#", 1)[1] for r in _unmatched(json.loads(out))[:3]]
    assert [line.strip(" -:") for line in text.splitlines() if line.startswith("    - ")] == shown
    assert "... and 397 more candidates" in text
