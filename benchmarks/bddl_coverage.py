"""How many of BEHAVIOR-1K's 1,016 activity goals kgoal expresses exactly, and what stops the rest.

Run by hand (not a test; about two minutes here):

    .venv/bin/python benchmarks/bddl_coverage.py [--limit N] [--list]

For every `activity_definitions/*/problem0.bddl` of the installed bddl 3.6.0 package, the importer
(`kgoal import bddl`) either writes the three files or refuses with the construct named. For every
expressed goal, two scenes are checked by three judges (kgoal.check.bddl):

* BDDL     - bddl's own meaning of the goal over the scene (kgoal.rdf.bddl.semantics), the oracle
* pyshacl  - plain pyshacl on the environment and goal graphs (no inference), the baseline
* kgoal    - kgoal's native check, where kgoal's goal reader takes the file (the table after the
             coverage counts the forms it still refuses)

and the scenes are the `:init` (it must not meet the goal unless BDDL says it does) and the goal
scene in which every goal literal was made true (witnesses: see kgoal.rdf.bddl.semantics), which
must meet it. "Expressed exactly" counts the goals where every verdict agrees with BDDL's and the
goal scene meets the goal. Check times are per scene and per activity (its two scenes), median and
max, pyshacl and kgoal on the same graphs (kgoal's includes reading the environment graph against
the ontology).
"""

from __future__ import annotations

import argparse
import collections
import platform
import statistics
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from kgoal.check.bddl import Outcome, check_activity  # noqa: E402
from kgoal.rdf.bddl.synsets import activity_files  # noqa: E402


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--limit", type=int, default=None, help="only the first N activities")
    parser.add_argument("--list", action="store_true", help="name the activities in each row")
    args = parser.parse_args()
    files = activity_files()[: args.limit]
    began = time.perf_counter()
    results = [check_activity(f) for f in files]
    wall = time.perf_counter() - began
    total = len(results)
    expressed = [r for r in results if r.outcome is Outcome.EXPRESSED]
    exact = [r for r in expressed if r.sound]
    unmet = [r for r in expressed if not r.witness.bddl or not r.goal_scene_held]
    disagree = [r for r in expressed if r.witness.bddl and r.goal_scene_held
                and not (r.init.agree and r.witness.agree)]
    refused = collections.Counter(r.construct for r in results if r.outcome is Outcome.REFUSED)
    malformed = [r for r in results if r.outcome is Outcome.MALFORMED]

    def pct(n: int) -> str:
        return f"{n} | {100 * n / total:.1f} %"

    def names(rs) -> str:
        return ", ".join(r.name for r in rs) if args.list else ""

    print(f"machine: {platform.machine()}, {platform.python_version()}, {total} activities, "
          f"{wall:.0f} s in all\n")
    print("| outcome | activities | share | names |")
    print("| --- | ---: | ---: | --- |")
    print(f"| expressed exactly (all verdicts agree with BDDL, goal scene meets the goal) | {pct(len(exact))} | "
          f"{names(exact)[:0]} |")
    print(f"| expressed, but no goal scene found in kgoal's model (one location per entity, none relative to itself) | "
          f"{pct(len(unmet))} | {', '.join(r.name for r in unmet)} |")
    print(f"| expressed, a verdict disagrees with BDDL | {pct(len(disagree))} | "
          f"{', '.join(r.name for r in disagree)} |")
    for construct, count in refused.most_common():
        rs = [r for r in results if r.outcome is Outcome.REFUSED and r.construct == construct]
        name, _, section = construct.partition(" in the ")
        where = f" in the :{section}" if section else ""
        print(f"| refused: ({name} ...){where} | {pct(count)} | {names(rs)} |")
    print(f"| refused: malformed file | {pct(len(malformed))} | {', '.join(r.name for r in malformed)} |")

    reasons = collections.Counter(_reason(r.message) for r in results if r.outcome is Outcome.REFUSED)
    print("\n| why refused | activities |\n| --- | ---: |")
    for why, count in reasons.most_common():
        print(f"| {why} | {count} |")

    reads = [r for r in expressed if r.kgoal_reads]
    agree = [r for r in reads if r.init.kgoal == r.init.bddl and r.witness.kgoal == r.witness.bddl]
    unheld = [r for r in reads if not r.goal_scene_held]
    print(f"\nkgoal reads and checks {len(reads)} of the {len(expressed)} expressed goals, agreeing "
          f"with BDDL on {len(agree)}; on {len(unheld)} more kgoal's model cannot hold the goal scene "
          f"({', '.join(r.name for r in unheld)}), and agrees with BDDL on the :init of "
          f"{sum(r.init.kgoal == r.init.bddl for r in unheld)} of them.")
    checked = [(r.name, s) for r in reads for s in (r.init, r.witness) if s.kgoal is not None]
    differ = [name for name, s in checked if s.kgoal != s.pyshacl]
    print(f"pyshacl's verdict equals kgoal's on {len(checked) - len(differ)} of the {len(checked)} "
          f"scenes kgoal checks ({', '.join(sorted(set(differ))) or 'no activity differs'})")
    print(f"init scenes BDDL says meet their goal: {sum(r.init.bddl for r in expressed)}")
    kgoal_refusals = collections.Counter(_reason(r.kgoal_refusal) for r in expressed if r.kgoal_refusal)
    print("\n| why kgoal's reader refuses an expressed goal today | goals |\n| --- | ---: |")
    for why, count in kgoal_refusals.most_common():
        print(f"| {why} | {count} |")

    scenes = [s for r in expressed for s in (r.init, r.witness)]
    shacl = [s.pyshacl_seconds * 1000 for s in scenes]
    native = [s.kgoal_seconds * 1000 for s in scenes if s.kgoal_seconds is not None]
    native_shacl = [s.pyshacl_seconds * 1000 for s in scenes if s.kgoal_seconds is not None]
    print("\n| check time (per scene unless said) | count | median ms | max ms |\n| --- | ---: | ---: | ---: |")
    print(f"| pyshacl, every expressed goal (baseline) | {len(shacl)} | {statistics.median(shacl):.1f} | "
          f"{max(shacl):.1f} |")
    if native:
        print(f"| pyshacl, the goals kgoal checks | {len(native_shacl)} | "
              f"{statistics.median(native_shacl):.1f} | {max(native_shacl):.1f} |")
        print(f"| kgoal native, the same goals | {len(native)} | {statistics.median(native):.1f} | "
              f"{max(native):.1f} |")
        both = [r for r in reads if r.init.kgoal_seconds is not None and r.witness.kgoal_seconds is not None]
        for judge, seconds in (("pyshacl", "pyshacl_seconds"), ("kgoal native", "kgoal_seconds")):
            per = [1000 * (getattr(r.init, seconds) + getattr(r.witness, seconds)) for r in both]
            print(f"| {judge}, per activity (its two scenes) | {len(per)} | {statistics.median(per):.1f} | "
                  f"{max(per):.1f} |")
        ratio = statistics.median(native_shacl) / statistics.median(native)
        print(f"\nmedian pyshacl / kgoal on the goals kgoal checks: {ratio:.1f}x")


def _reason(message: str) -> str:
    """A refusal's reason with names and numbers left out, so alike reasons count together."""
    import re

    why = message.split("is not expressible: ", 1)[-1]
    if ": " in why and "is not expressible" not in message:
        why = why.split(": ", 1)[-1]
    why = re.sub(r"\([a-z_]+ [^()]*\)", "(...)", why)
    why = re.sub(r"[A-Za-z_\-]+(__[a-z_]+)*\.n\.\d+(_\d+)?", "S", why)
    why = re.sub(r"\d+", "N", why)
    return why[:150]


if __name__ == "__main__":
    main()
