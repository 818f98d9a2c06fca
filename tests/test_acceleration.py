"""Smooth commands: published acceleration limits, hard acceleration rows, a start ramp, and
the metrics and figure that show them."""

from __future__ import annotations

import numpy as np
import pytest
from conftest import SCENARIOS, TORSO_URDF

import coopik
from coopik.assemble import StepState
from coopik.cli import main
from coopik.robots.acceleration import FULL_SPEED_TIME, acceleration_limits
from coopik.runner import run_case
from coopik.tasks.base import start_ramp

PAPER = SCENARIOS / "paper.yaml"
SHIPPED = sorted(SCENARIOS.glob("*.yaml"))


# --- the figures ----------------------------------------------------------------------------


def test_panda_limits_are_frankas_published_figures(pair: coopik.DualArm) -> None:
    panda = [i for i, name in enumerate(pair.joint_names) if name.startswith("panda_")]
    assert len(panda) == 7
    np.testing.assert_array_equal(
        pair.acceleration_limit[panda], [15.0, 7.5, 10.0, 12.5, 15.0, 20.0, 20.0]
    )


def test_fr3_limits_are_frankas_published_figures() -> None:
    names = [f"arm{k}_fr3_joint{i}" for k in (1, 2) for i in range(1, 8)]  # two copies
    limits = acceleration_limits(names, np.full(14, 2.62))
    np.testing.assert_array_equal(limits, np.full(14, 10.0))  # FR3: 10 rad/s^2 on every joint


def test_unpublished_limits_follow_the_full_speed_rule(pair: coopik.DualArm) -> None:
    iiwa = [i for i, name in enumerate(pair.joint_names) if name.startswith("iiwa_")]
    assert len(iiwa) == 7
    expected = pair.velocity_limit[iiwa] / FULL_SPEED_TIME
    np.testing.assert_allclose(pair.acceleration_limit[iiwa], expected)
    assert pair.acceleration_limit[iiwa].max() < 20.0  # below the Panda's fastest joints
    torso = coopik.DualArm.from_urdf(TORSO_URDF, ("left_hand", "right_hand"))
    np.testing.assert_allclose(torso.acceleration_limit, torso.velocity_limit / FULL_SPEED_TIME)


def test_two_copies_of_a_robot_keep_their_published_figures() -> None:
    limits = acceleration_limits(["arm2_panda_joint2", "other"], np.array([2.175, 0.0]))
    assert limits[0] == 7.5 and limits[1] == np.inf  # no URDF velocity either: no limit


# --- the hard rows --------------------------------------------------------------------------


def test_acceleration_rows_bound_the_change_from_the_previous_command(
    pair: coopik.DualArm,
) -> None:
    dt, prev = 0.005, np.linspace(-0.5, 0.5, pair.nq)
    limits = coopik.JointAccelerationLimits(dt, scale=0.5)
    rows = limits.rows(StepState.at(pair, pair.neutral(), qdot_prev=prev))
    np.testing.assert_allclose(rows.ub - prev, 0.5 * dt * pair.acceleration_limit)
    np.testing.assert_allclose(prev - rows.lb, 0.5 * dt * pair.acceleration_limit)
    at_rest = limits.rows(StepState.at(pair, pair.neutral()))
    np.testing.assert_allclose(at_rest.ub, 0.5 * dt * pair.acceleration_limit)
    with pytest.raises(ValueError, match="dt > 0"):
        coopik.JointAccelerationLimits(0.0)
    with pytest.raises(ValueError, match="scale > 0"):
        coopik.JointAccelerationLimits(0.01, scale=0.0)


def test_braking_bound_lets_a_joint_stop_at_its_margin(pair: coopik.DualArm) -> None:
    dt, margin, braking = 0.005, 0.05, 0.25
    limits = coopik.JointPositionLimits(dt, margin, gain=0.5, braking=braking)
    q = pair.neutral()
    distance = np.full(pair.nq, 0.2)
    q = pair.upper - margin - distance
    rows = limits.rows(StepState.at(pair, q))
    stop = np.sqrt(2 * braking * pair.acceleration_limit * distance)
    np.testing.assert_allclose(rows.ub, np.minimum(0.5 * distance / dt, stop))
    assert np.all(rows.ub < 0.5 * distance / dt)  # the braking bound is the tighter one here
    # Following the bound from the start, a joint never needs more than its limit to obey it.
    a, d, v = pair.acceleration_limit[0], 0.3, 0.0
    for _ in range(2000):
        bound = min(0.5 * d / dt, np.sqrt(2 * braking * a * d))
        v_next = min(v + a * dt, bound)
        assert v - v_next <= a * dt + 1e-12
        v, d = v_next, d - v_next * dt
        assert d >= 0
    with pytest.raises(ValueError, match="braking"):
        coopik.JointPositionLimits(dt, braking=1.5)


def test_qp_hard_commands_stay_within_the_acceleration_limits() -> None:
    result = run_case(coopik.load_scenario(PAPER).case("qp-hard"))
    metrics = result.metrics
    assert metrics["completed"] and metrics["status_counts"]["solved"] == metrics["steps"]
    assert 0 < metrics["max_acceleration_ratio"] <= 1.0  # the margin takes the round-off
    assert not metrics["collided"] and not metrics["joint_limits_violated"]


# --- the start ramp -------------------------------------------------------------------------


def test_start_ramp_is_a_smoothstep() -> None:
    assert start_ramp(0.0, 0.2) == 0.0 and start_ramp(0.1, 0.2) == pytest.approx(0.5)
    assert start_ramp(0.2, 0.2) == 1.0 and start_ramp(5.0, 0.2) == 1.0
    assert start_ramp(0.0, 0.0) == 1.0
    assert start_ramp(0.01, 0.2) < 0.01  # zero initial slope


def test_without_the_ramp_the_obstacle_case_jumps_and_with_it_does_not() -> None:
    case = coopik.load_scenario(PAPER).case("obstacle")
    ramped = case.controller().run(case.q0, 0.05)
    case.spec.solver.ramp_in = 0.0
    jumped = case.controller().run(case.q0, 0.05)
    limit = case.system.acceleration_limit
    assert (np.abs(jumped.joint_acceleration[0]) / limit).max() > 1.0  # the jump
    assert np.abs(ramped.qdot[0]).max() < 1e-12  # round-off: the primary task is at rest
    assert (np.abs(ramped.joint_acceleration) / limit).max() < 0.5


@pytest.mark.parametrize("path", SHIPPED, ids=[p.stem for p in SHIPPED])
def test_every_shipped_case_starts_from_rest_without_a_jump(path) -> None:
    for case in coopik.load_scenario(path).cases.values():
        metrics = run_case(case, duration=0.3).metrics
        assert metrics["max_acceleration_ratio"] <= 1.0, case.name


# --- metrics and figure ---------------------------------------------------------------------


def test_acceleration_metrics_come_from_the_commands() -> None:
    case = coopik.load_scenario(PAPER).case("obstacle+limits")
    result = run_case(case, duration=0.5)
    record = result.record
    commands = np.vstack([np.zeros(case.system.nq), record.qdot[: record.steps]])
    qddot = np.diff(commands, axis=0) / case.spec.dt
    metrics = result.metrics
    assert metrics["max_joint_acceleration"] == pytest.approx(np.abs(qddot).max())
    ratio = (np.abs(qddot) / case.system.acceleration_limit).max()
    assert metrics["max_acceleration_ratio"] == pytest.approx(ratio)
    assert metrics["fast_steps"] == metrics["steps"]  # the default: the compiled step
    assert metrics["fast_declined"] is None


def test_fast_steps_count_the_compiled_kernels_answers() -> None:
    case = coopik.load_scenario(PAPER).case("obstacle+limits")
    record = case.controller(fast=True).run(case.q0, 0.1)
    assert record.fast_steps == record.steps == 20
    reference = case.controller(fast=False).run(case.q0, 0.1)
    assert reference.fast_steps == 0 and "fast=False" in reference.fast_declined
    problems = case.controller().run(case.q0, 0.1, keep_problems=True)
    assert problems.fast_steps == 0 and "keep_problems" in problems.fast_declined


def test_coopik_run_writes_the_acceleration_figure(tmp_path) -> None:
    out = tmp_path / "out"
    assert (
        main(["run", str(PAPER), "--case", "qp-hard", "--duration", "0.05", "--out", str(out)]) == 0
    )
    assert (out / "joint_acceleration.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
