"""The zoo: robots of example-robot-data coopik never names, end to end as a new user runs them.

Each robot is inspected and run with ``--sim`` on a short scenario written here (a few steps
of a hold-still task): the run must end in exit 0 (every case completed within limits) or 3
(a case stopped or went over a limit, as a thrashing start in contact does), with ``sim.json``
for every case that compiled and no ``error`` in it, and nothing left in the working folder
(no picture unasked, no MuJoCo log). Bad input exits 2 with one line naming the item.
"""

from __future__ import annotations

import json
import re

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
pytest.importorskip("mujoco")
pytestmark = pytest.mark.xdist_group("zoo")  # one worker fits each robot (the run's fit cache)

P = "example-robot-data:"
TWO_ARMED = {  # one URDF, both arms: (URDF under robots/, the two hands)
    "pr2": ("pr2_description/urdf/pr2.urdf", ["l_gripper_tool_frame", "r_gripper_tool_frame"]),
    "baxter": ("baxter_description/urdf/baxter.urdf", ["left_hand_link", "right_hand_link"]),
    "tiago-dual": (
        "tiago_description/robots/tiago_dual.urdf",
        ["arm_left_tool_link", "arm_right_tool_link"],
    ),
    # the hands `coopik inspect` ranks first on each
    "talos": (
        "talos_data/robots/talos_full_v2.urdf",
        ["wrist_left_ft_tool_link", "wrist_right_ft_tool_link"],
    ),
    "g1": (
        "g1_description/urdf/g1_29dof_with_hand_rev_1_0.urdf",
        ["left_hand_palm_link", "right_hand_palm_link"],
    ),
    "romeo": ("romeo_description/urdf/romeo.urdf", ["l_gripper", "r_gripper"]),
    "alex": (
        "alex_description/urdf/alex_nub_hands.urdf",
        ["LeftGripperYawLink", "RightGripperYawLink"],
    ),
    "tiago-pro": (
        "tiago_pro_description/robots/tiago_pro.urdf",
        ["arm_left_tool_link", "arm_right_tool_link"],
    ),
    "icub": ("icub_description/robots/icub.urdf", ["l_hand", "r_hand"]),
    # its body's box is a <convex> element (pinocchio's coal Convex), once refused
    "simple-humanoid": (
        "simple_humanoid_description/urdf/simple_humanoid.urdf",
        ["l_wrist", "r_wrist"],
    ),
}
SINGLE_ARMS = {  # two copies facing each other: (URDF under robots/, hand)
    "z1": ("z1_description/urdf/z1.urdf", "gripperStator"),  # a link and a joint share a name
    "so101": ("so_arm_description/urdf/so101.urdf", "gripper_frame_link"),
}
DURATION, DT = 0.04, 0.01
# 1.6 m apart: at their neutral poses two Z1s 0.8 m apart overlap (grippers 73 mm deep on the
# meshes), which the start check refuses (exit 2), as it should
FACING = {"position": [1.6, 0.0, 0.0], "rpy": [0.0, 0.0, float(np.pi)]}


def _hold_still(system: coopik.DualArm) -> dict:
    """A task that keeps hand 2 where it is in hand 1's frame, from the neutral pose."""
    return {
        "mode": "cooperative",
        "waypoints": [
            {"time": 0.0, "current": True},
            {"time": DURATION, "position": system.relative_pose(system.neutral())[:3, 3].tolist()},
        ],
    }


def _two_armed(name: str) -> tuple[str, dict]:
    urdf, hands = TWO_ARMED[name]
    system = coopik.DualArm.from_urdf(P + urdf, (hands[0], hands[1]))
    spec = {"urdf": P + urdf, "hands": hands, "q0": system.neutral().tolist()}
    return P + urdf, {"system": spec, "task": _hold_still(system)}


def _pair(name: str) -> tuple[str, dict]:
    urdf, hand = SINGLE_ARMS[name]
    base = np.eye(4)
    base[:3, :3] = np.diag([-1.0, -1.0, 1.0])
    base[:3, 3] = FACING["position"]
    arm = coopik.Arm(P + urdf, hand)
    system = coopik.DualArm.from_arms(arm, coopik.Arm(P + urdf, hand, base=base))
    q0 = system.neutral()
    n = system.nq // 2
    robots = [
        {"urdf": P + urdf, "hand": hand, "q0": q0[:n].tolist()},
        {"urdf": P + urdf, "hand": hand, "q0": q0[n:].tolist(), "base": FACING},
    ]
    return P + urdf, {"robots": robots, "task": _hold_still(system)}


DEFAULT_RUN = {"baxter", "z1"}
"""One robot of each build (one URDF for both arms, two copies facing) in the default run; the
others are `slow` (`python -m pytest -m slow`): 10-25 s of CPU each."""


@pytest.mark.parametrize(
    "name,build",
    [
        pytest.param(n, build, marks=() if n in DEFAULT_RUN else pytest.mark.slow)
        for names, build in ((TWO_ARMED, _two_armed), (SINGLE_ARMS, _pair))
        for n in names
    ],
)
def test_inspect_and_run_with_sim_end_well_with_sim_json_per_case(
    name, build, tmp_path, monkeypatch, capsys
):
    monkeypatch.chdir(tmp_path)
    urdf, document = build(name)
    assert main(["inspect", urdf]) == 0
    printed = capsys.readouterr().out
    assert "candidate hand frames" in printed
    document |= {"dt": DT, "duration": DURATION, "cases": {"still": {}}}
    scenario = tmp_path / f"{name}.yaml"
    scenario.write_text(yaml.safe_dump(document))
    status = main(["run", str(scenario), "--sim", "--out", "out"])
    assert status in (0, 3), capsys.readouterr().err
    for case in ("still",):
        sim = json.loads((tmp_path / "out" / case / "sim.json").read_text())
        assert "error" not in sim, sim["error"]
        assert sim["steps"] > 1
        for repair in sim["model_repairs"]:
            assert ("link" in repair or "joint" in repair) and repair["what"] and repair["why"]
        metrics = json.loads((tmp_path / "out" / case / "metrics.json").read_text())
        assert metrics["within_limits"] == (status == 0 or metrics["within_limits"])
        if metrics["collided"]:
            assert metrics["closest_pair"]["distance"] <= 0.0
    manifest = json.loads((tmp_path / "out" / "coopik-manifest.json").read_text())
    assert set(manifest["cases"]) == {"still"}
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted(["out", scenario.name])


@pytest.mark.parametrize(
    "name,element,why",
    [
        ("pr2", "sensor_mount_link", "A + B >= C"),
        pytest.param(  # TIAGo's 25 s of CPU (fitting it): `python -m pytest -m slow`
            "tiago-dual", "base_antenna_left_link", "positive", marks=pytest.mark.slow
        ),
        ("baxter", "l_gripper_r_finger_joint", "locks"),
    ],
)
def test_repairs_name_the_links_mujoco_refused(name, element, why):
    """PR2's sensor mount breaks A + B >= C, TIAGo's antennas have a negative moment and
    Baxter's mimic fingers tie joints coopik locks: each is listed, and the model compiles."""
    from coopik.scenario import scenario_from_document
    from coopik.sim.model import build_sim

    _, document = _two_armed(name)
    document |= {"dt": DT, "duration": DURATION}
    case = scenario_from_document(document, example_robot_data_dir() / "zoo.yaml").case()
    repairs = build_sim(case).repairs
    named = [r for r in repairs if element in (r.get("link"), r.get("joint"))]
    assert named and any(why in r["why"] for r in named), (name, repairs)


def test_a_failing_physics_check_keeps_the_run_and_exits_4(tmp_path, monkeypatch, capsys):
    import coopik.sim.play as play

    def broken(case, dt):
        raise ValueError("Error: a defect\nElement name 'x'")

    monkeypatch.setattr(play, "sim_for", broken)
    _, document = _pair("z1")
    document |= {"dt": DT, "duration": DURATION}
    document["robots"][1]["base"] = {"position": [2.0, 0.0, 0.0], "rpy": [0.0, 0.0, 3.14159]}
    scenario = tmp_path / "z1.yaml"
    scenario.write_text(yaml.safe_dump(document))
    status = main(["run", str(scenario), "--sim", "--out", str(tmp_path / "out")])
    err = capsys.readouterr().err
    metrics = json.loads((tmp_path / "out" / "base" / "metrics.json").read_text())
    sim = json.loads((tmp_path / "out" / "base" / "sim.json").read_text())
    assert sim["error"] == "ValueError: Error: a defect Element name 'x'"
    assert "physics check failed" in err
    assert status == (4 if metrics["completed"] and metrics["within_limits"] else 3)
    assert (tmp_path / "out" / "base" / "trajectory.csv").exists()


PENDULUM = """<robot name="pendulum"><link name="base"/><link name="l1"/><link name="l2"/>
<joint name="j1" type="revolute"><parent link="base"/><child link="l1"/><axis xyz="0 1 0"/>
<limit lower="-3" upper="3" effort="{effort}" velocity="{velocity}"/></joint>
<joint name="j2" type="revolute"><parent link="l1"/><child link="l2"/><axis xyz="0 1 0"/>
<origin xyz="0 0 0.5"/><limit lower="-3" upper="3" effort="5" velocity="2"/></joint>
</robot>"""


def _pendulums(tmp_path, effort="5", velocity="2"):
    urdf = tmp_path / "pendulum.urdf"
    urdf.write_text(PENDULUM.format(effort=effort, velocity=velocity))
    robots = [
        {"urdf": str(urdf), "hand": "l2", "q0": [0.1, 0.2]},
        {"urdf": str(urdf), "hand": "l2", "q0": [0.1, 0.2], "base": FACING},
    ]
    task = {"mode": "cooperative", "waypoints": [{"time": 0.0, "current": True}]}
    scenario = tmp_path / "pendulums.yaml"
    scenario.write_text(
        yaml.safe_dump({"robots": robots, "task": task, "dt": 0.01, "duration": 0.05})
    )
    return scenario


@pytest.mark.parametrize(
    "kwargs,named",
    [
        ({}, ["6 rows", "4 joints"]),
        ({"velocity": "0"}, ["j1'", "velocity limit 0"]),
        ({"effort": "0"}, ["j1'", "effort limit 0"]),
    ],
)
def test_nonsense_is_refused_with_one_line_naming_it(kwargs, named, tmp_path, capsys):
    scenario = _pendulums(tmp_path, **kwargs)
    assert main(["run", str(scenario), "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and err.startswith("error: ")
    assert all(word in err for word in named), err
    assert not (tmp_path / "out").exists()


def test_inspect_ranks_the_hands_and_hides_the_rest(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    assert main(["inspect", P + TWO_ARMED["pr2"][0]]) == 0
    out = capsys.readouterr().out
    candidates = out.split("candidate hand frames (likeliest first):\n")[1].splitlines()[0]
    first = [name.strip() for name in candidates.split(",")][:2]
    assert first == ["l_gripper_tool_frame", "r_gripper_tool_frame"]
    assert "caster" not in candidates and "camera" not in candidates
    assert "--all-frames" in out
    assert main(["inspect", P + TWO_ARMED["pr2"][0], "--all-frames"]) == 0
    assert "fl_caster_rotation_link" in capsys.readouterr().out
    assert list(tmp_path.iterdir()) == []  # no picture unless --picture


def test_inspect_of_a_chain_too_short_for_a_hand_says_so(tmp_path, capsys):
    """A 3-joint chain (example-robot-data's finger_edu is one) has no candidate: inspect says
    none and that the scenario may name any frame, not an empty line."""
    links = "".join(f'<link name="l{k}"/>' for k in range(4))
    joints = "".join(
        f'<joint name="j{k}" type="revolute"><parent link="l{k}"/><child link="l{k + 1}"/>'
        '<origin xyz="0 0 0.1"/><axis xyz="0 1 0"/>'
        '<limit lower="-1" upper="1" effort="1" velocity="1"/></joint>'
        for k in range(3)
    )
    (tmp_path / "three.urdf").write_text(f'<robot name="three">{links}{joints}</robot>')
    assert main(["inspect", str(tmp_path / "three.urdf")]) == 0
    out = capsys.readouterr().out
    listed = out.split("candidate hand frames (likeliest first):\n")[1].splitlines()[0]
    assert listed.strip().startswith("none") and "robots[].hand" in listed


def test_a_hand_ranks_before_its_own_fingers():
    """G1's thumbs end their chains and are named ``hand``: its palms still come first, and no
    finger's link is ranked before a hand frame that is not a finger's."""
    import pinocchio as pin

    from coopik.packages import example_robot_urdf
    from coopik.robot_report import rank_hands

    urdf = example_robot_urdf("g1_description/urdf/g1_29dof_with_hand_rev_1_0.urdf")
    model = pin.buildModelFromUrdf(str(urdf))
    parents = {f.parentFrame for f in model.frames}
    leaves = {f.name for i, f in enumerate(model.frames) if i not in parents}
    ranked, _ = rank_hands(model, leaves)
    assert ranked[:2] == ["left_hand_palm_link", "right_hand_palm_link"]
    fingers = [i for i, name in enumerate(ranked) if re.search("thumb|index|middle", name)]
    hands = [i for i, name in enumerate(ranked) if "hand" in name and i not in fingers]
    assert fingers and max(hands) < min(fingers), ranked


def test_cases_that_differ_in_joints_and_duration_all_get_their_figures(tmp_path, capsys):
    """One case locks the torso (8 joints instead of 9) and runs half as long."""
    from conftest import SCENARIOS

    from coopik.cli.run import FIGURES

    document = yaml.safe_load((SCENARIOS / "torso.yaml").read_text())
    document["system"]["urdf"] = str((SCENARIOS / document["system"]["urdf"]).resolve())
    locked = {"system": {"locked": ["torso_joint"], "q0": document["system"]["q0"][1:]}}
    document["cases"] = {"all": {}, "no-torso": locked | {"duration": 0.1}}
    document["duration"] = 0.2
    scenario = tmp_path / "torso.yaml"
    scenario.write_text(yaml.safe_dump(document))
    assert main(["run", str(scenario), "--out", str(tmp_path / "out")]) == 0
    assert "warning" not in capsys.readouterr().err
    for name in FIGURES:
        assert (tmp_path / "out" / name).stat().st_size > 1000, name
