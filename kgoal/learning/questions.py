"""Questions and the two ways to answer them: a terminal, or a file keyed by question id.

A question has a stable id (`kind.B.contentLevel`), so an answers file does not depend on the
order questions come in, and a wrong or missing answer fails naming the question and what it
accepts.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from decimal import Decimal, InvalidOperation
from pathlib import Path
from typing import Any, TextIO

from kgoal.model.errors import KGoalError
from kgoal.model.files import read_text
from kgoal.model.limits import number_problem
from kgoal.model.values import show_literal


class AnswerError(KGoalError):
    """An answer that does not fit its question, an unknown question id, or a missing answer."""


class LearningAborted(KGoalError):
    """The user quit (q or end of input); nothing is written."""


@dataclass(frozen=True)
class Question:
    """`kind` is choice (one of `choices`), multi (several), number or yesno."""

    id: str
    text: str
    kind: str
    choices: tuple[tuple[str, str], ...] = ()
    default: Any = None
    help: str = ""

    def allowed(self) -> str:
        if self.kind in ("choice", "multi"):
            keys = ", ".join(k for k, _ in self.choices)
            return f"one of {keys}" if self.kind == "choice" else f"a list of {keys}"
        return "a number" if self.kind == "number" else "yes or no"

    def parse(self, raw: Any) -> Any:
        """The answer as a value; AnswerError naming the question if it does not fit."""
        keys = [k for k, _ in self.choices]
        if self.kind == "choice":
            value = str(raw).strip()
            if _is_choice_number(value, keys):
                return keys[int(value) - 1]
            if value not in keys:
                raise AnswerError(f"question {self.id}: {show_literal(raw)} is not allowed; "
                                  f"answer {self.allowed()}")
            return value
        if self.kind == "multi":
            items = raw if isinstance(raw, list) else [p for p in str(raw).replace(",", " ").split() if p]
            out = []
            for item in items:
                item = str(item).strip()
                if _is_choice_number(item, keys):
                    item = keys[int(item) - 1]
                if item not in keys:
                    raise AnswerError(f"question {self.id}: {show_literal(item)} is not allowed; "
                                      f"answer {self.allowed()}")
                out.append(item)
            return list(dict.fromkeys(out))
        if self.kind == "number":
            try:
                number = Decimal(repr(raw)) if isinstance(raw, float) else Decimal(str(raw).strip())
            except InvalidOperation:
                raise AnswerError(f"question {self.id}: {show_literal(raw)} is not a number") from None
            problem = number_problem(number)
            if problem is not None:
                raise AnswerError(f"question {self.id}: {show_literal(str(raw))} {problem}")
            return number
        text = str(raw).strip().lower() if not isinstance(raw, bool) else ("yes" if raw else "no")
        if text in ("y", "yes", "true"):
            return True
        if text in ("n", "no", "false"):
            return False
        raise AnswerError(f"question {self.id}: {show_literal(raw)} is not allowed; answer yes or no")


def _is_choice_number(text: str, keys: list[str]) -> bool:
    """Whether `text` is the number of a choice (1, 2, ...) rather than its name; checked on
    ASCII digits and a short string, since int() refuses other digits and very long numbers."""
    return (text.isascii() and text.isdigit() and len(text) <= 6 and 1 <= int(text) <= len(keys)
            and text not in keys)


@dataclass
class ScriptedAnswers:
    """Answers from a mapping {question id: answer}; `defaults` accepts defaults for the rest."""

    answers: dict[str, Any]
    source: str = "answers"
    defaults: bool = False
    asked: list[str] = field(default_factory=list)

    @staticmethod
    def read(path: str | Path, defaults: bool = False) -> ScriptedAnswers:
        text = read_text(path, "an answers file")
        try:
            if str(path).endswith(".json"):
                data = json.loads(text)
            else:
                import yaml

                data = yaml.safe_load(text)
        except Exception as exc:  # json and yaml raise their own error types
            raise AnswerError(f"is not valid {'JSON' if str(path).endswith('.json') else 'YAML'}: "
                              f"{str(exc).splitlines()[0]}", file=path) from None
        if not isinstance(data, dict):
            raise AnswerError("must map question ids to answers", file=path)
        return ScriptedAnswers({str(k): v for k, v in data.items()}, str(path), defaults)

    def keeps(self, question: Question, assumption: str) -> bool:
        """An assumption stands unless the file answers the question it replaces."""
        return question.id not in self.answers

    def ask(self, question: Question) -> Any:
        self.asked.append(question.id)
        if question.id not in self.answers:
            if self.defaults and question.default is not None:
                return question.default
            raise AnswerError(f"{self.source}: no answer for question {question.id} "
                              f"({question.text}); answer {question.allowed()}")
        try:
            return question.parse(self.answers[question.id])
        except AnswerError as exc:
            raise AnswerError(f"{self.source}: {exc.detail}") from None

    def check_all_used(self, known: set[str]) -> None:
        unknown = sorted(set(self.answers) - known)
        if unknown:
            raise AnswerError(f"{self.source}: unknown question id {unknown[0]}; this demonstration asks "
                              f"{', '.join(sorted(known))}")


@dataclass
class TerminalAnswers:
    """Numbered choices, defaults in brackets, `?` for help, `q` or end of input to quit; an
    assumption is shown before the question it replaces, and Enter keeps it."""

    input: TextIO
    output: TextIO
    asked: list[str] = field(default_factory=list)

    def keeps(self, question: Question, assumption: str) -> bool:
        """Show the assumption before the question it replaces: Enter keeps it, `c` asks."""
        out = self.output
        out.write(f"\nassumed {question.id}: {assumption}\n")
        while True:
            out.write(f"{question.id}: Enter keeps it, c changes it: ")
            out.flush()
            line = self._line()
            answer = line.strip().lower()
            if not line or answer in ("q", "quit"):
                raise LearningAborted("learning aborted; no goal written")
            if answer in ("", "y", "yes", "k", "keep"):
                return True
            if answer in ("c", "change", "n", "no"):
                return False
            out.write("  answer Enter to keep the assumption or c to change it\n")

    def ask(self, question: Question) -> Any:
        self.asked.append(question.id)
        out = self.output
        out.write(f"\n{question.text}\n")
        for i, (key, label) in enumerate(question.choices, 1):
            out.write(f"  {i}. {label} [{key}]\n")
        default = question.default
        shown = ", ".join(default) if isinstance(default, list) else (
            ("yes" if default else "no") if isinstance(default, bool) else default)
        while True:
            out.write(f"{question.id} [{shown}]: " if default is not None else f"{question.id}: ")
            out.flush()
            line = self._line()
            if not line or line.strip().lower() in ("q", "quit"):
                raise LearningAborted("learning aborted; no goal written")
            line = line.strip()
            if line == "?":
                out.write(f"  {question.help or question.text} Answer {question.allowed()}.\n")
                continue
            if not line and default is not None:
                return default
            try:
                return question.parse(line)
            except AnswerError as exc:
                out.write(f"  {exc.detail}\n")

    def _line(self) -> str:
        """The next answer; "" at the end of input, also when there is no input at all (stdin
        closed, or not text)."""
        if self.input is None or self.input.closed:
            raise LearningAborted("there is no input to read answers from; give --answers FILE")
        try:
            return self.input.readline()
        except (OSError, ValueError, UnicodeDecodeError):
            raise LearningAborted("the answers typed cannot be read as text; give --answers FILE") from None

    def check_all_used(self, known: set[str]) -> None:
        return None
