"""Shared fixtures (the shipped two-arm system, the single-URDF torso robot) and the test run's
isolation: the fit cache and hypothesis's examples are the test runs' own.

Set before coopik (and so numba) is imported, since both read their environment at import:
- ``COOPIK_CACHE_DIR``: the fitted shapes (and self-collision matrices) of runs of this code,
  ``.pytest_cache/fits/<digest>``, shared by the xdist workers (the controller names it, the
  workers inherit it): no test reads or writes the user's (``~/.cache/coopik/fits``). It is
  kept between runs (the example robots' fits are about 25 s of CPU) under a digest of
  coopik's source and of the versions of the libraries fits are made with (`FIT_INPUTS`), so
  that a change to either starts from an empty folder and every fit a test reads was made by
  the code under test; the controller removes the folders of other digests. (Fitting itself
  is tested on every run with folders of its own: tests/test_any_robot.py.)
- numba's cache is its own (beside coopik's source, as for any run of this checkout): the
  workers and their subprocesses fill it together, which `coopik.jit`'s lock makes safe, and a
  kernel compiled by one (or by the README's first ``coopik run``) is loaded by the others; numba
  keys it by the kernel's source, so it holds only the code under test (``NUMBA_CACHE_DIR``,
  when set, moves it as it does for any run).
- hypothesis: the ``coopik`` profile (derandomized, no example database, no deadline) unless
  ``COOPIK_FUZZ_EXAMPLES`` asks for a campaign, which loads ``campaign`` (fresh random examples,
  failures kept in ``.hypothesis/``, ``COOPIK_FUZZ_EXAMPLES`` examples where a test sets none).
"""

from __future__ import annotations

import hashlib
import importlib.metadata
import importlib.util
import os
import shutil
import subprocess
import sys
from pathlib import Path
from types import ModuleType

from hypothesis import HealthCheck, settings

REPO = Path(__file__).parent.parent
WORKER = os.environ.get("PYTEST_XDIST_WORKER")
"""This process's xdist worker id (gw0, gw1, ...), None in the controller or a plain run."""


FIT_INPUTS = ("numpy", "scipy", "pin", "coal")
"""The distributions whose versions name the fit cache, with coopik's source: the meshes'
reading (pinocchio, coal) and the fitting's arithmetic and optimiser (numpy, scipy)."""


def _fit_cache() -> str:
    """The fit cache's folder (module docstring): named, and the stale ones removed, by the
    controller (or a plain run); a worker's is the controller's, inherited."""
    if WORKER is not None:
        return os.environ["COOPIK_CACHE_DIR"]
    digest = hashlib.sha256()
    for path in sorted((REPO / "src" / "coopik").rglob("*.py")):
        digest.update(f"{path.relative_to(REPO)}\0".encode() + path.read_bytes())
    for name in FIT_INPUTS:
        digest.update(f"\0{name} {importlib.metadata.version(name)}".encode())
    root = REPO / ".pytest_cache" / "fits"
    folder = root / digest.hexdigest()[:16]
    for stale in root.glob("*"):
        if stale != folder:
            shutil.rmtree(stale, ignore_errors=True)
    return str(folder)


os.environ["COOPIK_CACHE_DIR"] = _fit_cache()

CAMPAIGN = "COOPIK_FUZZ_EXAMPLES" in os.environ
"""``COOPIK_FUZZ_EXAMPLES=N python -m pytest``: the hypothesis suites draw fresh examples."""
_UNTIMED = [HealthCheck.too_slow]  # a loaded machine is no failure: no timed checks
settings.register_profile(
    "coopik", derandomize=True, database=None, deadline=None, suppress_health_check=_UNTIMED
)
settings.register_profile(
    "campaign",
    derandomize=False,
    deadline=None,
    suppress_health_check=_UNTIMED,
    max_examples=int(os.environ.get("COOPIK_FUZZ_EXAMPLES", "100")),
)
settings.load_profile("campaign" if CAMPAIGN else "coopik")

import numpy as np  # noqa: E402  (after the environment above)
import pytest  # noqa: E402

import coopik  # noqa: E402

DATA = Path(__file__).parent / "data"
TORSO_URDF = DATA / "torso_dual_arm.urdf"
SCENARIOS = REPO / "configs" / "scenarios"
DRIVE_KEYS = (  # what drive.json must hold (issue 20), judged by the drive tests
    "backend",
    "period_s",
    "steps",
    "deadline_misses",
    "loop_p50_us",
    "loop_p99_us",
    "loop_max_us",
    "max_relative_error_m",
    "max_relative_error_rad",
    "max_velocity_ratio",
    "max_acceleration_ratio",
    "stopped_because",
    "faults",
)


def load_benchmark(name: str) -> ModuleType:
    """The script ``benchmarks/<name>.py`` as a module (the folder is not a package)."""
    spec = importlib.util.spec_from_file_location(name, REPO / "benchmarks" / f"{name}.py")
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module  # its dataclasses look their module up there
    spec.loader.exec_module(module)
    return module


def shipped_pair() -> coopik.DualArm:
    """The shipped Panda and iiwa 14 facing each other 1.2 m apart."""
    base2 = np.eye(4)
    base2[:3, :3] = np.diag([-1.0, -1.0, 1.0])
    base2[:3, 3] = [1.2, 0.0, 0.0]
    return coopik.DualArm.from_arms(coopik.Arm("panda"), coopik.Arm("iiwa14", base=base2))


def torso_robot() -> coopik.DualArm:
    """The test robot: one URDF, a torso joint shared by both 4-joint arms."""
    return coopik.DualArm.from_urdf(TORSO_URDF, hands=("left_hand", "right_hand"))


@pytest.fixture(scope="session")
def pair() -> coopik.DualArm:
    return shipped_pair()


@pytest.fixture(scope="session")
def torso() -> coopik.DualArm:
    return torso_robot()


def random_q(system: coopik.DualArm, rng: np.random.Generator, shrink: float = 0.9) -> np.ndarray:
    """A random configuration inside the limits (shrunk towards mid-range); a continuous
    joint's angle anywhere in [-pi, pi] (times `shrink`)."""
    mid, half = system.neutral(), 0.5 * (system.upper - system.lower)
    half = np.where(np.isfinite(half), half, np.pi)
    return mid + shrink * half * rng.uniform(-1, 1, system.nq)


MAX_WORKERS = 4
"""xdist workers for ``-n auto``: each holds the robots, pinocchio and numba (about 1 GB), and
some tests start processes of their own (sweep pools, Ray, the examples), so more workers than
this cost memory sooner than they save time."""


def pytest_xdist_auto_num_workers(config: pytest.Config) -> int:
    """``-n auto``: one worker per core this process may use, at most `MAX_WORKERS`."""
    cores = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count()
    return max(1, min(cores or 1, MAX_WORKERS))


@pytest.fixture(scope="session")
def docs_build(tmp_path_factory) -> tuple[Path, subprocess.CompletedProcess]:
    """The docs site built once from this checkout with ``mkdocs build --strict`` (where the docs
    extra is installed): its folder and the build's process. The tests that read it share the
    xdist group ``docs``, so one worker builds it for all of them."""
    for module in ("mkdocs", "material", "mkdocstrings_handlers.python"):
        pytest.importorskip(module, reason="needs the docs extra (pip install -e '.[docs]')")
    site = tmp_path_factory.mktemp("docs") / "site"
    done = subprocess.run(
        [sys.executable, "-m", "mkdocs", "build", "--strict", "--site-dir", str(site)],
        cwd=REPO,
        env=dict(os.environ, NO_MKDOCS_2_WARNING="1"),
        capture_output=True,
        text=True,
        timeout=300,
    )
    return site, done


def hold_still(urdf: Path, dt: float, duration: float) -> dict:
    """A scenario document: two copies of the 3-joint `urdf` (hand link ``hand``) 1 m apart,
    told to keep their relative pose."""
    robots = [
        {"urdf": str(urdf), "hand": "hand", "q0": [0.3, 0.5, 0.1]},
        {
            "urdf": str(urdf),
            "hand": "hand",
            "q0": [-0.3, 0.5, 0.1],
            "base": {"position": [1, 0, 0]},
        },
    ]
    task = {"mode": "cooperative", "waypoints": [{"time": 0.0, "current": True}]}
    return {"robots": robots, "task": task, "dt": dt, "duration": duration}
