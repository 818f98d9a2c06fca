"""Strict priority levels: recursive null-space projection and the QP cascade."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
import yaml

import coopik
import coopik.solvers
from coopik.problem import SolveStatus, TaskProblem
from coopik.runner import run_case
from coopik.scenario import Case, ScenarioError, scenario_from_document
from coopik.solvers.hierarchy import HierarchicalProblem, HierarchySolver, Level, solve_hierarchy


def random_hierarchy(seed: int, damping: float = 0.0) -> HierarchicalProblem:
    """3-4 random equality levels on 10-16 joints, with more rows than joints in total, so the
    lower levels are in conflict with the higher ones."""
    rng = np.random.default_rng(seed)
    n = int(rng.integers(10, 17))
    count = int(rng.integers(3, 5))
    rows = [int(rng.integers(3, 7))]  # level 0 (the primary, full row rank)
    while len(rows) < count:
        rows.append(int(rng.integers(2, n // 2 + 1)))
    if sum(rows) <= n:  # make sure at least the last level is in conflict
        rows[-1] += n - sum(rows) + 2
    levels = [
        Level(rng.normal(size=(m, n)), rng.normal(size=m), rng.uniform(0.2, 3.0, m)) for m in rows
    ]
    return HierarchicalProblem(tuple(levels), damping)


@pytest.mark.parametrize("seed", range(20))
@pytest.mark.parametrize("backend", ["quadprog", "daqp"])
def test_null_space_and_qp_cascade_agree(seed: int, backend: str) -> None:
    problem = random_hierarchy(seed)
    exact = solve_hierarchy(problem, "null-space")
    cascade = solve_hierarchy(problem, "qp-cascade", backend=backend)
    assert exact.status is SolveStatus.SOLVED and cascade.status is SolveStatus.SOLVED
    np.testing.assert_allclose(cascade.qdot, exact.qdot, rtol=0, atol=1e-6)
    # the conflict is real: the last level is not met
    assert exact.residuals[-1] > 1e-3
    assert exact.residuals[0] < 1e-9


def random_redundant_hierarchy(seed: int) -> HierarchicalProblem:
    """3-4 random equality levels on 14 joints with fewer rows than joints in total: every
    level is met and joints are left free, so the lexicographic optimum is a set."""
    rng = np.random.default_rng(seed)
    rows = [6] + [int(rng.integers(1, 3)) for _ in range(int(rng.integers(2, 4)))]
    levels = [
        Level(rng.normal(size=(m, 14)), rng.normal(size=m), rng.uniform(0.2, 3.0, m)) for m in rows
    ]
    return HierarchicalProblem(tuple(levels))


@pytest.mark.parametrize("seed", range(20))
@pytest.mark.parametrize("backend", ["quadprog", "daqp"])
def test_qp_cascade_is_the_minimum_norm_optimum_on_redundant_hierarchies(
    seed: int, backend: str
) -> None:
    """The cascade returns the smallest qdot of the lexicographic optimum, as null-space does
    (before its minimum-norm stage it was up to 4e-3 away)."""
    problem = random_redundant_hierarchy(seed)
    exact = solve_hierarchy(problem, "null-space")
    cascade = solve_hierarchy(problem, "qp-cascade", backend=backend)
    assert exact.status is SolveStatus.SOLVED and cascade.status is SolveStatus.SOLVED
    assert max(exact.residuals) < 1e-9  # every level met: the optimum is a set
    np.testing.assert_allclose(cascade.qdot, exact.qdot, rtol=0, atol=1e-6)
    # null-space's answer is the smallest: no component in the common null space
    stacked = np.vstack([level.J for level in problem.levels])
    null = np.linalg.svd(stacked)[2][stacked.shape[0] :]
    assert np.abs(null @ exact.qdot).max() < 1e-9


@pytest.mark.parametrize("seed", range(5))
def test_damped_levels_agree(seed: int) -> None:
    problem = random_hierarchy(seed, damping=0.1)
    exact = solve_hierarchy(problem, "null-space")
    cascade = solve_hierarchy(problem, "qp-cascade")
    np.testing.assert_allclose(cascade.qdot, exact.qdot, rtol=0, atol=1e-6)
    assert exact.residuals[0] < 1e-9  # the primary is never damped by a scalar damping


@pytest.mark.parametrize("seed", range(10))
@pytest.mark.parametrize("method", ["null-space", "qp-cascade"])
def test_adding_a_lower_level_leaves_higher_residuals_unchanged(seed: int, method: str) -> None:
    full = random_hierarchy(seed)
    for k in range(1, len(full.levels)):
        higher = solve_hierarchy(HierarchicalProblem(full.levels[:k]), method)
        more = solve_hierarchy(HierarchicalProblem(full.levels[: k + 1]), method)
        np.testing.assert_allclose(more.residuals[:k], higher.residuals, rtol=0, atol=1e-9)


@pytest.mark.parametrize("seed", range(10))
@pytest.mark.parametrize("damping", [0.0, 0.05])
def test_two_levels_are_eq15(seed: int, damping: float) -> None:
    rng = np.random.default_rng(100 + seed)
    n = int(rng.integers(10, 17))
    m, k = 6, int(rng.integers(2, n))
    task = TaskProblem(
        rng.normal(size=(m, n)),
        rng.normal(size=m),
        rng.normal(size=(k, n)),
        rng.normal(size=k),
        rng.uniform(0.5, 2.0, k),
        damping=damping,
    )
    eq15 = coopik.solvers.solve(task, "closed-form")
    hierarchy = HierarchicalProblem.from_task_problem(task)
    recursive = solve_hierarchy(hierarchy, "null-space")
    np.testing.assert_allclose(recursive.qdot, eq15.qdot, rtol=0, atol=1e-9)
    # both meet the primary task to round-off, which the damped closed form amplifies by the
    # condition of its damped least squares (measured: up to 1.5 eps kappa scale here, 3.2 on
    # an AMD EPYC): n eps kappa scale, kappa the worse of J_R's and [Q J_C; lambda I]'s
    round_off = (
        n
        * np.finfo(float).eps
        * _conditioning(task)
        * (np.linalg.norm(task.J_R, 2) * np.linalg.norm(eq15.qdot) + np.linalg.norm(task.xdot_R))
    )
    assert recursive.residuals[0] <= round_off
    assert eq15.primary_residual <= round_off
    assert recursive.residuals[1] == pytest.approx(eq15.secondary_residual, rel=1e-9)


def _conditioning(task: TaskProblem) -> float:
    """The condition number of the primary rows, or of the damped secondary least squares
    ``[Q J_C; lambda I]`` when there is a damping and that is worse."""
    kappa = float(np.linalg.cond(task.J_R))
    if task.damping > 0.0:
        damped = np.vstack([task.weights[:, None] * task.J_C, task.damping * np.eye(task.nq)])
        kappa = max(kappa, float(np.linalg.cond(damped)))
    return kappa


def inequality_hierarchy(rng: np.random.Generator, n: int = 14) -> tuple[list[Level], Level]:
    """Level 0 an equality, a middle inequality level (joint velocities 0..4 at most 0.1), then
    a task that pulls those joints up and a posture task; returns ``(levels, middle)``."""
    J0 = rng.normal(size=(6, n))
    G = np.eye(n)[:5]
    middle = Level(np.zeros((0, n)), np.zeros(0), G=G, h=np.full(5, 0.1), name="limits")
    pull = Level(G, np.full(5, 2.0), name="pull")
    posture = Level(np.eye(n), rng.normal(size=n), np.full(n, 0.1), name="posture")
    return [Level(J0, rng.normal(size=6), name="primary"), middle, pull, posture], middle


@pytest.mark.parametrize("seed", range(5))
@pytest.mark.parametrize("backend", ["quadprog", "daqp"])
def test_cascade_honours_middle_inequalities(seed: int, backend: str) -> None:
    rng = np.random.default_rng(200 + seed)
    levels, middle = inequality_hierarchy(rng)
    solution = solve_hierarchy(HierarchicalProblem(tuple(levels)), "qp-cascade", backend=backend)
    assert solution.ok, solution.message
    assert solution.residuals[0] < 1e-9
    assert max(solution.violations) < 1e-9
    # the pull level would break them: without the middle level it does
    free = solve_hierarchy(HierarchicalProblem((levels[0], *levels[2:])), "null-space")
    assert middle.violation(free.qdot) > 0.5
    # and the pull level gets what the inequalities leave: the joints it pulls at their bound
    np.testing.assert_allclose(solution.qdot[:5], 0.1, atol=1e-7)
    # the null-space method cannot pose them
    refused = solve_hierarchy(HierarchicalProblem(tuple(levels)), "null-space")
    assert refused.status is SolveStatus.UNSUPPORTED and not refused.qdot.any()


def test_infeasible_inequality_keeps_the_higher_level_and_its_least_violation() -> None:
    rng = np.random.default_rng(7)
    n = 12
    J0, x0 = rng.normal(size=(4, n)), rng.normal(size=4)
    # J0[0] qdot <= x0[0] - 1 contradicts level 0 (J0[0] qdot = x0[0]) by exactly 1
    bad = Level(np.zeros((0, n)), np.zeros(0), G=J0[:1], h=x0[:1] - 1.0)
    posture = Level(np.eye(n), np.zeros(n))
    solution = solve_hierarchy(HierarchicalProblem((Level(J0, x0), bad, posture)), "qp-cascade")
    assert solution.ok, solution.message
    assert solution.residuals[0] < 1e-9
    assert solution.violations[1] == pytest.approx(1.0, abs=1e-8)


def test_validation_names_the_level() -> None:
    rng = np.random.default_rng(3)
    good = {"J": rng.normal(size=(3, 8)), "target": np.zeros(3)}
    with pytest.raises(ValueError, match=r"level 2: weights must be >= 0"):
        HierarchicalProblem.build([good, good, {**good, "weights": [1.0, -1.0, 1.0]}])
    with pytest.raises(ValueError, match=r"level 1: target must have shape \(3,\)"):
        HierarchicalProblem.build([good, {**good, "target": np.zeros(2)}])
    with pytest.raises(ValueError, match=r"level 1: J has 1 non-finite"):
        J = good["J"].copy()
        J[1, 2] = np.nan
        HierarchicalProblem.build([good, {**good, "J": J}])
    with pytest.raises(ValueError, match=r"level 1: J must have 8 columns"):
        HierarchicalProblem.build([good, Level(np.ones((2, 7)), np.zeros(2))])
    with pytest.raises(ValueError, match=r"level 1: G and h go together"):
        HierarchicalProblem.build([good, {**good, "G": np.ones((1, 8))}])
    with pytest.raises(ValueError, match=r"level 0: h must have shape \(2,\)"):
        HierarchicalProblem.build([{**good, "G": np.ones((2, 8)), "h": np.zeros(3)}])
    with pytest.raises(ValueError, match=r"level 1: damping must be"):
        HierarchicalProblem.build([good, good], damping=[0.0, -1.0])
    with pytest.raises(ValueError, match=r"damping must be a number or have 2 entries"):
        HierarchicalProblem.build([good, good], damping=[0.0])
    with pytest.raises(ValueError, match="at least one level"):
        HierarchicalProblem(())
    with pytest.raises(ValueError, match="unknown hierarchy method"):
        solve_hierarchy(HierarchicalProblem.build([good]), "bogus")


def labelled_problem(seed: int, n: int = 14) -> TaskProblem:
    """A flat problem with the secondary rows of three tasks ``a``, ``b``, ``c``."""
    rng = np.random.default_rng(300 + seed)
    sizes = {"a": 4, "b": 5, "c": n}
    labels = tuple(f"{task}:{i}" for task, size in sizes.items() for i in range(size))
    k = len(labels)
    return TaskProblem(
        rng.normal(size=(6, n)),
        rng.normal(size=6),
        rng.normal(size=(k, n)),
        rng.normal(size=k),
        rng.uniform(0.5, 2.0, k),
        labels=labels,
    )


@pytest.mark.parametrize("seed", range(3))
def test_hierarchy_solver_splits_a_flat_problem_by_task(seed: int) -> None:
    problem = labelled_problem(seed)
    flat = HierarchySolver([]).solve(problem)  # one level with every secondary row: eq. 15
    np.testing.assert_allclose(flat.qdot, coopik.solvers.solve(problem).qdot, atol=1e-9)
    ordered = {}
    for priority in (["a", "b"], ["b", "a"]):
        solver = HierarchySolver(priority)
        levels = solver.hierarchy(problem).levels
        assert [level.name for level in levels] == ["primary", *priority, "others"]
        exact = solver.solve(problem)
        cascade = HierarchySolver(priority, "qp-cascade").solve(problem)
        assert exact.ok and cascade.ok and exact.solver == "hierarchy:null-space"
        np.testing.assert_allclose(cascade.qdot, exact.qdot, atol=1e-6)
        ordered[priority[0]] = exact.qdot
    # 4 + 5 rows in 8 free directions: whichever comes first is met, the other is not
    a, b = (problem.labels.index("a:0"), 4), (problem.labels.index("b:0"), 5)
    for (start, size), first in ((a, "a"), (b, "b")):
        rows = slice(start, start + size)
        wins = problem.J_C[rows] @ ordered[first] - problem.zdot[rows]
        loses = problem.J_C[rows] @ ordered["b" if first == "a" else "a"] - problem.zdot[rows]
        assert np.abs(wins).max() < 1e-9 < 1e-3 < np.abs(loses).max()
    with pytest.raises(ValueError, match="lists a task twice"):
        HierarchySolver(["a", "a"])


def test_hierarchy_solver_keeps_hard_bounds_at_level_0() -> None:
    problem = labelled_problem(0)
    bounded = TaskProblem(
        problem.J_R,
        problem.xdot_R,
        problem.J_C,
        problem.zdot,
        problem.weights,
        labels=problem.labels,
        lb=np.full(14, -0.5),
        ub=np.full(14, 0.5),
    )
    refused = HierarchySolver(["a"]).solve(bounded)
    assert refused.status is SolveStatus.UNSUPPORTED
    cascade = HierarchySolver(["a"], "qp-cascade").solve(bounded)
    assert cascade.ok, cascade.message
    assert bounded.inequality_violation(cascade.qdot) < 1e-9
    assert cascade.primary_residual < 1e-9


PRIORITIES = Path(__file__).parent.parent / "configs" / "scenarios" / "priorities.yaml"


def _drifts(case: Case, q: np.ndarray) -> list[float]:
    """The largest world-orientation change of each hand from ``q0`` over the rows of `q`."""
    system = case.system
    system.update(case.q0)
    start = [T[:3, :3].copy() for T in system.hand_poses()]
    drift = [0.0, 0.0]
    for qk in q:
        system.update(qk)
        for k, T in enumerate(system.hand_poses()):
            drift[k] = max(drift[k], float(np.linalg.norm(pin.log3(T[:3, :3] @ start[k].T))))
    return drift


def test_priorities_scenario_order_decides_which_hand_stays_level() -> None:
    scenario = coopik.load_scenario(PRIORITIES)
    drifts = {}
    for name, case in scenario.cases.items():
        controller = case.controller()
        assert isinstance(controller.solver, HierarchySolver)
        record = run_case(case).record
        assert all(status is SolveStatus.SOLVED for status in record.status)
        assert np.abs(record.error).max() < 1e-3
        drifts[name] = _drifts(case, record.q)
    assert scenario.case("tray-first").controller().solver.name == "hierarchy:null-space"
    assert scenario.case("tool-first").controller().solver.name == "hierarchy:qp-cascade"
    assert drifts["tray-first"][0] < 1e-4 and drifts["tray-first"][1] > 0.35
    assert drifts["tool-first"][1] < 1e-4 and drifts["tool-first"][0] > 0.35


def test_priority_names_are_checked() -> None:
    document = yaml.safe_load(PRIORITIES.read_text())
    document["cases"] = {"bad": {"priority": ["hand1_orientation", "posture"]}}
    with pytest.raises(ScenarioError, match=r"priority\.1: no enabled secondary task 'posture'"):
        scenario_from_document(document, PRIORITIES)
    document["cases"] = {"bad": {"solver": {"options": {"bogus": 1}}, "priority": []}}
    with pytest.raises(ScenarioError, match=r"solver\.options: unknown hierarchy options"):
        scenario_from_document(document, PRIORITIES)
    # an explicit solver overrides the priorities: the case is solved flat
    case = coopik.load_scenario(PRIORITIES).case("tray-first")
    assert case.controller("closed-form").solver.name == "closed-form"


def test_a_listed_task_without_rows_is_an_empty_level() -> None:
    """An inactive task (an obstacle task with no pair inside its activation distance) listed
    in ``priority`` gives an empty level, skipped: the answer is the one without it listed."""
    problem = labelled_problem(0)
    levels = HierarchySolver(["idle", "a"]).hierarchy(problem).levels
    assert [level.name for level in levels] == ["primary", "idle", "a", "others"]
    assert levels[1].J.shape == (0, problem.nq)
    with_idle = HierarchySolver(["idle", "a"]).solve(problem)
    assert with_idle.ok, with_idle.message
    np.testing.assert_array_equal(with_idle.qdot, HierarchySolver(["a"]).solve(problem).qdot)
    with pytest.raises(ValueError, match="no G gives the joint count"):
        Level(np.zeros(0), np.zeros(0))
