"""Files as kgoal reads and writes them: clear errors naming the file, atomic writes."""

from __future__ import annotations

import os
import tempfile
from pathlib import Path

from rdflib import Graph

from kgoal.model.errors import InputFileError
from kgoal.model.limits import MAX_FILE_BYTES


def read_bytes(path: str | Path, kind: str = "a Turtle file") -> bytes:
    """The file's content, or an InputFileError naming it; a file past MAX_FILE_BYTES is refused
    before it is read. `kind` says what the file should have been ("is a directory, not ...")."""
    try:
        with open(path, "rb") as handle:
            size = os.fstat(handle.fileno()).st_size
            if size > MAX_FILE_BYTES:
                raise InputFileError(f"is {size / 2**20:.0f} MB; kgoal reads files of at most "
                                     f"{MAX_FILE_BYTES // 2**20} MB", file=path)
            return handle.read(MAX_FILE_BYTES + 1)
    except FileNotFoundError:
        raise InputFileError("no such file", file=path) from None
    except IsADirectoryError:
        raise InputFileError(f"is a directory, not {kind}", file=path) from None
    except OSError as exc:
        raise InputFileError(f"cannot be read ({exc.strerror})", file=path) from None


def read_text(path: str | Path, kind: str = "a text file") -> str:
    """The file's content as UTF-8 text; an InputFileError naming the file and the first byte
    that is not UTF-8 (a binary file given by mistake)."""
    return decode_text(read_bytes(path, kind), path)


def decode_text(data: bytes, path: str | Path) -> str:
    """`data` read from `path` as UTF-8 text, or an InputFileError saying where it is not."""
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise InputFileError(f"is not UTF-8 text (byte 0x{data[exc.start]:02x} at offset {exc.start})",
                             file=path) from None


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
