"""MCAP logs (``coopik run --mcap``, ``coopik export DIR --mcap``) read back with the MCAP
reader and mcap_ros2's decoder, against trajectory.csv and the model's forward kinematics."""

from __future__ import annotations

import csv
import io
import json
import sys
from pathlib import Path

import numpy as np
import pytest
import yaml
from conftest import SCENARIOS

pytest.importorskip("mcap")
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory
from mcap_ros2.writer import Writer as Ros2Writer
from scipy.spatial.transform import Rotation

from coopik.cli import main
from coopik.export.mcap_log import write_mcap
from coopik.runner import run_case
from coopik.scenario import load_scenario

CASE = "min-norm"
DURATION = 0.5
OBSTACLES = {
    "ball": {"type": "sphere", "center": [0.45, 0.35, 0.35], "radius": 0.08},
    "post": {"type": "capsule", "a": [0.35, -0.67, 0.0], "b": [0.35, -0.67, 0.55], "radius": 0.04},
    "crate": {
        "type": "box",
        "center": [-0.35, -0.35, 0.2],
        "half_extents": [0.1, 0.08, 0.2],
        "rpy": [0.0, 0.0, 0.5],
    },
}
CYLINDER, SPHERE_LIST, SPHERE, CUBE = 3, 7, 2, 1  # visualization_msgs/Marker types


def _read(path: Path) -> dict[str, list]:
    """Per topic, its ``(schema, channel, message, decoded)`` in log-time order."""
    out: dict[str, list] = {}
    with open(path, "rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        for schema, channel, message, decoded in reader.iter_decoded_messages():
            out.setdefault(channel.topic, []).append((schema, channel, message, decoded))
    return out


def _trajectory(path: Path) -> tuple[list[str], np.ndarray]:
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    return rows[0], np.array(rows[1:], dtype=float)


def _pose(transform) -> np.ndarray:
    """A ``geometry_msgs/Transform`` (or ``Pose``) as a 4x4 matrix."""
    p = getattr(transform, "translation", None) or transform.position
    r = getattr(transform, "rotation", None) or transform.orientation
    H = np.eye(4)
    H[:3, :3] = Rotation.from_quat([r.x, r.y, r.z, r.w]).as_matrix()
    H[:3, 3] = [p.x, p.y, p.z]
    return H


def _transforms(decoded) -> dict[tuple[str, str], np.ndarray]:
    return {
        (tf.header.frame_id, tf.child_frame_id): _pose(tf.transform) for tf in decoded.transforms
    }


@pytest.fixture(scope="module")
def scenario(tmp_path_factory) -> Path:
    """The paper's min-norm case with three world obstacles, as a file."""
    document = yaml.safe_load((SCENARIOS / "paper.yaml").read_text())
    document["obstacles"] = OBSTACLES
    document["cases"] = {CASE: document["cases"][CASE]}
    path = tmp_path_factory.mktemp("scenario") / "paper_obstacles.yaml"
    path.write_text(yaml.safe_dump(document))
    return path


@pytest.fixture(scope="module")
def out(scenario, tmp_path_factory) -> Path:
    """``coopik run --mcap`` of the case, 0.5 s."""
    out = tmp_path_factory.mktemp("run") / "out"
    args = ["run", str(scenario), "--duration", str(DURATION), "--out", str(out), "--mcap"]
    assert main([*args, "--no-figures"]) == 0
    return out


@pytest.fixture(scope="module")
def log(out) -> dict[str, list]:
    return _read(out / CASE / "run.mcap")


def test_run_writes_the_log_and_lists_it_in_the_manifest(out):
    manifest = json.loads((out / "coopik-manifest.json").read_text())
    assert f"{CASE}/run.mcap" in manifest["files"]
    assert not list(out.glob(".coopik-staging*"))


def test_joint_states_are_the_trajectory(out, log, scenario):
    header, table = _trajectory(out / CASE / "trajectory.csv")
    system = load_scenario(scenario).case(CASE).system
    nq = system.nq
    names = header[1 : 1 + nq]
    ns = np.rint(table[:, 0] * 1e9).astype(np.int64)
    for arm, topic in ((1, "/arm1/joint_states"), (2, "/arm2/joint_states")):
        messages = log[topic]
        assert len(messages) == len(table)
        columns = [j for j in range(nq) if system.joint_arm[j] == arm]
        assert len(columns) == 7
        for k, (schema, channel, message, decoded) in enumerate(messages):
            assert schema.name == "sensor_msgs/msg/JointState"
            assert channel.message_encoding == "cdr"
            assert decoded.name == [names[j] for j in columns]
            np.testing.assert_array_equal(decoded.position, table[k, 1 + np.array(columns)])
            np.testing.assert_array_equal(decoded.velocity, table[k, 1 + nq + np.array(columns)])
            assert message.log_time == message.publish_time == ns[k]
            stamp = decoded.header.stamp
            assert stamp.sec * 1_000_000_000 + stamp.nanosec == ns[k]
    assert "/torso/joint_states" not in log


def test_tf_is_the_forward_kinematics(out, log, scenario):
    _, table = _trajectory(out / CASE / "trajectory.csv")
    system = load_scenario(scenario).case(CASE).system
    hand1, hand2 = system.hands
    messages = log["/tf"]
    assert len(messages) == len(table)
    for k in (0, len(table) // 3, len(table) - 1):
        q = table[k, 1 : 1 + system.nq]
        H1, H2 = (np.array(H) for H in system.hand_poses(q))
        frames = _transforms(messages[k][3])
        np.testing.assert_allclose(frames["world", hand1], H1, atol=1e-12)
        np.testing.assert_allclose(frames["world", hand2], H2, atol=1e-12)
        assert set(frames) == {("world", hand1), ("world", hand2), (hand1, f"{hand2}_target")}
    # The first waypoint is the start's relative pose ("current: true").
    start = _transforms(messages[0][3])[hand1, f"{hand2}_target"]
    np.testing.assert_allclose(start, system.relative_pose(table[0, 1 : 1 + system.nq]), atol=1e-9)


def test_tf_static_places_the_bases(log, scenario):
    (only,) = log["/tf_static"]
    frames = _transforms(only[3])
    document = yaml.safe_load(scenario.read_text())
    base = document["robots"][1]["base"]
    iiwa = frames["world", "iiwa_link_0"]
    np.testing.assert_allclose(iiwa[:3, 3], base["position"], atol=1e-12)
    np.testing.assert_allclose(
        iiwa[:3, :3], Rotation.from_euler("xyz", base["rpy"]).as_matrix(), atol=1e-12
    )
    np.testing.assert_allclose(frames["world", "panda_link0"], np.eye(4), atol=1e-12)


def test_capsule_markers_are_the_watched_capsules(out, log):
    metrics = json.loads((out / CASE / "metrics.json").read_text())
    capsules = metrics["watched"]["capsules"]
    messages = log["/capsules"]
    times = np.array([m[2].log_time for m in messages]) * 1e-9
    dt = 0.005
    assert times[0] == 0.0 and times[-1] == pytest.approx(DURATION, abs=1e-9)
    gaps = np.diff(times)
    assert np.all(gaps <= 1 / 30 + dt) and np.all(gaps[:-1] >= 1 / 30 - dt)
    for _, _, _, decoded in messages:
        markers = decoded.markers
        assert len(markers) == 2 * capsules
        assert len({(m.ns, m.id) for m in markers}) == len(markers)
        for body, caps in zip(markers[::2], markers[1::2], strict=True):
            assert (body.type, caps.type) == (CYLINDER, SPHERE_LIST)
            assert body.header.frame_id == caps.header.frame_id == "world"
            a, b = (np.array([p.x, p.y, p.z]) for p in caps.points)
            H = _pose(body.pose)
            np.testing.assert_allclose(H[:3, 3], (a + b) / 2, atol=1e-12)
            assert body.scale.z == pytest.approx(np.linalg.norm(b - a), abs=1e-12)
            if body.scale.z > 0:
                np.testing.assert_allclose(H[:3, 2], (b - a) / body.scale.z, atol=1e-9)
            assert body.scale.x == body.scale.y == caps.scale.x == caps.scale.z > 0


def test_obstacle_markers(log):
    (only,) = log["/obstacles"]
    markers = only[3].markers
    assert sorted(m.type for m in markers) == sorted([SPHERE, CYLINDER, SPHERE_LIST, CUBE])
    ball = next(m for m in markers if m.type == SPHERE)
    assert ball.scale.x == pytest.approx(2 * OBSTACLES["ball"]["radius"])
    np.testing.assert_allclose(_pose(ball.pose)[:3, 3], OBSTACLES["ball"]["center"])
    crate = next(m for m in markers if m.type == CUBE)
    np.testing.assert_allclose(
        [crate.scale.x, crate.scale.y, crate.scale.z],
        2 * np.array(OBSTACLES["crate"]["half_extents"]),
    )
    np.testing.assert_allclose(
        _pose(crate.pose)[:3, :3],
        Rotation.from_euler("xyz", OBSTACLES["crate"]["rpy"]).as_matrix(),
        atol=1e-12,
    )


def test_bytes_are_those_of_the_librarys_encoder(log):
    """Every topic's first and last message, encoded again by mcap_ros2's own writer from the
    decoded message and the file's schema, gives the same bytes."""
    for messages in log.values():
        for schema, channel, message, decoded in (messages[0], messages[-1]):
            buffer = io.BytesIO()
            writer = Ros2Writer(buffer)
            own = writer.register_msgdef(schema.name, schema.data.decode())
            writer.write_message(channel.topic, own, decoded, log_time=message.log_time)
            writer.finish()
            buffer.seek(0)
            (again,) = (m.data for _, _, m in make_reader(buffer).iter_messages())
            assert again == message.data, channel.topic


def test_export_of_a_saved_run_writes_the_same_log(out, scenario, tmp_path, capsys):
    saved = tmp_path / "saved"
    args = ["run", str(scenario), "--duration", str(DURATION), "--out", str(saved), "--no-figures"]
    assert main(args) == 0
    assert not (saved / CASE / "run.mcap").exists()
    capsys.readouterr()
    assert main(["export", str(saved), "--mcap"]) == 0
    assert str(saved / CASE / "run.mcap") in capsys.readouterr().out
    assert (saved / CASE / "run.mcap").read_bytes() == (out / CASE / "run.mcap").read_bytes()
    manifest = json.loads((saved / "coopik-manifest.json").read_text())
    assert f"{CASE}/run.mcap" in manifest["files"]


def test_export_refuses_bad_input_in_one_line(out, tmp_path, capsys):
    capsys.readouterr()
    assert main(["export", str(tmp_path / "nothing"), "--mcap"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("error:") and "no saved results" in err
    assert main(["export", str(out)]) == 2  # no format chosen
    assert capsys.readouterr().err.count("\n") == 1
    broken = tmp_path / "broken"
    (broken / CASE).mkdir(parents=True)
    (broken / CASE / "trajectory.npz").write_bytes(b"not a zip")
    (broken / CASE / "metrics.json").write_text((out / CASE / "metrics.json").read_text())
    assert main(["export", str(broken), "--mcap"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "trajectory.npz" in err
    assert not list((broken / CASE).glob("*.mcap*"))


def test_independent_mode_and_the_held_object(tmp_path):
    """The carry scenario: world targets of each hand, and the box in hand 1's frame."""
    case = load_scenario(SCENARIOS / "carry.yaml").case("independent")
    record = run_case(case, duration=0.1).record
    path = write_mcap(tmp_path / "run.mcap", case, record.t, record.q, record.qdot)
    log = _read(path)
    hand1, hand2 = case.system.hands
    first = _transforms(log["/tf"][0][3])
    H1, H2 = (np.array(H) for H in case.system.hand_poses(record.q[0]))
    np.testing.assert_allclose(first["world", f"{hand1}_target"], H1, atol=1e-9)
    np.testing.assert_allclose(first["world", f"{hand2}_target"], H2, atol=1e-9)
    grasp = yaml.safe_load((SCENARIOS / "carry.yaml").read_text())["object"]["grasp1"]
    held = _transforms(log["/tf_static"][0][3])[hand1, "object"]
    np.testing.assert_allclose(held[:3, 3], grasp["position"], atol=1e-12)
    np.testing.assert_allclose(
        held[:3, :3], Rotation.from_euler("xyz", grasp["rpy"]).as_matrix(), atol=1e-12
    )


def test_shared_joints_get_their_own_topic(tmp_path):
    """The torso robot: each joint on exactly one JointState topic, the torso's on its own."""
    case = load_scenario(SCENARIOS / "torso.yaml").case()
    record = run_case(case, duration=0.05).record
    log = _read(write_mcap(tmp_path / "run.mcap", case, record.t, record.q, record.qdot))
    topics = ("/arm1/joint_states", "/arm2/joint_states", "/torso/joint_states")
    names = [name for topic in topics for name in log[topic][0][3].name]
    assert sorted(names) == sorted(case.system.joint_names)
    torso = [case.system.joint_names[j] for j in np.flatnonzero(case.system.joint_arm == 0)]
    assert log["/torso/joint_states"][0][3].name == torso


def test_a_missing_library_exits_2_with_the_install_command(monkeypatch, capsys):
    monkeypatch.setitem(sys.modules, "mcap", None)  # import mcap now raises ImportError
    for command in (["export", "somewhere", "--mcap"], ["run", "scenario.yaml", "--mcap"]):
        with pytest.raises(SystemExit) as exit_:
            main(command)
        assert exit_.value.code == 2
        err = capsys.readouterr().err
        assert err.count("\n") == 1 and "pip install" in err
