"""`coopik drive` on the in-process MuJoCo backend: the closed loop tracks from the measured
state, beats the open loop where the measurement sees the disturbance, and every way the loop
ends (the trajectory's end, a late step, an infeasible step, a robot fault, SIGINT) ends in
the controlled stop, judged on the logged commands with limits read here from the URDFs and
Franka's datasheet, not from the code under test."""

from __future__ import annotations

import json
import os
import signal
import struct
import sys
import time
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("mujoco")
pytest.importorskip("ruckig")

from conftest import DRIVE_KEYS, REPO, SCENARIOS

from coopik.cli import main
from coopik.cli.drive import exit_status
from coopik.cli.run import interrupts
from coopik.drive import ArmFault, JointLimits, Measured
from coopik.drive.loop import LoopOptions, drive
from coopik.drive.mujoco import MujocoArms
from coopik.drive.realtime import RealtimeSettings, realtime
from coopik.scenario import load_scenario

FRANKA_ACCELERATION = {  # Franka's datasheet (FCI "Robot and interface specifications"), rad/s^2
    f"panda_joint{i}": a for i, a in enumerate([15.0, 7.5, 10.0, 12.5, 15.0, 20.0, 20.0], start=1)
}
TO_FULL_SPEED = 2.175 / 7.5  # s: the rule the docs state for a joint without a figure (iiwa)
NO_DEADLINE = 10**9  # late steps let pass where lateness is not what a test is about


@pytest.fixture(scope="module")
def paper():
    case = load_scenario(SCENARIOS / "paper.yaml").case("obstacle+limits")
    return case, case.controller()


def limits(case) -> tuple[np.ndarray, np.ndarray]:
    """Velocity limits from the URDF (pinocchio's model of it) and acceleration limits from
    Franka's datasheet, or the stated rule on the URDF's velocity."""
    system = case.system
    v = np.asarray(system.model.velocityLimit, dtype=float)
    a = np.array(
        [
            FRANKA_ACCELERATION.get(name, speed / TO_FULL_SPEED)
            for name, speed in zip(system.joint_names, v, strict=True)
        ]
    )
    return v, a


def assert_controlled_stop(log, case) -> None:
    """The commands, from rest, change by at most ``a_max dt`` a period, stay within the
    velocity limits, and end at exactly zero after at least one stop period; the log keeps
    every period up to the end, in time order."""
    v_max, a_max = limits(case)
    dt = log.dt
    commands = np.array(log.command)
    change = np.abs(np.diff(np.vstack([np.zeros((1, commands.shape[1])), commands]), axis=0))
    slack = 1e-9 * a_max * dt  # round-off on a change of a_max dt
    assert np.all(change <= a_max * dt + slack), (change / (a_max * dt)).max()
    assert np.all(np.abs(commands) <= v_max * (1 + 1e-9))
    assert log.phase[-1] == "stop" and "stop" in log.phase
    first_stop = log.phase.index("stop")
    assert all(p == "stop" for p in log.phase[first_stop:])
    assert np.array_equal(commands[-1], np.zeros(commands.shape[1]))
    assert np.all(np.diff(log.t) >= 0)
    assert len(log.t) == len(log.q) == len(log.command) == len(log.error)


def relative_error(log) -> float:
    """The largest measured relative position error (m) of the tracking rows."""
    error = np.array(log.error)[np.array(log.phase) == "track"]
    return float(np.linalg.norm(error[:, :3], axis=1).max())


def test_closed_loop_tracks_and_stops_at_the_end(paper) -> None:
    case, controller = paper
    duration = 0.5
    log = drive(controller, MujocoArms(case, controller.dt), LoopOptions(duration, NO_DEADLINE))
    assert log.stopped_because is None
    assert log.phase.count("track") == round(duration / controller.dt)
    # The bound: the distance the relative target moves in one period at its fastest over the
    # run (a loop that tracks lags by less than a period's travel).
    target = controller.primary.target
    speed = max(np.linalg.norm(target(t)[1][:3]) for t in np.linspace(0, duration, 101))
    assert relative_error(log) < speed * controller.dt
    assert_controlled_stop(log, case)


@pytest.mark.parametrize("delay", [0, 3])
def test_the_closed_loop_corrects_what_the_joints_measure(paper, delay: int) -> None:
    """Without injected errors (the joint servos' own lag) and with the commands reaching the
    joints 3 periods late, the closed loop's measured relative error is below the open loop's
    (the same commands' source, coopik's integrated state, on the same backend)."""
    case, controller = paper
    errors = {}
    for feedback in (False, True):
        arms = MujocoArms(case, controller.dt, delay=delay)
        options = LoopOptions(0.6, NO_DEADLINE, feedback=feedback)
        errors[feedback] = relative_error(drive(controller, arms, options))
    assert errors[True] < 0.5 * errors[False], errors


def test_the_injected_measurement_errors(paper) -> None:
    """Offsets add to the true q, the noise has the asked spread (within what 1400 samples
    allow), and a delayed command leaves the joints at rest for the delay's periods."""
    case, _ = paper
    nq = case.system.nq
    arms = MujocoArms(case, case.spec.dt, joint_offset=0.01, noise=1e-3, delay=2, seed=3)
    arms.open()
    true = arms.data.qpos[arms.sim.qpos]
    samples = np.array([arms.read().q - true for _ in range(100)])
    assert np.mean(samples) == pytest.approx(0.01, abs=4 * 1e-3 / np.sqrt(samples.size))
    assert np.std(samples) == pytest.approx(1e-3, rel=4 / np.sqrt(2 * samples.size))
    qdot = np.full(nq, 0.1)
    for _ in range(2):
        arms.command(qdot, 2 * case.spec.dt)
        assert np.allclose(arms.qdot_ref, 0.0)
    arms.command(qdot, 2 * case.spec.dt)
    assert np.allclose(arms.qdot_ref, qdot)
    assert arms.read().t == pytest.approx(3 * case.spec.dt)


def test_the_base_error_is_in_the_simulated_world_only(paper) -> None:
    """Arm 2's hand is off coopik's model by the injected placement: 5 mm plus 0.5 degrees
    about the base's z axis at the hand's distance from it."""
    case, _ = paper
    yaw = np.deg2rad(0.5)
    gaps = []
    for error in (None, [0.005, 0.0, 0.0, 0.0, 0.0, yaw]):
        arms = MujocoArms(case, case.spec.dt, base_error=error)
        m = arms.open()
        hand = arms.sim.hand_bodies[1]
        true = arms.data.xpos[hand]
        model = case.system.hand_poses(m.q)[1][:3, 3]
        gaps.append(float(np.linalg.norm(true - model)))
    base = np.array(case.spec.robots[1].base.position)
    reach = float(np.linalg.norm((model - base)[:2]))
    assert gaps[0] < 1e-6
    assert abs(gaps[1] - 0.005) <= yaw * reach + 1e-6


def test_a_base_error_under_a_held_box_is_not_corrected_but_squeezed() -> None:
    """carry.yaml's box welded to both hands, arm 2's base 5 mm and 0.5 degrees off: the
    measured joints see the error only through the box, which holds the hands; closing the
    loop does not remove it (docs/drive.md, "Under model error") and squeezes the box harder."""
    case = load_scenario(SCENARIOS / "carry.yaml").case("cooperative")
    controller = case.controller()
    error = [0.005, 0.0, 0.0, 0.0, 0.0, np.deg2rad(0.5)]
    seen, force = {}, {}
    for feedback in (False, True):
        arms = MujocoArms(case, controller.dt, base_error=error)
        log = drive(controller, arms, LoopOptions(1.2, NO_DEADLINE, feedback=feedback))
        seen[feedback], force[feedback] = relative_error(log), max(arms.internal_force)
    # the error shows (over 0.1 mm), no larger than the base error's reach over 1 m
    assert 1e-4 < seen[False] < 0.005 + np.deg2rad(0.5) * 1.0
    assert seen[True] > 0.9 * seen[False], seen
    assert force[True] > 2 * force[False], force


def test_a_late_step_ends_in_the_controlled_stop(paper) -> None:
    case, controller = paper
    late_at = 20

    def slow(k: int) -> None:
        if k == late_at:
            time.sleep(3 * controller.dt)

    log = drive(
        controller,
        MujocoArms(case, controller.dt),
        LoopOptions(0.5, late_steps=0, on_step=slow),
    )
    assert log.stopped_because == "late_step"
    assert log.phase.count("track") <= late_at  # the late step's command is not sent
    assert log.deadline_misses >= 1
    assert exit_status(log.stopped_because) == 3
    assert_controlled_stop(log, case)


def test_an_infeasible_step_ends_in_the_controlled_stop() -> None:
    case = load_scenario(SCENARIOS / "infeasible.yaml").case("stop")
    controller = case.controller()
    log = drive(controller, MujocoArms(case, controller.dt), LoopOptions(2.0, NO_DEADLINE))
    assert log.stopped_because == "infeasible"
    assert "infeasible" in log.stop_message and "collision_dampers" in log.stop_message
    assert 0 < log.phase.count("track") < round(2.0 / controller.dt)
    assert exit_status(log.stopped_because) == 3
    assert_controlled_stop(log, case)


class RunOnClockArms(MujocoArms):
    """The MuJoCo arms, whose clock ran on by `warm_up_s` at rest after `open` (franky's runs
    through the loop's warm-up; MuJoCo's waits for a command)."""

    def __init__(self, *args, warm_up_s: float, **kwargs) -> None:
        super().__init__(*args, **kwargs)
        self.warm_up_s, self.opened = warm_up_s, False

    def open(self) -> Measured:
        m = super().open()  # its reading at the clock's start
        self.opened = True
        return m

    def read(self) -> Measured:
        m = super().read()
        return m._replace(t=m.t + self.warm_up_s) if self.opened else m


def test_the_trajectory_starts_at_the_first_reading_of_the_loop(paper) -> None:
    """An arm clock that ran 50 ms at rest before the loop's first period: the trajectory still
    starts at t = 0 there, so the first command comes from rest within a_max dt (started 50 ms
    in, it would jump to the trajectory's speed then)."""
    case, controller = paper
    arms = RunOnClockArms(case, controller.dt, warm_up_s=0.05)
    log = drive(controller, arms, LoopOptions(0.3, NO_DEADLINE))
    assert log.t[0] == 0.0
    assert log.phase.count("track") == round(0.3 / controller.dt)
    assert_controlled_stop(log, case)


class FaultyArms(MujocoArms):
    """The MuJoCo arms, whose arm 2 reports a reflex at the `at`-th reading."""

    def __init__(self, *args, at: int, kind: str = "reflex", **kwargs) -> None:
        super().__init__(*args, **kwargs)
        self.at, self.kind, self.reads = at, kind, 0

    def read(self) -> Measured:
        self.reads += 1
        if self.reads == self.at:
            raise ArmFault(1, self.kind, "cartesian_reflex: joint torque over its limit")
        return super().read()


@pytest.mark.parametrize(("kind", "reason"), [("reflex", "fault"), ("connection", "connection")])
def test_an_arm_fault_ends_in_the_controlled_stop(paper, kind: str, reason: str) -> None:
    case, controller = paper
    arms = FaultyArms(case, controller.dt, at=40, kind=kind)
    log = drive(controller, arms, LoopOptions(0.5, NO_DEADLINE))
    assert log.stopped_because == reason
    assert log.faults[0]["arm"] == 1 and log.faults[0]["kind"] == kind
    assert "arm 2" in log.stop_message
    assert log.phase.count("track") == 40 - 2  # open() is the first reading
    assert exit_status(log.stopped_because) == 5
    assert_controlled_stop(log, case)


def test_sigint_ends_in_the_controlled_stop(paper) -> None:
    case, controller = paper

    def interrupt(k: int) -> None:
        if k == 30:
            os.kill(os.getpid(), signal.SIGINT)

    with interrupts() as signals:
        options = LoopOptions(0.5, NO_DEADLINE, on_step=interrupt)
        options.interrupted = lambda: signals.signum
        log = drive(controller, MujocoArms(case, controller.dt), options)
    assert log.stopped_because == "SIGINT"
    assert log.phase.count("track") == 31  # step 30's command went out; the next read saw it
    assert exit_status(log.stopped_because) == 130
    assert_controlled_stop(log, case)


def test_the_command_writes_a_complete_run_folder(tmp_path: Path) -> None:
    out = tmp_path / "drive"
    status = main(
        [
            "drive",
            str(SCENARIOS / "paper.yaml"),
            "--case",
            "obstacle+limits",
            "--duration",
            "0.2",
            "--late-steps",
            str(NO_DEADLINE),
            "--noise",
            "1e-5",
            "--out",
            str(out),
        ]
    )
    assert status == 0
    folder = out / "obstacle+limits"
    document = json.loads((folder / "drive.json").read_text())
    for key in DRIVE_KEYS:
        assert key in document, key
    assert document["backend"] == "mujoco" and document["stopped_because"] is None
    assert document["steps"] == document["tracking_steps"] + document["stop_steps"]
    assert document["tracking_steps"] == 40
    header = (folder / "trajectory.csv").read_text().splitlines()[0].split(",")
    assert "panda_joint1_measured_dot" in header and "phase" in header
    metrics = json.loads((folder / "metrics.json").read_text())
    assert metrics["completed"] is True and metrics["within_limits"] is True  # hence exit 0
    # the pair at the smallest measured distance is named, as coopik run names it
    assert metrics["closest_pair"]["distance"] == pytest.approx(metrics["min_obstacle_distance"])
    assert "|" in metrics["closest_pair"]["pair"]
    assert (out / "coopik-manifest.json").exists() and (out / "joint_speed.png").exists()


def test_a_drive_over_its_limits_says_so_and_exits_3(tmp_path: Path, capsys) -> None:
    """Open loop, with every encoder 0.02 rad off, the measured relative error starts
    centimetres over the 1 cm tolerance: the trajectory still ends, but the drive exits 3 as
    `coopik run` does for such a case, and the output and metrics.json say which limit it went
    over instead of only "trajectory ended"."""
    out = tmp_path / "drive"
    flags = ["--case", "min-norm", "--duration", "0.1", "--open-loop", "--joint-offset", "0.02"]
    late = ["--late-steps", str(NO_DEADLINE), "--no-figures"]
    status = main(["drive", str(SCENARIOS / "paper.yaml"), *flags, *late, "--out", str(out)])
    assert status == 3
    assert json.loads((out / "min-norm" / "drive.json").read_text())["stopped_because"] is None
    printed = capsys.readouterr().out
    metrics = json.loads((out / "min-norm" / "metrics.json").read_text())
    assert metrics["completed"] and not metrics["within_limits"]
    assert metrics["max_position_error"] > 0.02  # 2 x the tolerance: the premise holds
    listed = printed.split("exceeded:\n")[1].splitlines()
    assert any("primary position error" in line and "over its margin" in line for line in listed)


def test_a_stops_own_exit_status_wins_over_the_limits() -> None:
    """Over a limit beyond its margin: 3 when the trajectory ended; a stop keeps its own."""
    assert (exit_status(None), exit_status(None, within_limits=False)) == (0, 3)
    assert exit_status("SIGINT", within_limits=False) == 130
    assert exit_status("fault", within_limits=False) == 5
    assert exit_status("late_step", within_limits=False) == 3


@pytest.mark.parametrize("backend", ["franky", "franky-sim"])
def test_a_missing_franky_backend_names_its_extra(backend, tmp_path: Path, monkeypatch, capsys):
    """Without franky (its import made to fail), either franky backend exits 2 naming the extra
    before anything runs, and writes nothing."""
    monkeypatch.setitem(sys.modules, "franky", None)
    hosts = ["--hosts", "a", "b"] if backend == "franky" else []
    args = ["drive", str(SCENARIOS / "paper.yaml"), "--backend", backend, *hosts]
    with pytest.raises(SystemExit) as exit_:
        main([*args, "--out", str(tmp_path / "x")])
    assert exit_.value.code == 2
    assert ".[franka]" in capsys.readouterr().err
    assert not (tmp_path / "x").exists()


def test_realtime_names_what_it_was_refused() -> None:
    """Each setting is granted or refused with its reason, and everything is undone after."""
    before = os.sched_getscheduler(0), os.sched_getaffinity(0)
    with realtime(RealtimeSettings(priority=10, cpu=None, lock_memory=True)) as got:
        assert len(got.granted) + len(got.refused) == 4
        lines = got.granted + got.refused
        if "CPUs kept out of idle states" in got.granted:  # the kernel's request is in force
            assert Path("/dev/cpu_dma_latency").read_bytes() == struct.pack("i", 0)
        assert any("SCHED_FIFO priority 10" in line for line in lines)
        assert any("cpu" in line for line in lines)
        assert any("mlockall" in line or "memory locked" in line for line in lines)
        assert (got.warning() is None) == (not got.refused)
    assert (os.sched_getscheduler(0), os.sched_getaffinity(0)) == before


def test_the_stream_reads_the_trajectory_at_the_robot_time(paper) -> None:
    case, controller = paper
    stream = controller.stream(case.q0)
    step = stream.send(case.q0, 0.123)
    assert step.t == 0.123
    assert stream.t == pytest.approx(controller.dt)  # the next, unmeasured: k dt


def test_a_rehearsal_leaves_the_stream_as_it_was(paper) -> None:
    case, controller = paper
    plain, rehearsed = controller.stream(case.q0), controller.stream(case.q0)
    for k in range(3):
        if k:
            rehearsed.rehearse()
        a, b = next(plain), next(rehearsed)
        assert np.array_equal(a.qdot, b.qdot) and a.t == b.t
    assert np.array_equal(plain.q, rehearsed.q) and plain.k == rehearsed.k


def test_a_wall_paced_drive_tracks_and_stops(paper) -> None:
    """The paced path (sleep, rehearse, spin) on the lock-step backend; its timing is the
    benchmark's (benchmarks/drive.py), not this test's."""
    case, controller = paper
    options = LoopOptions(0.1, NO_DEADLINE, pace="wall")
    log = drive(controller, MujocoArms(case, controller.dt), options)
    assert log.paced and log.stopped_because is None
    assert log.phase.count("track") == round(0.1 / controller.dt)
    assert_controlled_stop(log, case)


class RecordingArms(MujocoArms):
    """The MuJoCo arms, keeping every command they were sent."""

    def __init__(self, *args, **kwargs) -> None:
        super().__init__(*args, **kwargs)
        self.sent: list[np.ndarray] = []

    def command(self, qdot, hold_s: float) -> None:
        self.sent.append(np.array(qdot))
        super().command(qdot, hold_s)


def test_an_error_inside_the_loop_still_stops_the_arms_then_is_raised(paper) -> None:
    case, controller = paper

    def broken(k: int) -> None:
        if k == 25:
            raise RuntimeError("a bug in the caller's hook")

    arms = RecordingArms(case, controller.dt)
    with pytest.raises(RuntimeError, match="a bug"):
        drive(controller, arms, LoopOptions(0.5, NO_DEADLINE, on_step=broken))
    _, a_max = limits(case)
    sent = np.array(arms.sent)
    assert len(sent) > 25 and np.array_equal(sent[-1], np.zeros(case.system.nq))
    change = np.abs(np.diff(np.vstack([np.zeros((1, sent.shape[1])), sent]), axis=0))
    assert np.all(change <= a_max * controller.dt * (1 + 1e-9))


def test_sigterm_to_the_command_stops_the_arms_and_keeps_the_log(tmp_path: Path) -> None:
    """The whole path: `coopik drive` in its own process, SIGTERM once its loop runs (paced
    by the wall clock so it lasts), exit 143 and a complete folder naming the signal."""
    import subprocess
    import sys

    out = tmp_path / "drive"
    command = [
        sys.executable,
        "-m",
        "coopik",
        "drive",
        str(SCENARIOS / "paper.yaml"),
        "--case",
        "obstacle+limits",
        "--pace",
        "wall",
        "--late-steps",
        str(NO_DEADLINE),
        "--no-figures",
        "--out",
        str(out),
    ]
    env = {**os.environ, "PYTHONPATH": str(REPO / "src")}
    process = subprocess.Popen(command, stderr=subprocess.PIPE, text=True, env=env)
    assert process.stderr is not None
    seen = []
    try:
        for line in process.stderr:
            seen.append(line)
            if line.startswith("running"):
                break
        time.sleep(0.5)
        if process.poll() is None:
            process.send_signal(signal.SIGTERM)
        seen.append(process.stderr.read())
        assert process.wait(timeout=120) == 143, "".join(seen)
    finally:
        if process.poll() is None:
            process.kill()
            process.wait()
    document = json.loads((out / "obstacle+limits" / "drive.json").read_text())
    assert document["stopped_because"] == "SIGTERM"
    assert 0 < document["tracking_steps"] < round(5.5 / 0.005)
    assert document["stop_steps"] >= 1


class Unreachable(MujocoArms):
    """Arms that never answer."""

    def open(self) -> Measured:
        raise ArmFault(None, "connection", "no answer from 172.16.0.2")


def test_arms_that_never_open_move_nothing_and_say_why(tmp_path: Path, monkeypatch) -> None:
    import coopik.cli.drive as cli

    monkeypatch.setattr(cli, "_arms", lambda args, case, stack: Unreachable(case, case.spec.dt))
    out = tmp_path / "drive"
    status = main(["drive", str(SCENARIOS / "paper.yaml"), "--out", str(out)])
    assert status == 5
    document = json.loads((out / "min-norm" / "drive.json").read_text())
    assert document["stopped_because"] == "connection" and document["steps"] == 0
    assert "172.16.0.2" in document["faults"][0]["message"]


@pytest.mark.parametrize(
    ("flags", "named"),
    [
        (["--hosts", "a", "b"], "--hosts"),
        (["--late-steps", "-1"], "--late-steps"),
        (["--joint-offset", "0.1", "0.2"], "--joint-offset"),
        (["--noise", "nan"], "noise"),
    ],
)
def test_bad_flags_exit_2_naming_the_flag(tmp_path: Path, capsys, flags, named) -> None:
    out = tmp_path / "x"
    status = main(["drive", str(SCENARIOS / "paper.yaml"), *flags, "--out", str(out)])
    err = capsys.readouterr().err.strip().splitlines()
    assert status == 2 and err[-1].startswith("error:") and named in err[-1]
    assert not (out / "min-norm").exists()


def test_the_stop_brakes_every_joint_along_the_last_command() -> None:
    """From a steady command, every joint keeps the command's direction (the same fraction of
    its start each period), none changes by more than a_max dt a period or goes faster than it
    was, and all reach zero together, no sooner than the slowest joint can."""
    from coopik.drive.stop import stop_commands

    dt = 0.005
    v = np.array([0.5, -0.3, 0.2, 0.0, 0.1, -0.4, 0.25])
    a_max = np.array([15.0, 7.5, 10.0, 12.5, 15.0, 20.0, 20.0])
    commands = np.array(list(stop_commands(v, v, dt, np.full(7, 2.0), a_max)))
    moving = v != 0
    fractions = commands[:, moving] / v[moving]
    assert np.allclose(fractions, fractions[:, :1], atol=1e-9)
    change = np.abs(np.diff(np.vstack([v, commands]), axis=0))
    assert np.all(change <= a_max * dt * (1 + 1e-9))
    assert np.all(np.abs(commands) <= np.abs(v) + 1e-12)
    assert np.array_equal(commands[-1], np.zeros(7)) and np.all(commands[:-1, moving] != 0)
    assert len(commands) * dt >= np.max(np.abs(v) / a_max)


class OwnLimitArms(MujocoArms):
    """The MuJoCo arms, declaring joint limits of their own (`Arms.limits`), as franky does:
    `acceleration` (rad/s^2) and `velocity` (rad/s), no jerk limit."""

    def __init__(self, *args, acceleration: np.ndarray, velocity: np.ndarray, **kwargs) -> None:
        super().__init__(*args, **kwargs)
        self.own = JointLimits(velocity, acceleration, np.full(acceleration.shape, np.inf))

    def limits(self) -> JointLimits:
        return self.own


def test_the_stop_brakes_within_the_arms_own_lower_limits(paper) -> None:
    """Arms that declare accelerations of their own, half Franka's on every joint but each
    arm's joint 1 (three times Franka's there): the stop (from mid-motion at 0.5 s) changes
    each command by at most the lower of the two limits times dt, joint by joint, and brakes
    at that lower limit (not at half of it: the check could fail), and drive.json's ratio is
    against it."""
    from coopik.drive.report import summary

    case, controller = paper
    _, a_datasheet = limits(case)
    factor = np.full(case.system.nq, 0.5)
    factor[[0, 7]] = 3.0
    arms = OwnLimitArms(
        case, controller.dt, acceleration=factor * a_datasheet, velocity=np.full(14, 10.0)
    )
    log = drive(controller, arms, LoopOptions(0.5, NO_DEADLINE))
    assert log.stopped_because is None
    a_min = np.minimum(a_datasheet, factor * a_datasheet)  # the judge: 0.5 or 1 of Franka's
    commands = np.array(log.command)
    first_stop = log.phase.index("stop")
    change = np.abs(np.diff(commands[first_stop - 1 :], axis=0))  # from the last tracking one
    ratio = change / (a_min * controller.dt)
    assert ratio.max() <= 1 + 1e-9, ratio.max(axis=0)
    assert ratio.max() > 0.9  # the stop uses the lower limit, not less
    assert np.array_equal(commands[-1], np.zeros(case.system.nq))
    document = summary(log, case, "mujoco")
    every = np.abs(np.diff(np.vstack([np.zeros((1, 14)), commands]), axis=0))
    expected = (every / (a_min * controller.dt)).max()
    assert document["max_acceleration_ratio"] == pytest.approx(expected, rel=1e-12)


OWN_SPEED, OWN_ACCELERATION = 0.6, 0.8
"""The fraction of the URDF's speeds and of the datasheet's (or the rule's) accelerations that
`own_limit_arms` declare: qp-hard's commands reach 0.75 of iiwa joint 4's speed by 1.5 s."""


def own_limit_arms(case) -> tuple[OwnLimitArms, np.ndarray, np.ndarray]:
    """Arms declaring speeds of `OWN_SPEED` and accelerations of `OWN_ACCELERATION` of this
    file's limits on every joint, and those lower limits (rad/s, rad/s^2)."""
    v, a = limits(case)
    arms = OwnLimitArms(
        case, case.spec.dt, velocity=OWN_SPEED * v, acceleration=OWN_ACCELERATION * a
    )
    return arms, OWN_SPEED * v, OWN_ACCELERATION * a


def ratios(commands: np.ndarray, v: np.ndarray, a: np.ndarray, dt: float) -> tuple[float, float]:
    """The largest ``|qdot_i| / v_i`` and ``|qdot_i - qdot_prev_i| / (a_i dt)`` (from rest)."""
    change = np.abs(np.diff(np.vstack([np.zeros((1, commands.shape[1])), commands]), axis=0))
    return float((np.abs(commands) / v).max()), float((change / (a * dt)).max())


@pytest.fixture(scope="module")
def qp_hard():
    return load_scenario(SCENARIOS / "paper.yaml").case("qp-hard")


def test_coopik_drive_plans_within_the_arms_own_lower_limits(
    qp_hard, tmp_path: Path, monkeypatch
) -> None:
    """qp-hard (velocity and acceleration rows) for 1.6 s on arms whose own limits are 0.6 of
    the URDF's speeds and 0.8 of the accelerations: `coopik drive` builds its controller once
    the arms have said them, and every command it sent (the compiled step's, then the stop's)
    is within them, the speed at them (ratio 1: the rows were active). The premise: the same
    drive with the controller built beforehand (the system's limits, as it was) goes a
    quarter over. The stop from mid-motion carries the hands centimetres off the trajectory
    (over the 1 cm a tracking error may reach), which is no tracking error: exit 0."""
    import coopik.cli.drive as cli

    case, dt = qp_hard, qp_hard.spec.dt
    arms, v, a = own_limit_arms(case)
    monkeypatch.setattr(cli, "_arms", lambda args, case, stack: arms)
    out = tmp_path / "drive"
    flags = ["--case", "qp-hard", "--duration", "1.6", "--late-steps", str(NO_DEADLINE)]
    flags.append("--no-figures")
    status = main(["drive", str(SCENARIOS / "paper.yaml"), *flags, "--out", str(out)])
    assert status == 0
    folder = out / "qp-hard"
    table = np.genfromtxt(folder / "trajectory.csv", delimiter=",", names=True)
    names = [f"{name}_dot" for name in case.system.joint_names]
    commands = np.column_stack([table[name] for name in names])
    assert (table["phase"] == 0).sum() == round(1.6 / dt)  # the whole trajectory ran
    speed, acceleration = ratios(commands, v, a, dt)
    assert speed <= 1 + 1e-9 and acceleration <= 1 + 1e-9, (speed, acceleration)
    assert speed > 1 - 1e-6  # at the lowered limit: the velocity rows did the work
    document = json.loads((folder / "drive.json").read_text())
    assert document["fast_steps"] == round(1.6 / dt) and document["stop_drift_m"] > 0.01
    before, _, _ = own_limit_arms(case)
    log = drive(case.controller(), before, LoopOptions(1.6, NO_DEADLINE))
    speed, acceleration = ratios(np.array(log.command), v, a, dt)
    assert log.stopped_because is None and speed > 1.2 and acceleration > 1.2


def test_the_reference_step_plans_within_the_arms_own_lower_limits(qp_hard) -> None:
    """The same on the reference step (`CaseController(fast=False)`, the Python API): every
    tracking command within the arms' own limits, and the controller that drove is logged,
    its constraints at those limits."""
    from coopik.drive import CaseController

    case, dt = qp_hard, qp_hard.spec.dt
    arms, v, a = own_limit_arms(case)
    log = drive(CaseController(case, fast=False), arms, LoopOptions(1.6, NO_DEADLINE))
    assert log.stopped_because is None and log.fast_steps == 0
    track = np.array(log.phase) == "track"
    speed, acceleration = ratios(np.array(log.command)[track], v, a, dt)
    assert 1 - 1e-6 < speed <= 1 + 1e-9 and acceleration <= 1 + 1e-9, (speed, acceleration)
    assert log.controller is not None and log.controller.fast_step is None
    assert case.system.velocity_limit == pytest.approx(v / OWN_SPEED)  # the case's unchanged


class LostArms(MujocoArms):
    """The MuJoCo arms, whose arm 2 stops answering at the `at`-th reading: every read from
    then on fails the same way (a lost arm); arm 1 refuses the stop's `refuse`-th command once
    (after it was sent to arm 2 too)."""

    def __init__(self, *args, at: int, refuse: int, **kwargs) -> None:
        super().__init__(*args, **kwargs)
        self.at, self.refuse, self.reads, self.commands_after = at, refuse, 0, 0

    def read(self) -> Measured:
        self.reads += 1
        if self.reads >= self.at:
            raise ArmFault(1, "connection", "172.16.0.3: connection lost (not called again)")
        return super().read()

    def command(self, qdot, hold_s: float) -> None:
        super().command(qdot, hold_s)
        if self.reads >= self.at:
            self.commands_after += 1
            if self.commands_after == self.refuse:
                raise ArmFault(0, "control", "172.16.0.2: command rejected")


def test_a_fault_met_in_every_period_of_the_stop_is_logged_once_with_its_count(paper) -> None:
    case, controller = paper
    arms = LostArms(case, controller.dt, at=40, refuse=3)
    log = drive(controller, arms, LoopOptions(0.5, NO_DEADLINE))
    assert log.stopped_because == "connection"
    stop_rows = log.phase.count("stop")
    assert stop_rows > 3
    lost, refused = log.faults  # two distinct faults, in the order met
    assert (lost["arm"], lost["kind"]) == (1, "connection")
    assert lost["repeats"] == stop_rows - 1  # every stop period read again but the first
    assert lost["t_last"] >= lost["t"]
    assert (refused["arm"], refused["kind"], refused["repeats"]) == (0, "control", 0)
    assert refused["t_last"] == refused["t"]
    assert_controlled_stop(log, case)


def test_a_command_change_after_a_held_up_loop_counts_over_the_robot_time_it_spans() -> None:
    """Rows at robot times 0, 4 dt, 4.5 dt (the loop held up for three periods, the arms
    holding the last command): the second change, 0.3 rad/s, is 0.3 / (4 dt) rad/s^2, not
    0.3 / dt; the third, half a period after the second, still counts a whole period."""
    from coopik.drive.report import DriveRecord

    dt = 0.001
    qdot = np.array([[0.1, 0.0], [0.4, 0.0], [0.4, 0.2], [0.0, 0.0]])
    record = DriveRecord(
        t=np.array([0.0, 4 * dt, 4.5 * dt, 5.5 * dt]),
        q=np.zeros((4, 2)),
        qdot=qdot,
        error=np.zeros((4, 6)),
        min_distance=np.ones(4),
        status=[None] * 3,
        step_seconds=np.zeros(3),
        dt=dt,
    )
    expected = np.array([[0.1 / dt, 0.0], [0.3 / (4 * dt), 0.0], [0.0, 0.2 / dt]])
    np.testing.assert_allclose(record.joint_acceleration, expected, rtol=1e-12)


def test_a_simulation_that_goes_unstable_is_a_backend_fault(monkeypatch) -> None:
    """MuJoCo resets a state whose accelerations blow up and carries on from time 0, so the
    trajectory's end would never come (a robot nobody tuned: example-robot-data's finger_edu
    pair ran on for minutes): the backend names it as a fault instead."""
    import mujoco

    case = load_scenario(SCENARIOS / "paper.yaml").case("min-norm")
    arms = MujocoArms(case, case.spec.dt)
    arms.open()
    step = mujoco.mj_step

    def unstable(model, data) -> None:  # what MuJoCo's mj_checkAcc does: reset, then count
        step(model, data)
        mujoco.mj_resetData(model, data)
        data.warning[mujoco.mjtWarning.mjWARN_BADQACC].number += 1

    monkeypatch.setattr(mujoco, "mj_step", unstable)
    with pytest.raises(ArmFault, match="unstable") as fault:
        arms.command(np.zeros(arms.nq), 0.1)
    assert fault.value.kind == "backend"
