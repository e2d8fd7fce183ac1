"""When Python's cyclic garbage collector may run in a ``hilbench run``: not during its
start-up, and during a loop only over what the loop itself allocates.

The start-up (imports, scenario, rig, warm-up) creates some 50 000 long-lived objects and
hardly any garbage, yet the collector's thresholds set off one full collection among the
bench's imports (17 ms here) besides the young ones: time before the first cycle spent on
finding nothing. The loops then keep the collector off everything built before them
(:func:`setup_frozen`), so a collection during a run costs what the run allocated since.
"""

from __future__ import annotations

import gc
from collections.abc import Iterator
from contextlib import contextmanager


@contextmanager
def collection_paused() -> Iterator[None]:
    """No automatic collection inside the block (loops inside it turn it back on for
    themselves, :func:`setup_frozen`); the collector's state before it is restored after."""
    enabled = gc.isenabled()
    gc.disable()
    try:
        yield
    finally:
        if enabled:
            gc.enable()


@contextmanager
def setup_frozen() -> Iterator[None]:
    """Collect automatically inside the block, over what it allocates only.

    A full collection walks every tracked object: with the libraries and the rig loaded one
    took 90 ms here, ninety late 1 ms cycles. Frozen, a collection sees only what the block
    allocated since. Nothing is collected first: that would be the same full pass at every
    start, to free the few reference cycles that imports and the warm-up leave behind (they
    are freed by the first full collection after the block instead). The collector's state
    before the block (off during a paused start-up) is restored after it.
    """
    enabled = gc.isenabled()
    gc.freeze()
    gc.enable()
    try:
        yield
    finally:
        gc.unfreeze()
        if not enabled:
            gc.disable()
