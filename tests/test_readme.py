"""The README's two quick-start commands, piece by piece, so they cannot rot."""

from __future__ import annotations

import re
import shlex

from helpers import ROOT, run_cli


def quick_start(name: str) -> str:
    text = (ROOT / "README.md").read_text()
    match = re.search(rf"<!-- quick-start:{name} -->\s*```sh\n(.+?)\n```", text, re.S)
    assert match, f"README has no quick-start:{name} block"
    return match.group(1).strip()


def pieces(command: str) -> list[list[str]]:
    return [shlex.split(part) for part in command.split("&&")]


def test_main_command_sets_up_and_runs_the_kitchen(tmp_path):
    setup, install, run = pieces(quick_start("main"))
    assert setup == ["python3", "-m", "venv", ".venv"]
    assert install[:2] == [".venv/bin/pip", "install"] and install[-1] == "." and "-e" in install
    assert run[0] == ".venv/bin/kgoal" and run[1] == "run"
    code, out, err = run_cli(*run[1:2], *(ROOT / p for p in run[2:]), "-o", tmp_path)
    assert code == 0, err
    assert "1. open M" in err and "2. pour 0.18 L from M into B" in err  # the plan, as it starts
    assert out.startswith("SATISFIED: goal reached after 2 skills")
    assert (tmp_path / "final.ttl").is_file() and (tmp_path / "trace.json").is_file()


def test_test_command_is_what_ci_runs():
    setup, install, test = pieces(quick_start("test"))
    assert setup == ["python3", "-m", "venv", ".venv"]
    assert install[-1] == ".[test]"
    assert test[:3] == [".venv/bin/python", "-m", "pytest"]
    ci = (ROOT / ".ci" / "run").read_text()
    assert "quick-start:test" in ci and "bash -c" in ci


def test_console_script_is_declared():
    assert 'kgoal = "kgoal.cli:main"' in (ROOT / "pyproject.toml").read_text()


def test_python_example_runs(monkeypatch):
    text = (ROOT / "README.md").read_text()
    block = re.search(r"## Python\n.*?```python\n(.+?)\n```", text, re.S)
    assert block, "README has no Python example"
    monkeypatch.chdir(ROOT)
    names: dict = {}
    exec(compile(block.group(1), "README.md", "exec"), names)
    result = names["result"]
    assert result.satisfied is True and len(result.assignment) == 2 and result.reasons.holds
