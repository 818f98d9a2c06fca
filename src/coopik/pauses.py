"""No garbage-collector pause inside a control loop.

Python's cyclic garbage collector runs when allocations pile up, at whatever step that
happens, and a full collection walks every tracked object. With coopik loaded (pinocchio,
numba, matplotlib: about 150,000 objects) a full collection took 36-89 ms on this machine
(`benchmarks/pauses.py`, two runs), seven to eighteen periods of a 5 ms control loop. A run
makes almost no cyclic garbage (8 objects after runs of 100, 200 or 400 steps of the paper
scenario), so the loop can leave the collector off and let it run after: `no_gc_pauses` does
so for a block.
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
