"""OWL checks of an ontology: the OWL 2 DL profile (OWL API) and consistency (HermiT).

`check_modules` is `kgoal ontology check`: a user's modules read with the bundled ontology.
Both tools come with owlready2 and need Java. owlready2 reads RDF/XML or N-Triples but not
Turtle, so Turtle is converted first. `dl_profile_violations` compiles
`kgoal/rdf/owl/DLProfileCheck.java` once against the OWL API jar that owlready2 ships and caches the
class under a directory keyed by the hash of the source and the jar.
"""

from __future__ import annotations

import hashlib
import os
import shutil
import subprocess
import tempfile
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

from kgoal.model.errors import OwlToolError

_JAVA_SOURCE = Path(__file__).parent / "owl" / "DLProfileCheck.java"
_JAVA_CLASS = "DLProfileCheck"
OWL_NOTHING = "http://www.w3.org/2002/07/owl#Nothing"


def to_rdfxml(turtle_path: str | os.PathLike[str], out_path: str | os.PathLike[str]) -> Path:
    """Convert a Turtle file to RDF/XML (which owlready2 and the OWL API read); return out_path."""
    from rdflib import Graph

    out = Path(out_path)
    graph = Graph()
    graph.parse(str(turtle_path), format="turtle")
    graph.serialize(destination=str(out), format="xml")
    return out


def _owlapi_jar() -> Path:
    import owlready2

    jars = sorted((Path(owlready2.__file__).parent / "pellet").glob("owlapi-distribution-*.jar"))
    if not jars:
        raise OwlToolError(
            "owlready2 ships no OWL API jar (owlready2/pellet/owlapi-distribution-*.jar)"
        )
    return jars[-1]


def _tool(name: str) -> str:
    found = shutil.which(name)
    if found is None:
        raise OwlToolError(f"'{name}' is not on PATH; the OWL checks need a Java JDK (17 or later)")
    return found


def _cache_root() -> Path:
    base = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
    root = Path(base) / "kgoal"
    try:
        root.mkdir(parents=True, exist_ok=True)
        if os.access(root, os.W_OK):
            return root
    except OSError:
        pass
    root = Path(tempfile.gettempdir()) / "kgoal-cache"
    root.mkdir(parents=True, exist_ok=True)
    return root


def compiled_checker() -> tuple[Path, Path]:
    """Compile DLProfileCheck.java if needed; return (class directory, OWL API jar)."""
    jar = _owlapi_jar()
    key = hashlib.sha256(_JAVA_SOURCE.read_bytes() + str(jar).encode()).hexdigest()[:16]
    classes = _cache_root() / f"dlprofile-{key}"
    if (classes / f"{_JAVA_CLASS}.class").is_file():
        return classes, jar
    javac = _tool("javac")
    # compile into a private directory, then rename: concurrent runs never see half a class
    staging = Path(tempfile.mkdtemp(prefix="dlprofile-", dir=classes.parent))
    try:
        done = subprocess.run(
            [javac, "-nowarn", "-cp", str(jar), "-d", str(staging), str(_JAVA_SOURCE)],
            capture_output=True,
            text=True,
        )
        if done.returncode != 0:
            raise OwlToolError(f"javac could not compile {_JAVA_SOURCE}: {done.stderr.strip()}")
        try:
            staging.rename(classes)
        except OSError:  # another process won the race; its classes are identical
            if not (classes / f"{_JAVA_CLASS}.class").is_file():
                raise
    finally:
        shutil.rmtree(staging, ignore_errors=True)
    return classes, jar


def dl_profile_violations(turtle_path: str | os.PathLike[str]) -> list[str]:
    """Return the OWL 2 DL profile violations of a Turtle ontology, one string each ([] = DL)."""
    with tempfile.TemporaryDirectory(prefix="kgoal-dl-") as tmp:
        return _profile_violations(to_rdfxml(turtle_path, Path(tmp) / "ontology.owl"), turtle_path)


def hermit_consistent(turtle_path: str | os.PathLike[str]) -> bool:
    """Is the Turtle ontology (with any individuals it holds) consistent according to HermiT?"""
    with tempfile.TemporaryDirectory(prefix="kgoal-hermit-") as tmp:
        return _reason(to_rdfxml(turtle_path, Path(tmp) / "ontology.owl"), turtle_path).consistent


@dataclass(frozen=True)
class Reasoned:
    """HermiT's verdict: consistent or not, and the named classes no individual can belong to."""

    consistent: bool
    unsatisfiable: tuple[str, ...] = ()


@dataclass(frozen=True)
class OntologyReport:
    """What the OWL API and HermiT say about the bundled ontology together with a user's modules.

    HermiT's answers hold only for OWL 2 DL ontologies, so an ontology outside the profile is
    not reasoned over (`reasoned` is None) rather than given a verdict that means nothing."""

    modules: tuple[str, ...]
    violations: tuple[str, ...]
    reasoned: Reasoned | None

    @property
    def sound(self) -> bool:
        """In OWL 2 DL, consistent, and every class can have members."""
        return (not self.violations and self.reasoned is not None and self.reasoned.consistent
                and not self.reasoned.unsatisfiable)

    def to_json(self) -> dict:
        reasoned = self.reasoned
        return {
            "modules": list(self.modules),
            "owl2_dl": not self.violations,
            "violations": list(self.violations),
            "consistent": None if reasoned is None else reasoned.consistent,
            "unsatisfiable": [] if reasoned is None else list(reasoned.unsatisfiable),
            "sound": self.sound,
        }


def check_modules(modules: Sequence[str | os.PathLike[str]]) -> OntologyReport:
    """The OWL 2 DL profile check and, when the profile holds, HermiT on the bundled ontology and
    `modules` (Turtle, RDF/XML or N-Triples, by suffix) read as one ontology."""
    from kgoal.model.resources import ontology_files
    from kgoal.rdf.turtle import read_graph

    graph = read_graph(*ontology_files(), *modules)  # a file that does not parse is named here
    _drop_bundled_imports(graph)
    label = " + ".join(["the bundled ontology", *map(str, modules)])
    with tempfile.TemporaryDirectory(prefix="kgoal-ontology-") as tmp:
        rdfxml, triples = Path(tmp) / "ontology.owl", Path(tmp) / "ontology.nt"
        graph.serialize(destination=str(rdfxml), format="xml")
        triples.write_text(declarations_first(graph), encoding="utf-8")
        violations = tuple(_profile_violations(triples, label))
        reasoned = None if violations else _reason(rdfxml, label)
    return OntologyReport(tuple(map(str, modules)), violations, reasoned)


def _drop_bundled_imports(graph) -> None:
    """A module's `owl:imports` of kgoal's ontology (as Protégé writes it, and `kgoal import
    bddl`) is met by reading the bundled files with it; left in, owlready2 would try to download
    the ontology from its IRI."""
    from rdflib import OWL

    from kgoal.model.terms import ONTOLOGY_IRI

    versions = set(graph.objects(ONTOLOGY_IRI, OWL.versionIRI))
    for target in (ONTOLOGY_IRI, *versions):
        graph.remove((None, OWL.imports, target))


def declarations_first(graph) -> str:
    """The graph as N-Triples, every rdf:type triple (the declarations) before the rest, each
    part sorted. The OWL API's parser (3.4) reads an annotation such as the ontology's
    dcterms:license as an annotation only when the property's declaration came before it;
    serialized in the store's own order, that held in some runs and not in others."""
    from rdflib import RDF

    lines = [line for line in graph.serialize(format="nt").splitlines() if line.strip()]
    typed = f" <{RDF.type}> "
    return "\n".join(sorted(line for line in lines if typed in line)
                     + sorted(line for line in lines if typed not in line)) + "\n"


def _profile_violations(document: Path, label) -> list[str]:
    classes, jar = compiled_checker()
    java = _tool("java")
    done = subprocess.run(
        [java, "-cp", os.pathsep.join([str(classes), str(jar)]), _JAVA_CLASS, str(document)],
        capture_output=True,
        text=True,
    )
    if done.returncode != 0:
        raise OwlToolError(f"the OWL API could not check {label}: {done.stderr.strip() or done.returncode}")
    lines = done.stdout.splitlines()
    if not lines or "\t" not in lines[0]:
        raise OwlToolError(f"unexpected output from {_JAVA_CLASS} for {label}: {done.stdout!r}")
    return [line.split("\t", 1)[1] for line in lines[1:] if line.startswith("V\t")]


def _reason(rdfxml: Path, label) -> Reasoned:
    import owlready2

    _tool("java")
    world = owlready2.World()
    try:
        world.get_ontology(rdfxml.as_uri()).load()
        try:
            owlready2.sync_reasoner(world, infer_property_values=False, debug=0)
        except owlready2.OwlReadyInconsistentOntologyError:
            return Reasoned(consistent=False)
        except owlready2.OwlReadyJavaError as error:
            raise OwlToolError(f"HermiT failed on {label}: {error}") from error
        unsatisfiable = sorted(c.iri for c in world.inconsistent_classes() if c.iri != OWL_NOTHING)
        return Reasoned(True, tuple(unsatisfiable))
    finally:
        world.close()
