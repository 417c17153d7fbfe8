"""Files as kgoal reads and writes them: clear errors naming the file, atomic writes."""

from __future__ import annotations

import os
import tempfile
from collections.abc import Iterable, Iterator, Mapping
from contextlib import contextmanager
from pathlib import Path
from typing import BinaryIO

from rdflib import Graph

from kgoal.model.errors import InputFileError
from kgoal.model.limits import MAX_FILE_BYTES


def read_bytes(path: str | Path, kind: str = "a Turtle file") -> bytes:
    """The file's content, or an InputFileError naming it; a file past MAX_FILE_BYTES is refused
    before it is read. `kind` says what the file should have been ("is a directory, not ...")."""
    with _opened(path, kind) as handle:
        return handle.read(MAX_FILE_BYTES + 1)


def checked_input(path: str | Path, kind: str = "a Turtle file") -> Path:
    """The path of a file read_bytes would read, or the same InputFileError: for a file that is
    streamed to its reader (a store's bulk loader) rather than read into memory here."""
    with _opened(path, kind):
        return Path(path)


@contextmanager
def _opened(path: str | Path, kind: str) -> Iterator[BinaryIO]:
    try:
        with open(path, "rb") as handle:
            size = os.fstat(handle.fileno()).st_size
            if size > MAX_FILE_BYTES:
                raise InputFileError(f"is {size / 2**20:.0f} MB; kgoal reads files of at most "
                                     f"{MAX_FILE_BYTES // 2**20} MB", file=path)
            yield handle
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
    write_together({path: text})


def write_together(files: Mapping[str | Path, str | bytes]) -> None:
    """Write several files as one: each goes to a temporary file beside it, and only when all
    are written are they renamed into place, so a failure leaves none of them half-written and
    (short of the renames themselves failing) none of them changed."""
    staged: list[tuple[str, Path]] = []
    try:
        for path, content in files.items():
            staged.append((_staged(Path(path), content), Path(path)))
        for tmp, path in staged:
            try:
                os.replace(tmp, path)
            except OSError as exc:
                raise InputFileError(f"cannot be written ({exc.strerror})", file=path) from None
    finally:
        for tmp, _ in staged:
            if os.path.exists(tmp):
                os.unlink(tmp)


def _staged(path: Path, content: str | bytes) -> str:
    """A temporary file beside `path` holding `content` (text as UTF-8), ready to be renamed."""
    folder = path.parent if str(path.parent) else Path(".")
    try:
        handle, tmp = tempfile.mkstemp(prefix=f".{path.name}.", dir=folder)
    except OSError as exc:
        raise InputFileError(f"cannot be written ({exc.strerror})", file=path) from None
    try:
        with os.fdopen(handle, "wb") as out:
            out.write(content.encode("utf-8") if isinstance(content, str) else content)
        os.chmod(tmp, ordinary_mode())
    except OSError as exc:
        os.unlink(tmp)
        raise InputFileError(f"cannot be written ({exc.strerror})", file=path) from None
    return tmp


def check_outputs(outputs: Iterable[str | Path], inputs: Iterable[str | Path] = ()) -> None:
    """Before any work, every file a command will write: its folder exists and is writable, it
    is not a folder, no two outputs are the same file, and none is one of the command's inputs
    (`kgoal learn PRE POST -o PRE` would otherwise replace the demonstration with the goal)."""
    seen: dict[str, Path] = {}
    read = {_identity(Path(p)): Path(p) for p in inputs if p is not None}
    for path in map(Path, outputs):
        folder = path.parent if str(path.parent) else Path(".")
        if not folder.is_dir():
            raise InputFileError(f"cannot be written: folder {folder} does not exist", file=path)
        if path.is_dir():
            raise InputFileError("cannot be written: it is a folder", file=path)
        if not os.access(folder, os.W_OK | os.X_OK):
            raise InputFileError(f"cannot be written: folder {folder} is not writable", file=path)
        key = _identity(path)
        if key in read:
            raise InputFileError(f"is also an input of this command ({read[key]}); "
                                 "choose another output file", file=path)
        if key in seen:
            raise InputFileError(f"is given as two outputs ({seen[key]}); give each its own file",
                                 file=path)
        seen[key] = path


def _identity(path: Path) -> str:
    """One name per file: the same file by any path (relative, symlinked, hard-linked)."""
    try:
        status = path.stat()
        return f"inode:{status.st_dev}:{status.st_ino}"
    except OSError:
        return os.path.realpath(path)


def ordinary_mode() -> int:
    """The permissions a newly created file gets under the umask (mkstemp's are 0600)."""
    mask = os.umask(0)
    os.umask(mask)
    return 0o666 & ~mask


def write_graph(graph: Graph, path: str | Path) -> None:
    """Serialise as Turtle, atomically."""
    write_text_atomically(path, graph.serialize(format="turtle"))
