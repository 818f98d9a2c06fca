"""The test run keeps to itself (tests/conftest.py): the fitted shapes go to the test runs' own
folder, named by the code that made them, never the user's cache; numba's compiled kernels to
this worker's folder; and the hypothesis suites draw the same examples on every run unless a
campaign asks for new ones."""

from __future__ import annotations

import os
from pathlib import Path

import numba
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


def test_numba_compiles_into_this_workers_own_folder():
    worker = os.environ.get("PYTEST_XDIST_WORKER", "main")
    folder = Path(numba.config.CACHE_DIR)
    assert folder.name == worker and folder.parent.name == "numba"
    assert folder.parent.parent.name == ".pytest_cache"


@pytest.mark.skipif("COOPIK_FUZZ_EXAMPLES" in os.environ, reason="a campaign draws new examples")
def test_hypothesis_examples_are_the_same_on_every_run():
    assert settings.default.derandomize
    assert settings.default.database is None
    assert settings.default.deadline is None  # a loaded machine is no failure
