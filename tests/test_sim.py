"""The MuJoCo physics check: the model against coopik's kinematics, tracking, contacts against
coopik's own distances, the held object's internal wrench, and bad input."""

from __future__ import annotations

import json
import sys

import numpy as np
import pytest
import yaml
from conftest import SCENARIOS, hold_still, random_q

import coopik
from coopik import Proximity, run_case
from coopik.cli import main
from coopik.scenario import ScenarioError, pose_matrix, scenario_from_document
from coopik.tasks import pose_error

mujoco = pytest.importorskip("mujoco")

from coopik.sim.model import ARM1, ARM2, SHARED, build_sim  # noqa: E402
from coopik.sim.play import play  # noqa: E402

PAPER = SCENARIOS / "paper.yaml"
CARRY = SCENARIOS / "carry.yaml"
TRACKING_TOLERANCE = 1e-3
"""rad: what the ID + PD actuators must hold on a contact-free run (measured: 9e-5)."""


@pytest.fixture(scope="module")
def paper() -> coopik.Scenario:
    return coopik.load_scenario(PAPER)


@pytest.fixture(scope="module")
def carry() -> coopik.Scenario:
    return coopik.load_scenario(CARRY)


@pytest.mark.parametrize("scenario", ["paper", "torso", "ur5_pair"])
def test_model_has_coopiks_kinematics_and_capsules(scenario):
    """Two URDFs on their bases, one URDF with a shared torso and locked joints, and two mesh
    URDFs (their capsules fitted by coopik; one of the UR5's is a sphere)."""
    case = next(iter(coopik.load_scenario(SCENARIOS / f"{scenario}.yaml").cases.values()))
    sim = build_sim(case)
    system = case.system
    assert sim.model.nu == sim.model.nv == system.nq
    arm_geoms = np.isin(sim.geom_class, [ARM1, ARM2, SHARED])
    assert arm_geoms.sum() == len(system.capsules)
    kinds = sim.model.geom_type[arm_geoms]
    assert np.isin(kinds, [mujoco.mjtGeom.mjGEOM_CAPSULE, mujoco.mjtGeom.mjGEOM_SPHERE]).all()
    for capsule in system.capsules:  # each of coopik's capsules, as MuJoCo sizes it
        assert np.isclose(sim.model.geom_size[arm_geoms, 0], capsule.radius).any()
    data = mujoco.MjData(sim.model)
    rng = np.random.default_rng(7)
    for _ in range(5):
        q = random_q(system, rng)
        data.qpos[sim.qpos] = q
        mujoco.mj_kinematics(sim.model, data)
        for body, T in zip(sim.hand_bodies, system.hand_poses(q), strict=True):
            np.testing.assert_allclose(data.xpos[body], T[:3, 3], atol=1e-12)
            np.testing.assert_allclose(data.xmat[body].reshape(3, 3), T[:3, :3], atol=1e-12)


@pytest.mark.parametrize("scenario", ["paper", "torso", "ur5_pair"])
def test_each_geom_is_the_capsule_it_comes_from(scenario):
    """Each arm geom MuJoCo places is one of coopik's capsules, one for one: on the capsule's
    link, of its radius, its segment's end points where coopik puts them in the world at a
    random ``q`` (a sphere at the middle of a segment next to nothing). "Some geom has this
    radius" would pass capsules of the right radius made shorter or moved."""
    case = next(iter(coopik.load_scenario(SCENARIOS / f"{scenario}.yaml").cases.values()))
    sim = build_sim(case)
    system = case.system
    q = random_q(system, np.random.default_rng(11))
    data = mujoco.MjData(sim.model)
    data.qpos[sim.qpos] = q
    mujoco.mj_kinematics(sim.model, data)
    system.update(q)
    unmatched = set(np.flatnonzero(np.isin(sim.geom_class, [ARM1, ARM2, SHARED])).tolist())
    for capsule in system.capsules:
        T = system.frame_pose(capsule.link)
        a, b = (T[:3, :3] @ p + T[:3, 3] for p in (capsule.a, capsule.b))
        scale = max(np.linalg.norm(b - a), capsule.radius)  # 1e-9 of the shape: round-off
        candidates = []
        for g in sorted(unmatched):
            if sim.body_name(g) != capsule.link:
                continue
            centre, axis = data.geom_xpos[g], data.geom_xmat[g].reshape(3, 3)[:, 2]
            if sim.model.geom_type[g] == mujoco.mjtGeom.mjGEOM_SPHERE:
                # a sphere stands for a capsule whose segment is a millionth of its radius
                gap = np.linalg.norm(centre - 0.5 * (a + b))
                if np.linalg.norm(b - a) > 1e-6 * capsule.radius:
                    continue
            else:
                ends = (
                    centre - sim.model.geom_size[g, 1] * axis,
                    centre + sim.model.geom_size[g, 1] * axis,
                )
                gap = min(
                    max(np.linalg.norm(ends[0] - a), np.linalg.norm(ends[1] - b)),
                    max(np.linalg.norm(ends[0] - b), np.linalg.norm(ends[1] - a)),
                )
            if gap <= 1e-9 * scale and abs(sim.model.geom_size[g, 0] - capsule.radius) <= (
                1e-12 * capsule.radius
            ):
                candidates.append(g)
        assert candidates, f"no geom on {capsule.link} is its capsule {capsule.a}-{capsule.b}"
        unmatched.discard(candidates[0])
    assert not unmatched, f"geoms that are none of coopik's capsules: {sorted(unmatched)}"


def test_simulated_joints_follow_a_contact_free_run(paper):
    case = paper.case("obstacle+limits")
    result = run_case(case, duration=0.5)
    run = play(case, result.record.t, result.record.q)
    assert run.substeps == 5
    assert run.tracking_error.max() < TRACKING_TOLERANCE
    assert not run.arm_contact.any() and not run.world_contact.any()
    assert 0 < run.torque_ratio.max() < 1


def _capsule_distances(case, q: np.ndarray) -> np.ndarray:
    """coopik's distance over every capsule pair of the two arms (watched or not) at each `q`."""
    system = case.system
    proximity = Proximity(system, system.capsules, {}, arm_pairs=True)
    distance = []
    for x in q:
        system.update(x)
        distance.append(proximity.read().min_distance)
    return np.array(distance)


@pytest.mark.parametrize(("scenario", "duration"), [("paper", 1.6), ("ur5_pair", 1.8)])
def test_contacts_only_where_coopiks_distance_says_so(scenario, duration):
    """min-norm collides (the Panda and iiwa at about 1.38 s, the UR5s, whose meshes MuJoCo
    sees as coopik's fitted capsules, at about 1.56 s): MuJoCo's contacts against coopik's
    distances over every capsule pair of the two arms, at the simulated joints of the same
    states."""
    case = coopik.load_scenario(SCENARIOS / f"{scenario}.yaml").case("min-norm")
    result = run_case(case, duration=duration)
    run = play(case, result.record.t, result.record.q)
    d = _capsule_distances(case, run.q)
    # a row's contact flag covers the sub-steps from its state to the next one
    lowest, highest = np.minimum(d[:-1], d[1:]), np.maximum(d[:-1], d[1:])
    contact = run.arm_contact[:-1]
    margin = 1e-3  # the same capsules in both; what the motion within one 5 ms step can bend
    assert contact.any()
    assert (lowest[contact] <= margin).all()
    assert contact[highest < -margin].all()
    first = run.t[np.argmax(run.arm_contact)]  # the collision coopik's run predicts
    coopik_first = result.record.t[np.argmax(result.record.min_distance <= 0)]
    assert abs(first - coopik_first) <= 0.02


def test_qp_hard_watches_every_link_and_nothing_touches_in_mujoco(paper):
    """qp-hard watches every capsule of both arms, hands included; over its whole run MuJoCo
    sees no contact, and coopik's distance over every pair stays clear at the simulated joints."""
    case = paper.case("qp-hard")
    assert {c.link for c in case.sensors()} == {c.link for c in case.system.capsules}
    result = run_case(case)
    assert result.metrics["completed"]
    run = play(case, result.record.t, result.record.q)
    assert not run.arm_contact.any() and not run.world_contact.any()
    assert _capsule_distances(case, run.q).min() > 0.02  # the dampers' safety distance
    assert run.tracking_error.max() < TRACKING_TOLERANCE


def test_ur5_avoidance_watches_every_link_and_nothing_touches_in_mujoco():
    """The mesh robots' avoidance case: no arm-arm contact in MuJoCo over the whole run."""
    case = coopik.load_scenario(SCENARIOS / "ur5_pair.yaml").case("avoidance")
    assert {c.link for c in case.sensors()} == {c.link for c in case.system.capsules}
    result = run_case(case)
    run = play(case, result.record.t, result.record.q)
    assert not run.arm_contact.any() and not run.world_contact.any()
    assert _capsule_distances(case, run.q).min() > 0.05


def _held_still(case, q_command: np.ndarray, seconds: float = 0.3):
    t = np.arange(0.0, seconds + 1e-9, case.spec.dt)
    return play(case, t, np.tile(q_command, (len(t), 1)))


def test_internal_force_is_small_when_held_and_spring_like_when_pulled(carry):
    case = carry.case("cooperative")
    system = case.system
    rest = _held_still(case, case.q0)
    assert rest.internal_force.max() < 0.05 and rest.internal_torque.max() < 0.01
    # command hand 2 away from hand 1 along hand 1's x (the grip's long axis) by a known amount
    J = system.relative_jacobian(case.q0)
    forces, gaps = [], []
    for pull in (1e-3, 2e-3):
        q = case.q0 + np.linalg.pinv(J) @ np.array([pull, 0, 0, 0, 0, 0])
        gaps.append(
            np.linalg.norm(system.relative_pose(q)[:3, 3] - system.relative_pose(case.q0)[:3, 3])
        )
        forces.append(_held_still(case, q).internal_force[-1])
    assert gaps[0] == pytest.approx(1e-3, rel=1e-2)
    assert forces[0] > 20 * rest.internal_force.max()
    # linear in the gap: a spring, as arm PD stiffness in series with a stiff weld should be
    assert forces[1] / forces[0] == pytest.approx(gaps[1] / gaps[0], rel=0.05)


def test_grasps_that_disagree_with_the_start_name_the_gap():
    document = yaml.safe_load(CARRY.read_text())
    document["object"]["grasp2"]["position"][0] += 0.01
    with pytest.raises(ScenarioError, match=r"object: .*gap of 0\.0100 m"):
        scenario_from_document(document, CARRY)


def test_run_sim_writes_sim_json_and_sim_dir_replays_it(tmp_path, capsys):
    out = tmp_path / "out"
    args = ["run", str(PAPER), "--case", "obstacle+limits", "--duration", "0.2", "--sim"]
    args.append("--no-figures")
    assert main([*args, "--out", str(out)]) == 0
    folder = out / "obstacle+limits"
    first = json.loads((folder / "sim.json").read_text())
    assert first["engine"] == "mujoco" and first["mujoco_version"] == mujoco.__version__
    assert first["arm_contact_steps"] == 0 and first["first_arm_contact_time"] is None
    assert first["max_tracking_error"] < TRACKING_TOLERANCE
    for figure in ("sim_tracking_error.png", "sim_contacts.png"):
        assert (folder / figure).stat().st_size > 0
    (folder / "sim.json").unlink()
    assert main(["sim", str(out)]) == 0
    assert json.loads((folder / "sim.json").read_text()) == first  # deterministic
    assert "obstacle+limits" in capsys.readouterr().out


def test_sim_of_a_folder_without_runs_exits_2(tmp_path, capsys):
    assert main(["sim", str(tmp_path)]) == 2
    assert "no saved results" in capsys.readouterr().err


def test_sim_flag_without_mujoco_names_the_install_command(tmp_path, monkeypatch, capsys):
    monkeypatch.setitem(sys.modules, "mujoco", None)  # import mujoco now raises ImportError
    out = tmp_path / "out"
    with pytest.raises(SystemExit) as exit_:
        main(["run", str(PAPER), "--sim", "--out", str(out)])
    assert exit_.value.code == 2
    err = capsys.readouterr().err
    assert 'pip install -e ".[sim]"' in err and "Traceback" not in err
    assert len(err.strip().splitlines()) == 1
    assert not out.exists()


def test_carrying_cooperatively_squeezes_the_box_an_order_of_magnitude_less(carry):
    # the independent hand paths end 0.7 mm and 1.6 mrad off the grip (rounded end poses)
    case = carry.case("independent")
    ends = [pose_matrix(h.waypoints[-1]) for h in (case.spec.task.hand1, case.spec.task.hand2)]
    planned = np.linalg.inv(ends[0]) @ ends[1]
    grip = case.system.relative_pose(case.q0)
    gap = pose_error(grip, planned)
    assert 0.7e-3 < np.linalg.norm(gap[:3]) < 0.8e-3
    assert 1.5e-3 < np.linalg.norm(gap[3:]) < 1.6e-3
    peak = {}
    for name in ("cooperative", "independent"):
        case = carry.case(name)
        result = run_case(case, duration=1.5)
        run = play(case, result.record.t, result.record.q)
        assert run.tracking_error.max() < TRACKING_TOLERANCE
        peak[name] = run.internal_force.max(), run.internal_torque.max()
    assert peak["independent"][0] > 10 * peak["cooperative"][0]
    assert peak["independent"][1] > 10 * peak["cooperative"][1]


def test_sim_help_has_an_example(capsys):
    with pytest.raises(SystemExit) as exit_:
        main(["sim", "--help"])
    assert exit_.value.code == 0
    assert "example: coopik sim" in capsys.readouterr().out


def test_a_joint_driven_past_its_limit_is_stopped_and_reported(paper):
    """The obstacle case drives iiwa joint 4 past its limit in coopik's run (from 1.66 s; by
    0.23 rad at 2.2 s, 0.49 rad later); in MuJoCo the joint's limit stops it there."""
    case = paper.case("obstacle")
    result = run_case(case, duration=2.2)
    run = play(case, result.record.t, result.record.q)
    assert run.contact_pairs["joint_limit"] == ["iiwa_joint_4"]
    past = (result.joint_margin < 0).any(axis=1)
    assert run.at_joint_limit[past].all()


def test_obstacles_touch_in_mujoco_exactly_where_coopik_says(paper):
    """Random spheres, capsules and turned boxes around the arms at q0: MuJoCo's contacts
    against coopik's signed distances (every capsule) to each obstacle."""
    rng = np.random.default_rng(5)
    case = paper.case("obstacle+limits")
    system = case.system
    system.update(case.q0)
    centres = [system.frame_pose(c.link)[:3, 3] for c in system.capsules]
    obstacles = {}
    for i in range(30):
        centre = (centres[i % len(centres)] + rng.normal(scale=0.08, size=3)).tolist()
        kind = ("sphere", "capsule", "box")[i % 3]
        if kind == "sphere":
            obstacles[f"o{i}"] = {"type": kind, "center": centre, "radius": 0.03}
        elif kind == "capsule":
            a = np.array(centre)
            b = a + rng.normal(scale=0.1, size=3)
            obstacles[f"o{i}"] = {"type": kind, "a": a.tolist(), "b": b.tolist(), "radius": 0.02}
        else:
            rpy = rng.uniform(-1, 1, size=3).tolist()
            half = [0.05, 0.02, 0.03]
            obstacles[f"o{i}"] = {"type": kind, "center": centre, "half_extents": half, "rpy": rpy}
    document = yaml.safe_load(PAPER.read_text())
    document["obstacles"] = obstacles
    document["cases"] = {"base": {}}
    case = scenario_from_document(document, PAPER).case("base")
    sim = build_sim(case)
    data = mujoco.MjData(sim.model)
    data.qpos[sim.qpos] = case.q0
    mujoco.mj_forward(sim.model, data)
    touched = {sim.model.geom(int(g)).name for g in data.contact.geom[: data.ncon].ravel()}
    proximity = Proximity(system, system.capsules, case.obstacles(), arm_pairs=False)
    system.update(case.q0)
    readings = proximity.read()
    checked = 0
    for name in obstacles:
        d = min(
            x
            for label, x in zip(readings.labels, readings.distance, strict=True)
            if label.endswith(f"|{name}")
        )
        if abs(d) > 2e-3:
            assert (name in touched) == (d < 0), (name, d)
            checked += 1
    hit = touched & set(obstacles)
    assert checked >= 25 and 5 <= len(hit) <= len(obstacles) - 5


ARM_WITH_NAMED_COLLISIONS = """<robot name="arm"><link name="base"/>
<link name="upper"><collision name="upper_collision"><origin xyz="0 0 0.2"/>
<geometry><cylinder radius="0.04" length="0.4"/></geometry></collision>
<inertial><mass value="1"/><inertia ixx="0.01" iyy="0.01" izz="0.01" ixy="0" ixz="0" iyz="0"/>
</inertial></link>
<link name="hand"><collision name="hand_collision"><geometry><sphere radius="0.03"/></geometry>
</collision><inertial><mass value="0.5"/>
<inertia ixx="0.001" iyy="0.001" izz="0.001" ixy="0" ixz="0" iyz="0"/></inertial></link>
<joint name="j1" type="revolute"><parent link="base"/><child link="upper"/><axis xyz="0 1 0"/>
<limit lower="-3" upper="3" effort="50" velocity="2"/></joint>
<link name="fore"><inertial><mass value="0.5"/>
<inertia ixx="0.001" iyy="0.001" izz="0.001" ixy="0" ixz="0" iyz="0"/></inertial></link>
<joint name="j2" type="revolute"><parent link="upper"/><child link="fore"/><axis xyz="0 1 0"/>
<origin xyz="0 0 0.4"/><limit lower="-3" upper="3" effort="50" velocity="2"/></joint>
<joint name="j3" type="revolute"><parent link="fore"/><child link="hand"/><axis xyz="1 0 0"/>
<origin xyz="0 0 0.3"/><limit lower="-3" upper="3" effort="50" velocity="2"/></joint>
</robot>"""


def test_two_copies_of_a_urdf_with_named_collision_elements_compile(tmp_path):
    """The FR3's URDF names its collision elements: two copies of it once made MuJoCo refuse
    the model ("repeated name 'fr3_link0_collision' in geom")."""
    urdf = tmp_path / "arm.urdf"
    urdf.write_text(ARM_WITH_NAMED_COLLISIONS)
    document = hold_still(urdf, 0.01, 0.05)
    case = scenario_from_document(document, tmp_path / "arms.yaml").case()
    sim = build_sim(case)
    assert sim.model.njnt == 6
    assert sorted(sim.model.joint(j).name for j in range(6)) == sorted(case.system.joint_names)
