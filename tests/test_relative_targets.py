"""Relative-task waypoints given as offsets (from the start or the previous waypoint, in hand
1's axes or the world's): they resolve to the poses computed here from ``relative_pose(q0)``,
run as the equivalent absolute waypoints do, and are written to the run's metrics."""

from __future__ import annotations

import copy
import json

import numpy as np
import pinocchio as pin
import pytest
import yaml
from conftest import SCENARIOS

import coopik
from coopik.cli import main
from coopik.runner import run_case
from coopik.scenario import scenario_from_document

SHIFT = [0.03, -0.05, -0.15]  # m
TURN = [0.0, 0.0, 0.4]  # rad, rpy
SECOND_SHIFT = [0.0, 0.04, 0.0]  # m
TOL = 1e-12  # of poses of unit scale: round-off


@pytest.fixture(scope="module")
def paper() -> dict:
    document = yaml.safe_load((SCENARIOS / "paper.yaml").read_text())
    document.pop("cases")
    document["duration"] = 0.05
    return document


def with_waypoints(document: dict, waypoints: list[dict]) -> coopik.scenario.Case:
    changed = copy.deepcopy(document)
    changed["task"]["waypoints"] = waypoints
    return scenario_from_document(changed, SCENARIOS / "paper.yaml").case()


def offsets(frame: str) -> list[dict]:
    return [
        {"time": 0.0, "current": True},
        {"time": 1.0, "offset": {"position": SHIFT, "rpy": TURN, "frame": frame}},
        {"time": 2.0, "offset": {"position": SECOND_SHIFT, "from": "previous", "frame": frame}},
    ]


def start(case: coopik.scenario.Case) -> tuple[np.ndarray, np.ndarray]:
    """The relative pose at q0 and hand 1's world rotation at q0."""
    system = case.system
    T0 = system.relative_pose(case.q0)
    system.update(case.q0)
    return T0, system.hand_poses()[0][:3, :3].copy()


def moved(T: np.ndarray, shift, turn, axes: np.ndarray) -> np.ndarray:
    """Hand 2 of `T` moved by `shift` and turned in place by `turn`, both given in `axes`
    (the columns: those axes in hand 1's frame)."""
    out = np.eye(4)
    rotation = axes @ pin.rpy.rpyToMatrix(np.array(turn, dtype=float)) @ axes.T
    out[:3, :3] = rotation @ T[:3, :3]
    out[:3, 3] = T[:3, 3] + axes @ np.array(shift, dtype=float)
    return out


def rotation_of(quaternion: list[float]) -> np.ndarray:
    """The rotation of a unit quaternion ``[x, y, z, w]`` (the textbook formula)."""
    x, y, z, w = quaternion
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
            [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
            [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
        ]
    )


def poses(case: coopik.scenario.Case) -> list[np.ndarray]:
    return [pose.homogeneous for pose in case.primary().target.poses]


@pytest.mark.parametrize("frame", ["hand1", "world"])
def test_offsets_resolve_to_the_poses_and_the_run_of_absolute_waypoints(paper, frame):
    case = with_waypoints(paper, offsets(frame))
    T0, R1 = start(case)
    axes = np.eye(3) if frame == "hand1" else R1.T  # world axes in hand 1's frame
    first = moved(T0, SHIFT, TURN, axes)
    second = moved(first, SECOND_SHIFT, [0.0, 0.0, 0.0], axes)
    for got, want in zip(poses(case), [T0, first, second], strict=True):
        np.testing.assert_allclose(got, want, rtol=0, atol=TOL)

    absolute = with_waypoints(
        paper,
        [
            {"time": 0.0, "current": True},
            *(
                {
                    "time": t,
                    "position": T[:3, 3].tolist(),
                    "quaternion": pin.Quaternion(T[:3, :3]).coeffs().tolist(),
                }
                for t, T in ((1.0, first), (2.0, second))
            ),
        ],
    )
    by_offsets, by_poses = run_case(case), run_case(absolute)
    np.testing.assert_allclose(by_offsets.record.q, by_poses.record.q, rtol=0, atol=1e-9)
    written = by_offsets.metrics["relative_waypoints"]
    assert [w["time"] for w in written] == [0.0, 1.0, 2.0]
    for w, want in zip(written, [T0, first, second], strict=True):
        np.testing.assert_allclose(w["position"], want[:3, 3], rtol=0, atol=TOL)
        np.testing.assert_allclose(pin.rpy.rpyToMatrix(np.array(w["rpy"])), want[:3, :3], atol=1e-9)
        np.testing.assert_allclose(rotation_of(w["quaternion"]), want[:3, :3], atol=1e-9)


def test_hand1_and_world_offsets_move_hand_2_along_their_own_axes(paper):
    by_hand1 = poses(with_waypoints(paper, offsets("hand1")))[1]
    case = with_waypoints(paper, offsets("world"))
    by_world = poses(case)[1]
    T0, R1 = start(case)
    assert np.abs(R1 - np.eye(3)).max() > 0.1  # hand 1 is turned: the frames differ
    # hand 1's axes: hand 2's position in hand 1's frame moves by the shift itself
    np.testing.assert_allclose(by_hand1[:3, 3] - T0[:3, 3], SHIFT, rtol=0, atol=TOL)
    # the world's: seen from the world (hand 1 held as at the start) hand 2 moves by the shift
    np.testing.assert_allclose(R1 @ (by_world[:3, 3] - T0[:3, 3]), SHIFT, rtol=0, atol=TOL)
    # and turns about the world's z by TURN's yaw: R1 R' = Rz (R1 R0)
    turn = pin.rpy.rpyToMatrix(np.array(TURN))
    np.testing.assert_allclose(R1 @ by_world[:3, :3], turn @ R1 @ T0[:3, :3], atol=TOL)
    np.testing.assert_allclose(by_hand1[:3, :3], turn @ T0[:3, :3], atol=TOL)
    assert np.abs(by_hand1[:3, 3] - by_world[:3, 3]).max() > 0.01  # m: visibly apart


def test_the_python_api_moves_a_pose_as_the_scenario_does(paper):
    case = with_waypoints(paper, offsets("world"))
    T0, _ = start(case)
    case.system.update(case.q0)
    hand1 = case.system.hand_poses()[0]
    offset = coopik.pose_from(SHIFT, rpy=TURN)
    np.testing.assert_allclose(
        coopik.offset_pose(T0, offset, "world", hand1), poses(case)[1], rtol=0, atol=TOL
    )
    with pytest.raises(ValueError, match="frame must be one of"):
        coopik.offset_pose(T0, offset, "hand2")
    with pytest.raises(ValueError, match="needs hand 1's world pose"):
        coopik.offset_pose(T0, offset, "world")
    with pytest.raises(ValueError, match="offset must be a finite 4x4"):
        coopik.offset_pose(T0, np.eye(3))


BAD_WAYPOINTS = [
    ({"position": SHIFT, "frame": "hand2"}, "task.cooperative.waypoints.1.offset.frame"),
    ({"position": SHIFT, "from": "next"}, "task.cooperative.waypoints.1.offset.from"),
    ({"position": SHIFT, "fram": "world"}, "task.cooperative.waypoints.1.offset.fram"),
    ({"position": SHIFT, "rpy": TURN, "axis_angle": TURN}, "task.cooperative.waypoints.1.offset"),
]


@pytest.mark.parametrize(("offset", "field"), BAD_WAYPOINTS, ids=[f for _, f in BAD_WAYPOINTS])
def test_a_bad_offset_exits_2_naming_the_field(paper, tmp_path, capsys, offset, field):
    document = copy.deepcopy(paper)
    document["task"]["waypoints"] = [
        {"time": 0.0, "current": True},
        {"time": 1.0, "offset": offset},
    ]
    path = tmp_path / "bad.yaml"
    path.write_text(yaml.safe_dump(document))
    out = tmp_path / "out"
    assert main(["run", str(path), "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert f"{field}:" in err and err.count("\n") == 1 and "Traceback" not in err
    assert not out.exists()


@pytest.mark.parametrize(
    ("waypoints", "field", "says"),
    [
        (
            [{"time": 0.0, "offset": {"position": SHIFT, "from": "previous"}}],
            "task.waypoints.0.offset.from",
            "has none before it",
        ),
        (
            [{"time": 0.0, "current": True, "offset": {"position": SHIFT}}],
            "task.cooperative.waypoints.0",
            "either an offset or a pose",
        ),
    ],
)
def test_an_offset_without_a_base_or_beside_a_pose_is_refused(paper, waypoints, field, says):
    with pytest.raises(coopik.ScenarioError, match=says) as error:
        with_waypoints(paper, waypoints)
    assert f": {field}" in str(error.value)


def test_only_the_relative_task_takes_offsets():
    document = yaml.safe_load((SCENARIOS / "independent.yaml").read_text())
    document.pop("cases", None)
    document["task"]["hand1"]["waypoints"][-1] = {"time": 1.0, "offset": {"position": SHIFT}}
    with pytest.raises(
        coopik.ScenarioError, match=r"task\.independent\.hand1\.waypoints\.1\.offset"
    ):
        scenario_from_document(document, SCENARIOS / "independent.yaml")


def test_coopik_run_writes_the_resolved_waypoints(paper, tmp_path):
    document = copy.deepcopy(paper)
    document["task"]["waypoints"] = offsets("hand1")
    path = tmp_path / "offsets.yaml"
    path.write_text(yaml.safe_dump(document))
    assert main(["run", str(path), "--out", str(tmp_path / "out"), "--no-figures"]) == 0
    metrics = json.loads((tmp_path / "out" / "base" / "metrics.json").read_text())
    case = with_waypoints(paper, offsets("hand1"))
    for w, want in zip(metrics["relative_waypoints"], poses(case), strict=True):
        np.testing.assert_allclose(w["position"], want[:3, 3], rtol=0, atol=TOL)
