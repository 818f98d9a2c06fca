"""coopik sweep: the file schema, paths into the scenario, seeds, failures as rows, the table,
resume after an interruption or a lost worker, the Ray backend, the summary and the CLI."""

from __future__ import annotations

import multiprocessing
import os
import signal
from pathlib import Path

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq
import pytest
import yaml
from conftest import REPO, SCENARIOS

from coopik.cli import main
from coopik.sweep import (
    RUNS,
    SUMMARY,
    RunTable,
    SweepError,
    WorkerLostError,
    execute,
    get_path,
    load_sweep,
    parse_path,
    run_sweep,
    set_path,
    write_summary,
)
from coopik.sweep.plan import case_for

# A 2 x 2 grid of arm 2's base x and obstacle gains, 0.05 s runs (10 steps).
SMALL = {
    "scenario": str(SCENARIOS / "paper.yaml"),
    "case": "obstacle+limits",
    "fixed": {"duration": 0.05},
    "parameters": [
        {"path": "robots[1].base.position[0]", "name": "x", "values": [0.7, 0.8]},
        {
            "path": "secondary.obstacles.gain",
            "name": "gain",
            "linspace": {"start": 0.1, "stop": 0.2, "num": 2},
        },
    ],
    "metrics": ["completed", "min_obstacle_distance", "status_counts.solved"],
}


def write_sweep(tmp_path: Path, content: dict, name: str = "sweep.yaml") -> Path:
    path = tmp_path / name
    path.write_text(yaml.safe_dump(content))
    return path


def without(table: pa.Table, *names: str) -> pa.Table:
    return table.sort_by("index").drop_columns(list(names))


@pytest.fixture(scope="module")
def small(tmp_path_factory):
    return load_sweep(write_sweep(tmp_path_factory.mktemp("small"), SMALL))


# --- the file ---------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("change", "message"),
    [
        (
            {"parameters": [{"path": "dt", "values": [0.01], "uniform": {"low": 0, "high": 1}}]},
            "parameters.0: Value error, give exactly one of values, linspace, uniform, normal",
        ),
        (
            {"parameters": [{"path": "dt", "uniform": {"low": 1, "high": 0}}]},
            "low (1.0) must be below high (0.0)",
        ),
        ({"samples": 3}, "samples > 1 needs a uniform or normal parameter"),
        ({"colour": "red"}, "colour: Extra inputs are not permitted"),
        (
            {"parameters": [{"path": "robots[2].q0[0]", "values": [0.0]}]},
            "parameters.0.path: robots has 2 items, no [2]",
        ),
        (
            {"parameters": [{"path": "secondary.obstacles.gian", "values": [0.1]}]},
            "parameters.0.path: secondary.obstacles has no key 'gian'",
        ),
        (
            {"parameters": [{"path": "robots[1].q0", "values": [0.1]}]},
            "robots[1].q0 is a list of 7, not a single value",
        ),
        ({"parameters": [{"path": "robots[1]..q0", "values": [0.1]}]}, "bad segment ''"),
        ({"metrics": ["min_distance"]}, "metrics.0: no metric 'min_distance'"),
        ({"metrics": ["status_counts"]}, "pick one of ['status_counts.solved'"),
        ({"fixed": {"durration": 1.0}}, "fixed.durration: <top level> has no key 'durration'"),
        ({"fixed": {"dt": -1.0}}, "dt: Input should be greater than 0"),
        ({"scenario": "missing.yaml"}, "no such scenario file"),
        ({"case": "nope"}, "no case 'nope'"),
        ({"summary": {"parameters": ["z"]}}, "summary.parameters: no parameter 'z'"),
        ({"summary": {"metric": "steps"}}, "summary: no column 'steps'"),
        ({"metrics": ["completed", "success"]}, "names taken by the table's own columns"),
    ],
)
def test_bad_sweep_files_name_the_item(tmp_path, change, message):
    with pytest.raises(SweepError) as error:
        load_sweep(write_sweep(tmp_path, {**SMALL, **change}))
    assert message in str(error.value)


def test_bad_sweep_exits_2_and_writes_nothing(tmp_path, capsys):
    path = write_sweep(tmp_path, {**SMALL, "metrics": ["nope"]})
    out = tmp_path / "out"
    assert main(["sweep", str(path), "--out", str(out)]) == 2
    assert "metrics.0: no metric 'nope'" in capsys.readouterr().err
    assert not out.exists()
    assert main(["sweep", "--report", str(out)]) == 2


# --- paths and runs ---------------------------------------------------------------------------


def test_paths_parse_read_and_set():
    assert parse_path("robots[1].base.position[0]") == ("robots", 1, "base", "position", 0)
    document = {"a": [{"b": [1.0, 2.0]}], "c": {"d": 3}}
    set_path(document, "a[0].b[1]", 5.0)
    set_path(document, "c.d", 4)
    assert document == {"a": [{"b": [1.0, 5.0]}], "c": {"d": 4}}
    assert get_path(document, "a[0].b[1]") == 5.0
    with pytest.raises(ValueError, match=r"a\[0\].b has 2 items, no \[2\]"):
        set_path(document, "a[0].b[2]", 1.0)
    with pytest.raises(ValueError, match=r"c\.d is not a list"):
        get_path(document, "c.d[0]")


def test_a_run_gets_its_values_and_nothing_else_changes(small):
    assert len(small) == 4
    assert [small.parameters(i) for i in range(4)] == [
        {"x": 0.7, "gain": 0.1}, {"x": 0.7, "gain": 0.2},
        {"x": 0.8, "gain": 0.1}, {"x": 0.8, "gain": 0.2},
    ]  # fmt: skip
    spec = case_for(small, 3).spec
    assert spec.robots[1].base.position == [0.8, 0.0, 0.0]
    assert spec.secondary.obstacles.gain == 0.2
    assert spec.duration == 0.05  # fixed
    base = case_for(small).spec.model_dump()
    changed = spec.model_dump()
    changed["robots"][1]["base"]["position"][0] = base["robots"][1]["base"]["position"][0]
    changed["secondary"]["obstacles"]["gain"] = base["secondary"]["obstacles"]["gain"]
    assert changed == base
    # the built system really moved: at the same joints, hand 2 is 0.1 m further along x
    hands = []
    for index in (1, 3):
        case = case_for(small, index)
        case.system.update(case.q0)
        hands.append(case.system.hand_poses()[1][:3, 3])
    assert hands[1] - hands[0] == pytest.approx([0.1, 0.0, 0.0], abs=1e-12)


def test_random_draws_depend_on_the_sweep_seed_and_index_only(tmp_path):
    content = {
        **SMALL,
        "seed": 7,
        "samples": 500,
        "parameters": [
            {"path": "robots[1].base.position[0]", "name": "x", "values": [0.7, 0.8]},
            {"path": "secondary.obstacles.gain", "name": "g", "uniform": {"low": 0.1, "high": 0.3}},
            {"path": "robots[0].q0[3]", "name": "q", "normal": {"mean": -1.0, "std": 0.1}},
        ],
    }
    plan = load_sweep(write_sweep(tmp_path, content))
    again = load_sweep(write_sweep(tmp_path, content, "copy.yaml"))
    other = load_sweep(write_sweep(tmp_path, {**content, "seed": 8}, "other.yaml"))
    assert len(plan) == 1000
    draws = [plan.parameters(i) for i in range(len(plan))]
    assert draws == [again.parameters(i) for i in range(len(plan))]
    assert [plan.seed(i) for i in range(10)] == [again.seed(i) for i in range(10)]
    assert len({plan.seed(i) for i in range(len(plan))}) == len(plan)
    assert other.parameters(0) != draws[0]
    assert [d["x"] for d in draws[:500]] == [0.7] * 500  # samples vary fastest
    g = np.array([d["g"] for d in draws])
    q = np.array([d["q"] for d in draws])
    assert g.min() >= 0.1 and g.max() < 0.3
    assert abs(g.mean() - 0.2) < 0.01  # 1000 draws: standard error 0.0018
    assert abs(q.mean() + 1.0) < 0.01 and abs(q.std() - 0.1) < 0.01
    assert plan.fingerprint() == again.fingerprint() != other.fingerprint()


def test_runs_are_deterministic_and_keep_the_metrics(small):
    first, second = execute(small, 2), execute(small, 2)
    assert first.pop("wall_time") > 0 and second.pop("wall_time") > 0
    assert first == second
    assert first["status"] == "ok" and first["error"] is None
    assert first["status_counts.solved"] == 10
    direct = case_for(small, 2)
    from coopik.runner import run_case

    assert first["min_obstacle_distance"] == run_case(direct).metrics["min_obstacle_distance"]


def test_failures_become_rows(tmp_path):
    content = {
        "scenario": str(SCENARIOS / "infeasible.yaml"),
        "case": "stop",
        "fixed": {"duration": 1.6},
        "parameters": [
            {"path": "solver.name", "values": ["daqp-direct", "magic"]},
            {"path": "constraints.joint_positions.margin", "name": "margin",
             "values": [0.5, -1.0]},
        ],
        "metrics": ["completed", "stopped_because"],
    }  # fmt: skip
    plan = load_sweep(write_sweep(tmp_path, content))
    infeasible, invalid, unknown, _ = (execute(plan, i) for i in range(4))
    assert infeasible["status"] == "failed" and not infeasible["success"]
    assert infeasible["completed"] is False
    assert infeasible["error"].startswith("stopped: ") and "iiwa_joint_4" in infeasible["error"]
    assert invalid["status"] == "failed" and invalid["completed"] is None
    assert "margin: Input should be greater than or equal to 0" in invalid["error"]
    assert unknown["status"] == "failed" and "unknown solver 'magic'" in unknown["error"]


# --- the table --------------------------------------------------------------------------------


def test_table_batches_widen_types_and_refuse_another_sweep(tmp_path, small):
    table = RunTable(tmp_path, small)
    table.commit([{"index": 0, "status": "ok", "note": None, "n": 1}])
    table.commit([{"index": 1, "status": "failed", "note": "why", "n": 2.5}])
    read = pq.read_table(tmp_path / RUNS)
    assert read.schema.field("note").type == pa.string()
    assert read.schema.field("n").type == pa.float64()
    assert read.to_pylist() == [
        {"index": 0, "status": "ok", "note": None, "n": 1.0},
        {"index": 1, "status": "failed", "note": "why", "n": 2.5},
    ]
    assert RunTable(tmp_path, small).finished() == ({0, 1}, {1})
    assert [p.name for p in tmp_path.iterdir()] == [RUNS]  # no temporary file left
    other = load_sweep(write_sweep(tmp_path, {**SMALL, "seed": 1}))
    with pytest.raises(SweepError, match="holds the runs of another sweep"):
        RunTable(tmp_path, other)


class Interrupt:
    """An `on_progress` that does `action` once, when `after` runs of this call are done."""

    def __init__(self, after: int, action) -> None:
        self.after, self.action, self.fired = after, action, False

    def __call__(self, progress) -> None:
        if not self.fired and progress.done - progress.resumed >= self.after:
            self.fired = True
            self.action()


def ctrl_c() -> None:
    raise KeyboardInterrupt


def kill_a_worker() -> None:
    os.kill(multiprocessing.active_children()[0].pid, signal.SIGKILL)


@pytest.mark.parametrize(
    ("action", "raised"),
    [  # the cheaper (15 s of CPU in its pools) in the default run; both resume the same way
        pytest.param(ctrl_c, KeyboardInterrupt, marks=pytest.mark.slow),
        (kill_a_worker, WorkerLostError),
    ],
)
def test_an_interrupted_sweep_resumes_with_none_lost_or_done_twice(tmp_path, action, raised):
    content = {**SMALL, "parameters": [
        {"path": "robots[1].base.position[0]", "name": "x", "linspace": {
            "start": 0.7, "stop": 0.9, "num": 10}}]}  # fmt: skip
    plan = load_sweep(write_sweep(tmp_path, content))
    out = tmp_path / "out"
    with pytest.raises(raised):
        run_sweep(plan, out, workers=2, limit=8, batch=2, on_progress=Interrupt(3, action))
    before = pq.read_table(out / RUNS).to_pylist()
    assert 3 <= len(before) < 8
    progress = run_sweep(plan, out, workers=2, limit=8, batch=2)
    assert progress.resumed == len(before) and progress.done == 8
    after = pq.read_table(out / RUNS).to_pylist()
    assert sorted(r["index"] for r in after) == list(range(8))
    assert after[: len(before)] == before  # kept as they were, wall times included: not rerun
    assert run_sweep(plan, out, limit=8).resumed == 8  # nothing left to do
    assert run_sweep(plan, out, workers=1, limit=9).done == 9  # a larger limit extends it


# --- backends ---------------------------------------------------------------------------------


def test_local_and_ray_give_the_same_table(tmp_path, small):
    ray = pytest.importorskip("ray", reason="the ray backend needs ray (the cluster extra)")
    # one process each (the two-process pool is test_an_interrupted_sweep_resumes...'s): the
    # table is the same whatever the number of workers, and each one costs seconds to start
    run_sweep(small, tmp_path / "local", workers=1)
    ray.init(num_cpus=1, include_dashboard=False, log_to_driver=False)
    try:
        run_sweep(small, tmp_path / "ray", backend="ray")
    finally:
        ray.shutdown()
    local = pq.read_table(tmp_path / "local" / RUNS)
    remote = pq.read_table(tmp_path / "ray" / RUNS)
    assert local.num_rows == 4
    assert without(local, "wall_time").equals(without(remote, "wall_time"))
    assert local.schema.metadata == remote.schema.metadata


def _dies_once(marker: Path):
    """`execute`, except that the first run to find no `marker` creates it and kills its own
    worker process (no exception: the process is gone, as when a node is lost)."""

    def run(plan, index):
        try:
            marker.touch(exist_ok=False)
        except FileExistsError:
            return execute(plan, index)
        os._exit(1)

    return run


@pytest.mark.slow  # a second Ray instance (test_local_and_ray_give_the_same_table starts one)
def test_a_ray_worker_lost_under_a_run_is_retried_and_the_sweep_completes(
    tmp_path, small, monkeypatch
):
    """One Ray worker dies under its run: Ray retries the task on another worker and the
    sweep finishes every run, as on the local backend (without retries it would stop with
    WorkerLostError)."""
    ray = pytest.importorskip("ray", reason="the ray backend needs ray (the cluster extra)")
    from coopik.sweep import backends

    marker = tmp_path / "a worker died"
    monkeypatch.setattr(backends, "execute", _dies_once(marker))
    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False)
    try:
        result = run_sweep(small, tmp_path / "ray", backend="ray")
    finally:
        ray.shutdown()
    assert marker.exists()  # a worker did die
    assert result.done == 4
    assert pq.read_table(tmp_path / "ray" / RUNS).num_rows == 4


# --- the summary and the command line ---------------------------------------------------------


def test_cli_sweeps_then_redraws_the_summary(tmp_path, capsys):
    path = write_sweep(tmp_path, SMALL)
    out = tmp_path / "out"
    assert main(["sweep", str(path), "--out", str(out), "--workers", "1", "--limit", "3"]) == 0
    assert "3 runs (0 failed)" in capsys.readouterr().out
    assert pq.read_table(out / RUNS).num_rows == 3
    assert (out / SUMMARY).stat().st_size > 0
    (out / SUMMARY).unlink()
    assert main(["sweep", "--report", str(out), "--metric", "min_obstacle_distance"]) == 0
    assert (out / SUMMARY).stat().st_size > 0
    with pytest.raises(SweepError, match="no column 'steps'"):
        write_summary(out, "steps")
    assert main(["sweep", str(path), "--out", str(out), "--metric", "steps"]) == 2


def test_the_example_sweep_loads():
    plan = load_sweep(REPO / "configs" / "sweeps" / "base_placement.yaml")
    assert len(plan) == 25 and plan.columns == ["base_x", "base_y"]


def test_heat_map_cells_are_the_means_of_their_runs():
    from coopik.sweep.summary import _cell_means

    x = np.array([0.0, 0.0, 1.0, 1.0, 1.0])
    y = np.array([5.0, 5.0, 5.0, 6.0, 6.0])
    value = np.array([1.0, 0.0, np.nan, 1.0, 0.5])
    grid = _cell_means(x, y, value, [0.0, 1.0], [5.0, 6.0])
    np.testing.assert_array_equal(grid, [[0.5, np.nan], [np.nan, 0.75]])


def test_summary_of_one_grid_and_random_parameters(tmp_path):
    content = {**SMALL, "samples": 2, "parameters": [
        {"path": "robots[1].base.position[0]", "name": "x", "values": [0.7, 0.8]},
        {"path": "secondary.obstacles.gain", "name": "g", "uniform": {"low": 0.1, "high": 0.2}},
    ]}  # fmt: skip
    plan = load_sweep(write_sweep(tmp_path, content))
    out = tmp_path / "out"
    run_sweep(plan, out, workers=1, limit=3)
    for metric in ("success", "min_obstacle_distance"):
        (out / SUMMARY).unlink(missing_ok=True)
        write_summary(out, metric)
        assert (out / SUMMARY).stat().st_size > 0


def test_sweep_help_has_an_example(capsys):
    with pytest.raises(SystemExit) as exit_:
        main(["sweep", "--help"])
    assert exit_.value.code == 0
    assert "example: coopik sweep" in capsys.readouterr().out
