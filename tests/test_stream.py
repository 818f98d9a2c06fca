"""`Controller.stream`: the on-line loop step by step, the same one `Controller.run` records;
`Step.qdot`; a measured state fed in is the next step's."""

from __future__ import annotations

import gc
import itertools

import numpy as np
import pytest
from conftest import SCENARIOS

import coopik
from coopik.stream import Stream, StreamStep

DURATION = 0.1  # s: 20 steps of paper.yaml's dt


@pytest.fixture(scope="module")
def case() -> coopik.scenario.Case:
    return coopik.load_scenario(SCENARIOS / "paper.yaml").case("obstacle+limits")


def round_off(steps: int, scale: float) -> float:
    """What `steps` Euler steps of values about `scale` may gather in round-off."""
    return 1e3 * steps * np.finfo(float).eps * (1.0 + scale)


@pytest.mark.parametrize("compiled", [True, False])
def test_a_stream_is_the_run_step_by_step(case, compiled):
    controller = case.controller()
    record = controller.run(case.q0, DURATION, keep_problems=not compiled)
    stream = controller.stream(case.q0, until=DURATION, compiled=compiled)
    with stream:
        steps = list(stream)
    assert stream.done and stream.stopped_because is None
    assert [s.k for s in steps] == list(range(record.steps))
    assert (stream.fast is not None) == compiled
    assert stream.fast_steps == record.fast_steps == (record.steps if compiled else 0)
    scale = float(np.abs(record.q).max())
    tol = round_off(record.steps, scale)
    np.testing.assert_allclose([s.t for s in steps], record.t[:-1], rtol=0, atol=tol)
    np.testing.assert_allclose([s.q for s in steps], record.q[:-1], rtol=0, atol=tol)
    np.testing.assert_allclose([s.qdot for s in steps], record.qdot[:-1], rtol=0, atol=tol)
    np.testing.assert_allclose(stream.q, record.q[-1], rtol=0, atol=tol)  # integrated last
    assert [s.status for s in steps] == record.status
    np.testing.assert_allclose(stream.qdot_prev, steps[-1].qdot, rtol=0, atol=0)
    # integration is explicit Euler on the commands
    for before, after in itertools.pairwise(steps):
        np.testing.assert_allclose(
            after.q, before.q + before.qdot * controller.dt, rtol=0, atol=tol
        )


def test_step_qdot_is_the_solution_s(case):
    controller = case.controller()
    step = controller.step(case.q0, 0.3)
    assert step.qdot is step.solution.qdot
    assert np.linalg.norm(step.qdot) > 0  # a moving task: the check is not on zeros


def test_a_measured_state_is_the_next_step_s(case):
    controller = case.controller(fast=False)  # the reference: the judge is the same function
    stream = controller.stream(case.q0, until=DURATION)
    first = [next(stream) for _ in range(5)]
    integrated = stream.q.copy()
    offset = np.linspace(-0.02, 0.02, controller.system.nq)  # rad: a measurement's error
    measured = integrated + offset
    step = stream.send(measured)
    assert step.k == 5 and step.t == pytest.approx(5 * controller.dt)
    np.testing.assert_array_equal(step.q, measured)
    expected = controller.outcome(measured, step.t, first[-1].qdot).qdot
    scale = float(np.abs(expected).max())
    np.testing.assert_allclose(step.qdot, expected, rtol=0, atol=round_off(1, scale))
    unmeasured = controller.outcome(integrated, step.t, first[-1].qdot).qdot
    assert np.abs(unmeasured - expected).max() > 1e3 * round_off(1, scale)  # it made a change
    np.testing.assert_allclose(
        stream.q, measured + step.qdot * controller.dt, rtol=0, atol=round_off(1, 1.0)
    )
    stream.measure(case.q0)  # the other way in
    assert next(stream).q.tolist() == case.q0.tolist()
    measured[:] = 0.0  # the stream holds its own copy
    assert step.q.tolist() == (integrated + offset).tolist()


def test_a_stream_without_an_end_runs_until_the_caller_stops(case):
    stream = case.controller().stream(case.q0)
    assert isinstance(stream, Stream) and stream.steps is None
    steps = [next(stream) for _ in range(3)]
    assert all(isinstance(s, StreamStep) and s.ok for s in steps)
    assert not stream.done and stream.k == 3
    assert stream.t == pytest.approx(3 * case.spec.dt)


def test_a_stream_block_runs_without_collector_pauses(case):
    stream = case.controller().stream(case.q0, until=DURATION)
    assert gc.isenabled()
    with stream:
        seen = [gc.isenabled() for _ in stream]
    assert seen == [False] * stream.k
    assert gc.isenabled()


def test_a_stream_stops_after_the_step_that_stops_a_run():
    case = coopik.load_scenario(SCENARIOS / "infeasible.yaml").case("stop")
    controller = case.controller()
    record = controller.run(case.q0, case.spec.duration)
    assert record.stopped_because is not None  # the scenario's point
    stream = controller.stream(case.q0, until=case.spec.duration)
    steps = list(stream)
    assert stream.stopped_because == record.stopped_because
    assert len(steps) == record.steps and steps[-1].status is coopik.SolveStatus.INFEASIBLE
    np.testing.assert_array_equal(stream.q, steps[-1].q)  # the stopping step is not integrated
    with pytest.raises(StopIteration):
        next(stream)


def test_bad_stream_input_is_refused(case):
    controller = case.controller()
    with pytest.raises(ValueError, match="shorter than one step"):
        controller.stream(case.q0, until=controller.dt / 3)
    with pytest.raises(ValueError, match="shape"):
        controller.stream(case.q0[:-1])
    stream = controller.stream(case.q0)
    with pytest.raises(ValueError, match="non-finite"):
        stream.measure(np.full(controller.system.nq, np.nan))
