"""Scenario files: every shipped one runs and its metrics match a recomputation from the CSV;
the paper's three outcomes; schema errors that say what is wrong and write nothing."""

from __future__ import annotations

import csv
import json
from pathlib import Path

import numpy as np
import pytest
import yaml
from conftest import SCENARIOS

import coopik
from coopik.cli import main
from coopik.runner import run_case
from coopik.tasks import pose_error

SHIPPED = sorted(SCENARIOS.glob("*.yaml"))
SHORT = 1.0  # seconds: enough to exercise every case of every scenario


def _read_csv(path: Path) -> tuple[list[str], np.ndarray]:
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    return rows[0], np.array(rows[1:], dtype=float)


def _check_against_the_csv(case, result, folder: Path) -> None:
    """The saved metrics match a recomputation from the saved CSV (and the NPZ the CSV)."""
    header, table = _read_csv(folder / "trajectory.csv")
    metrics = json.loads((folder / "metrics.json").read_text())
    system = case.system
    n = system.nq
    assert header[0] == "t"
    assert header[1 : 1 + n] == list(system.joint_names)
    assert len(header) == 1 + 2 * n + len(result.error_labels) + 2
    assert header[-2:] == ["min_distance", "min_joint_margin"]
    t, q = table[:, 0], table[:, 1 : 1 + n]
    assert metrics["steps"] == len(t) - 1
    # Joint-limit margins, recomputed from the limits.
    per_state = np.minimum(system.upper - q, q - system.lower).min(axis=1)
    np.testing.assert_allclose(table[:, -1], per_state, atol=1e-9)
    margin = per_state.min()
    assert metrics["min_joint_limit_margin"] == pytest.approx(margin, abs=1e-9)
    assert metrics["joint_limits_violated"] == bool(margin < 0)
    # Tracking errors, recomputed by forward kinematics against the task's target.
    primary = case.primary()
    errors = []
    for tk, qk in zip(t, q, strict=True):
        target = primary.target(tk)[0] if hasattr(primary, "target") else None
        if target is not None:
            errors.append(pose_error(target, system.relative_pose(qk)))
        else:
            T1, T2 = system.hand_poses(qk)
            errors.append(
                np.concatenate(
                    [
                        pose_error(primary.hand1.target(tk)[0], T1),
                        pose_error(primary.hand2.target(tk)[0], T2),
                    ]
                )
            )
    blocks = np.array(errors).reshape(len(t), -1, 6)
    position = np.linalg.norm(blocks[:, :, :3], axis=2).max()
    rotation = np.linalg.norm(blocks[:, :, 3:], axis=2).max()
    assert metrics["max_position_error"] == pytest.approx(position, rel=1e-6, abs=1e-12)
    assert metrics["max_orientation_error"] == pytest.approx(rotation, rel=1e-6, abs=1e-12)
    # Distances, recomputed from the CSV's configurations.
    proximity = case.proximity()
    distances = []
    for qk in q:
        system.update(qk)
        distances.append(proximity.read().min_distance)
    np.testing.assert_allclose(table[:, -2], distances, atol=1e-9)
    d_min = min(distances)
    assert metrics["min_obstacle_distance"] == pytest.approx(d_min, abs=1e-9)
    assert metrics["collided"] == bool(d_min <= 0)
    npz = np.load(folder / "trajectory.npz")
    np.testing.assert_allclose(npz["q"], q, atol=1e-12)


def test_scenarios_are_shipped():
    names = {p.stem for p in SHIPPED}
    assert {"paper", "independent", "hold_orientation", "torso"} <= names


@pytest.mark.parametrize("path", SHIPPED, ids=[p.stem for p in SHIPPED])
def test_shipped_scenario_runs_and_metrics_match_the_csv(path, tmp_path):
    scenario = coopik.load_scenario(path)
    for case in scenario.cases.values():
        result = run_case(case, duration=SHORT)
        _check_against_the_csv(case, result, result.save(tmp_path))


@pytest.mark.parametrize(
    ("case_name", "flag"), [("min-norm", "collided"), ("obstacle", "joint_limits_violated")]
)
def test_metrics_match_the_csv_where_the_flags_are_true(case_name, flag, tmp_path):
    """The whole paper run, where min-norm collides and obstacle breaks a limit: the flags and
    the minima behind them, recomputed from the CSV, agree when they are true too."""
    case = coopik.load_scenario(SCENARIOS / "paper.yaml").case(case_name)
    result = run_case(case)
    assert result.metrics[flag] is True
    _check_against_the_csv(case, result, result.save(tmp_path))


def test_each_state_is_the_previous_one_integrated_over_dt(tmp_path):
    """``q[k+1] = q[k] + qdot[k] dt`` on a recorded run, read back from the CSV."""
    case = coopik.load_scenario(SCENARIOS / "paper.yaml").case("obstacle+limits")
    folder = run_case(case, duration=0.5).save(tmp_path)
    _, table = _read_csv(folder / "trajectory.csv")
    n, dt = case.system.nq, case.spec.dt
    t, q, qdot = table[:, 0], table[:, 1 : 1 + n], table[:, 1 + n : 1 + 2 * n]
    np.testing.assert_allclose(np.diff(t), dt, rtol=1e-9)
    assert np.abs(qdot).max() > 0.01  # the arms move: the check below has something to see
    np.testing.assert_allclose(q[1:], q[:-1] + qdot[:-1] * dt, rtol=0, atol=1e-12)


def test_paper_scenario_shows_the_papers_three_outcomes_and_the_hard_qp_case():
    scenario = coopik.load_scenario(SCENARIOS / "paper.yaml")
    metrics = {name: run_case(case).metrics for name, case in scenario.cases.items()}
    assert list(metrics) == ["min-norm", "obstacle", "obstacle+limits", "qp-hard"]
    assert metrics["min-norm"]["collided"]
    assert not metrics["obstacle"]["collided"]
    assert metrics["obstacle"]["joint_limits_violated"]
    assert not metrics["obstacle+limits"]["collided"]
    assert not metrics["obstacle+limits"]["joint_limits_violated"]
    # hard limits and dampers instead of the secondary wishes: neither outcome happens
    assert not metrics["qp-hard"]["collided"]
    assert not metrics["qp-hard"]["joint_limits_violated"]
    assert metrics["qp-hard"]["status_counts"]["solved"] == metrics["qp-hard"]["steps"]
    for m in metrics.values():
        assert m["completed"]
        assert m["max_position_error"] < 1e-3
        assert m["max_orientation_error"] < 1e-3


def _broken(tmp_path: Path, edit) -> Path:
    document = yaml.safe_load((SCENARIOS / "paper.yaml").read_text())
    edit(document)
    path = tmp_path / "broken.yaml"
    path.write_text(yaml.safe_dump(document))
    return path


BROKEN = {
    "missing field": (lambda d: d.pop("dt"), "dt: Field required"),
    "wrong type": (lambda d: d.update(duration="long"), "duration: Input should be a valid number"),
    "unknown robot": (lambda d: d["robots"][0].update(urdf="puma560"), "puma560"),
    "unknown frame": (lambda d: d["robots"][1].update(hand="iiwa_tol"), "iiwa_tol"),
    "negative dt": (lambda d: d.update(dt=-0.01), "dt: Input should be greater than 0"),
    "unknown key": (lambda d: d.update(tsak={}), "tsak: Extra inputs are not permitted"),
    "wrong q0 length": (
        lambda d: d["robots"][0]["q0"].pop(),
        "robots.0.q0: has 6 values, robots[0] (panda) has 7 joints",
    ),
    "unknown solver": (lambda d: d["solver"].update(name="magic"), "unknown solver 'magic'"),
    "damper distances": (
        lambda d: d.update(
            constraints={"collision_dampers": {"influence_distance": 0.1, "safety_distance": 0.2}}
        ),
        "constraints.collision_dampers: Value error, safety_distance (0.2) must be below",
    ),
    "position gain": (
        lambda d: d.update(constraints={"joint_positions": {"gain": 2.0}}),
        "constraints.joint_positions.gain: Input should be less than or equal to 1",
    ),
    "velocity scale": (
        lambda d: d.update(constraints={"joint_velocities": {"scale": 0}}),
        "constraints.joint_velocities.scale: Input should be greater than 0",
    ),
}


@pytest.mark.parametrize("what", list(BROKEN))
def test_schema_errors_exit_2_with_a_clear_message_and_write_nothing(what, tmp_path, capsys):
    edit, expected = BROKEN[what]
    path = _broken(tmp_path, edit)
    out = tmp_path / "out"
    status = main(["run", str(path), "--out", str(out)])
    message = capsys.readouterr().err
    assert status == 2
    assert expected in message
    assert str(path) in message
    assert not out.exists()


def test_unknown_case_and_missing_file(tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)  # the default --out, ./out, is not the checkout's (the README's)
    assert main(["run", str(SCENARIOS / "paper.yaml"), "--case", "nope"]) == 2
    assert "no case 'nope'" in capsys.readouterr().err
    assert main(["run", str(tmp_path / "none.yaml")]) == 2
    assert "no such scenario file" in capsys.readouterr().err


def test_save_replaces_a_case_folder_atomically_keeping_files_it_did_not_write(tmp_path):
    scenario = coopik.load_scenario(SCENARIOS / "paper.yaml")
    result = run_case(scenario.case("min-norm"), duration=0.05)
    folder = result.save(tmp_path)
    (folder / "replay.html").write_text("an earlier replay")  # coopik's: go with the folder
    (folder / "run.mcap").write_bytes(b"an earlier log")
    (folder / "sim.json").write_text("{}")
    result.save(tmp_path)
    assert sorted(p.name for p in folder.iterdir()) == [
        "metrics.json", "trajectory.csv", "trajectory.npz"
    ]  # fmt: skip
    (folder / "notes.txt").write_text("mine")  # not coopik's: kept
    result.save(tmp_path)
    assert (folder / "notes.txt").read_text() == "mine"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["min-norm"]  # no staging left behind


def test_cli_run_writes_every_case_and_the_figures(tmp_path, capsys):
    out = tmp_path / "out"
    assert main(["run", str(SCENARIOS / "paper.yaml"), "--out", str(out), "--duration", "0.2"]) == 0
    for case in ("min-norm", "obstacle", "obstacle+limits"):
        for name in ("trajectory.csv", "trajectory.npz", "metrics.json"):
            assert (out / case / name).stat().st_size > 0
    for figure in ("distance_to_obstacles.png", "distance_to_joint_limits.png", "snapshots.png"):
        assert (out / figure).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    printed = capsys.readouterr().out
    assert "min-norm" in printed and "obstacle+limits" in printed
