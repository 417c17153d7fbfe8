"""Files as kgoal reads and writes them: clear errors naming the file, atomic writes."""

from __future__ import annotations

import os
import tempfile
from pathlib import Path

from rdflib import Graph

from kgoal.model.errors import InputFileError


def read_bytes(path: str | Path) -> bytes:
    """The file's content, or an InputFileError naming it."""
    try:
        return Path(path).read_bytes()
    except FileNotFoundError:
        raise InputFileError("no such file", file=path) from None
    except IsADirectoryError:
        raise InputFileError("is a directory, not a Turtle file", file=path) from None
    except OSError as exc:
        raise InputFileError(f"cannot be read ({exc.strerror})", file=path) from None


def write_text_atomically(path: str | Path, text: str) -> None:
    """Write through a temporary file in the same folder and rename, so no half file is left."""
    path = Path(path)
    folder = path.parent if str(path.parent) else Path(".")
    try:
        handle, tmp = tempfile.mkstemp(prefix=f".{path.name}.", dir=folder)
    except OSError as exc:
        raise InputFileError(f"cannot be written ({exc.strerror})", file=path) from None
    try:
        with os.fdopen(handle, "w", encoding="utf-8") as out:
            out.write(text)
        os.chmod(tmp, ordinary_mode())
        os.replace(tmp, path)
    except OSError as exc:
        os.unlink(tmp)
        raise InputFileError(f"cannot be written ({exc.strerror})", file=path) from None


def ordinary_mode() -> int:
    """The permissions a newly created file gets under the umask (mkstemp's are 0600)."""
    mask = os.umask(0)
    os.umask(mask)
    return 0o666 & ~mask


def write_graph(graph: Graph, path: str | Path) -> None:
    """Serialise as Turtle, atomically."""
    write_text_atomically(path, graph.serialize(format="turtle"))
