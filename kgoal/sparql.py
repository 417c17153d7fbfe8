"""`kgoal query`: SPARQL 1.1 over the ontology, the skill shapes and any data files.

The data (environments, goals, traces, any Turtle) is loaded with the ontology into one
in-memory Oxigraph store, so the concept hierarchy and the skills are always there to join
with. A query is a file or the name of a query shipped in `kgoal/queries/`. Values given with
`--bind name=value` are substituted for the query's variables by the engine (SEP-0007), never
pasted into its text.
"""

from __future__ import annotations

import csv
import io
import json
import re
from dataclasses import dataclass
from pathlib import Path

import pyoxigraph as ox

from kgoal.errors import InputFileError, KGoalError
from kgoal.knowledge import Knowledge, short
from kgoal.queries import _FOLDER as SHIPPED
from kgoal.rdfio import _kind, _syntax_error, rdf_format, read_bytes
from kgoal.resources import data_dir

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


def shipped() -> dict[str, str]:
    """Name -> first comment line of every query shipped with kgoal."""
    out = {}
    for path in sorted(SHIPPED.glob("*.rq")):
        first = path.read_text(encoding="utf-8").splitlines()[0]
        out[path.stem] = first.lstrip("# ").strip()
    return out


def query_text(name_or_path: str) -> QueryText:
    path = Path(name_or_path)
    if path.suffix == ".rq" and path.exists() or path.is_file():
        return QueryText(read_bytes(path).decode("utf-8"), str(path))
    stored = SHIPPED / f"{name_or_path}.rq"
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
        term = ox.NamedNode(value[1:-1])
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
    if isinstance(result, ox.QueryBoolean):
        return "true" if bool(result) else "false"
    if isinstance(result, ox.QueryTriples):
        out = io.BytesIO()
        ox.serialize(result, out, format=ox.RdfFormat.TURTLE, prefixes=PREFIXES)
        return out.getvalue().decode("utf-8").rstrip()
    names = [v.value for v in result.variables]
    rows = [[row[n] for n in names] for row in result]
    if form == "json":
        return json.dumps({"head": {"vars": names},
                           "results": {"bindings": [{n: json_term(t) for n, t in zip(names, row, strict=True)
                                                     if t is not None} for row in rows]}}, indent=2)
    if form == "csv":
        out = io.StringIO()
        writer = csv.writer(out)
        writer.writerow(names)
        writer.writerows([["" if t is None else t.value for t in row] for row in rows])
        return out.getvalue().rstrip()
    return _table(names, [[_short(t) for t in row] for row in rows])


def render_results(results: dict, form: str) -> str:
    """SPARQL 1.1 JSON results (from a store) as a table, CSV or JSON."""
    if "boolean" in results:
        return "true" if results["boolean"] else "false"
    if form == "json":
        return json.dumps(results, indent=2)
    names = results["head"]["vars"]
    rows = [[b.get(n, {}).get("value", "") for n in names] for b in results["results"]["bindings"]]
    if form == "csv":
        out = io.StringIO()
        csv.writer(out).writerows([names, *rows])
        return out.getvalue().rstrip()
    return _table(names, [[short(c) if "://" in c else c for c in r] for r in rows])


def _table(names: list[str], shown: list[list[str]]) -> str:
    widths = [max([len(n), *(len(r[i]) for r in shown)]) for i, n in enumerate(names)]
    lines = ["  ".join(n.ljust(w) for n, w in zip(names, widths, strict=True)).rstrip(),
             "  ".join("-" * w for w in widths)]
    lines += ["  ".join(c.ljust(w) for c, w in zip(r, widths, strict=True)).rstrip() for r in shown]
    lines.append(f"({len(shown)} row{'s' if len(shown) != 1 else ''})")
    return "\n".join(lines)


def _short(term) -> str:
    if term is None:
        return ""
    if isinstance(term, ox.NamedNode):
        return short(term.value)
    if isinstance(term, ox.BlankNode):
        return f"_:{term.value}"
    return term.value


def json_term(term) -> dict:
    """A term in the SPARQL 1.1 JSON results format."""
    if isinstance(term, ox.NamedNode):
        return {"type": "uri", "value": term.value}
    if isinstance(term, ox.BlankNode):
        return {"type": "bnode", "value": term.value}
    out = {"type": "literal", "value": term.value}
    if term.language:
        out["xml:lang"] = term.language
    elif term.datatype.value != PREFIXES["xsd"] + "string":
        out["datatype"] = term.datatype.value
    return out
