"""FrankyArms against franky-sim: two simulated FR3s served over the libfranka protocol.

One franky-sim server (a subprocess, `coopik.drive.franky_sim.FrankySim`) serves the module's
tests, all in one xdist group so they run in one worker, one after the other; the test that
kills a server starts its own. Motion is judged in the robot's clock (franky-sim's runs slower
than the wall on a loaded machine), from Franka's published limits, never from the backend's.
"""

from __future__ import annotations

import gc
import time
from pathlib import Path

import numpy as np
import pytest
import yaml

pytest.importorskip("franky", reason="franky-control is not installed (the franka extra)")
pytest.importorskip("franky_sim", reason="franky-sim is not installed (the franka extra)")

from coopik.drive import ArmFault, Arms, Measured
from coopik.drive.franky import FrankyArms, fault_kind
from coopik.drive.franky_sim import FrankySim, placement
from coopik.scenario import load_scenario, scenario_from_document

pytestmark = [
    pytest.mark.xdist_group("franky-sim"),
    pytest.mark.filterwarnings("ignore:the kernel is not PREEMPT_RT:RuntimeWarning"),
]

SCENARIO = Path(__file__).parent.parent / "configs" / "scenarios" / "fr3_pair.yaml"
ROBOTS = yaml.safe_load(SCENARIO.read_text())["robots"]
POSITIONS = [r.get("base", {}).get("position", [0.0, 0.0, 0.0]) for r in ROBOTS]
Q0 = np.concatenate([r["q0"] for r in ROBOTS])

# franky shapes every command with the Panda's published limits (Franka's "Robot and interface
# specifications"), also on an FR3: the fastest ramp from rest to a speed.
ACCELERATION = np.tile([15.0, 7.5, 10.0, 12.5, 15.0, 20.0, 20.0], 2)  # rad/s^2
JERK = np.tile([7500.0, 3750.0, 5000.0, 6250.0, 7500.0, 10000.0, 10000.0], 2)  # rad/s^3
VELOCITY = np.tile([2.175, 2.175, 2.175, 2.175, 2.61, 2.61, 2.61], 2)  # rad/s

PERIOD = 0.005  # wall seconds between commands (the loop's period)
HOLD = 0.05  # robot seconds each command is held (the watchdog)
HOLDING = 1e-3  # rad: how far a held joint may sit from where it was put (1 mm at 1 m)
REST = 1e-2  # rad/s: a joint "at rest", its mean speed over `WINDOW`
WINDOW = 0.2  # robot seconds: franky-sim's wrist joints hold in a limit cycle (its 1 kHz PD
# loop; arm 2's joint 7: +-0.08 rad/s at 1e-4 rad), so rest is judged on positions


@pytest.fixture(scope="module")
def sim():
    with FrankySim(POSITIONS, initial_q=[r["q0"] for r in ROBOTS]) as server:
        yield server


@pytest.fixture
def arms(sim):
    # franky-sim serves one client per arm: a franky.Robot of an earlier test that a caught
    # ArmFault's traceback still holds (a reference cycle) would keep the arm taken
    gc.collect()
    arms = FrankyArms(sim.hosts)
    try:
        yield arms
    finally:
        arms.close()


def drive(arms: FrankyArms, qdot: np.ndarray, robot_seconds: float) -> tuple[Measured, Measured]:
    """Command `qdot` every `PERIOD` until `robot_seconds` of robot time have passed; the
    readings before the first command and after the last."""
    first = arms.read()
    last = first
    while last.t - first.t < robot_seconds:
        arms.command(qdot, HOLD)
        time.sleep(PERIOD)
        last = arms.read()
    return first, last


def mean_velocity(arms: FrankyArms) -> np.ndarray:
    """Both arms' mean joint velocities over `WINDOW` of robot time, from the positions."""
    first = last = arms.read()
    while last.t - first.t < WINDOW:
        time.sleep(PERIOD)
        last = arms.read()
    return (last.q - first.q) / (last.t - first.t)


def test_open_reads_fourteen_joints_at_the_scenario_start(arms):
    assert isinstance(arms, Arms)
    first = arms.open()
    assert arms.nq == 14
    assert first.q.shape == first.qdot.shape == (14,)
    np.testing.assert_allclose(first.q, Q0, atol=HOLDING)
    assert np.all(np.abs(mean_velocity(arms)) < REST)
    later = arms.read()
    assert later.t > first.t  # one clock, the robot's, going on


def test_a_velocity_command_moves_the_joints_by_its_integral_in_robot_time(arms):
    start = arms.open()
    qdot = np.zeros(14)
    qdot[0], qdot[8], qdot[13] = 0.3, -0.2, 0.4  # arm 1 joint 1, arm 2 joints 2 and 7
    before, after = drive(arms, qdot, robot_seconds=0.5)
    elapsed = after.t - before.t
    moved = after.q - before.q
    # The judge: the command integrated over the robot time, less what a jerk-limited ramp
    # from rest loses (v^2 / 2a + v a / 2j), within two robot ticks' travel and 5% of the
    # travel for the arm's velocity tracking.
    speed = np.abs(qdot)
    ramp = speed**2 / (2 * ACCELERATION) + speed * ACCELERATION / (2 * JERK)
    expected = qdot * elapsed - np.sign(qdot) * ramp
    tolerance = ramp + speed * 2e-3 + 0.05 * speed * elapsed + HOLDING
    assert np.all(np.abs(moved - expected) <= tolerance), (moved, expected, tolerance)
    assert np.all(np.sign(moved[qdot != 0]) == np.sign(qdot[qdot != 0]))
    assert np.all(np.sign(after.qdot[qdot != 0]) == np.sign(qdot[qdot != 0]))
    assert np.all(np.abs(start.q - before.q) < HOLDING)


def test_close_brings_both_arms_to_rest_without_a_fault(sim, arms):
    arms.open()
    qdot = np.zeros(14)
    qdot[3], qdot[10] = 0.5, -0.5  # both elbows
    _, moving = drive(arms, qdot, robot_seconds=0.3)
    assert np.all(np.abs(moving.qdot[[3, 10]]) > 0.4)
    arms.close()
    arms.close()  # twice: nothing more to do
    assert arms.close_faults == []
    again = FrankyArms(sim.hosts)  # a fresh connection: no reflex pending, both at rest
    try:
        again.open()
        assert np.all(np.abs(mean_velocity(again)) < REST)
    finally:
        again.close()


def test_the_watchdog_stops_an_arm_that_gets_no_new_command(arms):
    arms.open()
    qdot = np.zeros(14)
    qdot[7] = 0.3
    _, moving = drive(arms, qdot, robot_seconds=0.2)
    # no more commands: within the hold, a ramp down and slack for the sim's pace, at rest
    ramp_down = 0.3 / ACCELERATION[7] + ACCELERATION[7] / JERK[7]
    state = moving
    while state.t - moving.t < HOLD + ramp_down + 0.1:
        time.sleep(PERIOD)
        state = arms.read()
    assert np.all(np.abs(mean_velocity(arms)) < REST)


def test_a_command_over_the_velocity_limit_is_a_control_fault_of_that_arm(arms):
    start = arms.open()
    qdot = np.zeros(14)
    qdot[7 + 4] = 3.0 * VELOCITY[11]  # arm 2's joint 5, three times over
    # franky refuses it on its control thread once `move` has returned, so `command` cannot
    # see it (franky.py's docstring): a later read does, within a few of franky's 1 ms ticks
    arms.command(qdot, HOLD)
    with pytest.raises(ArmFault) as fault:
        while arms.read().t - start.t < 1.0:
            time.sleep(PERIOD)
    assert (fault.value.arm, fault.value.kind) == (1, "control")
    assert "127.0.0.2" in fault.value.message and "arm 2" in str(fault.value)
    # refused, not sent: arm 2 stays where it was, at rest
    state = arms.read()
    assert np.all(np.abs(state.q[7:] - start.q[7:]) < HOLDING)
    assert np.all(np.abs(mean_velocity(arms)[7:]) < REST)


def test_the_arms_report_the_limits_franky_shapes_commands_with(sim, arms):
    """Franka's published Panda limits on both arms (the FR3's accelerations are higher but
    franky applies the Panda's), scaled by the relative dynamics factor; none before open."""
    assert arms.limits() is None
    arms.open()
    limits = arms.limits()
    np.testing.assert_array_equal(limits.velocity, VELOCITY)
    np.testing.assert_array_equal(limits.acceleration, ACCELERATION)
    np.testing.assert_array_equal(limits.jerk, JERK)
    arms.close()
    gc.collect()
    slower = FrankyArms(sim.hosts, relative_dynamics_factor=0.5)
    try:
        slower.open()
        limits = slower.limits()
        np.testing.assert_allclose(limits.acceleration, 0.5 * ACCELERATION, rtol=1e-12)
        np.testing.assert_allclose(limits.jerk, 0.5 * JERK, rtol=1e-12)
    finally:
        slower.close()


def test_a_fault_on_one_arm_still_commands_the_other(arms):
    start = arms.open()
    qdot = np.zeros(14)
    qdot[2] = np.nan  # arm 1's joint 3: a broken command, not sent
    qdot[7] = 0.3  # arm 2's joint 1
    faults = []
    state = start
    while state.t - start.t < 0.2:
        try:
            arms.command(qdot, HOLD)
        except ArmFault as fault:
            faults.append((fault.arm, fault.kind))
        time.sleep(PERIOD)
        state = arms.read()
    assert faults and set(faults) == {(0, "control")}
    assert np.all(np.abs(state.q[:7] - start.q[:7]) < HOLDING)  # arm 1 never moved
    assert state.q[7] - start.q[7] > 0.5 * 0.3 * 0.2  # arm 2 did: half its command at least


def test_franky_exceptions_map_to_fault_kinds():
    class ControlException(Exception):  # noqa: N818 (franky's class names)
        pass

    class NetworkException(Exception):  # noqa: N818
        pass

    reflex = "libfranka: Move command aborted: motion aborted by reflex! [joint_velocity_violation]"
    assert fault_kind(ControlException(reflex)) == "reflex"
    assert fault_kind(ControlException("libfranka: Move command rejected")) == "control"
    assert fault_kind(NetworkException("libfranka: UDP receive: Timeout")) == "connection"
    assert fault_kind(RuntimeError("Net Exception")) == "connection"
    assert fault_kind(RuntimeError("Waypoint velocity exceeds maximum velocity")) == "control"
    assert fault_kind(KeyError("x")) == "backend"


def test_placement_reads_a_case_and_refuses_a_rotated_base():
    positions, starts = placement(load_scenario(SCENARIO).case("avoidance"))
    assert positions == POSITIONS
    np.testing.assert_array_equal(np.concatenate(starts), Q0)
    document = yaml.safe_load(SCENARIO.read_text())
    document["robots"][1]["base"]["rpy"] = [0.0, 0.0, np.pi]
    turned = scenario_from_document(document, SCENARIO).case("avoidance")
    with pytest.raises(ValueError, match=r"robots\.1\.base: .*translation only"):
        placement(turned)


def test_bad_arguments_name_the_item():
    with pytest.raises(ValueError, match="two host names"):
        FrankyArms(["127.0.0.1"])
    with pytest.raises(ValueError, match="relative_dynamics_factor"):
        FrankyArms(["a", "b"], relative_dynamics_factor=1.5)
    with pytest.raises(ValueError, match=r"positions\[1\]"):
        FrankySim([[0.0, 0.0, 0.0], [0.0, 0.6]])


def test_a_server_that_stops_mid_command_is_a_connection_fault():
    """The fault is reported within 5 s of wall time: libfranka gives up after 1 s without a
    state, FrankyArms after 0.25 s of a state that stopped changing while driven."""
    with FrankySim(POSITIONS) as own:
        arms = FrankyArms(own.hosts)
        arms.open()
        qdot = np.zeros(14)
        qdot[0] = 0.2
        drive(arms, qdot, robot_seconds=0.05)
        own.kill()
        killed = time.monotonic()
        with pytest.raises(ArmFault) as fault:
            while time.monotonic() - killed < 30.0:
                arms.read()
                arms.command(qdot, HOLD)
                time.sleep(PERIOD)
        waited = time.monotonic() - killed
        assert fault.value.kind == "connection"
        assert fault.value.arm in (0, 1)
        assert waited < 5.0
        with pytest.raises(ArmFault) as again:  # the lost arm stays lost
            arms.read()
        assert again.value.kind == "connection"
        arms.close()  # after the fault: no exception, what it met is kept
        arms.close()
