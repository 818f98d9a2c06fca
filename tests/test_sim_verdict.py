"""The physics check's verdict: a plan the simulated arms cannot follow exits 4 and says why; a
shipped case they follow exits 0 with its simulated relative error under the run's tolerance.

The judge here is the test's own: the relative pose from pinocchio's forward kinematics at the
joints MuJoCo logged (``sim.npz``), against a target read from the scenario, never the code's
error function or thresholds.
"""

from __future__ import annotations

import json

import numpy as np
import pinocchio as pin
import pytest
import yaml
from conftest import SCENARIOS, hold_still

import coopik
from coopik.cli import main

pytest.importorskip("mujoco")

from coopik.sim.play import SimRun
from coopik.sim.verdict import failures

POSITION_TOLERANCE = 0.01
ORIENTATION_TOLERANCE = 0.02
"""m and rad: what docs/outputs.md says a run's primary-task error may reach (``limits_exceeded``
above them); written here, not imported, so the test judges the code by the documented rule."""

ARM = """<robot name="arm"><link name="base"/>
<link name="upper"><collision><origin xyz="0 0 0.2"/>
<geometry><cylinder radius="0.04" length="0.4"/></geometry></collision>
<inertial><origin xyz="0 0 0.2"/><mass value="2"/>
<inertia ixx="0.03" iyy="0.03" izz="0.002" ixy="0" ixz="0" iyz="0"/></inertial></link>
<link name="fore"><inertial><origin xyz="0 0 0.15"/><mass value="1"/>
<inertia ixx="0.008" iyy="0.008" izz="0.001" ixy="0" ixz="0" iyz="0"/></inertial></link>
<link name="hand"><collision><geometry><sphere radius="0.03"/></geometry></collision>
<inertial><mass value="0.5"/><inertia ixx="0.001" iyy="0.001" izz="0.001" ixy="0" ixz="0"
iyz="0"/></inertial></link>
<joint name="j1" type="revolute"><parent link="base"/><child link="upper"/><axis xyz="0 1 0"/>
<limit lower="-3" upper="3" effort="{effort}" velocity="2"/></joint>
<joint name="j2" type="revolute"><parent link="upper"/><child link="fore"/><axis xyz="0 1 0"/>
<origin xyz="0 0 0.4"/><limit lower="-3" upper="3" effort="{effort}" velocity="2"/></joint>
<joint name="j3" type="revolute"><parent link="fore"/><child link="hand"/><axis xyz="0 0 1"/>
<origin xyz="0 0 0.3"/><limit lower="-3" upper="3" effort="{effort}" velocity="2"/></joint>
</robot>"""
"""A three-joint arm: 2 kg upper arm, 1 kg forearm, 0.5 kg hand. At q0 (shoulder 0.3 rad,
forearm 0.8 rad from upright) gravity alone asks its shoulder for 9.81 (2 * 0.2 sin 0.3
+ 1 * (0.4 sin 0.3 + 0.15 sin 0.8) + 0.5 * (0.4 sin 0.3 + 0.3 sin 0.8)) = 5.0 N m."""

DT, DURATION = 0.01, 0.3


def _hold_still(tmp_path, effort: float):
    """Two arms 1 m apart, told to keep their relative pose for `DURATION` s."""
    urdf = tmp_path / "arm.urdf"
    urdf.write_text(ARM.format(effort=effort))
    document = hold_still(urdf, DT, DURATION)
    scenario = tmp_path / "hold.yaml"
    scenario.write_text(yaml.safe_dump(document))
    return scenario


def _relative_pose(system: coopik.DualArm, q: np.ndarray) -> pin.SE3:
    """Hand 2 in hand 1's frame, by pinocchio's forward kinematics of the system's model."""
    data = pin.Data(system.model)
    pin.framesForwardKinematics(system.model, data, system.pinocchio_q(q))
    hand1, hand2 = (data.oMf[i] for i in system.hand_ids)
    return hand1.actInv(hand2)


def _gap(target: pin.SE3, pose: pin.SE3) -> tuple[float, float]:
    """Position (m) and rotation angle (rad) between two poses of the same frame."""
    turn = np.clip((np.trace(target.rotation.T @ pose.rotation) - 1) / 2, -1.0, 1.0)
    return float(np.linalg.norm(target.translation - pose.translation)), float(np.arccos(turn))


def test_arms_too_weak_for_their_own_weight_fail_the_check_with_the_reason(tmp_path, capsys):
    """With 0.5 N m per joint the arms sag under a 5.0 N m load from the first step: the
    kinematic run holds the pose (its metrics pass) but the simulated hands drift apart."""
    scenario = _hold_still(tmp_path, effort=0.5)
    out = tmp_path / "out"
    assert main(["run", str(scenario), "--sim", "--no-figures", "--out", str(out)]) == 4
    printed = capsys.readouterr().out
    folder = out / "base"
    metrics = json.loads((folder / "metrics.json").read_text())
    assert metrics["completed"] and metrics["within_limits"]
    sim = json.loads((folder / "sim.json").read_text())
    assert sim["follows_plan"] is False
    reasons = sim["failed_because"]
    assert any("position error" in r and "tolerance" in r and "t = " in r for r in reasons)
    assert any("saturated" in r for r in reasons)
    for reason in reasons:  # one line each, on the console too
        assert "\n" not in reason and reason in printed

    # the test's own numbers: the relative pose at the logged joints against the start's
    case = coopik.load_scenario(scenario).case()
    with np.load(folder / "sim.npz") as npz:
        t, q, ratio = npz["t"], npz["q"], npz["torque_ratio"]
    start = _relative_pose(case.system, case.q0)
    drift, _ = _gap(start, _relative_pose(case.system, q[-1]))
    assert drift > POSITION_TOLERANCE
    assert sim["max_relative_error_m"] >= drift * (1 - 1e-6)
    saturated = int(np.count_nonzero(ratio > 1))
    assert saturated == sim["saturated_steps"] and saturated > 0.5 * len(t)
    # coopik sim on the saved run: the same verdict, the same exit status
    (folder / "sim.json").unlink()
    assert main(["sim", str(out)]) == 4
    assert json.loads((folder / "sim.json").read_text()) == sim


def test_the_same_arms_with_enough_torque_follow_and_exit_0(tmp_path, capsys):
    """The case above with 50 N m per joint, ten times its gravity load: it follows."""
    scenario = _hold_still(tmp_path, effort=50.0)
    out = tmp_path / "out"
    assert main(["run", str(scenario), "--sim", "--no-figures", "--out", str(out)]) == 0
    sim = json.loads((out / "base" / "sim.json").read_text())
    assert sim["follows_plan"] is True and sim["failed_because"] == []
    assert sim["saturated_steps"] == 0
    assert sim["max_relative_error_m"] < POSITION_TOLERANCE
    assert "do not follow" not in capsys.readouterr().out


def test_a_shipped_case_that_follows_exits_0_under_the_tolerance(tmp_path):
    """The paper's qp-hard, run past its last waypoint (3.9 s): exit 0; at the last simulated
    state the relative pose is the waypoint's own (from the YAML) to well under the tolerance,
    and sim.json's worst relative error is at least that state's and under the tolerance."""
    paper = SCENARIOS / "paper.yaml"
    out = tmp_path / "out"
    args = ["run", str(paper), "--case", "qp-hard", "--duration", "4.0", "--sim", "--no-figures"]
    assert main([*args, "--out", str(out)]) == 0
    folder = out / "qp-hard"
    sim = json.loads((folder / "sim.json").read_text())
    assert sim["follows_plan"] is True and sim["failed_because"] == []
    assert sim["max_relative_error_m"] < POSITION_TOLERANCE
    assert sim["max_relative_error_rad"] < ORIENTATION_TOLERANCE

    last = yaml.safe_load(paper.read_text())["task"]["waypoints"][-1]
    assert last["time"] < 4.0
    target = pin.SE3(pin.rpy.rpyToMatrix(*last["rpy"]), np.array(last["position"]))
    case = coopik.load_scenario(paper).case("qp-hard")
    with np.load(folder / "sim.npz") as npz:
        q_end = npz["q"][-1]
    position, rotation = _gap(target, _relative_pose(case.system, q_end))
    assert position < 0.1 * POSITION_TOLERANCE and rotation < 0.1 * ORIENTATION_TOLERANCE
    assert sim["max_relative_error_m"] >= position * (1 - 1e-6)
    assert sim["max_relative_error_rad"] >= rotation - 1e-7  # arccos near 0: ~1e-8 rad


def _run_saturated_on(steps: list[int], seconds: float = 1.0, dt: float = 0.01) -> SimRun:
    """A playback of `seconds` at `dt` that follows its task exactly, its actuators saturated
    (demand 1.5 times the limit) on the recorded `steps` only."""
    t = np.arange(round(seconds / dt) + 1) * dt
    n = len(t)
    ratio = np.full(n, 0.5)
    ratio[steps] = 1.5
    never = np.zeros(n, dtype=bool)
    return SimRun(
        t=t,
        q=np.zeros((n, 6)),
        tracking_error=np.zeros(n),
        task_error=np.zeros((n, 6)),
        torque_ratio=ratio,
        arm_contact=never,
        world_contact=never,
        arm_contact_depth=np.zeros(n),
        at_joint_limit=never,
        internal_force=np.zeros(n),
        internal_torque=np.zeros(n),
        contact_pairs={"arm": [], "world": [], "joint_limit": []},
        substeps=10,
    )


def test_saturation_fails_only_beyond_20_ms_a_second_of_trajectory():
    """docs/physics.md: saturation is allowed for 20 ms per s of trajectory (at least one
    step). One second at 10 ms steps allows 2 saturated states; a third fails, named with its
    count and first time; a 0.2 s run still allows one."""
    assert failures(_run_saturated_on([40, 41])) == []
    (reason,) = failures(_run_saturated_on([40, 41, 70]))
    assert "saturated on 3 of 101 steps from t = 0.400 s" in reason
    assert "1.5 times" in reason and "2 allowed" in reason
    assert failures(_run_saturated_on([5], seconds=0.2)) == []
    assert len(failures(_run_saturated_on([5, 6], seconds=0.2))) == 1


def test_a_diverged_simulation_fails():
    run = _run_saturated_on([])
    run.q[30:] = np.nan
    (reason,) = failures(run)
    assert "diverged" in reason and "t = 0.300 s" in reason
