"""The folder of an embedded store: whole Oxigraph stores ("segments"), one of them current.

Removing quads from Oxigraph costs more than bulk-loading them (measured here at 1.36 M
triples: 2.3x the load, quad by quad in bounded updates). What an embedded store no longer needs
is therefore collected by copying instead: what is still read goes into a fresh segment, the
folder's mark switches to it, and the old segment is deleted as files, at no cost per quad. A
store whose one big graph is replaced then costs one bulk load per write.

Layout: `FOLDER/segment` names the current segment, `FOLDER/segments/NAME/` holds each. The mark
is replaced by a rename, so a process killed at any point leaves the old segment or the new one
current, and whatever else lies in `segments/` is deleted by the next process that opens the
folder. A folder that already holds an Oxigraph store of its own (written before segments, or by
another tool) is opened as it is, without segments (`folder.legacy`).

Only the process that holds the current segment open (Oxigraph locks it) makes or switches
segments, so a process that opened a segment and still finds it named by the mark owns the folder.
"""

from __future__ import annotations

import shutil
import time
import uuid
from pathlib import Path

import pyoxigraph as ox

from kgoal.model.errors import KGoalError, StoreError
from kgoal.model.files import write_text_atomically

MARK = "segment"
SEGMENTS = "segments"
OPEN_ATTEMPTS = 5  # opens that may each find the mark switched meanwhile by a process closing


class SegmentFolder:
    """The segments of one embedded store, on disk (a folder) or in memory (None)."""

    def __init__(self, folder: Path | None):
        self.folder = folder
        self.legacy = folder is not None and not (folder / MARK).exists() and folder.is_dir() and any(
            entry.name != SEGMENTS for entry in folder.iterdir())
        self.current: Path | None = None

    def open(self) -> ox.Store:
        """The current segment, made if the folder has none; leftovers of killed writes deleted."""
        if self.folder is None:
            return ox.Store()
        if self.legacy:
            return self._oxigraph(self.folder)
        for _ in range(OPEN_ATTEMPTS):
            named = self._named()
            if named is None:
                path, store = self.fresh()
                self.switch(path)
            elif not named.is_dir():
                raise StoreError(f"the store's mark {self.folder / MARK} names the segment "
                                 f"{named.name}, which is not in {named.parent}")
            else:
                path, store = named, self._oxigraph(named)
            if self._named() == path:  # nobody switched away from it while it was opened
                self.current = path
                self._delete_all_but(path)
                return store
            del store
        raise StoreError(f"the store in {self.folder} was switched to another segment "
                           f"{OPEN_ATTEMPTS} times while it was opened; open it again")

    def fresh(self) -> tuple[Path | None, ox.Store]:
        """A new, empty segment that nothing reads until `switch`."""
        if self.folder is None:
            return None, ox.Store()
        path = self.folder / SEGMENTS / f"{time.time_ns() // 1_000_000}-{uuid.uuid4()}"
        path.parent.mkdir(parents=True, exist_ok=True)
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
        if path is not None:
            shutil.rmtree(path, ignore_errors=True)

    def _named(self) -> Path | None:
        try:
            name = (self.folder / MARK).read_text().strip()
        except FileNotFoundError:
            return None
        except OSError as exc:
            raise StoreError(f"the store's mark {self.folder / MARK} cannot be read ({exc})") from None
        if not name or "/" in name or name.startswith("."):
            raise StoreError(f"the store's mark {self.folder / MARK} names no segment ({name!r})")
        return self.folder / SEGMENTS / name

    def _delete_all_but(self, keep: Path) -> None:
        for entry in (self.folder / SEGMENTS).iterdir():
            if entry != keep:
                self.discard(entry)

    def _oxigraph(self, path: Path) -> ox.Store:
        try:
            return ox.Store(str(path))
        except OSError as exc:
            raise StoreError(f"the store in {self.folder} cannot be opened: {exc}") from None
