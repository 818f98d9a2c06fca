"""Hard inequalities: their validation in `TaskProblem`, the constraint objects that write them,
every QP solver honouring them (and agreeing), the closed forms refusing them, and the paper's
``qp-hard`` case never violating them."""

from __future__ import annotations

import itertools
import re

import numpy as np
import pytest
from conftest import SCENARIOS
from hypothesis import given, settings
from hypothesis import strategies as st
from test_solvers import log_uniform, well_conditioned

import coopik
from coopik.assemble import StepState, stack_rows
from coopik.constraints import (
    CollisionDampers,
    InequalityRows,
    JointPositionLimits,
    JointVelocityLimits,
)
from coopik.problem import SolveStatus, TaskProblem
from coopik.runner import run_case
from coopik.solvers import available_solvers, cross_check, make_solver, solve
from coopik.solvers.closed_form import IGNORED, REFUSAL
from coopik.tasks.base import TaskRows

CLOSED_FORMS = ["closed-form", "closed-form-pinv"]
QP_SOLVERS = [name for name in available_solvers() if name not in CLOSED_FORMS]
PAPER = SCENARIOS / "paper.yaml"


def feasible_problem(rng: np.random.Generator, n: int, m: int, k: int, p: int) -> TaskProblem:
    """A strictly convex problem with bounds and rows that a known point meets strictly.

    The slack at that point is small next to the unconstrained answer, so most draws have
    active inequalities; some bounds and one row are infinite ("no bound")."""
    J_R = well_conditioned(rng, m, n)
    x0 = rng.standard_normal(n)
    G = rng.standard_normal((p, n))
    h = G @ x0 + rng.uniform(0.01, 0.5, p)
    h[0] = np.inf
    lb, ub = x0 - rng.uniform(0.01, 1.0, n), x0 + rng.uniform(0.01, 1.0, n)
    lb[::3], ub[1::4] = -np.inf, np.inf
    return TaskProblem(
        J_R,
        J_R @ x0,
        well_conditioned(rng, k, n),
        5.0 * rng.standard_normal(k),
        log_uniform(rng, 0.1, 10.0, k),
        damping=0.05,
        lb=lb,
        ub=ub,
        G=G,
        h=h,
    )


# --- the problem ----------------------------------------------------------------------------

N = 4
BASE = {
    "J_R": np.eye(2, N),
    "xdot_R": np.zeros(2),
    "J_C": np.zeros((0, N)),
    "zdot": np.zeros(0),
    "weights": np.zeros(0),
}
INVALID = {
    "lb shape": ({"lb": np.zeros(3)}, "lb must have shape (4,)"),
    "ub NaN": ({"ub": [0.0, np.nan, 0.0, 0.0]}, "ub has a NaN at index 1"),
    "lb > ub": ({"lb": np.ones(N), "ub": np.zeros(N)}, "lb must be <= ub; lb[0] = 1.0"),
    "lb +inf": ({"lb": [0.0, np.inf, 0.0, 0.0]}, "lb[1] is +inf"),
    "ub -inf": ({"ub": [0.0, 0.0, -np.inf, 0.0]}, "ub[2] is -inf"),
    "G alone": ({"G": np.zeros((1, N))}, "G and h go together"),
    "G columns": ({"G": np.zeros((1, 3)), "h": [0.0]}, "G must have 4 columns"),
    "G inf": ({"G": [[0.0, np.inf, 0.0, 0.0]], "h": [0.0]}, "G has 1 non-finite"),
    "h shape": ({"G": np.zeros((2, N)), "h": [0.0]}, "h must have shape (2,)"),
    "h -inf": ({"G": np.zeros((1, N)), "h": [-np.inf]}, "h must be a number or +inf"),
    "labels": ({"G": np.zeros((1, N)), "h": [0.0], "inequality_labels": ()}, "inequality_labels"),
}


@pytest.mark.parametrize("what", list(INVALID))
def test_invalid_inequalities_are_refused_naming_the_field(what: str) -> None:
    extra, message = INVALID[what]
    with pytest.raises(ValueError, match=re.escape(message)):
        TaskProblem(**BASE, **extra)


def test_infinite_bounds_are_no_bounds() -> None:
    free = TaskProblem(**BASE, lb=np.full(N, -np.inf), ub=np.full(N, np.inf))
    assert not free.has_inequalities
    assert TaskProblem(**BASE, G=np.ones((1, N)), h=[np.inf]).inequality_violation(np.ones(N)) == 0
    bounded = TaskProblem(**BASE, lb=-np.ones(N), G=np.ones((1, N)), h=[1.0])
    assert bounded.has_inequalities
    assert bounded.inequality_violation([-3.0, 0.0, 2.0, 2.0]) == pytest.approx(2.0)
    assert not bounded.without_inequalities().has_inequalities


# --- the solvers ----------------------------------------------------------------------------


@settings(max_examples=25, deadline=None)
@given(
    seed=st.integers(0, 2**32 - 1),
    n=st.integers(4, 14),
    p=st.integers(1, 10),
)
def test_every_qp_solver_honours_inequalities_and_they_agree(seed: int, n: int, p: int) -> None:
    rng = np.random.default_rng(seed)
    m = int(rng.integers(1, n))
    problem = feasible_problem(rng, n, m, n + int(rng.integers(0, n)), p)
    check = cross_check(problem, QP_SOLVERS)
    solved = [name for name, solution in check.solutions.items() if solution.ok]
    # May report a failure, never a wrong answer: proxqp can falsely report a feasible problem
    # primal infeasible (seed 149115 here, proxqp-direct too, whatever its settings; see
    # BACKEND_OPTIONS), and osqp (ADMM) sometimes runs out of iterations at the 1e-9 tolerances
    # cross-validation needs (seeds 182 and 2355). The active-set solvers must solve every one.
    assert set(QP_SOLVERS) - set(solved) <= {"qp:proxqp", "proxqp-direct", "qp:osqp"}, str(check)
    assert {"qp:daqp", "qp:quadprog", "daqp-direct"} <= set(solved), str(check)
    for name in set(QP_SOLVERS) - set(solved):  # a false infeasibility verdict is not kept
        assert check.solutions[name].status is not SolveStatus.INFEASIBLE, str(check)
    for name in solved:
        solution = check.solutions[name]
        assert problem.inequality_violation(solution.qdot) <= 1e-7, name
        assert solution.primary_residual <= 1e-7, name
    for a, b in itertools.combinations(solved, 2):
        assert check.difference(a, b) <= 1e-6, str(check)


@pytest.mark.parametrize("name", QP_SOLVERS)
def test_persistent_solvers_honour_inequalities_step_after_step(name: str) -> None:
    rng = np.random.default_rng(3)
    solver, reference = make_solver(name), make_solver("qp:quadprog")
    for _ in range(20):
        problem = feasible_problem(rng, 14, 6, 20, int(rng.integers(1, 4)))  # rows change
        expected = reference.solve(problem).qdot
        solution = solver.solve(problem)
        assert solution.ok, solution.message
        assert problem.inequality_violation(solution.qdot) <= 1e-7
        assert np.abs(solution.qdot - expected).max() <= 1e-6


@pytest.mark.parametrize("name", available_solvers())
def test_inactive_inequalities_change_nothing(name: str) -> None:
    rng = np.random.default_rng(5)
    plain = feasible_problem(rng, 10, 4, 14, 3).without_inequalities()
    answer = solve(plain, "closed-form-pinv").qdot
    loose = TaskProblem(
        plain.J_R,
        plain.xdot_R,
        plain.J_C,
        plain.zdot,
        plain.weights,
        plain.damping,
        lb=answer - 1.0,
        ub=answer + 1.0,
        G=np.ones((1, 10)),
        h=[answer.sum() + 1.0],
    )
    options = {"ignore_inequalities": True} if name in CLOSED_FORMS else {}
    solution = solve(loose, name, **options)
    assert solution.ok, solution.message
    assert np.abs(solution.qdot - answer).max() <= 1e-6


@pytest.mark.parametrize("name", CLOSED_FORMS)
def test_closed_forms_refuse_inequalities_unless_told_to_ignore_them(name: str) -> None:
    problem = feasible_problem(np.random.default_rng(7), 8, 3, 10, 2)
    refused = solve(problem, name)
    assert refused.status is SolveStatus.UNSUPPORTED and not refused.ok
    assert refused.message == REFUSAL
    assert "use a qp:* or *-direct solver, or ignore_inequalities=True" in refused.message
    assert not refused.qdot.any()
    ignored = solve(problem, name, ignore_inequalities=True)
    assert ignored.ok and IGNORED in ignored.message
    np.testing.assert_array_equal(ignored.qdot, solve(problem.without_inequalities(), name).qdot)


# --- the constraints ------------------------------------------------------------------------


def test_joint_position_limits_keep_the_next_step_inside_and_never_push(
    pair: coopik.DualArm,
) -> None:
    system, dt = pair, 0.01
    limits = JointPositionLimits(dt, margin=0.05, gain=0.5)
    q = system.neutral()
    q[0] = system.lower[0] + 0.02  # inside the margin
    q[1] = system.upper[1] - 0.3
    rows = limits.rows(StepState.at(system, q))
    assert rows.lb[0] == 0.0 and rows.ub[0] > 0  # held, not pushed out
    assert rows.ub[1] == pytest.approx(0.5 * (0.3 - 0.05) / dt)
    assert np.all(rows.lb <= 0) and np.all(rows.ub >= 0)
    for qdot in (rows.lb, rows.ub):
        nxt = q + np.clip(qdot, -1e9, 1e9) * dt
        assert np.all(nxt >= system.lower) and np.all(nxt <= system.upper)


def test_joint_velocity_limits_scale_the_urdf_limits(pair: coopik.DualArm) -> None:
    rows = JointVelocityLimits(0.5).rows(StepState.at(pair, pair.neutral()))
    np.testing.assert_array_equal(rows.ub, 0.5 * pair.velocity_limit)
    np.testing.assert_array_equal(rows.lb, -0.5 * pair.velocity_limit)


def test_joint_limit_constraints_given_their_own_limits_use_them(pair: coopik.DualArm) -> None:
    """Velocity, acceleration and braking bounds at limits given per joint (what a drive gives
    for a robot's driver's lower ones), the system's untouched; a limit vector of another
    length or with a limit <= 0 is refused by name."""
    dt, n = 0.005, pair.nq
    v, a = np.linspace(0.1, 0.5, n), np.linspace(1.0, 3.0, n)
    system_v, system_a = pair.velocity_limit.copy(), pair.acceleration_limit.copy()
    prev = np.linspace(-0.05, 0.05, n)
    state = StepState.at(pair, pair.neutral(), qdot_prev=prev)
    rows = JointVelocityLimits(0.5, velocity_limit=v).rows(state)
    np.testing.assert_array_equal(rows.ub, 0.5 * v)
    rows = coopik.JointAccelerationLimits(dt, acceleration_limit=a).rows(state)
    np.testing.assert_allclose(rows.ub - prev, a * dt, rtol=1e-8)  # less the round-off margin
    distance = 0.2
    braking = JointPositionLimits(dt, 0.05, gain=1.0, braking=0.25, acceleration_limit=a)
    rows = braking.rows(StepState.at(pair, pair.upper - 0.05 - distance))
    np.testing.assert_allclose(rows.ub, np.sqrt(2 * 0.25 * a * distance))
    np.testing.assert_array_equal(pair.velocity_limit, system_v)
    np.testing.assert_array_equal(pair.acceleration_limit, system_a)
    with pytest.raises(ValueError, match="3 joint limits for a system of"):
        JointVelocityLimits(velocity_limit=v[:3]).rows(state)
    with pytest.raises(ValueError, match="JointAccelerationLimits needs a vector of limits > 0"):
        coopik.JointAccelerationLimits(dt, acceleration_limit=np.zeros(n))


def test_collision_damper_rows_are_the_distance_rate() -> None:
    case = coopik.load_scenario(PAPER).case("qp-hard")
    system, proximity = case.system, case.proximity()
    dampers = CollisionDampers(influence_distance=0.4, safety_distance=0.02, xi=0.5)
    state = StepState.at(system, case.q0, proximity=proximity)
    rows = dampers.rows(state)
    inside = np.flatnonzero(state.pairs.distance < 0.4)
    assert len(rows.labels) == inside.size > 3
    d = state.pairs.distance[inside]
    np.testing.assert_allclose(rows.h, 0.5 * (d - 0.02) / (0.4 - 0.02))
    qdot = np.random.default_rng(0).standard_normal(system.nq)
    eps = 1e-6
    ahead = StepState.at(system, case.q0 + eps * qdot, proximity=proximity).pairs.distance
    behind = StepState.at(system, case.q0 - eps * qdot, proximity=proximity).pairs.distance
    rate = (ahead - behind)[inside] / (2 * eps)
    np.testing.assert_allclose(-rows.G @ qdot, rate, rtol=1e-4, atol=1e-6)


def test_stack_rows_intersects_bounds_and_stacks_rows() -> None:
    main = TaskRows(np.eye(1, 3), np.zeros(1), np.zeros(1), ())
    a = InequalityRows(np.ones((1, 3)), np.array([1.0]), ("a:0",), -np.ones(3), np.ones(3))
    b = InequalityRows.bounds(np.array([-2.0, 0.0, -np.inf]), np.array([0.5, 2.0, np.inf]))
    problem = stack_rows(main, [], 0.0, [a, b])
    np.testing.assert_array_equal(problem.lb, [-1.0, 0.0, -1.0])
    np.testing.assert_array_equal(problem.ub, [0.5, 1.0, 1.0])
    assert problem.G.shape == (1, 3) and problem.inequality_labels == ("a:0",)
    assert not stack_rows(main, []).has_inequalities


# --- the paper's qp-hard case ---------------------------------------------------------------


def test_qp_hard_never_violates_its_hard_constraints(tmp_path) -> None:
    case = coopik.load_scenario(PAPER).case("qp-hard")
    result = run_case(case, keep_problems=True)
    record, system = result.record, case.system
    for problem, qdot in zip(record.problems, record.qdot, strict=False):
        assert problem.inequality_violation(qdot) <= 1e-7
    folder = result.save(tmp_path)
    table = np.loadtxt(folder / "trajectory.csv", delimiter=",", skiprows=1)
    n = system.nq
    q, qdot = table[:, 1 : 1 + n], table[:, 1 + n : 1 + 2 * n]
    margin = case.spec.constraints.joint_positions.margin
    assert np.all(q >= system.lower + margin - 1e-9) and np.all(q <= system.upper - margin + 1e-9)
    assert np.all(np.abs(qdot) <= system.velocity_limit + 1e-9)
    proximity = case.proximity()
    distances = [StepState.at(system, qk, proximity=proximity).pairs.min_distance for qk in q]
    np.testing.assert_allclose(table[:, -2], distances, atol=1e-9)  # the CSV's min_distance
    # the dampers' promise: the safety distance, less at most a millimetre of Euler overshoot
    assert min(distances) >= case.spec.constraints.collision_dampers.safety_distance - 1e-3
    metrics = result.metrics
    assert metrics["completed"] and not metrics["collided"]
    # the steps with an active damper row, recomputed from the recorded problems
    active = [
        k
        for k, (problem, qdot) in enumerate(zip(record.problems, record.qdot, strict=False))
        if any(
            label.startswith("collision_dampers:") and g @ qdot >= h - 1e-6 * (1 + abs(h))
            for label, g, h in zip(problem.inequality_labels, problem.G, problem.h, strict=True)
        )
    ]
    assert active and metrics["active_constraints"]["collision_dampers"]["steps"] == active
    assert metrics["max_position_error"] < 1e-3 and metrics["max_orientation_error"] < 1e-3


def test_a_closed_form_on_qp_hard_stops_at_once_and_says_why() -> None:
    case = coopik.load_scenario(PAPER).case("qp-hard")
    result = run_case(case, solver="closed-form", duration=0.05)
    assert result.record.status == [SolveStatus.UNSUPPORTED]
    step = case.controller("closed-form").step(case.q0, 0.0)
    assert step.solution.message == REFUSAL


@pytest.mark.parametrize("name", QP_SOLVERS)
def test_contradictory_inequalities_are_never_reported_solved(name: str) -> None:
    n = 5
    problem = TaskProblem(  # J_R asks qdot_0 = 1, ub allows at most 0.5
        np.eye(1, n), [1.0], np.eye(n), np.zeros(n), np.ones(n), 0.1, ub=np.full(n, 0.5)
    )
    solution = solve(problem, name)
    assert solution.status in (SolveStatus.INFEASIBLE, SolveStatus.FAILED)
    assert not solution.qdot.any()
