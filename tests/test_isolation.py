"""The test run keeps to itself (tests/conftest.py): the fitted shapes go to the test runs' own
folder, named by the code that made them, never the user's cache; numba's compiled kernels to
its own cache, which the workers share under coopik's lock (`coopik.jit`); and the hypothesis
suites draw the same examples on every run unless a campaign asks for new ones."""

from __future__ import annotations

import os
from pathlib import Path

import pytest
from conftest import REPO
from hypothesis import settings

from coopik.fitting import FitCache, cache_dir


def user_fit_caches() -> list[Path]:
    """Where coopik would keep a user's fits without COOPIK_CACHE_DIR (its documented places)."""
    places = [Path.home() / ".cache" / "coopik" / "fits"]
    if os.environ.get("XDG_CACHE_HOME"):
        places.append(Path(os.environ["XDG_CACHE_HOME"]) / "coopik" / "fits")
    return places


def test_fits_go_to_the_test_runs_folder_not_the_users():
    run_cache = Path(os.environ["COOPIK_CACHE_DIR"])
    assert run_cache.parent == REPO / ".pytest_cache" / "fits"
    assert len(run_cache.name) == 16  # the digest of the code (conftest._fit_cache)
    assert cache_dir() == run_cache
    assert FitCache().directory == run_cache
    for user in user_fit_caches():
        assert not run_cache.resolve().is_relative_to(user.resolve())


def test_numba_saves_a_cache_index_only_under_the_lock_beside_it(tmp_path):
    """While another process (here another open file) holds the index's lock, numba's save of a
    new signature waits; once released it goes through, and the index holds it."""
    import fcntl
    import threading

    from numba.core import caching

    import coopik.jit  # noqa: F401 (the lock is set on import)

    index = caching.IndexDataCacheFile(str(tmp_path), "kernel-1.py311", ("stamp", 1))
    saved = threading.Event()
    with open(tmp_path / "kernel-1.py311.nbi.lock", "a") as held:
        fcntl.flock(held, fcntl.LOCK_EX)
        saver = threading.Thread(target=lambda: (index.save("sig", b"code"), saved.set()))
        saver.start()
        assert not saved.wait(0.5)  # a save without the lock would be done long before
        assert not (tmp_path / "kernel-1.py311.nbi").exists()
    assert saved.wait(60)
    saver.join()
    assert index.load("sig") == b"code"


@pytest.mark.skipif("COOPIK_FUZZ_EXAMPLES" in os.environ, reason="a campaign draws new examples")
def test_hypothesis_examples_are_the_same_on_every_run():
    assert settings.default.derandomize
    assert settings.default.database is None
    assert settings.default.deadline is None  # a loaded machine is no failure
