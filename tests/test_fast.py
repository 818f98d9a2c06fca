"""The compiled step (`coopik.fast`) against the reference numpy step, along whole runs."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
import yaml
from scipy.linalg import lapack

import coopik
from coopik.fast import SUPPORTED, FastStep, UnsupportedStepError
from coopik.fast import _kernels as kernels
from coopik.scenario import ScenarioError, scenario_from_document
from coopik.solvers.closed_form import _well_conditioned
from coopik.tasks import TaskRows

SCENARIOS = Path(__file__).resolve().parent.parent / "configs" / "scenarios"
PAPER = SCENARIOS / "paper.yaml"
TOL = 1e-9  # rad/s: the bar for "the same qdot"


def paper_case(name: str = "obstacle+limits") -> coopik.Case:
    return coopik.load_scenario(PAPER).case(name)


def assert_same_along(controller: coopik.Controller, q0: np.ndarray, duration: float) -> int:
    """Run the reference; at every state it visits (with the previous command) the kernel must
    answer (no fallback) with the reference's qdot. Returns the number of steps checked."""
    return assert_kernel_along(controller, controller.run(q0, duration))


def assert_kernel_along(controller: coopik.Controller, record: coopik.Record) -> int:
    """At every state the reference's `record` (a run of `controller`) visits, with the previous
    command, the kernel must answer (no fallback) with the reference's qdot. Returns the number
    of steps checked."""
    assert record.fast_steps == 0, "pass a controller with fast=False: the reference"
    assert record.stopped_because is None
    fast = FastStep(controller)
    previous = np.vstack([np.zeros(controller.system.nq), record.qdot[:-1]])
    for q, t, qdot, prev in zip(record.q[:-1], record.t, record.qdot, previous, strict=False):
        answer, solved_by_kernel = fast._kernel_solve(q, float(t), prev)
        assert solved_by_kernel, f"the kernel declined the step at t = {t}"
        np.testing.assert_allclose(answer, qdot, rtol=0, atol=TOL, err_msg=f"t = {t}")
    return record.steps


@pytest.mark.parametrize("solver", ["closed-form", "daqp-direct"])
def test_paper_scenario_whole_run_matches_reference(solver: str) -> None:
    case = paper_case()
    steps = assert_same_along(case.controller(solver, fast=False), case.q0, case.spec.duration)
    assert steps == 1100


def test_fast_run_records_the_reference_run() -> None:
    case = paper_case()
    reference = case.controller(fast=False).run(case.q0, case.spec.duration)
    fast = case.controller(fast=True).run(case.q0, case.spec.duration)
    np.testing.assert_allclose(fast.q, reference.q, rtol=0, atol=TOL)
    np.testing.assert_allclose(fast.qdot, reference.qdot, rtol=0, atol=TOL)
    np.testing.assert_allclose(fast.error, reference.error, rtol=0, atol=TOL)
    np.testing.assert_allclose(fast.min_distance, reference.min_distance, rtol=0, atol=TOL)
    assert fast.status == reference.status
    for name, rows in reference.active_rows.items():
        np.testing.assert_array_equal(fast.active_rows[name], rows)
    assert reference.active_rows["obstacles"].max() > 0  # the obstacle rows were exercised
    assert reference.active_rows["joint_limits"].max() > 0


def test_qp_hard_constraints_compile_and_match_reference() -> None:
    case = paper_case("qp-hard")
    kinds = {type(c) for c in case.controller().constraints}
    assert kinds == {
        coopik.JointPositionLimits,
        coopik.JointVelocityLimits,
        coopik.JointAccelerationLimits,
        coopik.CollisionDampers,
    }
    controller = case.controller(fast=False)
    reference = controller.run(case.q0, case.spec.duration, keep_problems=True)
    assert assert_kernel_along(controller, reference) == 1100
    fast = case.controller(fast=True).run(case.q0, case.spec.duration)
    assert fast.fast_steps == fast.steps == reference.steps
    np.testing.assert_allclose(fast.q, reference.q, rtol=0, atol=TOL)
    np.testing.assert_allclose(fast.qdot, reference.qdot, rtol=0, atol=TOL)
    # the constraints were exercised: damper rows and bounds active along the run
    active_rows = [
        p.G @ v >= p.h - 1e-9 for p, v in zip(reference.problems, reference.qdot, strict=False)
    ]
    at_bound = [
        (v <= p.lb + 1e-9) | (v >= p.ub - 1e-9)
        for p, v in zip(reference.problems, reference.qdot, strict=False)
    ]
    # (the obstacle wish keeps the arms apart, so a damper binds on only 10 steps of qp-hard)
    assert sum(bool(a.any()) for a in active_rows) >= 5
    assert sum(bool(b.any()) for b in at_bound) > 100


def test_hard_constraints_against_world_obstacles_match_reference() -> None:
    document = world_obstacle_document()
    document["secondary"] = {"obstacles": {"enabled": False}}
    document["constraints"] = {
        "joint_positions": {"enabled": True, "margin": 0.05, "braking": 0.25},
        "joint_velocities": {"enabled": True, "scale": 0.5},
        "collision_dampers": {"enabled": True, "influence_distance": 0.2},
    }  # no acceleration limits: the start lies inside an obstacle, the dampers push out at once
    document["solver"] = {"name": "daqp-direct", "damping": 0.01}
    case = scenario_from_document(document, PAPER).case("base")
    controller = case.controller(fast=False)
    labels = controller.proximity.labels
    assert any(label.endswith("|block") for label in labels)
    assert assert_same_along(controller, case.q0, case.spec.duration) == 400


@dataclass
class PushClosestPair:
    """A user's own task, in Python: one row separating the closest watched pair (it reads the
    pair readings, which the compiled step hands over from the kernel)."""

    speed: float = 0.02
    weight: float = 0.5
    name: str = "push_closest"

    def rows(self, state: coopik.StepState) -> TaskRows:
        pairs, system = state.pairs, state.system
        i = int(np.argmin(pairs.distance))
        n = pairs.normal[i : i + 1]
        J = system.normal_rows(pairs.frame_a[i : i + 1], pairs.point_a[i : i + 1], n)
        J -= system.normal_rows(pairs.frame_b[i : i + 1], pairs.point_b[i : i + 1], n)
        label = f"{self.name}:{pairs.labels[i]}"
        return TaskRows(J, np.array([self.speed]), np.array([self.weight]), (label,))


@pytest.mark.parametrize("solver", ["closed-form", "daqp-direct"])
def test_a_python_task_joins_the_compiled_rows(solver: str) -> None:
    case = paper_case("obstacle+limits")
    controller = case.controller(solver, fast=False)
    controller.secondary.append(PushClosestPair())
    reference = controller.run(case.q0, case.spec.duration)
    assert_kernel_along(controller, reference)
    controller.fast_step = FastStep(controller)
    fast = controller.run(case.q0, case.spec.duration)
    assert fast.fast_steps == fast.steps == 1100
    np.testing.assert_allclose(fast.qdot, reference.qdot, rtol=0, atol=TOL)
    np.testing.assert_array_equal(fast.active_rows["push_closest"], 1)


def test_a_changed_part_gets_a_new_compiled_step() -> None:
    controller = paper_case("obstacle+limits").controller()
    first = controller.fast_step
    assert isinstance(first, FastStep) and controller.fast_declined is None
    q0 = paper_case().q0
    controller.secondary.append(PushClosestPair())
    record = controller.run(q0, 0.05)
    assert controller.fast_step is not first
    assert record.fast_steps == record.steps == 10 and record.fast_declined is None
    np.testing.assert_array_equal(record.active_rows["push_closest"], 1)
    controller.solver = coopik.make_solver("qp:quadprog")  # not compiled: the reference, named
    record = controller.run(q0, 0.05)
    assert record.fast_steps == 0 and "solver 'qp:quadprog'" in record.fast_declined
    assert SUPPORTED not in record.fast_declined  # the part, not the whole list


def world_obstacle_document() -> dict:
    """paper.yaml's base case with a sphere, a capsule and a box in the arms' way, the paper's
    3-row point form, a hand-pose wish and no joint limits, over 2 s."""
    document = yaml.safe_load(PAPER.read_text())
    document.pop("cases")
    document["duration"] = 2.0
    document["obstacles"] = {
        "ball": {"type": "sphere", "center": [0.45, 0.15, 0.55], "radius": 0.06},
        "bar": {"type": "capsule", "a": [0.3, -0.3, 0.35], "b": [0.5, -0.3, 0.35], "radius": 0.03},
        "block": {
            "type": "box",
            "center": [0.40, 0.0, 0.05],
            "half_extents": [0.10, 0.25, 0.05],
            "rpy": [0.0, 0.1, 0.3],
        },
    }
    document["secondary"]["obstacles"]["rows"] = "point"
    document["secondary"]["joint_limits"] = {"enabled": False}
    document["secondary"]["hand_pose"] = [
        {"hand": 1, "position": False, "orientation": True, "weight": 0.5}
    ]
    return document


def test_more_obstacles_than_sensors_compile_and_match_reference() -> None:
    """An obstacle's index is no sensor's: more obstacles than capsules (the pair table's
    arm-pair column was once read for every pair)."""
    document = world_obstacle_document()
    document["duration"] = 0.1
    rng = np.random.default_rng(3)
    for i in range(40):
        centre = [0.45 + rng.normal(scale=0.1), rng.normal(scale=0.3), 0.3 + abs(rng.normal())]
        document["obstacles"][f"s{i}"] = {"type": "sphere", "center": centre, "radius": 0.02}
    case = scenario_from_document(document, PAPER).case("base")
    controller = case.controller(fast=False)
    assert len(controller.proximity.sensors) < 40
    assert assert_same_along(controller, case.q0, case.spec.duration) == 20
    assert case.controller(fast=True).run(case.q0, 0.02).fast_steps == 4


def test_world_obstacles_point_rows_and_hand_pose_match_reference() -> None:
    case = scenario_from_document(world_obstacle_document(), PAPER).case("base")
    controller = case.controller(fast=False)
    record = controller.run(case.q0, case.spec.duration)
    # every kind of pair is in play: arm against arm, against the sphere/capsule, the box
    labels = controller.proximity.labels
    assert any(label.endswith("|block") for label in labels)
    assert any(label.endswith("|ball") for label in labels)
    assert record.active_rows["obstacles"].max() >= 3
    assert record.active_rows["hand1_orientation"].min() == 3
    assert_same_along(controller, case.q0, case.spec.duration)
    pairs = controller.proximity
    fast = FastStep(controller)
    q = record.q[len(record.q) // 2]
    controller.system.update(q)
    readings = pairs.read()
    fast._kernel_solve(q, 1.0)
    read = ~np.isnan(fast._normal[:, 0])  # the pairs the step needs (see sensor_pairs)
    assert read.any() and not read.all()
    np.testing.assert_allclose(fast._distance[read], readings.distance[read], rtol=0, atol=1e-12)
    np.testing.assert_allclose(fast._normal[read], readings.normal[read], rtol=0, atol=1e-9)
    assert_unread_pairs_far(fast, readings)


def assert_unread_pairs_far(fast: FastStep, readings) -> None:
    """`sensor_pairs`' promise: every pair within reach, and the closest, read exactly; an
    unread pair's distance a lower bound of the true one, beyond the reach."""
    read = ~np.isnan(fast._normal[:, 0])
    reach = fast._reach[0]
    assert (readings.distance[~read] > reach).all()
    assert (fast._distance[~read] <= readings.distance[~read] + 1e-12).all()
    assert (fast._distance[~read] > reach).all()
    assert ((readings.distance >= reach) | read).all()
    assert fast._info[2] == pytest.approx(readings.distance.min(), abs=1e-12)


@pytest.mark.parametrize("reach", [-np.inf, 0.0, 0.1, 0.3, np.inf])
def test_sensor_pairs_read_every_pair_within_reach(reach: float) -> None:
    """At random configurations and reaches, the pairs within reach (and the closest) are
    read as `Proximity.read` reads them, the rest bounded from below (brute force: every
    pair read)."""
    case = scenario_from_document(world_obstacle_document(), PAPER).case("base")
    controller = case.controller(fast=False)
    fast = FastStep(controller)
    fast._reach[0] = reach
    rng = np.random.default_rng(11)
    system = controller.system
    for _ in range(20):
        q = rng.uniform(np.maximum(system.lower, -3), np.minimum(system.upper, 3))
        fast._kernel_solve(q, 0.5)
        readings = controller.proximity.read()  # after the kernel's own update at q
        read = ~np.isnan(fast._normal[:, 0])
        np.testing.assert_allclose(fast._distance[read], readings.distance[read], atol=1e-12)
        assert_unread_pairs_far(fast, readings)
        if reach == np.inf:
            assert read.all()


def test_placements_copied_when_not_read_in_place(monkeypatch) -> None:
    """Where pinocchio's layout check fails (`_placements` None), the step copies each
    placement instead, and answers the same."""
    import coopik.fast.step as fast_step

    case = coopik.load_scenario(PAPER).case("obstacle+limits")
    controller = case.controller(fast=False)
    in_place = FastStep(controller)
    monkeypatch.setattr(fast_step, "_placements", lambda system: None)
    copied = FastStep(controller)
    assert in_place._placements is not None and copied._placements is None
    q = case.q0 + 0.05
    np.testing.assert_array_equal(in_place.qdot(q, 0.3), copied.qdot(q, 0.3))
    np.testing.assert_array_equal(in_place._P, copied._P)


def test_active_set_first_is_the_qp_answer_whenever_it_accepts() -> None:
    """`_kernels.active_set_first` against daqp on random QPs with bounds and rows: with an
    empty guess it accepts exactly when nothing binds; with daqp's own active set it accepts;
    with a wrong guess it refuses or gives daqp's answer, never another."""
    import daqp

    from coopik.solvers.direct import daqp_sense

    rng = np.random.default_rng(5)
    n, m, p = 14, 6, 5
    seen = {"empty": 0, "binding": 0, "daqp's": 0, "wrong refused": 0}
    row_pair = np.arange(p, dtype=np.int64) * 2  # rows of pairs 0, 2, 4, ...
    for _ in range(80):
        M = rng.normal(size=(20, n))
        P, f = M.T @ M + 0.1 * np.eye(n), rng.normal(size=n)
        JR, xdot = rng.normal(size=(m, n)), rng.normal(size=m)
        A = np.vstack([JR, rng.normal(size=(p, n))])
        limit = rng.uniform(0.3, 3.0)
        upper = np.concatenate([np.full(n, limit), xdot, rng.uniform(0.5, 5.0, p)])
        lower = np.concatenate([np.full(n, -limit), xdot, np.full(p, -np.inf)])
        reference, _, exitflag, _ = daqp.solve(P, f, A, upper, lower, daqp_sense(n, m, p))
        guess = np.zeros(n + 2 * p, dtype=np.int64)
        x, free = kernels.active_set_first(P, f, JR, xdot, A, upper, lower, n, p, row_pair, guess)
        if exitflag != 1:  # infeasible: the bounds leave no room for the equalities
            assert not free
            continue
        if free:
            seen["empty"] += 1
            np.testing.assert_allclose(x, reference, rtol=1e-9, atol=1e-9)
            continue
        seen["binding"] += 1
        assert not np.allclose(x, reference, rtol=1e-6, atol=1e-6)
        kernels.active_set(reference, A, upper, lower, n, m, p, row_pair, guess)
        assert guess.any()
        x, free = kernels.active_set_first(P, f, JR, xdot, A, upper, lower, n, p, row_pair, guess)
        if free:
            seen["daqp's"] += 1
            np.testing.assert_allclose(x, reference, rtol=1e-8, atol=1e-8)
        wrong = guess.copy()
        wrong[rng.integers(n)] = rng.choice([-1, 1])  # one bound more (or flipped)
        x, free = kernels.active_set_first(P, f, JR, xdot, A, upper, lower, n, p, row_pair, wrong)
        if free:
            np.testing.assert_allclose(x, reference, rtol=1e-8, atol=1e-8)
        else:
            seen["wrong refused"] += 1
    assert min(seen.values()) >= 5, seen


def two_pandas_controller(target: coopik.tasks.PoseTarget, damping: float = 0.0):
    base = np.eye(4)
    base[:3, :3] = np.diag([-1.0, -1.0, 1.0])
    base[:3, 3] = [1.0, 0.0, 0.0]
    system = coopik.DualArm.from_arms(coopik.Arm("panda"), coopik.Arm("panda", base=base))
    ready = np.array([0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785])
    q0 = np.concatenate([ready, ready])
    q0[6] = 2.65  # near a limit: the joint-limit rows are active
    T0 = system.relative_pose(q0)
    trajectory = target(T0)
    controller = coopik.Controller(
        system,
        coopik.RelativeTask(trajectory),
        [coopik.Posture(q0, gain=1.0, weight=1e-2), coopik.JointLimitAvoidance()],
        dt=0.01,
        damping=damping,
        fast=False,  # the reference; the tests build its FastStep
    )
    return controller, q0


@pytest.mark.parametrize("kind", ["trajectory", "constant"])
def test_peer_problem_matches_reference(kind: str) -> None:
    shift = coopik.pose_from([0.03, -0.02, 0.04], axis_angle=[0.1, 0.1, 0.26])

    def target(T0):
        if kind == "constant":
            return coopik.tasks.constant_target(T0 @ shift)
        return coopik.PoseTrajectory([T0, T0 @ shift, T0], [0.0, 2.0, 4.0])

    controller, q0 = two_pandas_controller(target)
    assert_same_along(controller, q0, 4.5)


def test_declined_steps_are_the_reference_steps() -> None:
    """Without secondary rows or damping H = 0: the kernel declines, the reference answers."""
    controller, q0 = two_pandas_controller(lambda T0: coopik.tasks.constant_target(T0))
    controller.secondary = []
    fast = FastStep(controller)
    _, solved_by_kernel = fast._kernel_solve(q0, 0.0)
    assert not solved_by_kernel
    reference = controller.step(q0, 0.0)
    np.testing.assert_array_equal(fast.qdot(q0, 0.0), reference.solution.qdot)
    outcome = fast.step(q0, 0.0)
    assert outcome.problem is not None and outcome.status is reference.solution.status


def random_rotations(rng: np.random.Generator, angles: np.ndarray) -> list[np.ndarray]:
    axes = rng.normal(size=(angles.size, 3))
    axes /= np.linalg.norm(axes, axis=1)[:, None]
    return [pin.exp3(a * axis) for a, axis in zip(angles, axes, strict=True)]


def test_log3_matches_pinocchio() -> None:
    rng = np.random.default_rng(3)
    angles = np.concatenate(
        [
            rng.uniform(0, np.pi - 0.2, 300),
            10.0 ** rng.uniform(-9, -3, 50),
            np.pi - 10.0 ** rng.uniform(-6, -0.7, 50),
            [0.0],
        ]
    )
    out = np.empty(3)
    for R in random_rotations(rng, angles):
        kernels.log3(R, out, 0)
        np.testing.assert_allclose(out, pin.log3(R), rtol=0, atol=1e-10)


def test_exp6_matches_pinocchio() -> None:
    rng = np.random.default_rng(4)
    R, p = np.empty((3, 3)), np.empty(3)
    for scale in (1e-7, 1e-3, 0.3, 2.0):
        for xi in rng.normal(size=(50, 6)) * scale:
            kernels.exp6(xi, R, p)
            M = pin.exp6(xi)
            np.testing.assert_allclose(R, M.rotation, rtol=0, atol=1e-14)
            np.testing.assert_allclose(p, M.translation, rtol=0, atol=1e-14)


def test_trajectory_in_the_kernel_matches_pose_trajectory() -> None:
    T0 = np.eye(4)
    T1 = coopik.pose_from([0.1, 0.2, 0.3], rpy=[0.3, -0.2, 1.0])
    T2 = coopik.pose_from([0.0, 0.1, 0.2], rpy=[3.0, 0.1, -1.0])
    trajectory = coopik.PoseTrajectory([T0, T1, T2], [0.5, 1.0, 2.5])
    times = np.array(trajectory._times)
    poses = np.array([pose.homogeneous for pose in trajectory.poses])
    screws = np.array(trajectory._xi)
    T, twist = np.empty((4, 4)), np.empty(6)
    for t in np.concatenate([[0.0, 0.5, 1.0, 2.5, 3.0], np.linspace(0.4, 2.6, 97)]):
        kernels.trajectory_at(times, poses, screws, t, T, twist)
        T_ref, twist_ref = trajectory(t)
        np.testing.assert_allclose(T, T_ref, rtol=0, atol=1e-14, err_msg=f"t = {t}")
        np.testing.assert_allclose(twist, twist_ref, rtol=0, atol=1e-14, err_msg=f"t = {t}")


def test_condition_test_is_never_laxer_than_the_reference() -> None:
    rng = np.random.default_rng(5)
    Q, _ = np.linalg.qr(rng.normal(size=(8, 8)))
    for cond, expected in ((1e3, True), (1e7, True), (1e10, False), (1e14, False)):
        M = Q @ np.diag(np.geomspace(1.0, 1.0 / cond, 8)) @ Q.T
        Li, ok = kernels.cholesky_inverse(M)
        assert ok is expected, cond
        if ok:
            np.testing.assert_allclose(Li @ M @ Li.T, np.eye(8), atol=1e-8)
    _, ok = kernels.cholesky_inverse(-np.eye(3))
    assert not ok
    # Against the reference's own test (LAPACK's rcond estimate): wherever the kernel accepts
    # a matrix, the reference does too; the sweep crosses both thresholds, so it sees matrices
    # both accept, both refuse, and ones only the reference accepts (the margin).
    verdicts = set()
    for n in (3, 8, 14):
        for seed in range(3):
            Q, _ = np.linalg.qr(np.random.default_rng(seed).normal(size=(n, n)))
            for cond in np.geomspace(1e6, 1e12, 40):
                M = Q @ np.diag(np.geomspace(1.0, 1.0 / cond, n)) @ Q.T
                M = 0.5 * (M + M.T)
                _, ok = kernels.cholesky_inverse(M)
                L, info = lapack.dpotrf(M, lower=1, clean=1)
                reference = info == 0 and _well_conditioned(L, M)
                assert reference or not ok, (n, seed, cond)
                verdicts.add((bool(ok), bool(reference)))
    assert verdicts == {(True, True), (False, True), (False, False)}


def test_unsupported_controllers_are_refused_by_name() -> None:
    controller, _ = two_pandas_controller(lambda T0: coopik.tasks.constant_target(T0))
    system = controller.system
    cases = [
        (dict(solver="qp:osqp"), "solver 'qp:osqp'"),
        (
            dict(solver="closed-form", solver_options={"ignore_inequalities": True}),
            "solver 'closed-form'",
        ),
        (dict(constraints=[coopik.JointVelocityLimits()]), "hard constraints with a closed"),
        (
            dict(solver="daqp-direct", constraints=[coopik.JointVelocityLimits()] * 2),
            "hard constraint JointVelocityLimits",
        ),
        (
            dict(
                solver="daqp-direct",
                constraints=[
                    coopik.JointPositionLimits(0.01, braking=0.25),
                    coopik.JointAccelerationLimits(0.01, acceleration_limit=np.ones(system.nq)),
                ],
            ),
            "braking at another acceleration limit",
        ),
    ]
    for options, message in cases:
        bad = coopik.Controller(
            system, controller.primary, controller.secondary, dt=0.01, **options
        )
        with pytest.raises(UnsupportedStepError, match=message):
            FastStep(bad)
        assert bad.fast_step is None and message in bad.fast_declined  # the default declines
        with pytest.raises(UnsupportedStepError, match=message):  # fast=True insists
            coopik.Controller(
                system, controller.primary, controller.secondary, dt=0.01, fast=True, **options
            )
    two_posture = [coopik.Posture(np.zeros(system.nq)), coopik.Posture(np.zeros(system.nq))]
    with pytest.raises(UnsupportedStepError, match="two Posture tasks"):
        coopik.Controller(system, controller.primary, two_posture, dt=0.01, fast=True)


def test_scenario_fast_flag_errors_name_the_field() -> None:
    document = yaml.safe_load((SCENARIOS / "priorities.yaml").read_text())
    document.pop("cases")
    document["priority"] = ["hand1_orientation", "hand2_orientation"]
    document["solver"].update(hierarchy="qp-cascade", options={"backend": "daqp"}, fast=True)
    # the case is checked when the file loads, before anything runs
    with pytest.raises(ScenarioError, match=r"solver\.fast.*solver 'hierarchy:qp-cascade'"):
        scenario_from_document(document, SCENARIOS / "priorities.yaml")


def test_scenario_fast_flag_applies_to_the_files_own_solver() -> None:
    document = yaml.safe_load(PAPER.read_text())
    document.pop("cases")
    document["solver"]["fast"] = True
    case = scenario_from_document(document, PAPER).case("base")
    assert isinstance(case.controller().fast_step, FastStep)
    # another solver named on the command line (coopik bench) runs the reference step
    assert case.controller("qp:quadprog").fast_step is None
