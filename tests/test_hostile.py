"""Hostile and careless inputs: every one is one sentence on stderr and exit 2 (issue 16).

Each case builds its input from the shipped examples (or the small corpus in
tests/data/hostile/) with one thing broken, runs the CLI in-process, and asserts the contract:
exit 2, exactly one line on stderr starting "kgoal: ", naming no exception and no traceback,
and nothing written. The cases are the ones seen when kgoal was attacked: internal errors shown
as exception names, library noise, wrong answers instead of errors, unbounded work, partial or
destructive writes.
"""

from __future__ import annotations

import os
import re
import stat
import sys
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pytest
from helpers import DATA, GOALS, KITCHEN_ENV, ROOT, run_cli
from PIL import Image

CORPUS = DATA / "hostile"
DEMO = ROOT / "examples" / "demonstrations"
POUR = DEMO / "pour"
CAMERA = DEMO / "camera" / "camera.yaml"
MAP = DEMO / "camera" / "markers.ttl"
INTERVAL = GOALS / "interval.ttl"
ZONE = GOALS / "zone.ttl"
XSD = "http://www.w3.org/2001/XMLSchema#"
NOISE = re.compile(r"Traceback|\b[A-Z]\w*(Error|Exception|Warning)\b|internal error|pybullet build time")
TARGETED = "ex:Other a sh:NodeShape ; sh:targetClass kg:Cup .\nex:Bowlish a"
SWEEP = ("sweep", KITCHEN_ENV, INTERVAL, "--mode", "check", "--variants", "1")
LEVEL_BOUNDS = "sh:minInclusive 0.28 ; sh:maxInclusive 0.32"
MIN, MAX = LEVEL_BOUNDS.split(" ; ")
UPPER, LOWER = "upper.B.contentLevel", "lower.B.contentLevel"


def contract_breaches(code: int, err: str, expected: int | None = 2) -> list[str]:
    """What is wrong with a command's answer to a bad input (empty: it kept the contract)."""
    lines = err.strip().splitlines()
    problems = []
    if expected is not None and code != expected:
        problems.append(f"exit {code}, not {expected}")
    if code not in (0, 1, 2):
        problems.append(f"exit {code} is not 0, 1 or 2")
    if NOISE.search(err):
        problems.append("stderr names an exception, a traceback or library noise")
    if code == 2 and (len(lines) != 1 or not lines[0].startswith("kgoal: ")):
        problems.append(f"stderr is {len(lines)} lines, not one sentence starting 'kgoal: '")
    return problems


def write(tmp: Path, name: str, content: str | bytes) -> Path:
    path = tmp / name
    path.parent.mkdir(parents=True, exist_ok=True)
    if isinstance(content, bytes):
        path.write_bytes(content)
    else:
        path.write_text(content, encoding="utf-8")
    return path


def goal(tmp: Path, old: str, new: str, base: Path = INTERVAL) -> Path:
    text = base.read_text()
    assert old in text, old
    return write(tmp, "goal.ttl", text.replace(old, new, 1))


def env(tmp: Path, old: str, new: str, base: Path = KITCHEN_ENV, name: str = "env.ttl") -> Path:
    text = base.read_text()
    assert old in text, old
    return write(tmp, name, text.replace(old, new, 1))


def check_goal(old: str, new: str, *extra: str) -> Callable[[Path], tuple]:
    return lambda tmp: ("check", KITCHEN_ENV, goal(tmp, old, new), *extra)


def check_env(old: str, new: str, goal_file: Path = INTERVAL, command: str = "check",
              *extra: str) -> Callable[[Path], tuple]:
    return lambda tmp: (command, env(tmp, old, new), goal_file, *extra)


def learn_with_answers(content: str | bytes) -> Callable[[Path], tuple]:
    return lambda tmp: ("learn", POUR / "before.ttl", POUR / "after.ttl",
                        "--answers", write(tmp, "answers.yaml", content), "-o", tmp / "goal.ttl")


def answers(question: str, answer: str) -> str:
    """The pour's answers with one question's answer replaced."""
    text = (POUR / "answers.yaml").read_text()
    line = re.search(rf"^{re.escape(question)}: .*$", text, re.M)
    assert line is not None, question
    return text[:line.start()] + f"{question}: {answer}" + text[line.end():]


def frames(tmp: Path, count: int = 2, size=(640, 480), csv: str | None = None) -> Path:
    folder = tmp / "recording"
    folder.mkdir(exist_ok=True)
    for i in range(count):
        Image.fromarray(np.full((size[1], size[0], 3), 255, np.uint8)).save(folder / f"frame_{i:03d}.png")
    if csv is not None:
        write(folder, "frames.csv", csv)
    return folder


def observe(recording: Callable[[Path], Path], camera: Callable[[Path], Path] = lambda tmp: CAMERA,
            markers: Path = MAP) -> Callable[[Path], tuple]:
    return lambda tmp: ("observe", recording(tmp), "--camera", camera(tmp), "--markers", markers,
                        "-o", tmp / "before.ttl", tmp / "after.ttl")


def camera(old: str, new: str) -> Callable[[Path], Path]:
    def build(tmp: Path) -> Path:
        text = CAMERA.read_text()
        assert old in text
        return write(tmp, "camera.yaml", text.replace(old, new, 1))
    return build


def nested(depth: int) -> str:
    return "sh:not [ " * depth + "sh:minInclusive 0.28" + " ]" * depth


def unreadable(tmp: Path) -> Path:
    """A file that cannot be read: mode 000, or for root (who reads those) a file whose read
    fails, /proc/self/mem at offset 0."""
    if os.geteuid() == 0:
        return Path("/proc/self/mem")
    path = write(tmp, "locked.ttl", INTERVAL.read_text())
    path.chmod(0)
    return path


@dataclass(frozen=True)
class Case:
    name: str
    argv: Callable[[Path], tuple]
    says: str  # words the sentence must contain


CASES = [
    # --- internal errors that showed as exception names ------------------------------------
    Case("shapes nested 1000 deep", check_goal(LEVEL_BOUNDS, nested(1000)), "nest more than"),
    Case("lists nested 1000 deep", check_goal(
        LEVEL_BOUNDS, "sh:or ( [ " * 1000 + "sh:minInclusive 0.28" + " ] )" * 1000), "nest more than"),
    Case("sh:not cycle", check_goal(
        LEVEL_BOUNDS, "sh:not ex:N1 ] .\nex:N1 sh:not ex:N2 . ex:N2 sh:not ex:N1 .\nex:Z ex:q [ "),
        "contains itself"),
    Case("self-referencing sh:node", check_goal(
        LEVEL_BOUNDS, "sh:node ex:Loop ] .\nex:Loop sh:node ex:Loop .\nex:Z ex:q [ "), "contains itself"),
    Case("bound 1e999999999", check_goal(MAX, f"{MAX[:-5]} 1e999999999"), "too large"),
    Case("bound 1e999999999, pyshacl", check_goal(MAX, f"{MAX[:-5]} 1e999999999", "--engine", "pyshacl"),
         "too large"),
    Case("bound of 5000 digits", check_goal(MAX, f"{MAX[:-5]} {'9' * 5000}"), "too long"),
    Case("bound of 50 significant digits", check_goal(MAX, f"{MAX[:-5]} 0.{'3' * 50}"), "digits"),
    Case("bound 1e-999999999", check_goal(MIN, f"{MIN[:-5]} 1e-999999999"), "too small"),
    Case("sh:minCount \"x\"", check_goal("sh:minCount 1", 'sh:minCount "x"'), "sh:minCount"),
    Case("sh:minCount INF", check_goal("sh:minCount 1", f'sh:minCount "INF"^^<{XSD}integer>'),
         "sh:minCount"),
    Case("sh:minCount -1", check_goal("sh:minCount 1", "sh:minCount -1"), "0 or more"),
    Case("sh:minCount 0.5", check_goal("sh:minCount 1", "sh:minCount 0.5"), "whole number"),
    Case("sh:qualifiedMinCount of 5000 digits", check_goal("sh:qualifiedMinCount 1",
                                                           "sh:qualifiedMinCount " + "1" * 5000),
         "qualifiedMinCount"),
    Case("binary goal file", lambda tmp: ("check", KITCHEN_ENV, CORPUS / "binary.bin"), "binary.bin"),
    Case("binary environment file", lambda tmp: ("check", CORPUS / "binary.bin", INTERVAL), "binary.bin"),
    Case("goal is a folder", lambda tmp: ("check", KITCHEN_ENV, tmp), "is a directory"),
    Case("environment is a folder", lambda tmp: ("plan", tmp, INTERVAL), "is a directory"),
    Case("goal cannot be read", lambda tmp: ("check", KITCHEN_ENV, unreadable(tmp)), "cannot be read"),
    Case("binary --ontology module", lambda tmp: ("check", KITCHEN_ENV, INTERVAL, "--ontology",
                                                  CORPUS / "binary.bin"), "binary.bin"),
    Case("binary query", lambda tmp: ("query", CORPUS / "binary.bin"), "not UTF-8"),
    Case("binary query file .rq", lambda tmp: ("query", write(tmp, "q.rq", b"\xff\xfeSELECT"),
                                               KITCHEN_ENV), "not UTF-8"),
    Case("query of 3000 nested groups", lambda tmp: (
        "query", write(tmp, "q.rq", "SELECT * WHERE " + "{ " * 3000 + "?s ?p ?o" + " }" * 3000),
        KITCHEN_ENV), "nests brackets more than 64 deep"),
    Case("binary query data", lambda tmp: ("query", "skills_changing", CORPUS / "binary.bin"),
         "binary.bin"),
    Case("binary answers", learn_with_answers(b"\xff\xfe\x00kind"), "not UTF-8"),
    Case("answers are a folder", lambda tmp: ("learn", POUR / "before.ttl", POUR / "after.ttl",
                                              "--answers", tmp, "-o", tmp / "goal.ttl"), "directory"),
    Case("answer 1e999999999", learn_with_answers(answers(UPPER, "1e999999999")), "too large"),
    Case("answer -1e999999999", learn_with_answers(answers(LOWER, "'-1e999999999'")), "too large"),
    Case("answer of 5000 digits", learn_with_answers(answers(UPPER, "9" * 5000)), "answers.yaml"),
    Case("answer of 5000 digits quoted", learn_with_answers(answers(UPPER, "'" + "9" * 5000 + "'")),
         "digits"),
    Case("choice of 5000 digits", learn_with_answers(answers("kind.B.contentLevel", "'" + "1" * 5000 + "'")),
         "not allowed"),
    Case("binary camera", observe(lambda tmp: frames(tmp), lambda tmp: CORPUS / "binary.bin"), "not UTF-8"),
    Case("camera is a folder", observe(lambda tmp: frames(tmp), lambda tmp: tmp), "directory"),
    Case("camera width 1e400", observe(lambda tmp: frames(tmp), camera("width: 640", "width: 1.0e+400")),
         "camera"),
    Case("camera width of 5000 digits",
         observe(lambda tmp: frames(tmp), camera("width: 640", "width: " + "9" * 5000)), "camera"),
    Case("query default binding <>", lambda tmp: (
        "query", write(tmp, "q.rq", "# default: p=<>\nSELECT ?p WHERE { }"), KITCHEN_ENV), "absolute IRI"),
    Case("camera NaN focal length", observe(lambda tmp: frames(tmp), camera("fx: 514.6816609222941",
                                                                            "fx: .nan")), "fx"),
    Case("camera infinite position", observe(lambda tmp: frames(tmp), camera("- 1.25", "- .inf")),
         "position"),
    Case("decompression bomb frame", observe(lambda tmp: _bomb(tmp)), "100000 x 100000"),
    Case("frame smaller than the camera's", observe(lambda tmp: frames(tmp, size=(10, 10))), "10 x 10"),
    Case("10x10 depth for 640x480 frames", observe(lambda tmp: frames(
        tmp, 1, csv=f"index,time,image,depth\n0,0.0,frame_000.png,{CORPUS / 'tiny_depth.npy'}\n")),
        "depth frame has shape (10, 10)"),
    Case("binary frames.csv", observe(lambda tmp: _binary_listing(tmp)), "not UTF-8"),
    Case("observe --fps nan", lambda tmp: ("observe", frames(tmp), "--camera", CAMERA, "--markers", MAP,
                                           "--fps", "nan", "-o", tmp / "b.ttl", tmp / "a.ttl"), "--fps"),
    Case("sweep --variants 1e26", lambda tmp: (*SWEEP, "--variants", "9" * 26, "-o", tmp / "s"),
         "--variants"),
    Case("sweep -o a file", lambda tmp: (*SWEEP, "-o", write(tmp, "file", "x")), "it is a file"),
    Case("binary sweep --vary", lambda tmp: (*SWEEP, "--vary", CORPUS / "binary.bin", "-o", tmp / "s"),
         "binary.bin"),
    # --- library noise ---------------------------------------------------------------------
    Case("weird boolean in the environment", check_env(
        "kg:isOpen false", f'kg:isOpen "maybe"^^<{XSD}boolean>', INTERVAL, "check", "--engine", "pyshacl"),
        '"maybe"^^xsd:boolean'),
    Case("ill-typed number in the environment", check_env(
        "kg:contentLevel 0.10", f'kg:contentLevel "lots"^^<{XSD}decimal>'), "not a valid xsd:decimal"),
    Case("position 1e308", check_env("kg:x 0.10", "kg:x 1e308", ZONE), "too large"),
    Case("position 1e308, plan", check_env("kg:x 0.10", "kg:x 1e308", ZONE, "plan"), "too large"),
    Case("content level 1e999999999", check_env("kg:contentLevel 0.10", "kg:contentLevel 1e999999999",
                                                INTERVAL, "plan"), "too large"),
    # --- wrong answers that must be errors -------------------------------------------------
    Case("sh:sparql in a property shape", check_goal(
        "sh:minCount 1 ;", 'sh:minCount 1 ; sh:sparql [ sh:select "SELECT $this WHERE { }" ] ;'),
        "sh:sparql"),
    Case("sh:sparql in a property shape, pyshacl", check_goal(
        "sh:minCount 1 ;", 'sh:minCount 1 ; sh:sparql [ sh:select "SELECT $this WHERE { }" ] ;',
        "--engine", "pyshacl"), "sh:sparql"),
    Case("sh:sparql on the goal node", check_goal(
        "sh:targetClass kg:Environment ;", 'sh:targetClass kg:Environment ; '
        'sh:sparql [ sh:select "SELECT $this WHERE { }" ] ;'), "sh:sparql"),
    Case("sh:maxCount on the kg:hasEntity shape", check_goal(
        "sh:qualifiedMinCount 1", "sh:qualifiedMinCount 1 ; sh:maxCount 3"), "sh:maxCount"),
    Case("a targeted shape beside the goal", check_goal("ex:Bowlish a", TARGETED), "only goals"),
    Case("a targeted shape beside the goal, pyshacl",
         check_goal("ex:Bowlish a", TARGETED, "--engine", "pyshacl"), "only goals"),
    Case("sh:qualifiedValueShape \"x\"", check_goal("sh:qualifiedValueShape ex:Bowlish",
                                                    'sh:qualifiedValueShape "x"'), "literal"),
    Case("sh:qualifiedValueShape naming nothing", check_goal(
        "sh:qualifiedValueShape ex:Bowlish", "sh:qualifiedValueShape ex:Nothing"), "does not describe"),
    Case("sh:node naming nothing", check_goal(LEVEL_BOUNDS, "sh:node ex:Nothing"), "does not describe"),
    Case("location loop, check", check_env("kg:width 1.2 ;", (
        "kg:width 1.2 ; kg:location [ a kg:Location ; kg:reference env:BackTable ; kg:pose [ a kg:Pose ; "
        "kg:x 0.0 ; kg:y 0.0 ; kg:z 0.0 ; kg:qx 0.0 ; kg:qy 0.0 ; kg:qz 0.0 ; kg:qw 1.0 ] ] ;"), ZONE),
        "loop"),
    Case("location loop, plan", check_env("kg:width 1.2 ;", (
        "kg:width 1.2 ; kg:location [ a kg:Location ; kg:reference env:BackTable ; kg:pose [ a kg:Pose ; "
        "kg:x 0.0 ; kg:y 0.0 ; kg:z 0.0 ; kg:qx 0.0 ; kg:qy 0.0 ; kg:qz 0.0 ; kg:qw 1.0 ] ] ;"), ZONE,
        "plan"), "loop"),
    Case("reference to no entity, check", check_env("kg:reference env:BackTable", "kg:reference env:Nowhere",
                                                    ZONE), "not an entity of the environment"),
    Case("reference to no entity, plan", check_env("kg:reference env:BackTable", "kg:reference env:Nowhere",
                                                   ZONE, "plan"), "not an entity of the environment"),
    Case("reference to no entity, run", check_env("kg:reference env:BackTable", "kg:reference env:Nowhere",
                                                  ZONE, "run"), "not an entity of the environment"),
    Case("--environment naming an entity", lambda tmp: (
        "check", KITCHEN_ENV, INTERVAL, "--environment", "https://w3id.org/kgoal/examples/kitchen#B"),
        "is not a kg:Environment"),
    # --- partial or destructive writes -----------------------------------------------------
    Case("learn -o PRE", lambda tmp: ("learn", write(tmp, "pre.ttl", (POUR / "before.ttl").read_text()),
                                      POUR / "after.ttl", "--answers", POUR / "answers.yaml",
                                      "-o", tmp / "pre.ttl"), "is also an input"),
    Case("learn -o a folder", lambda tmp: ("learn", POUR / "before.ttl", POUR / "after.ttl", "--answers",
                                           POUR / "answers.yaml", "-o", tmp), "it is a folder"),
    Case("observe BEFORE = AFTER", lambda tmp: ("observe", frames(tmp), "--camera", CAMERA, "--markers", MAP,
                                                "-o", tmp / "same.ttl", tmp / "same.ttl"), "two outputs"),
    Case("observe AFTER a folder", lambda tmp: ("observe", frames(tmp), "--camera", CAMERA, "--markers", MAP,
                                                "-o", tmp / "before.ttl", tmp), "it is a folder"),
    Case("observe over its marker map", lambda tmp: (
        "observe", frames(tmp), "--camera", CAMERA, "--markers", write(tmp, "map.ttl", MAP.read_text()),
        "-o", tmp / "before.ttl", tmp / "map.ttl"), "is also an input"),
    Case("run over its environment", lambda tmp: (
        "run", write(tmp / "out", "final.ttl", KITCHEN_ENV.read_text()), INTERVAL, "-o", tmp / "out"),
        "is also an input"),
    Case("run --record .avi", lambda tmp: ("run", KITCHEN_ENV, INTERVAL, "-o", tmp / "out",
                                           "--record", tmp / "run.avi"), "use .mp4 or .gif"),
    Case("run --record into a missing folder", lambda tmp: (
        "run", KITCHEN_ENV, INTERVAL, "-o", tmp / "out", "--record", tmp / "no" / "run.mp4"),
        "does not exist"),
]


def _bomb(tmp: Path) -> Path:
    folder = tmp / "recording"
    folder.mkdir()
    (folder / "frame_000.png").write_bytes((CORPUS / "bomb.png").read_bytes())
    return folder


def _binary_listing(tmp: Path) -> Path:
    folder = frames(tmp, 1)
    (folder / "frames.csv").write_bytes(b"index,time,image\n0,0.0,\xff\xfe.png\n")
    return folder


@pytest.mark.parametrize("case", CASES, ids=[c.name for c in CASES])
def test_a_hostile_input_is_one_sentence_and_exit_2(case, tmp_path):
    argv = case.argv(tmp_path)
    before = _snapshot(tmp_path)
    code, _, err = run_cli(*argv)
    assert contract_breaches(code, err) == [], err
    assert case.says in err, err
    assert _snapshot(tmp_path) == before, "a refused command wrote or changed files"


def _snapshot(folder: Path) -> dict[str, bytes]:
    """Every file under `folder` and its content (a refused command must change none)."""
    return {str(p): p.read_bytes() for p in sorted(folder.rglob("*"))
            if p.is_file() and os.access(p, os.R_OK)}


# --- annotations kgoal does not use never fail a check -------------------------------------

ANNOTATIONS = [
    ("ill-typed label on an entity", "rdfs:label \"bowl B\"", f'rdfs:label "x"^^<{XSD}integer>'),
    ("weird boolean label", "rdfs:label \"bowl B\"", f'rdfs:label "maybe"^^<{XSD}boolean>'),
    ("5000-digit label", "rdfs:label \"bowl B\"", f'rdfs:label "{"9" * 5000}"^^<{XSD}integer>'),
    ("huge label", "rdfs:label \"bowl B\"", f'rdfs:label "1e999999999"^^<{XSD}double>'),
]


@pytest.mark.parametrize("engine", ["native", "pyshacl"])
@pytest.mark.parametrize("name,old,new", ANNOTATIONS, ids=[a[0] for a in ANNOTATIONS])
def test_an_annotation_kgoal_does_not_read_never_fails_a_check(name, old, new, engine, tmp_path):
    expected = run_cli("check", KITCHEN_ENV, INTERVAL, "--engine", engine)
    annotated_env = env(tmp_path, old, new)
    annotated_goal = goal(tmp_path, 'rdfs:comment "some', new.replace("rdfs:label", "rdfs:label", 1)
                          + ' ; rdfs:comment "some')
    code, out, err = run_cli("check", annotated_env, annotated_goal, "--engine", engine)
    assert (code, err) == (expected[0], ""), err
    assert out.splitlines()[0] == expected[1].splitlines()[0]


def test_the_contract_check_catches_what_it_should():
    """The assertion helper itself: a traceback, an exception name, two lines, a wrong code."""
    assert contract_breaches(2, "kgoal: x.ttl: is bad\n") == []
    assert contract_breaches(2, "Traceback (most recent call last):\n  ...\n")
    assert contract_breaches(2, "kgoal: internal error: ValueError: x\n")
    assert contract_breaches(2, "warn\nkgoal: bad\n")
    assert contract_breaches(1, "kgoal: bad\n")
    assert contract_breaches(139, "")


# --- outputs: all together, after every path was checked -----------------------------------

def test_write_together_leaves_nothing_when_one_file_fails(tmp_path):
    from kgoal.model.errors import InputFileError
    from kgoal.model.files import write_together

    (tmp_path / "a.txt").write_text("old")
    with pytest.raises(InputFileError, match="cannot be written"):
        write_together({tmp_path / "a.txt": "new", tmp_path / "missing" / "b.txt": "new"})
    assert (tmp_path / "a.txt").read_text() == "old"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a.txt", "missing"] or \
        sorted(p.name for p in tmp_path.iterdir()) == ["a.txt"]


def test_a_learnt_goal_replaces_the_output_atomically_and_keeps_its_mode(tmp_path):
    output = write(tmp_path, "goal.ttl", "old")
    output.chmod(0o644)
    code, _, err = run_cli("learn", POUR / "before.ttl", POUR / "after.ttl", "--answers",
                           POUR / "answers.yaml", "-o", output)
    assert code == 0, err
    assert "kg:Goal" in output.read_text()
    assert stat.S_IMODE(output.stat().st_mode) & 0o444
    assert [p.name for p in tmp_path.iterdir()] == ["goal.ttl"]  # no temporary left behind


def test_learn_with_no_input_to_ask_on_says_so(tmp_path, monkeypatch):
    monkeypatch.setattr(sys, "stdin", None)
    code, _, err = run_cli("learn", POUR / "before.ttl", POUR / "after.ttl", "-o", tmp_path / "g.ttl")
    assert contract_breaches(code, err) == [], err
    assert "--answers" in err and not (tmp_path / "g.ttl").exists()


# --- library noise stays off stderr, --debug shows it ---------------------------------------

def _noisy_command(args):
    import logging
    import warnings

    warnings.warn("a library's RuntimeWarning", RuntimeWarning, stacklevel=1)
    logging.getLogger("imageio_ffmpeg").warning("a library's logged warning")
    return 0


def test_library_warnings_are_kept_off_stderr(monkeypatch):
    import warnings

    from kgoal.cli import check

    monkeypatch.setattr(check, "run", _noisy_command)
    with warnings.catch_warnings(record=True) as shown:
        warnings.simplefilter("always")
        assert run_cli("check", KITCHEN_ENV, INTERVAL)[0] == 0
    assert shown == []


def test_library_logs_are_kept_off_stderr():
    """In a process of its own: pytest's log capture would hide what logging's last resort prints."""
    import subprocess

    script = ("import logging, sys\nfrom kgoal.cli import check, main\n"
              "check.run = lambda args: logging.getLogger('imageio_ffmpeg').warning(\"a library's logged "
              "warning\") or 0\nsys.exit(main(['check', 'x', 'y']))")
    quiet = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, cwd=ROOT)
    loud = subprocess.run([sys.executable, "-c", script.replace("['check'", "['--debug', 'check'")],
                          capture_output=True, text=True, cwd=ROOT)
    assert (quiet.returncode, quiet.stderr) == (0, "")
    assert "a library's logged warning" in loud.stderr


def test_debug_lets_library_warnings_through(monkeypatch):
    from kgoal.cli import check

    monkeypatch.setattr(check, "run", _noisy_command)
    with pytest.warns(RuntimeWarning, match="a library's RuntimeWarning"):
        run_cli("--debug", "check", KITCHEN_ENV, INTERVAL)


# --- the limits themselves -------------------------------------------------------------------

@pytest.mark.parametrize("number,problem", [
    ("0.3", None), ("0", None), ("-12.5", None), ("1e14", None), ("1e-40", None),
    ("1e15", "too large"), ("-1e15", "too large"), ("1e-41", "too small"),
    ("0." + "1" * 41, "digits"), ("NaN", "finite"), ("-Infinity", "finite"),
    ("1e999999999", "too large"),
])
def test_number_limits(number, problem):
    from decimal import Decimal

    from kgoal.model.limits import number_problem

    found = number_problem(Decimal(number))
    assert (found is None) if problem is None else (problem in found), found
