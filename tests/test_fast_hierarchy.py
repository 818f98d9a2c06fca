"""The compiled null-space hierarchy (`coopik.fast._kernels.null_space`) against the reference
`coopik.solvers.hierarchy.solve_hierarchy`: the same answer and the same dropped directions on
random hierarchies, rank-deficient levels and damping included; and whole runs whose levels mix
every compiled task kind and a Python task (`coopik.fast._levels`), in several orders."""

from __future__ import annotations

import re
from dataclasses import dataclass, replace

import numpy as np
import pytest
from conftest import SCENARIOS

import coopik
from coopik.constraints import JointVelocityLimits
from coopik.fast import FastStep, UnsupportedStepError
from coopik.fast import _kernels as k
from coopik.problem import SolveStatus
from coopik.runner import run_case
from coopik.solvers.closed_form import RCOND
from coopik.solvers.hierarchy import HierarchicalProblem, HierarchySolver, Level, solve_hierarchy
from coopik.tasks import HandPose, Posture, Ramp, SecondaryTask, TaskRows

TOL = 1e-9
"""rad/s, relative to ``1 + |qdot|`` (as tests/test_fast_coverage.py)."""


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


def test_null_space_kernel_forgets_the_last_steps_dropped_directions() -> None:
    """A level the freedom never reaches (an earlier level took it all) drops nothing, even
    when it dropped directions at the call before."""
    eye = np.eye(14)
    JR, xdot = eye[:6], np.ones(6)
    twice = np.vstack([eye[6], eye[6] + 1e-13 * eye[7]])  # all but one row twice: 1 dropped
    dropped, cutoffs = np.zeros(4, dtype=np.int64), np.zeros(4)
    k.null_space(JR, xdot, twice, np.ones(2), np.array([3, 3]), 3, 0.0, RCOND, dropped, cutoffs)
    assert dropped.tolist() == [0, 0, 0, 1]
    A = np.vstack([eye, twice])  # level 1 takes every direction left: levels 2, 3 get none
    level = np.array([1] * 14 + [3, 3])
    k.null_space(JR, xdot, A, np.ones(16), level, 3, 0.0, RCOND, dropped, cutoffs)
    assert dropped.tolist() == [0, 0, 0, 0]


@dataclass
class SteadyTool(SecondaryTask):
    """A user's own task, in Python: keep half of the tool's (hand 2's) last angular velocity,
    held more firmly the farther the closest pair is. It reads the pair readings and the
    previous command, which the compiled step hands over."""

    name: str = "steady_tool"

    def rows(self, state: coopik.StepState) -> TaskRows:
        J = state.system.hand_jacobian(2)[3:]
        previous = np.zeros(state.system.nq) if state.qdot_prev is None else state.qdot_prev
        weights = np.full(3, 0.2 + float(state.pairs.distance.min()))
        labels = tuple(f"{self.name}:{axis}" for axis in ("rx", "ry", "rz"))
        return TaskRows(J, 0.5 * (J @ previous), weights, labels)


ORDERS = {
    # the Python task repeats directions that hand 1's orientation and the primary fix: dropped
    "hand-first": ["hand1_orientation", "steady_tool", "obstacles", "joint_limits", "posture"],
    # hand 1's orientation and the posture unlisted: one last level shared by both
    "limits-first": ["joint_limits", "obstacles", "steady_tool"],
    # the posture takes every direction left: no level after it gets any
    "posture-first": ["posture", "obstacles"],
    "obstacles-first": ["obstacles", "hand1_orientation", "joint_limits", "steady_tool", "posture"],
}
"""Priority orders of `mixed_hierarchy`'s tasks."""


def mixed_hierarchy(order: list[str], rows_kind: str) -> tuple[coopik.Controller, np.ndarray]:
    """paper.yaml's obstacle+limits (its obstacle and joint-limit tasks with their weight ramps,
    damping and start ramp) as the null-space hierarchy `order` of them, a posture, hand 1's
    world orientation held and `SteadyTool`; the reference step (fast=False), and its q0."""
    case = coopik.load_scenario(SCENARIOS / "paper.yaml").case("obstacle+limits")
    base = case.controller(fast=False)
    obstacles, limits = base.secondary
    hand1 = base.system.hand_poses(case.q0)[0].copy()
    secondary = [
        replace(obstacles, rows_kind=rows_kind),
        limits,
        Posture(case.q0, gain=1.0, weight=0.05),
        HandPose(
            1, lambda t: (hand1, np.zeros(6)), position=False, orientation_gain=5.0, weight=0.7
        ),
        SteadyTool(),
    ]
    controller = coopik.Controller(
        base.system, base.primary, secondary, dt=base.dt, solver=HierarchySolver(order),
        damping=base.damping, proximity=base.proximity, fast=False, ramp_in=base.ramp_in,
    )  # fmt: skip
    return controller, case.q0


def assert_compiled_is_the_reference(controller: coopik.Controller, q0, duration: float) -> int:
    """At every state of the reference's run the kernel gives its qdot, its message (the
    dropped directions) and its active rows, every task having rows at some step; the compiled
    run answers every step and follows the same trajectory. Returns the steps with a note."""
    record = controller.run(q0, duration)
    for task in controller.secondary:  # every task has rows at some step: all are compared
        assert record.active_rows[task.name].max() > 0, task.name
    fast = FastStep(controller)
    previous = np.vstack([np.zeros(controller.system.nq), record.qdot[:-1]])
    notes = 0
    for q, t, prev in zip(record.q[:-1], record.t, previous, strict=False):
        reference = controller.outcome(q, float(t), prev)
        assert reference.status is SolveStatus.SOLVED, f"t = {t}: {reference.message}"
        qdot, ok = fast._kernel_solve(q, float(t), prev)
        assert ok, f"t = {t}: {fast._declined}"
        tol = TOL * (1.0 + np.abs(reference.qdot).max())
        np.testing.assert_allclose(qdot, reference.qdot, rtol=0, atol=tol, err_msg=f"t = {t}")
        assert fast._message == reference.message, f"t = {t}"
        assert fast._rows() == reference.rows, f"t = {t}"
        notes += bool(reference.message)
    controller.fast_step = fast
    compiled = controller.run(q0, duration)
    assert compiled.fast_steps == compiled.steps == record.steps
    np.testing.assert_allclose(compiled.q, record.q, rtol=0, atol=1e-8)
    return notes


MIXED_DEFAULT_RUN = {("hand-first", "normal"), ("obstacles-first", "point")}
"""The (order, rows) pairs of the default run, one of each kind of rows; the other six are
`slow` (`python -m pytest -m slow`): 1100 steps of reference and kernel, 6 s of CPU each."""


@pytest.mark.parametrize(
    ("order", "rows_kind"),
    [
        pytest.param(
            tasks,
            rows,
            id=f"{name}-{rows}",
            marks=() if (name, rows) in MIXED_DEFAULT_RUN else pytest.mark.slow,
        )
        for name, tasks in ORDERS.items()
        for rows in ("normal", "point")
    ],
)
def test_mixed_hierarchy_is_compiled_and_the_reference(order: list[str], rows_kind: str) -> None:
    controller, q0 = mixed_hierarchy(order, rows_kind)
    notes = assert_compiled_is_the_reference(controller, q0, 5.5)
    if order[:2] == ["hand1_orientation", "steady_tool"]:
        assert notes == 1100  # its 3 directions are dropped at every step


def test_independent_mode_hierarchy_is_compiled_and_the_reference() -> None:
    """Independent operation (hand 1 rises 5 cm/s, hand 2 holds its pose) as level 0, for 1 s
    (past 1.2 s the arms near a singularity, qdot grows past 1 rad/s and round-off with it).
    `SteadyTool` asks for hand 2's angular velocity, which level 0 fixes: its directions are
    dropped at every step."""
    controller, q0 = mixed_hierarchy([], "normal")
    obstacles, limits, posture, _hand1, steady = controller.secondary
    hand1, hand2 = (pose.copy() for pose in controller.system.hand_poses(q0))
    rise = np.array([0.0, 0.0, 0.05, 0.0, 0.0, 0.0])
    # two joints inside the margin from the start, one of them at weight 0 (a row counted, as
    # the reference counts it, but left out of its level)
    near = replace(limits, margin=0.9, weight=Ramp(1.0, start=0.85, full=0.5))

    def rising(t: float) -> tuple[np.ndarray, np.ndarray]:
        T = hand1.copy()
        T[2, 3] += rise[2] * t
        return T, rise

    primary = coopik.IndependentTask(
        HandPose(1, rising), HandPose(2, lambda t: (hand2, np.zeros(6)))
    )
    controller = coopik.Controller(
        controller.system, primary, [obstacles, steady, near, posture], dt=controller.dt,
        solver=HierarchySolver(["steady_tool", "obstacles", "joint_limits"]),
        damping=controller.damping, proximity=controller.proximity, fast=False,
        ramp_in=controller.ramp_in,
    )  # fmt: skip
    assert assert_compiled_is_the_reference(controller, q0, 1.0) == 200


def test_hard_constraints_with_the_null_space_hierarchy_are_refused_by_name() -> None:
    """The reference's null-space hierarchy ignores inequalities (UNSUPPORTED), so the
    compiled step does not take them: the reference step runs and says so."""
    controller, q0 = mixed_hierarchy(ORDERS["limits-first"], "normal")
    controller.constraints.append(JointVelocityLimits())
    assert controller.outcome(q0, 0.0).status is SolveStatus.UNSUPPORTED
    with pytest.raises(UnsupportedStepError, match="JointVelocityLimits with hierarchy:null"):
        FastStep(controller)
