"""The default damping lets the compiled step answer an ordinary problem (a UR5 + Kinova pair
with avoidance, which undamped it declines step after step), and a run whose compiled step
declines steps says so once: a `FastPathWarning`, and a line of ``coopik run``'s summary."""

from __future__ import annotations

import warnings

import numpy as np
import pytest
import yaml

import coopik
from coopik.cli import main
from coopik.packages import example_robot_data_dir

try:
    example_robot_data_dir()
except ModuleNotFoundError:  # the robots extra (part of the test extra) is not installed
    pytest.skip("example-robot-data is not installed", allow_module_level=True)

BASE_2 = {"position": [0.9, 0.0, 0.0], "rpy": [0.0, 0.0, float(np.pi)]}
Q0_UR5 = [0.0, -1.0, 1.5, -2.0, -1.57, 0.0]
Q0_KINOVA = [0.0, 2.9, 1.3, -2.0, 1.4, 0.0]
DT, DURATION = 0.01, 0.5


@pytest.fixture(scope="module")
def pair() -> coopik.DualArm:
    base = coopik.pose_from(BASE_2["position"], BASE_2["rpy"])
    return coopik.DualArm.from_arms(
        coopik.Arm("example-robot-data:ur5"), coopik.Arm("example-robot-data:kinova", base=base)
    )


def controller(system: coopik.DualArm, **options) -> tuple[coopik.Controller, np.ndarray]:
    """Hand 2 10 cm along hand 1's -z in 0.5 s, with obstacle and joint-limit avoidance."""
    q0 = np.array(Q0_UR5 + Q0_KINOVA)
    T0 = system.relative_pose(q0)
    path = coopik.PoseTrajectory([T0, coopik.pose_from([0.0, 0.0, -0.1]) @ T0], [0.0, DURATION])
    tasks = [coopik.ObstacleAvoidance(), coopik.JointLimitAvoidance()]
    proximity = coopik.Proximity(system)
    task = coopik.RelativeTask(path)
    return coopik.Controller(system, task, tasks, dt=DT, proximity=proximity, **options), q0


def run_noting_warnings(
    chosen: coopik.Controller, q0: np.ndarray
) -> tuple[coopik.Record, list[warnings.WarningMessage]]:
    with warnings.catch_warnings(record=True) as seen:
        warnings.simplefilter("always")
        record = chosen.run(q0, DURATION)
    return record, [w for w in seen if issubclass(w.category, coopik.FastPathWarning)]


def test_the_default_damping_takes_the_compiled_step_where_undamped_does_not(pair):
    default, q0 = controller(pair)
    record, noted = run_noting_warnings(default, q0)
    steps = round(DURATION / DT)
    assert record.steps == steps and record.stopped_because is None
    assert record.fast_steps == steps and record.fast_declined is None
    assert noted == [] and record.fast_path_note is None
    assert default.damping > 0

    undamped, _ = controller(pair, damping=0.0)
    bare, noted = run_noting_warnings(undamped, q0)
    assert bare.steps == steps and bare.fast_steps < steps  # the slow path, declined steps
    assert len(noted) == 1  # said once, not per step
    message = str(noted[0].message)
    assert message == bare.fast_path_note
    assert f"declined {steps - bare.fast_steps} of {steps} steps" in message
    assert "ill-conditioned" in message and "damping > 0" in message
    # What damping does, on the same states (the undamped run's): it never lengthens the
    # command (Tikhonov shrinks every direction of the secondary least squares, most those
    # whose gain is below the damping: the pairs of several capsules on one link give such
    # nearly repeated rows), and it keeps the primary task, an equality in both.
    for k in range(steps):
        before = bare.qdot[k - 1] if k else np.zeros(pair.nq)
        damped = default.step(bare.q[k], bare.t[k], before)
        plain = undamped.step(bare.q[k], bare.t[k], before)
        assert np.linalg.norm(damped.qdot) <= np.linalg.norm(plain.qdot) * (1 + 1e-9)
        J_R, xdot_R = damped.problem.J_R, damped.problem.xdot_R
        size = np.linalg.norm(J_R, 2) * np.linalg.norm(damped.qdot) + np.linalg.norm(xdot_R)
        assert np.linalg.norm(J_R @ damped.qdot - xdot_R) <= 1e-3 * size
    position_error = np.linalg.norm(record.error[:, :3], axis=1).max()
    bare_error = np.linalg.norm(bare.error[:, :3], axis=1).max()
    assert position_error <= 2 * bare_error + 1e-6  # m: as well tracked


def test_a_damping_too_small_is_named_with_its_value(pair):
    tiny, q0 = controller(pair, damping=1e-9)
    record, noted = run_noting_warnings(tiny, q0)
    assert len(noted) == 1 and record.fast_steps < record.steps
    assert "raise the damping" in str(noted[0].message) and "1e-09" in str(noted[0].message)


def scenario(tmp_path, solver: dict) -> str:
    document = {
        "robots": [
            {"urdf": "example-robot-data:ur5", "q0": Q0_UR5},
            {"urdf": "example-robot-data:kinova", "base": BASE_2, "q0": Q0_KINOVA},
        ],
        "task": {
            "mode": "cooperative",
            "waypoints": [
                {"time": 0.0, "current": True},
                {"time": DURATION, "current": True},
            ],
        },
        "secondary": {"obstacles": {"enabled": True}, "joint_limits": {"enabled": True}},
        "solver": solver,
        "proximity": {"geometry": "capsule"},
        "dt": DT,
        "duration": DURATION,
    }
    path = tmp_path / "ur5_kinova.yaml"
    path.write_text(yaml.safe_dump(document))
    return str(path)


def test_coopik_run_says_once_in_its_summary_when_steps_were_declined(tmp_path, capsys):
    # capsules on every link (geometry: capsule): the loose links' exact pairs, the default,
    # would make the compiled step decline for another reason
    path = scenario(tmp_path, {"name": "closed-form", "damping": 0.0})
    assert main(["run", path, "--out", str(tmp_path / "undamped"), "--no-figures"]) == 0
    out, err = capsys.readouterr()
    lines = [line for line in out.splitlines() if "the compiled step declined" in line]
    assert len(lines) == 1 and lines[0].startswith("base: ")
    assert "solver.damping" in lines[0] and "ill-conditioned" in lines[0]
    assert "FastPathWarning" not in err  # said in the summary, not twice

    path = scenario(tmp_path, {"name": "closed-form"})  # the default damping
    assert main(["run", path, "--out", str(tmp_path / "default"), "--no-figures"]) == 0
    out, _ = capsys.readouterr()
    assert "the compiled step declined" not in out
    metrics = yaml.safe_load((tmp_path / "default" / "base" / "metrics.json").read_text())
    assert metrics["fast_steps"] == metrics["steps"] == round(DURATION / DT)
