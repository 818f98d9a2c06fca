"""No garbage-collector pause inside a control loop.

Python's cyclic garbage collector runs when allocations pile up, at whatever step that
happens, and a full collection walks every tracked object. With coopik loaded (pinocchio,
numba, matplotlib: about 150,000 objects) a full collection took 42-49 ms on this machine,
nine periods of a 5 ms control loop. A run makes almost no cyclic garbage (8 objects after a
whole 1100-step run of the paper scenario, the same after a run twice as long), so the loop
can leave the collector off and let it run after: `no_gc_pauses` does so for a block.
"""

from __future__ import annotations

import gc
from collections.abc import Iterator
from contextlib import contextmanager


@contextmanager
def no_gc_pauses() -> Iterator[None]:
    """The cyclic garbage collector off for the block, then back as it was (reference
    counting, which frees everything that is not in a cycle, goes on as usual)."""
    enabled = gc.isenabled()
    gc.disable()
    try:
        yield
    finally:
        if enabled:
            gc.enable()
