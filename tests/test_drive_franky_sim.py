"""`coopik drive configs/scenarios/fr3_pair.yaml --backend franky-sim` end to end, as a user runs
it: a subprocess that starts its own franky-sim server. The shipped scenario tracks and ends
cleanly; a server killed mid-run ends in a connection fault (exit 5) with the log kept; SIGINT
brings both arms to rest (exit 130) and leaves no server behind. Commands are judged on the run
folder against Franka's published figures written here, not coopik's."""

from __future__ import annotations

import csv
import json
import os
import signal
import subprocess
import sys
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest
import yaml
from conftest import DRIVE_KEYS, REPO, SCENARIOS

pytest.importorskip("franky", reason="franky-control is not installed (the franka extra)")
pytest.importorskip("franky_sim", reason="franky-sim is not installed (the franka extra)")

pytestmark = pytest.mark.xdist_group("franky-sim")  # one server at a time on the machine

SCENARIO = SCENARIOS / "fr3_pair.yaml"
DT = yaml.safe_load(SCENARIO.read_text())["dt"]  # s: the period coopik commands at

# franky applies the Panda's published joint limits to an FR3 too (Franka's "Robot and interface
# specifications", frankaemika.github.io/docs/control_parameters.html), per arm:
PANDA_VELOCITY = np.tile([2.175, 2.175, 2.175, 2.175, 2.61, 2.61, 2.61], 2)  # rad/s
PANDA_ACCELERATION = np.tile([15.0, 7.5, 10.0, 12.5, 15.0, 20.0, 20.0], 2)  # rad/s^2
FR3_ACCELERATION = np.full(14, 10.0)  # rad/s^2, every joint (the same datasheet, FR3 table)
ROUND_OFF = 1e-9  # relative: a change of exactly a_max dt computed in floating point

NO_DEADLINE = "1000000"  # late steps let pass: the machine's load is not what these judge


def start_drive(out: Path, *extra: str) -> subprocess.Popen[str]:
    """`coopik drive` of the avoidance case on franky-sim, in a process of its own."""
    command = [
        sys.executable,
        "-m",
        "coopik",
        "drive",
        str(SCENARIO),
        "--backend",
        "franky-sim",
        "--late-steps",
        NO_DEADLINE,
        "--no-figures",
        "--out",
        str(out),
        *extra,
    ]
    env = {**os.environ, "PYTHONPATH": str(REPO / "src")}
    return subprocess.Popen(
        command, stderr=subprocess.PIPE, stdout=subprocess.PIPE, text=True, env=env
    )


def wait_running(process: subprocess.Popen[str]) -> None:
    """Read the drive's stderr until its loop says it runs (the server serves both arms)."""
    assert process.stderr is not None
    for line in process.stderr:
        if line.startswith("running"):
            return
    pytest.fail(f"coopik drive ended before its loop ran: {process.wait()}")


def server_pid(drive: subprocess.Popen[str]) -> int:
    """The franky-sim server `drive` started (its child running ``coopik.drive.franky_sim``)."""
    for children in Path(f"/proc/{drive.pid}/task").glob("*/children"):
        for pid in children.read_text().split():
            cmdline = Path(f"/proc/{pid}/cmdline").read_bytes().replace(b"\0", b" ")
            if b"coopik.drive.franky_sim" in cmdline:
                return int(pid)
    pytest.fail("no franky-sim server among coopik drive's children")


def finish(process: subprocess.Popen[str]) -> tuple[int, str]:
    """The drive's exit status and its stdout (the outcome lines)."""
    stdout, _ = process.communicate(timeout=120)
    return process.returncode, stdout


def drive_moving_then(
    tmp_path: Path, act: Callable[[subprocess.Popen[str], int], None]
) -> tuple[int, str, int]:
    """`coopik drive` into ``tmp_path/x``, `act` on it and its franky-sim server's PID once the
    arms move, then the drive's exit status, stdout and that PID (the drive killed if it
    hangs)."""
    drive = start_drive(tmp_path / "x")
    try:
        wait_running(drive)
        server = server_pid(drive)
        time.sleep(0.5)  # wall time: the arms are moving
        act(drive, server)
        status, stdout = finish(drive)
    finally:
        if drive.poll() is None:
            drive.kill()
            drive.wait()
    return status, stdout, server


def folder_of(out: Path) -> tuple[dict, np.ndarray, np.ndarray, np.ndarray]:
    """drive.json, and from trajectory.csv: the robot times, the commands sent (one row a
    period) and whether each row is of the stop."""
    folder = out / "avoidance"
    document = json.loads((folder / "drive.json").read_text())
    with (folder / "trajectory.csv").open() as f:
        rows = list(csv.DictReader(f))
    names = [k for k in rows[0] if k.endswith("_dot") and not k.endswith("_measured_dot")]
    assert len(names) == 14
    commands = np.array([[float(r[k]) for k in names] for r in rows])
    t = np.array([float(r["t"]) for r in rows])
    stop = np.array([float(r["phase"]) != 0.0 for r in rows])  # 0: tracking, 1: stop
    return document, t, commands, stop


def changes(commands: np.ndarray) -> np.ndarray:
    """|qdot_k - qdot_{k-1}| of consecutive commands, the first from rest."""
    return np.abs(np.diff(np.vstack([np.zeros((1, commands.shape[1])), commands]), axis=0))


def assert_stopped_to_rest(commands: np.ndarray, stop: np.ndarray) -> None:
    """The stop rows come last, and bring the commands to exactly zero within the lower of the
    FR3's published accelerations (coopik's model) and the Panda's (franky's), joint by joint:
    what franky follows as sent."""
    assert stop[-1] and stop.any()
    first = int(np.argmax(stop))
    assert stop[first:].all()
    assert np.array_equal(commands[-1], np.zeros(14))
    bound = np.minimum(FR3_ACCELERATION, PANDA_ACCELERATION) * DT * (1 + ROUND_OFF)
    assert np.all(changes(commands)[first:] <= bound), (changes(commands)[first:] / bound).max()


def test_the_shipped_scenario_tracks_and_ends_cleanly(tmp_path: Path) -> None:
    """1.5 s of the avoidance case. The measured relative error stays below the relative
    target's travel at its fastest (0.66 m/s, 1.33 rad/s, at t = 1.5 s of the 3 s move) in one
    period plus the longest robot-time gap between two readings: a closed loop that tracks lags
    by less than a period, and while the loop is held up (a loaded machine) the arms hold the
    last command and then stop (franky's watchdog), falling behind by at most the target's
    travel in the gap (3.3 mm and 6.7 mrad when no step is late). Every
    command is inside franky's velocity limits and changes by at most franky's a_max dt (the
    scenario keeps coopik's changes on joint 2 under half the FR3's 10 rad/s^2, so under the
    Panda's 7.5; on the other joints the Panda's are at least the FR3's; the slack is round-off
    only), judged in robot time: a change after a gap (the loop held up) spans the gap.

    The exit status is 0 unless a command changed faster than the FR3's published acceleration
    (coopik's limit, 10 rad/s^2, below franky's 12.5-20 on joints 4-7) beyond its margin, which
    the drive reports and exits 3 for. That is all it may report: franky-sim runs slower than
    real time and its clock advances 0-5 ms per 5 ms period, so the closed loop's corrections
    come unevenly and a command may spike past 10 rad/s^2 on joints 4-7 (about 1 run in 4
    here, up to 1.35 times), inside franky's limits (asserted below on every row)."""
    duration = 1.5
    status, stdout = finish(start_drive(tmp_path / "x", "--duration", str(duration)))
    document, t, commands, stop = folder_of(tmp_path / "x")
    metrics = json.loads((tmp_path / "x" / "avoidance" / "metrics.json").read_text())
    over = [e for e in metrics["limits_exceeded"] if e["fails"]]
    assert status == (3 if over else 0), stdout
    assert all(e["what"] == "joint acceleration" for e in over), over
    for key in DRIVE_KEYS:
        assert key in document, key
    assert document["backend"] == "franky-sim"
    assert document["stopped_because"] is None and document["faults"] == []
    assert document["steps"] == len(t) and t[~stop][-1] < duration
    gap = DT + float(np.diff(t[~stop]).max())
    assert document["max_relative_error_m"] < 0.66 * gap
    assert document["max_relative_error_rad"] < 1.33 * gap
    assert np.all(np.abs(commands) <= PANDA_VELOCITY)
    covered = np.maximum(DT, np.diff(t, prepend=t[0]))[:, None]  # robot s per row
    bound = PANDA_ACCELERATION * covered * (1 + ROUND_OFF)
    assert np.all(changes(commands) <= bound), (changes(commands) / bound).max()
    assert_stopped_to_rest(commands, stop)


@pytest.mark.slow  # a whole run on franky-sim; test_drive_franky.py's
# test_a_server_that_stops_mid_command_is_a_connection_fault is the same fault in process, and
# test_a_server_that_does_not_come_up_is_named_and_keeps_no_results the command's exit 5
def test_a_server_killed_mid_run_is_a_lost_connection_and_the_log_is_kept(
    tmp_path: Path,
) -> None:
    # as an unplugged controller
    status, stdout, _ = drive_moving_then(
        tmp_path, lambda _, server: os.kill(server, signal.SIGKILL)
    )
    assert status == 5, stdout
    document, t, commands, stop = folder_of(tmp_path / "x")
    assert document["stopped_because"] == "connection"
    assert document["faults"] and all(f["kind"] == "connection" for f in document["faults"])
    assert np.any(commands[~stop] != 0.0) and len(t) == document["steps"]
    assert_stopped_to_rest(commands, stop)


def test_sigint_brings_both_arms_to_rest_and_stops_the_server(tmp_path: Path) -> None:
    status, stdout, server = drive_moving_then(
        tmp_path, lambda drive, _: drive.send_signal(signal.SIGINT)
    )
    assert status == 130, stdout
    document, _, commands, stop = folder_of(tmp_path / "x")
    assert document["stopped_because"] == "SIGINT" and document["faults"] == []
    assert np.abs(commands[~stop][-1]).max() > 0.01  # interrupted while moving
    assert_stopped_to_rest(commands, stop)
    assert not Path(f"/proc/{server}").exists()  # the server went with the drive


def test_a_server_that_does_not_come_up_is_named_and_keeps_no_results(
    tmp_path: Path, monkeypatch, capsys
) -> None:
    """franky-sim failing to start (a port taken, a crash) exits 5, the status of arms that do
    not answer, with franky-sim's message in one line; the output folder holds no results,
    only the manifest's record of why."""
    from coopik.cli import main
    from coopik.drive.franky_sim import FrankySim, FrankySimError

    def refuse(self) -> None:
        raise FrankySimError("franky-sim exited before serving: Address already in use")

    monkeypatch.setattr(FrankySim, "start", refuse)
    out = tmp_path / "x"
    status = main(["drive", str(SCENARIO), "--backend", "franky-sim", "--out", str(out)])
    err = capsys.readouterr().err
    assert status == 5
    assert "error: franky-sim exited before serving: Address already in use" in err
    manifest = json.loads((out / "coopik-manifest.json").read_text())
    assert manifest["files"] == [] and "Address already in use" in manifest["interrupted"]["reason"]
    assert sorted(p.name for p in out.iterdir()) == ["coopik-manifest.json"]
