"""numba's ``njit`` as coopik's kernels use it: compiled once, cached on disk, and the cache
safe to fill from several processes at once.

numba keeps one index file per kernel mapping each compiled signature to its data file, and
saves a new signature by reading the index, picking the next free data file and writing the
index back, without a lock. Two processes compiling different signatures of one kernel at the
same moment (a sweep's workers, or the test suite's, on a fresh install) can then both pick the
same data file: one signature's index entry points at the other's machine code. coopik holds an
exclusive ``flock`` on a lock file beside the index (``<index>.lock``) while numba saves, so
saves are serialised; loads need none (data files are written whole, then renamed). On a system
without ``fcntl`` the cache is numba's own.
"""

from __future__ import annotations

import functools
from collections.abc import Callable
from typing import Any

from numba import njit as _njit
from numba.core import caching

try:
    import fcntl
except ImportError:  # not POSIX: numba's cache as it is
    fcntl = None

__all__ = ["LOCKED", "njit"]


def _locked(save: Callable[..., Any]) -> Callable[..., Any]:
    """numba's ``IndexDataCacheFile.save`` under an exclusive lock beside the index."""

    @functools.wraps(save)
    def locked_save(self: caching.IndexDataCacheFile, key: Any, data: Any) -> Any:
        with open(f"{self._index_path}.lock", "a") as lock:
            fcntl.flock(lock, fcntl.LOCK_EX)  # released when the file closes
            return save(self, key, data)

    locked_save.coopik_locked = True
    return locked_save


LOCKED = fcntl is not None
"""Whether numba's cache index is saved under coopik's lock (POSIX)."""
if LOCKED and not getattr(caching.IndexDataCacheFile.save, "coopik_locked", False):
    caching.IndexDataCacheFile.save = _locked(caching.IndexDataCacheFile.save)

njit = functools.partial(_njit, cache=True)
"""``numba.njit(cache=True)``: ``@njit`` on a kernel."""
