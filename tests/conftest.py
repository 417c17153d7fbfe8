"""Shared fixtures: the ontology, the bundled kitchen, and a helper to run the CLI in-process."""

from __future__ import annotations

import contextlib
import io
from pathlib import Path

import pytest

from kgoal.cli import main
from kgoal.environment import read_environment
from kgoal.knowledge import load_knowledge

ROOT = Path(__file__).resolve().parent.parent
KITCHEN = ROOT / "examples" / "kitchen"
KITCHEN_ENV = KITCHEN / "kitchen.ttl"
GOALS = KITCHEN / "goals"
DATA = Path(__file__).resolve().parent / "data"
ENV_NS = "https://w3id.org/kgoal/examples/kitchen#"


@pytest.fixture(scope="session")
def knowledge():
    return load_knowledge()


@pytest.fixture(scope="session")
def kitchen(knowledge):
    return read_environment(KITCHEN_ENV, knowledge)


def run_cli(*argv: str) -> tuple[int, str, str]:
    """Run `kgoal ARGV` in this process; returns (exit code, stdout, stderr)."""
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        code = main([str(a) for a in argv])
    return code, out.getvalue(), err.getvalue()
