"""Two Franka arms (Panda or FR3) through franky, one `franky.Robot` per arm, in joint velocity
control: the `coopik.drive.Arms` backend for real arms and for franky-sim.

Each period `FrankyArms.command` re-issues one `franky.JointVelocityMotion` per arm
(asynchronously: it takes over the running motion seamlessly). franky shapes every motion with
its own ruckig under the limits it applies (the Panda's published joint velocity, acceleration
and jerk limits, also for an FR3, times ``relative_dynamics_factor``: `FrankyArms.limits`, which
the loop's controlled stop keeps within), and the motion's duration is the watchdog: once the
target is reached and held `hold_s` (ms resolution), franky brings the arm to rest by itself.

Joint vectors: arm 1's seven joints, then arm 2's (rad, rad/s). Times: arm 1's robot clock
(`franky.RobotState.time`, s), which counts the robot's 1 kHz control ticks; each arm has its own
clock (franky-sim's start at the connection, a real arm's at its boot).

Faults (`coopik.drive.ArmFault`, the arm named, franky's message kept): a
``ControlException`` is a ``"reflex"`` when its message names one, else ``"control"``; a
command franky refuses (``CommandException``, ``InvalidOperationException``, or its
``RuntimeError`` for a target beyond its limits) is ``"control"``; a lost connection
(``NetworkException``, franky's ``RuntimeError("Net Exception")``, or a state that stopped
advancing for `FrankyArms`'s ``stale_after_s``) is ``"connection"``; anything else is
``"backend"``.

When a refusal is seen: what ``robot.move`` raises itself is raised by `command`, in the
period the command was sent. A target beyond franky's limits is not: ``move(motion,
asynchronous=True)`` only queues the motion and returns (35-55 us on franky-sim); franky checks
the target when its control thread takes the motion over, at one of its next 1 kHz ticks, and
keeps the exception for the next ``poll_motion`` or ``join_motion``. Nothing at command time
shows it: ``move`` returns None, the motion object has no status (its callback never runs for
a refused motion), and a ``poll_motion`` right after ``move`` returns normally with the robot
still in control; the refusal surfaced at ``poll_motion`` 1.3-1.9 ms of wall time (3 robot
ticks) after ``move`` (franky-sim, measured here). Waiting for it would hold the loop at least
one of franky's ticks per arm every period, longer than a 1 kHz period. So the fault comes at
the next `read` (which polls each arm's motion first), one period later, and the loop's stop
starts from the refused command.
"""

from __future__ import annotations

import math
import time
import warnings
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any, TypeVar

import numpy as np

from .arms import ArmFault, Array, JointLimits, Measured

__all__ = ["INSTALL_HINT", "FrankyArms", "fault_kind", "require_franky"]

INSTALL_HINT = 'pip install -e ".[franka]"  (or: pip install franky-control)'

JOINTS = 7
"""Joints of one Franka arm."""

_T = TypeVar("_T")

_CONTROL = ("CommandException", "InvalidOperationException", "InvalidMotionTypeException")
_CONNECTION = ("NetworkException",)


def require_franky() -> Any:
    """The `franky` module; ImportError with the install command when it cannot be imported."""
    try:
        import franky
    except ImportError as exc:
        raise ImportError(f"driving Franka arms needs franky: {INSTALL_HINT}") from exc
    return franky


def fault_kind(exc: BaseException) -> str:
    """The `ArmFault` kind of an exception franky raised (see the module's docstring)."""
    name, message = type(exc).__name__, str(exc).lower()
    if name == "ControlException":
        return "reflex" if "reflex" in message else "control"
    if name in _CONNECTION or (isinstance(exc, RuntimeError) and "net exception" in message):
        return "connection"
    if name in _CONTROL or type(exc) is RuntimeError:
        return "control"
    return "backend"


def _shaping_limits(robot: Any) -> tuple[Array, Array, Array]:
    """One arm's joint velocity, acceleration and jerk limits as franky's ruckig applies them:
    the robot's, times its relative dynamics factor."""
    factor = robot.relative_dynamics_factor
    return (
        np.asarray(robot.joint_velocity_limit.get(), dtype=float) * factor.velocity,
        np.asarray(robot.joint_acceleration_limit.get(), dtype=float) * factor.acceleration,
        np.asarray(robot.joint_jerk_limit.get(), dtype=float) * factor.jerk,
    )


def _realtime_kernel() -> bool:
    """Whether the kernel is PREEMPT_RT, as libfranka checks it (``/sys/kernel/realtime``)."""
    try:
        return Path("/sys/kernel/realtime").read_text().strip() == "1"
    except OSError:
        return False


class FrankyArms:
    """Two Franka arms at `hosts` (arm 1's FCI address, then arm 2's), driven as one system.

    Args:
        hosts: the two arms' FCI host names or addresses (franky-sim: ``FrankySim.hosts``).
        relative_dynamics_factor: franky's factor in (0, 1] on the velocity, acceleration and
            jerk limits its ruckig shapes every command (and the stops) with.
        realtime: libfranka's real-time setting: True requires a PREEMPT_RT kernel and the
            permission to raise franky's control thread to real-time priority (libfranka's
            ``RealtimeConfig.Enforce``, what Franka requires on a real arm); False runs without
            (``Ignore``); None (default): True on a PREEMPT_RT kernel, else False with a
            warning.
        stale_after_s: wall seconds an arm's state may stay unchanged while it is being
            driven before `read` reports the connection lost (libfranka's own timeout is 1 s).
        stop_timeout_s: wall seconds `close` waits for both arms to come to rest.
        recover_errors: whether `open` runs the robot's automatic error recovery when an arm
            reports errors (a past reflex); False: such an arm is a fault.
    """

    nq: int = 2 * JOINTS
    """Joints of both arms (7 + 7)."""

    def __init__(
        self,
        hosts: Sequence[str],
        *,
        relative_dynamics_factor: float = 1.0,
        realtime: bool | None = None,
        stale_after_s: float = 0.25,
        stop_timeout_s: float = 5.0,
        recover_errors: bool = False,
    ) -> None:
        hosts = list(hosts)
        if len(hosts) != 2 or not all(isinstance(h, str) and h for h in hosts):
            raise ValueError(f"FrankyArms needs two host names (arm 1, arm 2), got {hosts!r}")
        if not 0.0 < relative_dynamics_factor <= 1.0:
            raise ValueError(
                f"relative_dynamics_factor must be in (0, 1], got {relative_dynamics_factor}"
            )
        for name, value in (("stale_after_s", stale_after_s), ("stop_timeout_s", stop_timeout_s)):
            if not (math.isfinite(value) and value > 0):
                raise ValueError(f"{name} must be a positive number of seconds, got {value}")
        self._franky = require_franky()
        self.hosts: tuple[str, str] = (hosts[0], hosts[1])
        self.relative_dynamics_factor = relative_dynamics_factor
        self.realtime = _realtime_kernel() if realtime is None else realtime
        if realtime is None and not self.realtime:
            warnings.warn(
                "the kernel is not PREEMPT_RT: franky's control threads run without real-time "
                "priority (fine for franky-sim; Franka requires a real-time kernel on real arms)",
                RuntimeWarning,
                stacklevel=2,
            )
        self.stale_after_s = stale_after_s
        self.stop_timeout_s = stop_timeout_s
        self.recover_errors = recover_errors
        self.close_faults: list[ArmFault] = []
        """Faults met while `close` brought the arms to rest (close itself never raises)."""
        self._robots: list[Any] = []
        self._limits: JointLimits | None = None
        self._seen: list[tuple[float, float]] = []  # per arm: (robot time, wall time first seen)
        self._lost: set[int] = set()  # arms whose connection is lost: not called again
        self._closed = False

    # ---------------------------------------------------------------------------- the protocol

    def open(self) -> Measured:
        """Connect to both arms (arm 1 first), check they report no errors (or recover them
        with ``recover_errors``), and return their first state."""
        if self._robots:
            raise RuntimeError("FrankyArms.open called twice")
        franky = self._franky
        config = franky.RealtimeConfig.Enforce if self.realtime else franky.RealtimeConfig.Ignore
        per_arm: list[tuple[Array, Array, Array]] = []
        for k, host in enumerate(self.hosts):
            robot = self._call(
                k,
                lambda host=host: franky.Robot(
                    host,
                    relative_dynamics_factor=self.relative_dynamics_factor,
                    realtime_config=config,
                ),
            )
            self._robots.append(robot)
            if self._call(k, lambda robot=robot: robot.has_errors):
                errors = self._call(k, lambda robot=robot: robot.state.current_errors)
                if not self.recover_errors:
                    raise ArmFault(
                        k,
                        "reflex",
                        f"{host} reports errors {errors} (clear them on the robot, or "
                        "FrankyArms(recover_errors=True) runs the automatic error recovery)",
                    )
                if not self._call(k, robot.recover_from_errors):
                    raise ArmFault(
                        k, "reflex", f"{host}: automatic error recovery failed: {errors}"
                    )
            per_arm.append(self._call(k, lambda robot=robot: _shaping_limits(robot)))
        self._limits = JointLimits(*map(np.concatenate, zip(*per_arm, strict=True)))
        self._closed = False
        self._seen = [(math.nan, 0.0)] * len(self.hosts)
        self._lost = set()
        return self.read()

    def limits(self) -> JointLimits | None:
        """The joint limits franky shapes both arms' commands with (read from franky at `open`:
        each robot's ``joint_velocity_limit``, ``joint_acceleration_limit`` and
        ``joint_jerk_limit`` times its ``relative_dynamics_factor``); None before `open`."""
        return self._limits

    def read(self) -> Measured:
        """Both arms' latest measured state; an error of an arm's running motion is raised
        here, after the other arm has been read."""
        robots = self._opened()
        states: list[Any] = []
        faults: list[ArmFault] = []
        now = time.monotonic()
        for k, robot in enumerate(robots):
            try:
                self._usable(k)
                self._call(k, robot.poll_motion)
                state = self._call(k, lambda robot=robot: robot.state)
                self._check_fresh(k, state.time.to_sec(), now, robot)
                states.append(state)
            except ArmFault as fault:
                faults.append(fault)
        if faults:
            raise faults[0]
        q = np.concatenate([np.asarray(s.q, dtype=float) for s in states])
        qdot = np.concatenate([np.asarray(s.dq, dtype=float) for s in states])
        return Measured(q, qdot, states[0].time.to_sec())

    def command(self, qdot: Array, hold_s: float) -> None:
        """Send arm 1's then arm 2's joint velocities, each held `hold_s` robot seconds once
        franky's ruckig has reached it (at least 1 ms); past that, franky stops the arm. An
        arm's fault (its part not finite, refused by ``move``, or the arm lost) is raised after
        the other arm got its command, so a fault on one arm never leaves the other
        uncommanded. A target beyond franky's limits is refused on its control thread after
        this returns: the next `read` raises it (the module's docstring says why)."""
        robots = self._opened()
        qdot = np.asarray(qdot, dtype=float)
        if qdot.shape != (self.nq,):
            raise ValueError(f"qdot must have {self.nq} entries (arm 1, arm 2), got {qdot.shape}")
        if not (math.isfinite(hold_s) and hold_s > 0):
            raise ValueError(f"hold_s must be a positive number of seconds, got {hold_s}")
        franky = self._franky
        hold = franky.Duration(max(1, math.ceil(hold_s * 1000.0)))
        faults: list[ArmFault] = []
        for k, robot in enumerate(robots):
            part = qdot[k * JOINTS : (k + 1) * JOINTS]
            try:
                self._usable(k)
                if not np.all(np.isfinite(part)):
                    raise ArmFault(k, "control", f"non-finite joint velocities {part} (not sent)")
                motion = franky.JointVelocityMotion(part, duration=hold)
                self._call(
                    k, lambda robot=robot, motion=motion: robot.move(motion, asynchronous=True)
                )
            except ArmFault as fault:
                faults.append(fault)
        if faults:
            raise faults[0]

    def close(self) -> None:
        """Bring both arms to rest together with franky's jerk-limited `JointVelocityStopMotion`
        and release them. `robot.stop` (abrupt) only for an arm still moving after
        ``stop_timeout_s``. Never raises: faults met on the way go to `close_faults`."""
        if self._closed:
            return
        self._closed = True
        robots, self._robots = self._robots, []
        franky = self._franky
        stopping = []
        for k, robot in enumerate(robots):
            if k in self._lost:
                continue
            try:
                if robot.is_in_control:
                    robot.move(franky.JointVelocityStopMotion(), asynchronous=True)
                    stopping.append((k, robot))
            except Exception as exc:
                self.close_faults.append(self._fault(k, exc))
        deadline = time.monotonic() + self.stop_timeout_s
        for k, robot in stopping:
            try:
                if not robot.join_motion(max(0.0, deadline - time.monotonic())):
                    robot.stop()
                    self.close_faults.append(
                        ArmFault(
                            k, "control", f"still moving after {self.stop_timeout_s} s: stopped"
                        )
                    )
            except Exception as exc:
                self.close_faults.append(self._fault(k, exc))

    # ------------------------------------------------------------------------------- helpers

    def __enter__(self) -> FrankyArms:
        return self

    def __exit__(self, *exc_info: object) -> None:
        self.close()

    def _opened(self) -> list[Any]:
        if not self._robots:
            raise RuntimeError("FrankyArms is not open (call open() first)")
        return self._robots

    def _fault(self, k: int, exc: BaseException) -> ArmFault:
        fault = (
            exc
            if isinstance(exc, ArmFault)
            else ArmFault(k, fault_kind(exc), f"{self.hosts[k]}: {type(exc).__name__}: {exc}")
        )
        if fault.kind == "connection":
            self._lost.add(k)
        return fault

    def _usable(self, k: int) -> None:
        """Arm `k`'s connection fault, at once, when its connection was lost earlier (franky
        would block up to 1 s on it again, holding up the other arm's stop)."""
        if k in self._lost:
            raise ArmFault(k, "connection", f"{self.hosts[k]}: connection lost (not called again)")

    def _call(self, k: int, fn: Callable[[], _T]) -> _T:
        """`fn()`, a franky exception turned into arm `k`'s `ArmFault`."""
        try:
            return fn()
        except Exception as exc:
            raise self._fault(k, exc) from exc

    def _check_fresh(self, k: int, t: float, now: float, robot: Any) -> None:
        """Arm `k`'s connection fault when, while driven, its robot time has not advanced for
        `stale_after_s` wall seconds (franky keeps returning the last state it received)."""
        if self._seen[k][0] != t:
            self._seen[k] = (t, now)
            return
        frozen = now - self._seen[k][1]
        if frozen > self.stale_after_s and robot.is_in_control:
            self._lost.add(k)
            raise ArmFault(
                k,
                "connection",
                f"{self.hosts[k]}: no new state for {frozen:.2f} s (robot time {t:.3f} s)",
            )
