"""The folder of an embedded store: whole Oxigraph stores ("segments"), one of them current.

Removing quads from Oxigraph costs more than bulk-loading them (measured here at 1.36 M
triples: 2.5x the load, quad by quad in bounded updates). What an embedded store no longer needs
is therefore collected by copying instead: what is still read goes into a fresh segment, the
folder's mark switches to it, and the old segment is deleted as files, at no cost per quad. A
store whose one big graph is replaced then costs one bulk load per write.

Layout: `FOLDER/segment` names the current segment, `FOLDER/segments/NAME/` holds each, and
`FOLDER/lock` is held (an OS file lock, released when the process ends however it ends) by the
one process that has the store open. The mark is replaced by a rename, so a process killed at any
point leaves the old segment or the new one current; the next process to open the folder deletes
whatever else lies in `segments/` and any half-written mark. The first open writes the mark
before it makes the segment, so a mark naming a missing segment in a folder with no segment at
all is a first open cut short, and any other disagreement between mark and segments is refused
rather than guessed at. A folder that holds an Oxigraph store of its own (RocksDB's `CURRENT`
file, written before segments or by another tool) is opened as it is (`folder.legacy`).
"""

from __future__ import annotations

import fcntl
import re
import shutil
import time
import uuid
from pathlib import Path

import pyoxigraph as ox

from kgoal.model.errors import KGoalError, StoreError
from kgoal.model.files import write_text_atomically

MARK = "segment"
SEGMENTS = "segments"
LOCK = "lock"
_NAME = re.compile(r"[0-9]+-[0-9a-f]{8}-[0-9a-f]{4}-[0-9a-f]{4}-[0-9a-f]{4}-[0-9a-f]{12}")


class SegmentFolder:
    """The segments of one embedded store, on disk (a folder) or in memory (None)."""

    def __init__(self, folder: Path | None):
        self.folder = folder
        self.legacy = (folder is not None and not (folder / MARK).exists()
                       and (folder / "CURRENT").is_file())
        self.current: Path | None = None
        self._lock = None  # the open lock file, held as long as this object lives

    def open(self) -> ox.Store:
        """The current segment, made if the folder has none; leftovers of killed writes deleted."""
        if self.folder is None:
            return ox.Store()
        if self.folder.exists() and not self.folder.is_dir():
            raise StoreError(f"the store {self.folder} is a file, not a folder")
        if self.legacy:
            return self._oxigraph(self.folder)
        self._hold()
        named, present = self._named(), self._present()
        if named is None and present:
            raise StoreError(f"the store {self.folder} has segments ({', '.join(p.name for p in present)}) "
                             f"but no mark {self.folder / MARK} naming the current one; write the "
                             "name of the segment to keep into it")
        if named is None or (named not in present and not present):  # new, or a first open cut short
            named = self._new_path(named)
            self.switch(named)
        elif named not in present:
            raise StoreError(f"the store's mark {self.folder / MARK} names the segment {named.name}, "
                             f"which is not in {named.parent}")
        store = self._oxigraph(named)
        self.current = named
        for leftover in [p for p in present if p != named] + list(self.folder.glob(f".{MARK}.*")):
            self.discard(leftover)
        return store

    def fresh(self) -> tuple[Path | None, ox.Store]:
        """A new, empty segment that nothing reads until `switch`."""
        if self.folder is None:
            return None, ox.Store()
        path = self._new_path()
        return path, self._oxigraph(path)

    def switch(self, path: Path | None) -> None:
        """Make `path` the current segment: one rename, so the folder is never between two."""
        if path is None:
            return
        try:
            write_text_atomically(self.folder / MARK, path.name + "\n")
        except KGoalError as exc:
            raise StoreError(f"the store in {self.folder} could not switch segments: {exc}") from None
        self.current = path

    def discard(self, path: Path | None) -> None:
        """Delete a segment nobody reads any more (its store must be closed: no reference left)."""
        if path is None:
            return
        if path.is_dir():
            shutil.rmtree(path, ignore_errors=True)
        else:
            path.unlink(missing_ok=True)

    def release(self) -> None:
        """Let another process open the folder (the lock goes; so must every segment's store)."""
        if self._lock is not None:
            self._lock.close()
            self._lock = None

    def _hold(self) -> None:
        """Take the folder's lock, or say which folder another process has open."""
        try:
            self.folder.mkdir(parents=True, exist_ok=True)
            lock = open(self.folder / LOCK, "a")  # noqa: SIM115 - held open as long as the store
        except OSError as exc:
            raise StoreError(f"the store in {self.folder} cannot be written ({exc})") from None
        try:
            fcntl.flock(lock, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            lock.close()
            raise StoreError(f"the store in {self.folder} is open in another process (or another "
                             "store object of this one); close it first") from None
        self._lock = lock

    def _named(self) -> Path | None:
        try:
            name = (self.folder / MARK).read_text(encoding="ascii").strip()
        except FileNotFoundError:
            return None
        except (OSError, UnicodeDecodeError) as exc:
            raise StoreError(f"the store's mark {self.folder / MARK} cannot be read ({exc})") from None
        if not _NAME.fullmatch(name):
            raise StoreError(f"the store's mark {self.folder / MARK} names no segment ({name[:80]!r})")
        return self.folder / SEGMENTS / name

    def _present(self) -> list[Path]:
        folder = self.folder / SEGMENTS
        return sorted(folder.iterdir()) if folder.is_dir() else []

    def _new_path(self, path: Path | None = None) -> Path:
        path = path or self.folder / SEGMENTS / f"{time.time_ns() // 1_000_000}-{uuid.uuid4()}"
        try:
            path.parent.mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            raise StoreError(f"the store in {self.folder} cannot be written ({exc})") from None
        return path

    def _oxigraph(self, path: Path) -> ox.Store:
        try:
            return ox.Store(str(path))
        except OSError as exc:
            raise StoreError(f"the store in {self.folder} cannot be opened: {exc}") from None
