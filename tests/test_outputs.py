"""The ``--out`` folder: files coopik did not write are never deleted or overwritten, the
figures match the case folders beside them, permissions follow the umask, bad outputs are
refused before the work, interrupts leave no staging and say so, a stopped case exits 3."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from conftest import SCENARIOS

from coopik.cli import main
from coopik.cli.run import FIGURES
from coopik.outputs import MANIFEST, STAGING_PREFIX, OutputError, OutputFolder

PAPER = str(SCENARIOS / "paper.yaml")
SRC = Path(__file__).resolve().parents[1] / "src"


def _run(out: Path, *extra: str, duration: str = "0.02", figures: bool = False) -> int:
    """``coopik run paper.yaml`` into `out`; without the figures unless a test is about them
    (they take most of a short run's time)."""
    flags = [] if figures else ["--no-figures"]
    return main(["run", PAPER, "--out", str(out), "--duration", duration, *flags, *extra])


def _files(root: Path) -> set[str]:
    return {str(p.relative_to(root)) for p in root.rglob("*") if p.is_file()}


def _manifest(root: Path) -> dict:
    return json.loads((root / MANIFEST).read_text())


def test_a_rerun_keeps_the_users_files_and_the_figures_match_the_folders(tmp_path):
    out = tmp_path / "out"
    assert _run(out, figures=True) == 0
    assert _files(out) == set(_manifest(out)["files"]) | {MANIFEST}
    notes = out / "min-norm" / "notes.txt"
    notes.write_text("mine")
    assert _run(out, "--case", "min-norm", figures=True) == 0
    assert notes.read_text() == "mine"
    # the other cases' folders went with the figures that drew them
    assert sorted(p.name for p in out.iterdir() if p.is_dir()) == ["min-norm"]
    listed = set(_manifest(out)["files"])
    assert listed == {*FIGURES, *(f"min-norm/{n}" for n in ("metrics.json", "trajectory.csv",
                                                           "trajectory.npz"))}  # fmt: skip
    assert _files(out) == listed | {MANIFEST, "min-norm/notes.txt"}
    assert _manifest(out)["cases"] == {"min-norm": "completed"}


def test_a_rerun_without_figures_removes_the_figures_of_the_earlier_run(tmp_path):
    """``--no-figures`` draws none; the earlier run's would no longer match the folders, so
    they go (coopik's own files), and the manifest lists none."""
    out = tmp_path / "out"
    assert _run(out, "--case", "min-norm", figures=True) == 0
    assert {*FIGURES} <= _files(out)
    assert _run(out, "--case", "obstacle") == 0
    assert _files(out) == set(_manifest(out)["files"]) | {MANIFEST}
    assert not {*FIGURES} & _files(out)
    assert {f.split("/")[0] for f in _manifest(out)["files"]} == {"obstacle"}


def test_a_users_file_in_a_case_folder_the_rerun_drops_survives(tmp_path):
    """A rerun without a case removes that case's files coopik wrote, but the folder itself
    only when nothing else is left in it: a user's file there (and the folder) stays."""
    out = tmp_path / "out"
    assert _run(out) == 0
    dropped = sorted(p for p in out.iterdir() if p.is_dir() and p.name != "min-norm")[0]
    ours = {f for f in _manifest(out)["files"] if f.startswith(f"{dropped.name}/")}
    assert ours
    notes = dropped / "notes.txt"
    notes.write_text("mine")
    assert _run(out, "--case", "min-norm") == 0
    assert notes.read_text() == "mine"
    assert _files(out) & ours == set()
    assert {f for f in _files(out) if f.startswith(f"{dropped.name}/")} == {
        f"{dropped.name}/notes.txt"
    }


def test_a_folder_coopik_did_not_write_is_refused_unless_forced(tmp_path, capsys):
    out = tmp_path / "theirs"
    out.mkdir()
    (out / "thesis.tex").write_text("mine")
    (out / "snapshots.png").write_text("my own figure")
    assert _run(out) == 2
    err = capsys.readouterr().err
    assert "not written by coopik" in err and "--force" in err and err.count("\n") == 1
    assert _files(out) == {"thesis.tex", "snapshots.png"}
    assert _run(out, "--force", "--case", "obstacle", figures=True) == 0
    assert (out / "thesis.tex").read_text() == "mine"
    assert (out / "snapshots.png").read_bytes()[:4] == b"\x89PNG"  # asked for: replaced


def test_a_file_coopik_would_overwrite_is_refused_even_with_a_manifest(tmp_path, capsys):
    out = tmp_path / "out"
    assert _run(out, "--case", "min-norm") == 0
    (out / "obstacle").mkdir()
    (out / "obstacle" / "metrics.json").write_text("{}")  # not coopik's
    assert _run(out, "--case", "obstacle") == 2
    assert "would overwrite 'obstacle/metrics.json'" in capsys.readouterr().err
    assert (out / "obstacle" / "metrics.json").read_text() == "{}"


@pytest.mark.parametrize("kind", ["a file", "under a file", "not creatable"])
def test_a_bad_out_is_refused_before_any_run(kind, tmp_path, capsys):
    (tmp_path / "file").write_text("x")
    out = {
        "a file": tmp_path / "file",
        "under a file": tmp_path / "file" / "sub",
        "not creatable": Path("/proc/coopik-test/out"),
    }[kind]
    assert _run(out, duration="5.5") == 2
    err = capsys.readouterr().err
    assert err.startswith(f"error: --out {out}") and err.count("\n") == 1
    assert "steps" not in err  # refused before the plan is announced and any step taken
    assert (tmp_path / "file").read_text() == "x"


def test_permissions_follow_the_umask(tmp_path):
    out = tmp_path / "out"
    previous = os.umask(0o027)
    try:
        assert _run(out, "--case", "min-norm") == 0
    finally:
        os.umask(previous)
    for path in [out, *out.rglob("*")]:
        mode = path.stat().st_mode & 0o777
        assert mode == (0o750 if path.is_dir() else 0o640), (path, oct(mode))


def test_a_stopped_case_shows_when_and_why_and_exits_3(tmp_path, capsys):
    out = tmp_path / "out"
    scenario = str(SCENARIOS / "infeasible.yaml")
    assert main(["run", scenario, "--case", "stop", "--out", str(out)]) == 3
    printed = capsys.readouterr().out
    assert "stopped at 1.500 s" in printed
    assert "stop: step 300 (t = 1.500 s): infeasible: the primary task" in printed
    metrics = json.loads((out / "stop" / "metrics.json").read_text())
    assert metrics["stopped_at"] == {"step": 300, "t": pytest.approx(1.5)}
    assert _manifest(out)["cases"] == {"stop": "stopped at 1.500 s"}


def test_a_case_the_solver_refuses_stops_at_its_first_step_and_exits_3(tmp_path, capsys):
    out = tmp_path / "out"
    args = ["--case", "qp-hard", "--solver", "closed-form"]
    assert _run(out, *args) == 3
    printed = capsys.readouterr().out
    assert "stopped at 0.000 s" in printed and "unsupported" in printed


def test_output_folder_refuses_a_tampered_manifest(tmp_path):
    (tmp_path / MANIFEST).write_text(json.dumps({"files": ["../../etc/passwd"]}))
    with pytest.raises(OutputError, match="outside"):
        OutputFolder(tmp_path).check([])
    (tmp_path / MANIFEST).write_text("{not json")
    with pytest.raises(OutputError, match="not a readable coopik manifest"):
        OutputFolder(tmp_path).check([])


def _interrupt(tmp_path: Path, signum: int) -> tuple[int, str, Path]:
    """Run the paper scenario in a subprocess, send `signum` once a case is under way."""
    out = tmp_path / "out"
    env = {**os.environ, "PYTHONPATH": str(SRC)}
    command = [sys.executable, "-m", "coopik", "run", PAPER, "--out", str(out)]
    process = subprocess.Popen(command, env=env, stderr=subprocess.PIPE, text=True)
    try:
        deadline = time.monotonic() + 120
        while not any(out.glob(f"{STAGING_PREFIX}*")) and time.monotonic() < deadline:
            time.sleep(0.05)
        time.sleep(0.3)  # into the first case
        process.send_signal(signum)
        _, err = process.communicate(timeout=120)
    finally:
        process.kill()
    return process.returncode, err, out


@pytest.mark.parametrize(
    ("signum", "status"), [(signal.SIGINT, 130), (signal.SIGTERM, 143)], ids=["INT", "TERM"]
)
def test_an_interrupt_cleans_up_records_itself_and_says_so_in_one_line(signum, status, tmp_path):
    code, err, out = _interrupt(tmp_path, signum)
    assert code == status, err
    last = err.strip().splitlines()[-1]
    assert last.startswith(f"interrupted by {signal.Signals(signum).name}")
    assert "Traceback" not in err
    assert not any(p.name.startswith(".") for p in out.rglob("*"))  # no staging, no temp file
    manifest = _manifest(out)
    assert manifest["files"] == []
    assert manifest["interrupted"]["reason"].startswith(signal.Signals(signum).name)
    assert _files(out) == {MANIFEST}


def test_replay_pages_join_the_manifest_so_a_later_run_may_replace_them(tmp_path):
    out = tmp_path / "out"
    assert _run(out, "--case", "min-norm") == 0
    assert main(["replay", str(out)]) == 0
    assert "min-norm/replay.html" in _manifest(out)["files"]
    assert _run(out, "--case", "obstacle") == 0  # not refused: the page is coopik's
    assert not (out / "min-norm").exists()


def test_the_csv_gives_each_margin_column_one_unit():
    """A revolute (rad) and a prismatic joint (m): their margins go to separate columns."""
    import numpy as np

    from coopik.controller import Record
    from coopik.results import CaseResult

    t = np.array([0.0, 0.01])
    q = np.array([[0.1, 0.2], [0.1, 0.25]])
    record = Record(t, q, np.zeros_like(q), np.zeros((2, 1)), np.full(2, np.inf), [], t)
    margin = np.array([[0.5, 0.03], [0.4, 0.02]])  # rad, m
    base = {"case": "c", "solver": "s", "joint_names": ("j1", "lift"), "error_labels": ("x",)}
    result = CaseResult(**base, record=record, joint_margin=margin, joint_units=("rad", "m"))
    assert result.columns()[-3:] == ["min_distance", "min_joint_margin", "min_joint_margin_m"]
    np.testing.assert_array_equal(result.table()[:, -2:], [[0.5, 0.03], [0.4, 0.02]])
    revolute = CaseResult(**base, record=record, joint_margin=margin, joint_units=("rad", "rad"))
    assert revolute.columns()[-2:] == ["min_distance", "min_joint_margin"]
    np.testing.assert_array_equal(revolute.table()[:, -1], [0.03, 0.02])
