"""What a SPARQL text may ask before any engine sees it: its size, its nesting, its length in
terms, and whether it reaches outside the store (`SERVICE`, `LOAD`).

Oxigraph parses and evaluates recursively: 3 000 nested `{ }`, or about 10 000 chained operators,
triple patterns or BINDs, overflow the stack and kill the process with no message. The bounds
here sit far below those depths (measured: nesting 2 000 and 5 000 chained terms still pass),
so a query within them cannot crash the engine and one beyond them is refused with a sentence.

The scan is lexical but follows the SPARQL grammar's terminals exactly (strings, IRIs, comments),
so a keyword cannot hide in a comment, a string or behind a prefix; it is conservative where a
lexer alone cannot know what a parser will read:
- Oxigraph reads keywords without a word boundary (`SERVICEex:x { }` calls `ex:x`), so a keyword
  anywhere in a bare word or a prefix counts.
- Inside parentheses, `<` after a term may be less-than rather than an IRI; a parser that reads
  it so may then see a string or comment where the lexer saw IRI text, and the two would fall
  out of step. Such an "IRI" is refused when it holds a character that could open a string, a
  comment or a group; its length counts as terms.
Whatever the scan cannot read as SPARQL is refused: the engine would refuse it too.
"""

from __future__ import annotations

import re
import urllib.parse
from dataclasses import dataclass, field

from kgoal.model.errors import KGoalError
from kgoal.model.limits import MAX_NESTING

MAX_BYTES = 1_000_000
MAX_DEPTH = MAX_NESTING  # brackets; Oxigraph's parser segfaults near 3 000
MAX_TERMS = 4_000
FEDERATION = ("SERVICE", "LOAD")


class QueryGuardError(KGoalError):
    """A query or update refused before evaluation."""


class QueryTooComplex(QueryGuardError):
    """Larger, deeper or longer than the engine can evaluate safely."""


class QueryTooLarge(QueryTooComplex):
    """More bytes than the limit (HTTP 413 at the endpoint)."""


class FederationRefused(QueryGuardError):
    """`SERVICE` or `LOAD` towards a source the operator has not allowed."""


@dataclass(frozen=True)
class QueryLimits:
    """The bounds one query or update must keep; the defaults suit any hand-written query."""

    max_bytes: int = MAX_BYTES
    max_depth: int = MAX_DEPTH
    max_terms: int = MAX_TERMS


@dataclass(frozen=True)
class Reach:
    """One `SERVICE` or `LOAD` in a text: the keyword and its target IRI, or None when the
    target is a variable, relative, or not readable from the text alone."""

    keyword: str
    target: str | None
    line: int


@dataclass(frozen=True)
class Inspection:
    depth: int
    terms: int
    reaches: tuple[Reach, ...] = field(default=())


_UCHAR = r"\\u[0-9A-Fa-f]{4}|\\U[0-9A-Fa-f]{8}"
_ECHAR = r"""\\[tbnrf\\"']"""
_LONG1 = rf"'''(?:(?:'|'')?(?:[^'\\]|{_ECHAR}|{_UCHAR}))*'''"
_LONG2 = rf'"""(?:(?:"|"")?(?:[^"\\]|{_ECHAR}|{_UCHAR}))*"""'
_SHORT1 = rf"'(?:[^'\\\n\r]|{_ECHAR}|{_UCHAR})*'"
_SHORT2 = rf'"(?:[^"\\\n\r]|{_ECHAR}|{_UCHAR})*"'
_NAME = r"[^\W\d_](?:[\w.\-\u00B7\u0300-\u036F\u203F\u2040]*[\w\-\u00B7\u0300-\u036F\u203F\u2040])?"
_LOCAL = (r"(?:[\w:\u00B7\u0300-\u036F\u203F\u2040]|%[0-9A-Fa-f]{2}|\\[_~.\-!$&'()*+,;=/?#@%])"
          r"(?:(?:[\w.:\-\u00B7\u0300-\u036F\u203F\u2040]|%[0-9A-Fa-f]{2}|\\[_~.\-!$&'()*+,;=/?#@%])*"
          r"(?:[\w:\-\u00B7\u0300-\u036F\u203F\u2040]|%[0-9A-Fa-f]{2}|\\[_~.\-!$&'()*+,;=/?#@%]))?")
_TOKENS = [
    ("space", r"\s+"),
    ("comment", r"#[^\n\r]*"),
    ("iri", rf"<(?:[^<>\"{{}}|^`\\\x00-\x20]|{_UCHAR})*>"),
    ("string", f"{_LONG1}|{_LONG2}|{_SHORT1}|{_SHORT2}"),
    ("var", r"[?$][\w\u00B7\u0300-\u036F\u203F\u2040]+"),
    ("number", r"[0-9]+\.[0-9]*(?:[eE][+-]?[0-9]+)?|\.[0-9]+(?:[eE][+-]?[0-9]+)?|[0-9]+(?:[eE][+-]?[0-9]+)?"),
    ("blank", r"_:[\w\u00B7\u0300-\u036F\u203F\u2040](?:[\w.\-\u00B7\u0300-\u036F\u203F\u2040]*[\w\-])?"),
    ("word", rf"(?:{_NAME})?:(?:{_LOCAL})?|[^\W\d]\w*"),
    ("lang", r"@[A-Za-z]+(?:-[A-Za-z0-9]+)*(?:--[A-Za-z]+)?"),
    # `<` alone, never `<<`: the next `<` must get its chance to start an IRI, as in a parser.
    ("punct", r"\^\^|<=|>=|!=|&&|\|\||\{\||\|\}|[{}()\[\],;.*/+\-!=<>|^?~]"),
]
_LEXER = re.compile("|".join(f"(?P<{name}>{pattern})" for name, pattern in _TOKENS))
_OPEN, _CLOSE = ("{", "(", "["), ("}", ")", "]")
# After these, `<` starts an operand: an IRI for every parser.
_BEFORE_OPERAND = {"(", ",", "^^", "<=", ">=", "!=", "&&", "||", "=", "<", ">", "+", "-", "*", "/",
                   "!", "|", "^", "DISTINCT"}
# An ambiguous `<…>` holding one of these could put a parser into a string, comment or group.
_UNSAFE_IN_AMBIGUOUS = set("'#()[]")


@dataclass
class _Scan:
    limits: QueryLimits
    strict: bool
    stack: list = field(default_factory=list)  # (bracket, is_data_block)
    depth: int = 0
    terms: int = 0
    reaches: list = field(default_factory=list)
    prefixes: dict = field(default_factory=dict)
    has_base: bool = False


def inspect(text: str, limits: QueryLimits = QueryLimits(), *, default_prefixes=None,
            strict: bool = True) -> Inspection:
    """The text's nesting depth, number of terms and every `SERVICE`/`LOAD` in it; raises
    QueryTooComplex beyond the limits. `strict` (the endpoint) also refuses text the scan cannot
    read and IRIs a parser might read otherwise; without it they are only counted, and the
    engine reports what is malformed."""
    size = len(text.encode("utf-8"))
    if size > limits.max_bytes:
        raise QueryTooLarge(f"the query is {size} bytes long, more than the {limits.max_bytes} accepted")
    scan = _Scan(limits, strict, prefixes=dict(default_prefixes or {}))
    tokens = list(_tokens(text, strict))
    words = [(kind, value, start) for kind, value, start in tokens if kind not in ("space", "comment")]
    for index, (kind, value, start) in enumerate(words):
        previous = words[index - 1] if index else (None, "", 0)
        _step(scan, words, index, kind, value, previous, lambda at=start: _line(text, at))
    return Inspection(scan.depth, scan.terms, tuple(scan.reaches))


def _tokens(text: str, strict: bool):
    """(kind, text, offset) of each token; what cannot be read is refused, or read one character
    at a time so that every bracket in it still counts."""
    position = 0
    while position < len(text):
        match = _LEXER.match(text, position)
        if match is not None and match.end() > position:
            yield match.lastgroup, match.group(), position
            position = match.end()
        elif strict:
            raise QueryGuardError(f"malformed SPARQL: {text[position]!r} at line {_line(text, position)} "
                                  "starts no term, string or IRI (or a string or IRI is not closed)")
        else:
            yield "other", text[position], position
            position += 1


def _step(scan: _Scan, words, index, kind, value, previous, line) -> None:
    in_data = bool(scan.stack) and scan.stack[-1][1]
    if not in_data:
        scan.terms += 1
    if value in _OPEN:
        scan.stack.append((value, in_data or _opens_data(words, index)))
        scan.depth = max(scan.depth, len(scan.stack))
        if len(scan.stack) > scan.limits.max_depth:
            raise QueryTooComplex(f"the query nests brackets more than {scan.limits.max_depth} deep "
                                  f"(at line {line()}); flatten it")
    elif value in _CLOSE:
        if not scan.stack or _OPEN[_CLOSE.index(value)] != scan.stack[-1][0]:
            if scan.strict:
                raise QueryGuardError(f"malformed SPARQL: {value!r} at line {line()} closes nothing")
        else:
            scan.stack.pop()
    elif kind == "iri" and not in_data and _ambiguous(scan, previous):
        if scan.strict and _UNSAFE_IN_AMBIGUOUS & set(value):
            raise QueryGuardError(f"the query has {value[:40]!r} right after a term inside parentheses "
                                  f"at line {line()}, which reads as an IRI or as less-than; write "
                                  "the IRI with a prefix, or a space after '<' for less-than")
        scan.terms += len(value)
        scan.depth = max(scan.depth, len(scan.stack) + value.count("(") + value.count("["))
        if scan.depth > scan.limits.max_depth:
            raise QueryTooComplex(f"the query nests brackets more than {scan.limits.max_depth} deep "
                                  f"(at line {line()}); flatten it")
    elif kind in ("word", "lang", "blank"):
        _keywords(scan, words, index, value, line)
    if scan.terms > scan.limits.max_terms:
        raise QueryTooComplex(f"the query has more than {scan.limits.max_terms} terms outside its "
                              "data blocks; split it or move constants into VALUES")


def _opens_data(words, index) -> bool:
    """A `{` of INSERT DATA / DELETE DATA or of VALUES: ground terms only, no expressions."""
    if words[index][1] != "{" or index == 0:
        return False
    before = [w[1].upper() for w in words[max(0, index - 2):index]]
    if before[-2:] in (["INSERT", "DATA"], ["DELETE", "DATA"]):
        return True
    back = index - 1
    if words[back][1] == ")":
        while back > 0 and words[back][1] != "(":
            back -= 1
            if words[back][0] != "var" and words[back][1] != "(":
                return False
    return back > 0 and words[back - 1][1].upper() == "VALUES" and (
        words[back][0] == "var" or words[back][1] == "(")


def _ambiguous(scan: _Scan, previous) -> bool:
    """`<` right after a term inside parentheses: less-than to a parser reading an expression."""
    return bool(scan.stack) and scan.stack[-1][0] == "(" and previous[1].upper() not in _BEFORE_OPERAND


def _keywords(scan: _Scan, words, index, value, line) -> None:
    upper = value.upper()
    if upper == "BASE":
        scan.has_base = True
    if upper == "PREFIX" and index + 2 < len(words) and words[index + 2][0] == "iri":
        scan.prefixes[words[index + 1][1].rstrip(":")] = _unescape(words[index + 2][1][1:-1])
    head, colon, local = value.partition(":")
    checked = head if colon and re.fullmatch(r"[A-Za-z0-9_.:%\\-]*", local) else value
    for keyword in FEDERATION:
        if keyword in checked.upper():
            exact = upper == keyword
            scan.reaches.append(Reach(keyword, _target(scan, words, index) if exact else None, line()))


def _target(scan: _Scan, words, index) -> str | None:
    """The absolute IRI a SERVICE or LOAD names, or None when the text alone does not fix it."""
    following = [w for w in words[index + 1:index + 3]]
    if following and following[0][1].upper() == "SILENT":
        following = following[1:]
    if not following:
        return None
    kind, value, _ = following[0]
    if kind == "iri":
        iri = _unescape(value[1:-1])
    elif kind == "word" and ":" in value:
        prefix, _, local = value.partition(":")
        if prefix not in scan.prefixes:
            return None
        iri = scan.prefixes[prefix] + re.sub(r"\\(.)", r"\1", local)
    else:
        return None
    parts = urllib.parse.urlsplit(iri)
    return iri if parts.scheme and not scan.has_base else None


def _unescape(text: str) -> str:
    return re.sub(r"\\u([0-9A-Fa-f]{4})|\\U([0-9A-Fa-f]{8})",
                  lambda m: chr(int(m.group(1) or m.group(2), 16)), text)


def _line(text: str, position: int) -> int:
    return text.count("\n", 0, position) + 1


def check(text: str, limits: QueryLimits = QueryLimits(), *,
          allowed: dict[str, tuple[str, ...]] | None = None, default_prefixes=None) -> Inspection:
    """`inspect`, then refuse every SERVICE or LOAD whose target is not under a prefix the
    operator allowed for that keyword (`allowed` maps "SERVICE"/"LOAD" to IRI prefixes)."""
    found = inspect(text, limits, default_prefixes=default_prefixes)
    for reach in found.reaches:
        prefixes = (allowed or {}).get(reach.keyword, ())
        if reach.target is None or not any(under(reach.target, p) for p in prefixes):
            option = f"--allow-{reach.keyword.lower()}"
            where = f" {reach.target}" if reach.target else ""
            raise FederationRefused(f"{reach.keyword}{where} (line {reach.line}) is refused: this endpoint "
                                    f"reaches no other source unless its operator allows it with {option} "
                                    "PREFIX (and then only absolute IRIs under that prefix)")
    return found


def under(iri: str, prefix: str) -> bool:
    """Is `iri` on the same scheme and host as `prefix`, below its path, with no user part and
    no dot segments that would climb out of it?"""
    target, base = urllib.parse.urlsplit(iri), urllib.parse.urlsplit(prefix)
    if "@" in target.netloc or target.scheme.lower() != base.scheme.lower():
        return False
    segments = urllib.parse.unquote(target.path).split("/")
    if "." in segments or ".." in segments or "\\" in target.path:
        return False
    return target.netloc.lower() == base.netloc.lower() and target.path.startswith(base.path)


def bounded(text: str, source: str, limits: QueryLimits = QueryLimits()) -> Inspection:
    """`kgoal query`'s check of its own query file: size, nesting and length only, in one
    sentence naming the file."""
    try:
        return inspect(text, limits, strict=False)
    except QueryGuardError as exc:
        raise type(exc)(exc.detail, file=source) from None
