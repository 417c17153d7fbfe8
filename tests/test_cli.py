"""The command line's shape: commands from one registry, help that imports no library, usage
errors as one sentence."""

from __future__ import annotations

import subprocess
import sys

import pytest
from helpers import run_cli

from kgoal.cli.app import COMMANDS


def test_kgoal_help_builds_every_command_without_importing_the_library():
    script = ("import sys\nfrom kgoal.cli import main\nmain(['--help'])\n"
              "print(sorted(m for m in ('rdflib', 'pyoxigraph', 'pyshacl', 'pybullet') if m in sys.modules))")
    done = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, check=True)
    assert done.stdout.splitlines()[-1] == "[]"
    for command in COMMANDS:
        assert f"    {command.NAME} " in done.stdout


@pytest.mark.parametrize("command", [c.NAME for c in COMMANDS])
def test_each_command_has_help(command):
    code, out, _ = run_cli(command, "--help")
    assert code == 0 and out.startswith(f"usage: kgoal {command}")


@pytest.mark.parametrize("argv, words", [
    (["check", "--engine", "fast", "a.ttl", "b.ttl"], "unknown engine 'fast'; choose one of native, pyshacl"),
    (["query", "--format", "xml"], "unknown format 'xml'; choose one of table, csv, json"),
    (["store", "copy", "folder"], "argument action: invalid choice: 'copy'"),
    (["frobnicate"], "invalid choice: 'frobnicate'"),
    ([], "the following arguments are required: COMMAND"),
])
def test_a_usage_error_is_one_sentence_naming_the_help(argv, words):
    code, out, err = run_cli(*argv)
    assert code == 2 and out == "" and err.count("\n") == 1
    assert err.startswith("kgoal: ") and words in err and "--help)" in err
