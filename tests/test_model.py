"""DualArm: Jacobians against central finite differences, construction and errors."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
from conftest import TORSO_URDF, random_q, shipped_pair

import coopik

H = 1e-6
TOL = 1e-6


def _fd_twist(pose_of, q: np.ndarray, i: int) -> np.ndarray:
    """Central difference of a pose function along joint i: [d/dt p; omega] in its own axes."""
    dq = np.zeros_like(q)
    dq[i] = H
    Tp, Tm = pose_of(q + dq), pose_of(q - dq)
    v = (Tp[:3, 3] - Tm[:3, 3]) / (2 * H)
    w = pin.log3(Tp[:3, :3] @ Tm[:3, :3].T) / (2 * H)
    return np.concatenate([v, w])


def _fd_jacobian(pose_of, q: np.ndarray) -> np.ndarray:
    return np.column_stack([_fd_twist(pose_of, q, i) for i in range(q.size)])


@pytest.mark.parametrize("system_name", ["pair", "torso"])
@pytest.mark.parametrize(("pose", "seed"), [("relative", 1), ("absolute", 3)])
def test_relative_and_absolute_jacobians_match_finite_differences(pose, seed, system_name, request):
    """``<pose>_jacobian`` against central differences of ``<pose>_pose`` (relative: hand 2 in
    hand 1's frame; absolute: the frame halfway between the hands, world axes)."""
    system = request.getfixturevalue(system_name)
    pose_of, jacobian_of = getattr(system, f"{pose}_pose"), getattr(system, f"{pose}_jacobian")
    rng = np.random.default_rng(seed)
    for _ in range(25):
        q = random_q(system, rng)
        J = jacobian_of(q)
        J_fd = _fd_jacobian(pose_of, q)
        assert J.shape == (6, system.nq)
        np.testing.assert_allclose(J, J_fd, atol=TOL)


@pytest.mark.parametrize("system_name", ["pair", "torso"])
def test_hand_jacobians_match_finite_differences(system_name, request):
    system = request.getfixturevalue(system_name)
    rng = np.random.default_rng(2)
    for _ in range(15):
        q = random_q(system, rng)
        for hand in (1, 2):
            J = system.hand_jacobian(hand, q)
            J_fd = _fd_jacobian(lambda x, h=hand: system.hand_poses(x)[h - 1], q)
            np.testing.assert_allclose(J, J_fd, atol=TOL)


@pytest.mark.parametrize("system_name", ["pair", "torso"])
def test_point_jacobian_matches_finite_differences(system_name, request):
    system = request.getfixturevalue(system_name)
    rng = np.random.default_rng(3)
    links = [c.link for c in system.capsules]
    for _ in range(15):
        q = random_q(system, rng)
        link = links[rng.integers(len(links))]
        T0 = system.frame_pose(link, q)
        local = rng.uniform(-0.1, 0.1, 3)
        point = T0[:3, :3] @ local + T0[:3, 3]
        J = system.point_jacobian(link, point, q)

        def position(x, link=link, local=local):
            T = system.frame_pose(link, x)
            return T[:3, :3] @ local + T[:3, 3]

        J_fd = np.column_stack(
            [(position(q + H * e) - position(q - H * e)) / (2 * H) for e in np.eye(system.nq)]
        )
        np.testing.assert_allclose(J, J_fd, atol=TOL)


def test_relative_pose_is_hand1_inverse_times_hand2(pair):
    rng = np.random.default_rng(4)
    q = random_q(pair, rng)
    T1, T2 = pair.hand_poses(q)
    np.testing.assert_allclose(pair.relative_pose(q), np.linalg.inv(T1) @ T2, atol=1e-12)


def test_shipped_pair_joints_limits_and_arms(pair):
    assert pair.nq == 14
    assert pair.joint_names[:7] == tuple(f"panda_joint{i}" for i in range(1, 8))
    assert pair.joint_names[7:] == tuple(f"iiwa_joint_{i}" for i in range(1, 8))
    assert list(pair.joint_arm) == [1] * 7 + [2] * 7
    assert np.all(pair.lower < pair.upper)
    assert np.all(pair.velocity_limit > 0)
    # Arm 1's joints do not move hand 2 and vice versa (paper eq. 4, 6: zero columns).
    rng = np.random.default_rng(5)
    q = random_q(pair, rng)
    assert np.all(pair.hand_jacobian(1, q)[:, 7:] == 0)
    assert np.all(pair.hand_jacobian(2, q)[:, :7] == 0)


def test_base_placement_moves_the_arm():
    system = shipped_pair()
    q = system.neutral()
    lone = coopik.DualArm.from_arms(coopik.Arm("panda"), coopik.Arm("iiwa14"))
    T_lone = lone.hand_poses(q)[1]
    T = system.hand_poses(q)[1]
    base2 = np.eye(4)
    base2[:3, :3] = np.diag([-1.0, -1.0, 1.0])
    base2[:3, 3] = [1.2, 0.0, 0.0]
    np.testing.assert_allclose(T, base2 @ T_lone, atol=1e-12)
    # A pinocchio SE3 base is accepted too.
    se3 = coopik.DualArm.from_arms(coopik.Arm("panda"), coopik.Arm("iiwa14", base=pin.SE3(base2)))
    np.testing.assert_allclose(se3.hand_poses(q)[1], T, atol=1e-12)


def test_two_copies_of_one_robot_get_prefixed_names():
    system = coopik.DualArm.from_arms(coopik.Arm("panda"), coopik.Arm("panda"))
    assert system.nq == 14
    assert system.joint_names[0] == "arm1_panda_joint1"
    assert system.joint_names[7] == "arm2_panda_joint1"
    assert system.hands == ("arm1_panda_hand_tcp", "arm2_panda_hand_tcp")
    assert {system.arm_of(c.link) for c in system.capsules} >= {1, 2}


def test_torso_shared_joint_and_locked_joints(torso):
    names = torso.joint_names
    assert "torso_joint" in names
    assert not any("finger" in n or "head" in n for n in names), names
    shared = names.index("torso_joint")
    assert torso.joint_arm[shared] == 0
    rng = np.random.default_rng(6)
    q = random_q(torso, rng)
    # The shared joint moves both hands.
    assert np.linalg.norm(torso.hand_jacobian(1, q)[:, shared]) > 1e-3
    assert np.linalg.norm(torso.hand_jacobian(2, q)[:, shared]) > 1e-3


def test_unknown_hand_frame_is_named():
    with pytest.raises(ValueError, match="panda_hand_tpc"):
        coopik.DualArm.from_arms(coopik.Arm("panda", hand="panda_hand_tpc"), coopik.Arm("iiwa14"))
    with pytest.raises(ValueError, match="nope"):
        coopik.DualArm.from_urdf(TORSO_URDF, hands=("left_hand", "nope"))


def test_missing_urdf_is_named(tmp_path):
    missing = tmp_path / "nothing.urdf"
    with pytest.raises(FileNotFoundError, match=r"nothing\.urdf"):
        coopik.DualArm.from_arms(coopik.Arm(missing, hand="h"), coopik.Arm("iiwa14"))


def test_bad_q_and_bad_base_are_explained(pair):
    with pytest.raises(ValueError, match=r"shape \(14,\)"):
        pair.update(np.zeros(13))
    q = np.zeros(14)
    q[3] = np.nan
    with pytest.raises(ValueError, match="non-finite"):
        pair.update(q)
    with pytest.raises(ValueError, match="rotation"):
        coopik.DualArm.from_arms(coopik.Arm("panda"), coopik.Arm("iiwa14", base=2 * np.eye(4)))


def test_normal_rows_are_normals_times_point_jacobians(pair):
    rng = np.random.default_rng(7)
    pair.update(random_q(pair, rng))
    frames = np.array([pair.frame_id(c.link) for c in pair.capsules] + [-1])
    points = rng.normal(size=(len(frames), 3))
    normals = rng.normal(size=(len(frames), 3))
    J = pair.point_jacobians(frames, points)
    np.testing.assert_allclose(
        pair.normal_rows(frames, points, normals),
        np.einsum("pi,pij->pj", normals, J),
        atol=1e-12,
    )
    assert np.all(J[-1] == 0)  # frame -1: a point fixed in the world


def test_torso_links_belong_to_their_arm_and_are_paired(torso):
    arms = {c.link: torso.arm_of(c.link) for c in torso.capsules}
    assert {1, 2} <= set(arms.values()), arms
    proximity = coopik.Proximity(torso)
    torso.update(torso.neutral())
    assert any(label.startswith("left") and "|right" in label for label in proximity.labels)


def test_absolute_pose_is_halfway_between_the_hands(pair):
    rng = np.random.default_rng(4)
    q = random_q(pair, rng)
    T1, T2 = pair.hand_poses(q)
    T_a = pair.absolute_pose(q)
    np.testing.assert_allclose(T_a[:3, 3], 0.5 * (T1[:3, 3] + T2[:3, 3]), atol=1e-12)
    # half-way: the rotation from hand 1 to the absolute frame equals the one onwards to hand 2
    np.testing.assert_allclose(T1[:3, :3].T @ T_a[:3, :3], T_a[:3, :3].T @ T2[:3, :3], atol=1e-9)
