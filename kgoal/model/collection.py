"""Pausing Python's cyclic garbage collector while a large, acyclic structure is built.

Reading 10 000 entities makes about a million tuples, lists, dicts and values that stay alive.
With the collector on, each of its passes walks every object made so far: measured here, that
was a third of the time of reading an environment and building its nodes. Those structures
hold no reference cycles, so pausing the collector loses nothing; reference counting still
frees whatever is dropped, and the collector runs again as before when the block ends.
"""

from __future__ import annotations

import contextlib
import gc
from collections.abc import Iterator


@contextlib.contextmanager
def paused_collection() -> Iterator[None]:
    """The cyclic collector off inside the block (nested blocks and a collector already off
    are left as they were).

    When the block ends, what it made is moved to the collector's oldest generation before the
    collector is turned on again (`gc.freeze` then `gc.unfreeze`, two list splices): otherwise
    its very next pass would walk the million young objects once more (0.12 s at 10 000
    entities). Nothing is lost by it: garbage among them is collected by the next full pass."""
    was_enabled = gc.isenabled()
    gc.disable()
    try:
        yield
    finally:
        if was_enabled:
            gc.freeze()
            gc.unfreeze()
            gc.enable()
