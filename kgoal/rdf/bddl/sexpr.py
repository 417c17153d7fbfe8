"""A small s-expression reader for BDDL, keeping the line of every atom and list.

BDDL is Lisp-like text: `(`, `)`, atoms separated by white space, `;` comments to the end of
the line. The reader is ours (a few dozen lines) so that an error names the file and line, and
so that kgoal does not run the `bddl` package's own parser, which prints and raises bare
exceptions.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from pathlib import Path

from kgoal.model.errors import KGoalError
from kgoal.model.limits import MAX_NESTING


class BddlError(KGoalError):
    """A BDDL file kgoal cannot import: malformed, or saying what kgoal cannot express."""

    def __init__(self, message: str, *, file: str | Path | None, line: int | None = None):
        self.line = line
        super().__init__(message, file=file)


class NotExpressible(BddlError):
    """The file uses a construct kgoal cannot state exactly; `construct` names it."""

    def __init__(self, construct: str, line: int, why: str, file: str | Path | None,
                 section: str = "goal"):
        self.construct = construct
        self.section = section
        super().__init__(f"({construct} ...) at {section} line {line} is not expressible: {why}",
                         file=file, line=line)


@dataclass(frozen=True)
class Atom:
    text: str
    line: int


@dataclass(frozen=True)
class SList:
    items: tuple[Atom | SList, ...]
    line: int

    @property
    def head(self) -> str | None:
        """The first item's text when it is an atom (the operator or predicate)."""
        return self.items[0].text if self.items and isinstance(self.items[0], Atom) else None


Expr = Atom | SList
_TOKEN = re.compile(r";[^\n]*|\(|\)|[^\s();]+|\s+")


def read_sexpr(text: str, file: str | Path | None = None) -> SList:
    """The one top-level list of `text`; a BddlError naming the line of an unbalanced
    parenthesis, of text outside it, or of lists nested deeper than the shapes a goal file may
    nest (MAX_NESTING: what is read here is walked recursively, and written as nested shapes)."""
    stack: list[tuple[list[Expr], int]] = []
    done: SList | None = None
    line = 1
    for match in _TOKEN.finditer(text):
        token = match.group()
        if token[0] in " \t\r\n\f\v" or token[0] == ";":
            line += token.count("\n")
            continue
        if done is not None:
            raise BddlError(f"text after the closing parenthesis of the problem at line {line}",
                            file=file, line=line)
        if token == "(":
            if len(stack) >= MAX_NESTING:
                raise BddlError(f"lists nest more than {MAX_NESTING} deep at line {line}",
                                file=file, line=line)
            stack.append(([], line))
        elif token == ")":
            if not stack:
                raise BddlError(f"unbalanced ')' at line {line}", file=file, line=line)
            items, start = stack.pop()
            node = SList(tuple(items), start)
            if stack:
                stack[-1][0].append(node)
            else:
                done = node
        elif not stack:
            raise BddlError(f"{token!r} outside any parenthesis at line {line}", file=file, line=line)
        else:
            stack[-1][0].append(Atom(token, line))
    if stack:
        start = stack[-1][1]
        raise BddlError(f"the '(' at line {start} is never closed", file=file, line=start)
    if done is None:
        raise BddlError("holds no s-expression (an empty file?)", file=file)
    return done
