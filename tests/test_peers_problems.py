"""`benchmarks/peers.py`'s problems: each builds, its target starts at the start and moves, and
at a state off the target every runner answers, finite and within its hard limits, with
coopik's compiled step giving its reference step's answer (pink is in the ``peers`` extra:
skipped without it)."""

from __future__ import annotations

import argparse

import numpy as np
import pytest
from conftest import load_benchmark

import coopik
from coopik.tasks import pose_error

pytest.importorskip("pink")

TOL = 1e-9  # rad/s, relative to 1 + |qdot|: the compiled step against the reference

peers = load_benchmark("peers")


@pytest.fixture(scope="module", params=list(peers.PROBLEMS))
def built(request):
    """A problem, its model and its moving target."""
    problem = peers.PROBLEMS[request.param]()
    system = problem.make_system()
    target = problem.moving(system.relative_pose(problem.q0))
    return request.param, problem, system, target


def test_default_problem_is_the_first_one() -> None:
    problem = peers.PROBLEMS["panda-ready"]()
    assert next(iter(peers.PROBLEMS)) == "panda-ready"
    assert (problem.dt, problem.duration) == (0.01, 4.5)
    np.testing.assert_array_equal(problem.q0, peers.start_configuration())


def test_target_starts_at_the_start_and_moves(built) -> None:
    _, problem, system, target = built
    T0 = system.relative_pose(problem.q0)
    np.testing.assert_allclose(target(0.0)[0], T0, atol=1e-12)
    farthest = max(
        np.linalg.norm(pose_error(target(t)[0], T0)) for t in np.linspace(0.0, problem.duration, 31)
    )
    assert farthest > 0.03
    np.testing.assert_allclose(target(problem.duration)[0], T0, atol=1e-9)  # back and held


def test_every_runner_answers_within_its_limits(built) -> None:
    name, problem, system, target = built
    args = argparse.Namespace(velocity_limit=False, pink_equality=False, coopik_gain=10.0)
    runners = peers.make_runners(system, problem, target, args)
    q, t = problem.q0, problem.duration / 4  # the target has moved away from the start
    answers = {}
    for runner in runners:
        qdot, ok = runner.step(q, t)
        assert ok and np.isfinite(qdot).all(), runner.name
        answers[runner.name] = qdot
    for solver in peers.COOPIK_SOLVERS:
        reference = answers[f"coopik:{solver}"]
        tol = TOL * (1.0 + np.abs(reference).max())
        np.testing.assert_allclose(answers[f"coopik:{solver}/fast"], reference, atol=tol)
    limited = [n for n in answers if n.startswith("pink") or "daqp-direct" in n]
    if name == "ur5-hold":
        v_max = peers.VELOCITY_SCALE * system.velocity_limit
        for runner in limited:
            # pink's variable is dq = qdot dt, met to the QP's tolerance (proxqp's: ~1e-6)
            slack = 1e-5 / problem.dt if runner.startswith("pink") else 1e-6 * v_max
            assert np.all(np.abs(answers[runner]) <= v_max + slack), runner
        # the limit binds here: the closed form, which has none, goes past it
        assert np.any(np.abs(answers["coopik:closed-form"]) > v_max)
    if name == "panda-reach":
        for runner in limited:
            q_next = q + answers[runner] * problem.dt
            assert np.all((system.lower - 1e-6 <= q_next) & (q_next <= system.upper + 1e-6))


def test_compiled_step_answers_every_step(built) -> None:
    _, problem, system, target = built
    runner = peers.CoopikRunner(system, problem, target, "daqp-direct/fast")
    record = runner.controller.run(problem.q0, 50 * problem.dt)
    assert record.steps == 50 and record.fast_steps == record.steps
    assert isinstance(runner.controller, coopik.Controller)
