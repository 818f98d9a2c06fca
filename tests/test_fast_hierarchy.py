"""The compiled null-space hierarchy (`coopik.fast._kernels.null_space`) against the reference
`coopik.solvers.hierarchy.solve_hierarchy`: the same answer and the same dropped directions on
random hierarchies, rank-deficient levels and damping included."""

from __future__ import annotations

import re

import numpy as np
import pytest
from conftest import SCENARIOS

import coopik
from coopik.fast import _kernels as k
from coopik.runner import run_case
from coopik.solvers.closed_form import RCOND
from coopik.solvers.hierarchy import HierarchicalProblem, Level, solve_hierarchy


def random_levels(seed: int) -> tuple[np.ndarray, np.ndarray, list[tuple[np.ndarray, np.ndarray]]]:
    """A full-rank primary (``J_R, xdot``) and 2-4 weighted secondary levels on 14 joints; some
    levels repeat a row (rank-deficient) or hold a row far below the rank cutoff."""
    rng = np.random.default_rng(seed)
    n = 14
    JR, xdot = rng.normal(size=(6, n)), rng.normal(size=6)
    levels = []
    for _ in range(int(rng.integers(2, 5))):
        m = int(rng.integers(2, 6))
        J = rng.normal(size=(m, n)) * rng.uniform(0.2, 3.0, (m, 1))
        if rng.random() < 0.5:
            J[-1] = J[0] + 1e-12 * rng.normal(size=n)  # all but dependent: gain below the cutoff
        if rng.random() < 0.5:
            J[1] = 1e-13 * rng.normal(size=n)  # a direction below the cutoff
        levels.append((J, rng.normal(size=m)))
    return JR, xdot, levels


@pytest.mark.parametrize("damping", [0.0, 0.01, 0.3])
@pytest.mark.parametrize("seed", range(12))
def test_null_space_kernel_is_the_reference(seed: int, damping: float) -> None:
    JR, xdot, levels = random_levels(seed)
    problem = HierarchicalProblem((Level(JR, xdot), *(Level(J, x) for J, x in levels)), damping)
    reference = solve_hierarchy(problem, "null-space")
    A = np.vstack([J for J, _ in levels])
    b = np.concatenate([x for _, x in levels])
    level = np.concatenate([np.full(len(x), i + 1) for i, (_, x) in enumerate(levels)])
    dropped, cutoffs = np.zeros(len(levels) + 1, dtype=np.int64), np.zeros(len(levels) + 1)
    qdot = k.null_space(JR, xdot, A, b, level, len(levels), damping, RCOND, dropped, cutoffs)
    np.testing.assert_allclose(qdot, reference.qdot, rtol=0, atol=1e-9 * (1 + np.abs(qdot).max()))
    noted = {
        int(m[0]): int(m[1])
        for m in re.findall(r"level (\d+): (\d+) directions", reference.message)
    }
    assert {i: int(c) for i, c in enumerate(dropped) if c} == noted


def test_shipped_null_space_case_runs_every_step_compiled() -> None:
    case = coopik.load_scenario(SCENARIOS / "priorities.yaml").case("tray-first")
    metrics = run_case(case).metrics
    assert metrics["fast_steps"] == metrics["steps"] == round(case.spec.duration / case.spec.dt)
