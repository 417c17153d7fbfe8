"""`kgoal query`: SPARQL 1.1 over the ontology, the skill shapes and any data files.

The data (environments, goals, traces, any Turtle) is loaded with the ontology into one
in-memory Oxigraph store, so the concept hierarchy and the skills are always there to join
with. A query is a file or the name of a query shipped for users in `queries/` (the wheel carries
it as `kgoal/queries/`); the queries kgoal runs itself stay in `kgoal/rdf/queries/`, out of
`kgoal query --list`. Values given with `--bind name=value` are substituted for the query's
variables by the engine (SEP-0007), never pasted into its text.
"""

from __future__ import annotations

import csv
import io
import json
import re
from dataclasses import dataclass
from pathlib import Path

import pyoxigraph as ox

from kgoal.model.errors import InputFileError, KGoalError
from kgoal.model.files import read_bytes, read_text
from kgoal.model.knowledge import Knowledge, short
from kgoal.model.resources import data_dir
from kgoal.rdf.sparql_guard import bounded
from kgoal.rdf.turtle import _kind, _syntax_error, rdf_format

PREFIXES = {
    "kg": "https://w3id.org/kgoal#", "rdf": "http://www.w3.org/1999/02/22-rdf-syntax-ns#",
    "rdfs": "http://www.w3.org/2000/01/rdf-schema#", "owl": "http://www.w3.org/2002/07/owl#",
    "sh": "http://www.w3.org/ns/shacl#", "xsd": "http://www.w3.org/2001/XMLSchema#",
}
FORMATS = ("table", "csv", "json")


class QueryError(KGoalError):
    """A query that does not parse, a binding that is not a term, or a query that failed."""


@dataclass(frozen=True)
class QueryText:
    text: str
    source: str


def shipped_folder() -> Path:
    """Where the queries shipped for users are: `queries/`, installed or in a checkout."""
    return data_dir("queries")


def shipped() -> dict[str, str]:
    """Name -> first comment line of every query shipped with kgoal."""
    out = {}
    for path in sorted(shipped_folder().glob("*.rq")):
        first = path.read_text(encoding="utf-8").splitlines()[0]
        out[path.stem] = first.lstrip("# ").strip()
    return out


def query_text(name_or_path: str) -> QueryText:
    path = Path(name_or_path)
    if path.suffix == ".rq" and path.exists() or path.is_file():
        text = read_text(path, "a query file")
        bounded(text, str(path))  # sizes and nesting an engine evaluates without crashing
        return QueryText(text, str(path))
    stored = shipped_folder() / f"{name_or_path}.rq"
    if stored.is_file():
        return QueryText(stored.read_text(encoding="utf-8"), str(stored))
    raise InputFileError(f"is neither a query file nor a shipped query ({', '.join(shipped())})",
                         file=name_or_path)


def load(knowledge: Knowledge, data: list[str | Path]) -> ox.Store:
    """The ontology, the skill shapes and the data files in one in-memory store."""
    store = ox.Store()
    for path in (*knowledge.sources, data_dir("shapes") / "skills.ttl", *data):
        content = read_bytes(path)
        try:
            store.load(content, format=rdf_format(path), base_iri=Path(path).resolve().as_uri())
        except SyntaxError as exc:
            raise _syntax_error(exc, path, _kind(rdf_format(path))) from None
    return store


def binding(text: str) -> tuple[ox.Variable, object]:
    """`name=value`: a prefixed name or <IRI>, a number, true/false, or any other text."""
    name, sep, value = text.partition("=")
    if not sep or not re.fullmatch(r"[A-Za-z_][A-Za-z0-9_]*", name):
        raise QueryError(f"--bind {text!r} is not NAME=VALUE")
    value = value.strip()
    if value.startswith("<") and value.endswith(">"):
        try:
            term = ox.NamedNode(value[1:-1])
        except ValueError as exc:
            raise QueryError(f"--bind {text!r}: {value} is not an absolute IRI ({exc})") from None
    elif re.fullmatch(r"[A-Za-z][\w-]*:[\w.-]*", value) and value.split(":")[0] in PREFIXES:
        prefix, local = value.split(":", 1)
        term = ox.NamedNode(PREFIXES[prefix] + local)
    elif re.fullmatch(r"[+-]?\d+", value):
        term = ox.Literal(value, datatype=ox.NamedNode(PREFIXES["xsd"] + "integer"))
    elif re.fullmatch(r"[+-]?\d*\.\d+", value):
        term = ox.Literal(value, datatype=ox.NamedNode(PREFIXES["xsd"] + "decimal"))
    elif value in ("true", "false"):
        term = ox.Literal(value, datatype=ox.NamedNode(PREFIXES["xsd"] + "boolean"))
    else:
        term = ox.Literal(value)
    return ox.Variable(name), term


def run(query: QueryText, store: ox.Store, bindings: list[str]):
    """The query's result; a `# default: name=value` line in the query binds `name` unless the
    caller does."""
    substitutions = dict(binding(b) for b in re.findall(r"^#\s*default:\s*(\S+)", query.text, re.M))
    substitutions.update(binding(b) for b in bindings)
    try:
        return store.query(query.text, prefixes=PREFIXES, substitutions=substitutions or None)
    except SyntaxError as exc:
        raise QueryError(f"{query.source}: malformed SPARQL: {exc}") from None
    except (OSError, ValueError) as exc:
        raise QueryError(f"{query.source}: the query failed: {exc}") from None


def is_false(result) -> bool:
    """An ASK query that answered no (the command exits 1, as `check` does)."""
    return isinstance(result, ox.QueryBoolean) and not bool(result)


def render(result, form: str) -> str:
    """A local query's result: CONSTRUCT as Turtle, anything else as `render_results` shows it."""
    if isinstance(result, ox.QueryTriples):
        out = io.BytesIO()
        ox.serialize(result, out, format=ox.RdfFormat.TURTLE, prefixes=PREFIXES)
        return out.getvalue().decode("utf-8").rstrip()
    return render_results(as_json(result), form)


def as_json(result) -> dict:
    """SELECT or ASK results in the SPARQL 1.1 JSON results format, as Oxigraph writes it."""
    return json.loads(result.serialize(format=ox.QueryResultsFormat.JSON))


def render_results(results: dict, form: str) -> str:
    """SPARQL 1.1 JSON results as a table, CSV or JSON; ASK as true or false."""
    if "boolean" in results:
        return "true" if results["boolean"] else "false"
    if form == "json":
        return json.dumps(results, indent=2)
    names = results["head"]["vars"]
    bindings = results["results"]["bindings"]
    if form == "csv":
        out = io.StringIO()
        rows = ([b[n]["value"] if n in b else "" for n in names] for b in bindings)
        csv.writer(out).writerows([names, *rows])
        return out.getvalue().rstrip()
    return _table(names, [[_shown(b.get(n)) for n in names] for b in bindings])


def _table(names: list[str], shown: list[list[str]]) -> str:
    widths = [max([len(n), *(len(r[i]) for r in shown)]) for i, n in enumerate(names)]
    lines = ["  ".join(n.ljust(w) for n, w in zip(names, widths, strict=True)).rstrip(),
             "  ".join("-" * w for w in widths)]
    lines += ["  ".join(c.ljust(w) for c, w in zip(r, widths, strict=True)).rstrip() for r in shown]
    lines.append(f"({len(shown)} row{'s' if len(shown) != 1 else ''})")
    return "\n".join(lines)


def _shown(term: dict | None) -> str:
    if term is None:
        return ""
    if term["type"] == "uri":
        return short(term["value"])
    if term["type"] == "bnode":
        return f"_:{term['value']}"
    return term["value"]
