"""A mutation fuzzer over the example files, for every command that reads files (issue 16).

Hypothesis mutates one input of a command that works (a number made hostile, a line dropped or
repeated, a term swapped for another, the file cut short, bytes that are not UTF-8, brackets
nested deep) and runs the CLI in-process. Whatever the mutant, the command keeps the contract:
exit 0, 1 or 2, no traceback or exception name on stderr, at most 3 lines of it, and an answer
within CALL_SECONDS. The budget is fixed and small for CI (derandomised, so every run tries the
same mutants); KGOAL_FUZZ_SCALE=10 tries ten times as many, by hand.

`run` and `sweep` are left out: they read their files through the same readers as `plan`, and
a simulation per mutant would cost minutes.
"""

from __future__ import annotations

import os
import re
import signal
from collections import Counter
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pytest
from helpers import GOALS, KITCHEN_ENV, ROOT, run_cli
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from PIL import Image
from test_hostile import NOISE

SCALE = int(os.environ.get("KGOAL_FUZZ_SCALE", "1"))
CALL_SECONDS = 30
POUR = ROOT / "examples" / "demonstrations" / "pour"
CAMERA_DIR = ROOT / "examples" / "demonstrations" / "camera"
QUERY = ROOT / "queries" / "skills_changing.rq"

HOSTILE_NUMBERS = ["1e999999999", "-1e999999999", "1e308", "1e-999999999", "9" * 5000, "0." + "1" * 60,
                   "NaN", "INF", "-0", "x", '"x"', '"1"^^<http://www.w3.org/2001/XMLSchema#integer>',
                   '"maybe"^^<http://www.w3.org/2001/XMLSchema#boolean>', "-1", "0", "2", "1.5", "true",
                   "kg:Nothing", "_:b0", "( )", "[ ]"]
TERMS = ["kg:hasEntity", "kg:location", "kg:reference", "kg:pose", "kg:contentLevel", "kg:isOpen",
         "kg:Environment", "kg:Goal", "sh:not", "sh:node", "sh:or", "sh:and", "sh:in", "sh:path",
         "sh:minCount", "sh:qualifiedValueShape", "sh:qualifiedMinCount", "sh:sparql", "sh:class",
         "sh:hasValue", "a", "rdf:type", "env:B", "env:FrontTable", "ex:Goal", "ex:Bowlish", "<>"]
NUMBER = re.compile(r"(?<![\w.:#-])-?\d+(\.\d+)?([eE][-+]?\d+)?(?![\w.])")
TERM = re.compile(r"\b(kg|sh|env|ex|rdf|rdfs):\w+|\ba\b")


class TooSlow(BaseException):
    """Raised in the command by the alarm: not an Exception, so kgoal's handler cannot eat it."""


def _alarm(signum, frame):
    raise TooSlow


@st.composite
def mutated(draw, text: str) -> str | bytes:
    """`text` with one to three mutations."""
    for _ in range(draw(st.integers(1, 3))):
        kind = draw(st.sampled_from(["number", "term", "drop", "repeat", "cut", "bytes", "nest",
                                     "swap", "char"]))
        text = MUTATIONS[kind](draw, text)
        if isinstance(text, bytes):
            return text
    return text


def _nth(draw, pattern: re.Pattern, text: str) -> re.Match | None:
    found = list(pattern.finditer(text))
    return draw(st.sampled_from(found)) if found else None


def _number(draw, text):
    match = _nth(draw, NUMBER, text)
    if match is None:
        return text
    return text[:match.start()] + draw(st.sampled_from(HOSTILE_NUMBERS)) + text[match.end():]


def _term(draw, text):
    match = _nth(draw, TERM, text)
    if match is None:
        return text
    return text[:match.start()] + draw(st.sampled_from(TERMS + HOSTILE_NUMBERS[:4])) + text[match.end():]


def _lines(draw, text):
    lines = text.splitlines(keepends=True)
    return lines, draw(st.integers(0, max(len(lines) - 1, 0)))


def _drop(draw, text):
    lines, i = _lines(draw, text)
    return "".join(lines[:i] + lines[i + 1:])


def _repeat(draw, text):
    lines, i = _lines(draw, text)
    return "".join(lines[:i + 1] + lines[i:])


def _swap(draw, text):
    lines, i = _lines(draw, text)
    j = draw(st.integers(0, max(len(lines) - 1, 0)))
    if lines:
        lines[i], lines[j] = lines[j], lines[i]
    return "".join(lines)


def _cut(draw, text):
    return text[:draw(st.integers(0, len(text)))]


def _bytes(draw, text):
    data = text.encode("utf-8")
    at = draw(st.integers(0, len(data)))
    return data[:at] + draw(st.binary(min_size=1, max_size=8)) + data[at:]


def _nest(draw, text):
    depth = draw(st.sampled_from([70, 1000, 5000]))
    at = draw(st.integers(0, len(text)))
    opening, closing = draw(st.sampled_from([("[ sh:not ", " ]"), ("( ", " )"), ("{ ", " }"), ("[ ", " ]")]))
    return text[:at] + opening * depth + closing * depth + text[at:]


def _char(draw, text):
    at = draw(st.integers(0, len(text)))
    return text[:at] + draw(st.sampled_from(list(";.,[]()<>\"'\\#@^_:{}\x00\u2028") + ["\n"])) + text[at:]


MUTATIONS = {"number": _number, "term": _term, "drop": _drop, "repeat": _repeat, "cut": _cut,
             "bytes": _bytes, "nest": _nest, "swap": _swap, "char": _char}


@dataclass(frozen=True)
class Target:
    """A command and the one input file of it that is mutated."""

    name: str
    original: Path
    argv: Callable[[Path, Path], tuple]  # (mutant, folder) -> argv
    examples: int


def _recording(folder: Path) -> Path:
    recording = folder / "recording"
    if not recording.exists():
        recording.mkdir()
        for i in range(2):
            Image.fromarray(np.full((480, 640, 3), 255, np.uint8)).save(recording / f"frame_{i}.png")
    return recording


TARGETS = [
    Target("check GOAL", GOALS / "interval.ttl", lambda m, d: ("check", KITCHEN_ENV, m), 120),
    Target("check GOAL (zone)", GOALS / "zone.ttl", lambda m, d: ("check", KITCHEN_ENV, m), 60),
    Target("check ENV", KITCHEN_ENV, lambda m, d: ("check", m, GOALS / "two_cups.ttl"), 120),
    Target("check --engine pyshacl", GOALS / "union.ttl",
           lambda m, d: ("check", KITCHEN_ENV, m, "--engine", "pyshacl"), 30),
    Target("plan GOAL", GOALS / "carton_open_cup_filled.ttl", lambda m, d: ("plan", KITCHEN_ENV, m), 40),
    Target("plan ENV", KITCHEN_ENV, lambda m, d: ("plan", m, GOALS / "interval.ttl"), 40),
    Target("learn POST", POUR / "after.ttl", lambda m, d: (
        "learn", POUR / "before.ttl", m, "--answers", POUR / "answers.yaml", "-o", d / "goal.ttl"), 60),
    Target("learn --answers", POUR / "answers.yaml", lambda m, d: (
        "learn", POUR / "before.ttl", POUR / "after.ttl", "--answers", m, "-o", d / "goal.ttl"), 60),
    Target("query QUERY", QUERY, lambda m, d: ("query", m, KITCHEN_ENV), 60),
    Target("query DATA", KITCHEN_ENV, lambda m, d: ("query", QUERY, m), 40),
    Target("observe --camera", CAMERA_DIR / "camera.yaml", lambda m, d: (
        "observe", _recording(d), "--camera", m, "--markers", CAMERA_DIR / "markers.ttl",
        "-o", d / "b.ttl", d / "a.ttl"), 30),
    Target("observe --markers", CAMERA_DIR / "markers.ttl", lambda m, d: (
        "observe", _recording(d), "--camera", CAMERA_DIR / "camera.yaml", "--markers", m,
        "-o", d / "b.ttl", d / "a.ttl"), 30),
]


def breaches(code: int, err: str) -> list[str]:
    """The fuzzer's contract: exit 0, 1 or 2; no traceback or exception name; <= 3 lines."""
    problems = []
    if code not in (0, 1, 2):
        problems.append(f"exit {code}")
    if NOISE.search(err):
        problems.append("stderr names an exception or a traceback")
    if len(err.strip().splitlines()) > 3:
        problems.append(f"{len(err.strip().splitlines())} lines of stderr")
    return problems


@pytest.mark.parametrize("target", TARGETS, ids=[t.name for t in TARGETS])
def test_a_mutant_input_keeps_the_contract(target, tmp_path_factory):
    folder = tmp_path_factory.mktemp("fuzz")
    original = target.original.read_text(encoding="utf-8")
    mutant_file = folder / target.original.name
    tried = []

    @settings(max_examples=target.examples * SCALE, deadline=None, derandomize=True, database=None,
              suppress_health_check=list(HealthCheck))
    @given(mutated(original))
    def keeps_the_contract(mutant):
        if isinstance(mutant, bytes):
            mutant_file.write_bytes(mutant)
        else:
            mutant_file.write_text(mutant, encoding="utf-8")
        previous = signal.signal(signal.SIGALRM, _alarm)
        signal.alarm(CALL_SECONDS)
        try:
            code, _, err = run_cli(*target.argv(mutant_file, folder))
        except TooSlow:
            code, err = -1, f"no answer within {CALL_SECONDS} s"
        finally:
            signal.alarm(0)
            signal.signal(signal.SIGALRM, previous)
        tried.append(code)
        assert breaches(code, err) == [], err

    keeps_the_contract()
    print(f"{target.name}: {len(tried)} mutants, exit codes {dict(sorted(Counter(tried).items()))}")
    assert len(tried) >= target.examples * SCALE // 2  # the budget was spent on real mutants
