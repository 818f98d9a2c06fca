"""Tasks: rows against independent truth (distance rates, error decrease), weights, assembly."""

from __future__ import annotations

import numpy as np
import pytest
from conftest import random_q

import coopik
from coopik.tasks import constant_target, pose_error
from coopik.trajectory import pose_from


def _ball_near_panda_forearm(pair: coopik.DualArm, q: np.ndarray) -> coopik.Sphere:
    T = pair.frame_pose("panda_link5", q)
    return coopik.Sphere(T[:3, 3] + np.array([0.0, 0.0, 0.2]), 0.05)


@pytest.mark.parametrize("rows_kind", ["point", "normal"])
def test_obstacle_rows_give_the_rate_of_every_pair_distance(pair, rows_kind):
    """n^T J qdot must equal d/dt of each active pair's distance (finite differences)."""
    rng = np.random.default_rng(10)
    q = random_q(pair, rng, 0.6)
    proximity = coopik.Proximity(pair, obstacles={"ball": _ball_near_panda_forearm(pair, q)})
    task = coopik.ObstacleAvoidance(activation_distance=5.0, rows_kind=rows_kind)
    state = coopik.StepState.at(pair, q, proximity=proximity)
    rows = task.rows(state)
    qdot = rng.normal(size=pair.nq)
    h = 1e-6
    pair.update(q + h * qdot)
    d_plus = proximity.read().distance
    pair.update(q - h * qdot)
    d_minus = proximity.read().distance
    rate_fd = (d_plus - d_minus) / (2 * h)
    active = state.pairs.distance < task.activation_distance
    if rows_kind == "point":
        J = rows.J.reshape(-1, 3, pair.nq)
        rate = np.einsum("pi,pij,j->p", state.pairs.normal[active], J, qdot)
    else:
        rate = rows.J @ qdot
    np.testing.assert_allclose(rate, rate_fd[active], atol=1e-5)
    assert len(rows.labels) == rows.J.shape[0]


def test_obstacle_target_points_away_and_grows_as_distance_falls():
    task = coopik.ObstacleAvoidance(activation_distance=0.2, gain=0.1)
    alpha = task.alpha(np.array([0.3, 0.2, 0.1, 0.05, 0.0, -0.1]))
    assert alpha[0] == alpha[1] == 0.0
    assert np.all(np.diff(alpha[1:5]) > 0)
    assert alpha[4] == alpha[5]  # floored: finite in penetration


def test_joint_limit_rows_only_near_limits_and_point_inward(pair):
    task = coopik.JointLimitAvoidance(margin=0.2, gain=0.1)
    q = pair.neutral().copy()
    q[2] = pair.upper[2] - 0.05
    q[9] = pair.lower[9] + 0.1
    q[12] = pair.upper[12] + 0.02  # past the limit: still pushed back
    rows = task.rows(coopik.StepState.at(pair, q))
    active = np.flatnonzero(np.any(rows.J, axis=0))
    assert active.tolist() == [2, 9, 12]
    assert rows.target[0] < 0 and rows.target[1] > 0 and rows.target[2] < 0
    np.testing.assert_allclose(rows.target, [-0.1 / 0.05, 0.1 / 0.1, -0.1 / task.floor])
    assert rows.labels[0] == f"joint_limits:{pair.joint_names[2]}"


def test_hand_pose_rows_reduce_the_error(pair):
    """The fixed sign of eq. 14: following the rows moves the hand towards its target."""
    rng = np.random.default_rng(11)
    q = random_q(pair, rng, 0.6)
    T = pair.hand_poses(q)[0]
    goal = T @ pose_from([0.03, -0.02, 0.01], rpy=[0.05, 0.02, -0.04])
    task = coopik.HandPose(1, constant_target(goal), position_gain=1.0, orientation_gain=1.0)
    state = coopik.StepState.at(pair, q)
    rows = task.rows(state)
    qdot = np.linalg.lstsq(rows.J, rows.target, rcond=None)[0]
    before = np.linalg.norm(task.error(state))
    after = np.linalg.norm(task.error(coopik.StepState.at(pair, q + 0.1 * qdot)))
    assert after < 0.95 * before


def test_relative_task_feedback_and_feed_forward(pair):
    rng = np.random.default_rng(12)
    q = random_q(pair, rng, 0.6)
    T_rel = pair.relative_pose(q)
    twist = rng.normal(size=6)
    goal = T_rel @ pose_from([0.01, 0.0, 0.0])
    task = coopik.RelativeTask(lambda t: (goal, twist), position_gain=5.0, orientation_gain=3.0)
    rows = task.rows(coopik.StepState.at(pair, q))
    e = pose_error(goal, T_rel)
    np.testing.assert_allclose(rows.target, twist + np.repeat([5.0, 3.0], 3) * e, atol=1e-12)
    np.testing.assert_allclose(rows.J, pair.relative_jacobian(q), atol=0)


def test_ramp_weight():
    ramp = coopik.Ramp(weight=4.0, start=0.2, full=0.1)
    np.testing.assert_allclose(ramp(np.array([0.3, 0.2, 0.15, 0.1, 0.0])), [0, 0, 2, 4, 4])
    with pytest.raises(ValueError, match="full < start"):
        coopik.Ramp(1.0, 0.1, 0.2)


def _problem(pair, q, secondary):
    proximity = coopik.Proximity(pair, obstacles={"ball": _ball_near_panda_forearm(pair, q)})
    T_rel = pair.relative_pose(q)
    primary = coopik.RelativeTask(constant_target(T_rel @ pose_from([0.0, 0.0, 0.01])))
    state = coopik.StepState.at(pair, q, proximity=proximity)
    return coopik.build_problem(state, primary, secondary)


def test_zero_weight_removes_a_task_exactly(pair):
    rng = np.random.default_rng(13)
    q = random_q(pair, rng, 0.6)
    limits = coopik.JointLimitAvoidance(margin=3.0, gain=0.1)
    obstacles = coopik.ObstacleAvoidance(activation_distance=5.0)
    silent = coopik.ObstacleAvoidance(activation_distance=5.0, weight=0.0)
    with_zero = _problem(pair, q, [limits, silent])
    without = _problem(pair, q, [limits])
    assert with_zero.J_C.shape[0] > without.J_C.shape[0]
    for solver in coopik.available_solvers():
        a = coopik.solve(with_zero, solver).qdot
        b = coopik.solve(without, solver).qdot
        np.testing.assert_allclose(a, b, atol=1e-7, err_msg=solver)
    # ... while a non-zero weight changes the answer.
    loud = coopik.solve(_problem(pair, q, [limits, obstacles])).qdot
    assert np.abs(loud - coopik.solve(without).qdot).max() > 1e-3


def test_build_problem_stacks_rows_with_labels(pair):
    rng = np.random.default_rng(14)
    q = random_q(pair, rng, 0.6)
    problem = _problem(
        pair, q, [coopik.JointLimitAvoidance(margin=3.0), coopik.ObstacleAvoidance(5.0)]
    )
    assert problem.J_R.shape == (6, 14)
    assert problem.J_C.shape[0] == len(problem.labels) == problem.zdot.size
    assert any(label.startswith("joint_limits:") for label in problem.labels)
    assert any(label.startswith("obstacles:") for label in problem.labels)


def test_primary_task_is_held_along_a_motion_by_every_solver(pair):
    """J_R qdot = xdot_R on real problems along a short run, and all solvers agree."""
    rng = np.random.default_rng(15)
    q = random_q(pair, rng, 0.5)
    secondary = [coopik.JointLimitAvoidance(margin=0.6), coopik.ObstacleAvoidance(0.3)]
    for _ in range(10):
        problem = _problem(pair, q, secondary)
        reference = coopik.solve(problem, "closed-form-pinv")
        assert reference.primary_residual < 1e-9
        damped = coopik.TaskProblem(
            problem.J_R, problem.xdot_R, problem.J_C, problem.zdot, problem.weights, 1e-3
        )
        check = coopik.cross_check(damped)
        assert check.max_difference < 1e-6, str(check)
        q = q + 0.02 * reference.qdot


def test_posture_rows_pull_towards_the_reference(pair):
    rng = np.random.default_rng(16)
    q = random_q(pair, rng, 0.5)
    reference = random_q(pair, rng, 0.5)
    task = coopik.Posture(reference, gain=2.0, weight=0.1)
    rows = task.rows(coopik.StepState.at(pair, q))
    np.testing.assert_array_equal(rows.J, np.eye(pair.nq))
    np.testing.assert_allclose(rows.target, 2.0 * (reference - q))
    assert np.all(rows.weights == 0.1)
    assert rows.labels[0] == f"posture:{pair.joint_names[0]}"
    with pytest.raises(ValueError, match="reference has shape"):
        coopik.Posture(np.zeros(3)).rows(coopik.StepState.at(pair, q))


def test_independent_task_stacks_both_hands(pair):
    rng = np.random.default_rng(17)
    q = random_q(pair, rng, 0.5)
    T1, T2 = pair.hand_poses(q)
    task = coopik.IndependentTask(
        coopik.HandPose(1, constant_target(T1 @ pose_from([0.01, 0, 0]))),
        coopik.HandPose(2, constant_target(T2)),
    )
    rows = task.rows(coopik.StepState.at(pair, q))
    assert rows.J.shape == (12, pair.nq)
    np.testing.assert_allclose(rows.J[:6], pair.hand_jacobian(1, q))
    np.testing.assert_allclose(rows.J[6:], pair.hand_jacobian(2, q))
    np.testing.assert_allclose(rows.error[6:], 0.0, atol=1e-12)
    assert np.linalg.norm(rows.error[:3]) == pytest.approx(0.01)
