"""The on-line loop: every period read both arms, solve the step from the measured state at the
robot's time, command both arms together; every way the loop ends goes through the
controlled stop (`coopik.drive.stop`). Given a `coopik.drive.planning.ControllerFactory`, the
loop builds its controller once the arms are open, to plan within their own joint limits.

Timing (``time.perf_counter_ns``, monotonic): a step's time runs from its period's scheduled
start to the moment its command is handed to the backend (the read, the solve and the
bookkeeping); over the period it is a deadline miss. A backend whose time passes only when it
is commanded (``lockstep = True``, `coopik.drive.mujoco`) needs no pacing; any other is paced
by the wall clock (`coopik.drive.clock`): sleep, rehearse the step once just before the period
(`coopik.Stream.rehearse`, discarded; `LoopOptions.rehearse`), then spin, so the step starts on
time with its caches warm.

How the loop ends (`DriveLog.stopped_because`): None when the trajectory ended (the robot's
time reached the duration); ``late_step`` (more deadline misses than
`LoopOptions.late_steps`), ``over_budget`` (the solver ran out of the step budget),
``infeasible``, ``solver_failed``, ``fault`` (an `ArmFault` of kind reflex, control or
backend), ``connection`` (an `ArmFault` of kind connection), ``SIGINT``, ``SIGTERM``, and
``error`` (an exception inside the loop, raised after the stop). In every case both arms are
then brought to rest together from the last command sent.
"""

from __future__ import annotations

import signal
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..controller import Controller, _min_distance
from ..problem import SolveStatus
from ..stream import Stream
from ..tasks.base import error_at
from .arms import ArmFault, Arms, JointLimits, Measured, joint_limits, own_limits
from .clock import Clock
from .planning import ControllerFactory
from .realtime import Granted, RealtimeSettings, realtime
from .stop import stop_commands

Array = NDArray[np.float64]

TRACK, STOP = "track", "stop"
"""A logged period's phase: following the trajectory, or the controlled stop."""
HOLD_PERIODS = 2.0
"""A command is held for at most this many periods (`Arms.command`'s watchdog)."""

_SOLVER_REASONS = {
    SolveStatus.INFEASIBLE: "infeasible",
    SolveStatus.OVER_BUDGET: "over_budget",
}


@dataclass
class LoopOptions:
    """How the loop runs.

    Attributes:
        duration: the trajectory's length in robot time (s).
        late_steps: how many deadline misses are let pass; one more stops the run.
        pace: ``auto`` (pace by the wall clock unless the backend is lock-step), ``wall`` or
            ``none``.
        spin: the least time (s) the sleep ends before the rehearsal (or the period's start),
            spun instead; more when the recent wake-ups were later (`coopik.drive.clock`).
        rehearse: just before the period, run the step once at the last state, discarded
            (paced loops only; it starts twice the recent step time before the period).
        feedback: solve from the measured state (False: from the stream's own integrated
            state, the commands of an open-loop playback).
        realtime: the real-time settings to ask for (None: none).
        on_step: called with the step's index after each solve (a test's hook).
        interrupted: the signal number that arrived, or None (polled once a period).
        on_start: called with what the real-time settings got, before the first step (to say
            what was refused).
    """

    duration: float
    late_steps: int = 0
    pace: str = "auto"
    spin: float = 2e-4
    rehearse: bool = True
    feedback: bool = True
    realtime: RealtimeSettings | None = None
    on_step: Callable[[int], None] | None = None
    interrupted: Callable[[], int | None] = lambda: None
    on_start: Callable[[Granted], None] | None = None


@dataclass
class DriveLog:
    """Every period the loop ran, tracking and stop alike, one row each.

    Rows: ``t`` (robot time since the first tracking period's reading, s), the measured ``q``
    and ``qdot``, the ``command`` sent in that period (rad/s or m/s), the primary task's
    ``error`` and ``min_distance`` at the measured state, the ``phase`` (`TRACK` or `STOP`)
    and ``loop_ns`` (the step's time, tracking rows only: 0 in the stop). ``status`` has one
    entry per solved step (the tracking rows, then the step that stopped the run if a solve
    did); ``rehearsals`` counts the periods a paced loop rehearsed its step in
    (`LoopOptions.rehearse`).

    ``faults``: one entry per distinct fault (its ``arm``, ``kind`` and ``message``, as
    `ArmFault` has them), in the order first met: ``t`` when it was first met, ``repeats`` how
    many more times the same one was met after that (a lost arm fails every read and command
    of the stop) and ``t_last`` when it was last met (``t`` when never repeated). ``limits``:
    the joint limits the stop braked within (`coopik.drive.arms.joint_limits`; None before it
    ran). ``controller``: the one that drove (the one given, or the factory's; None when the
    arms did not open).
    """

    dt: float
    t: list[float] = field(default_factory=list)
    q: list[Array] = field(default_factory=list)
    qdot: list[Array] = field(default_factory=list)
    command: list[Array] = field(default_factory=list)
    error: list[Array] = field(default_factory=list)
    min_distance: list[float] = field(default_factory=list)
    phase: list[str] = field(default_factory=list)
    loop_ns: list[int] = field(default_factory=list)
    solve_seconds: list[float] = field(default_factory=list)
    status: list[SolveStatus] = field(default_factory=list)
    deadline_misses: int = 0
    stopped_because: str | None = None
    stop_message: str = ""
    faults: list[dict[str, Any]] = field(default_factory=list)
    limits: JointLimits | None = None
    realtime: Granted = field(default_factory=Granted)
    fast_steps: int = 0
    over_budget_steps: int = 0
    paced: bool = False
    rehearsals: int = 0
    controller: Controller | None = None

    def row(
        self,
        m: Measured,
        t: float,
        command: Array,
        error: Array,
        distance: float,
        phase: str,
        loop_ns: int,
    ) -> None:
        """Log one period."""
        self.t.append(t)
        self.q.append(np.asarray(m.q, dtype=float).copy())
        self.qdot.append(np.asarray(m.qdot, dtype=float).copy())
        self.command.append(np.asarray(command, dtype=float).copy())
        self.error.append(np.asarray(error, dtype=float).copy())
        self.min_distance.append(float(distance))
        self.phase.append(phase)
        self.loop_ns.append(int(loop_ns))

    def fault(self, fault: ArmFault, t: float) -> None:
        """Note a fault met at `t` (the stop's too): a new entry, or one more ``repeats`` of the
        entry with the same arm, kind and message."""
        same = (fault.arm, fault.kind, fault.message)
        for entry in self.faults:
            if (entry["arm"], entry["kind"], entry["message"]) == same:
                entry["repeats"] += 1
                entry["t_last"] = t
                return
        self.faults.append(
            {
                "arm": fault.arm,
                "kind": fault.kind,
                "message": fault.message,
                "t": t,
                "repeats": 0,
                "t_last": t,
            }
        )


@dataclass
class _Last:
    """What the stop starts from: the last reading `m` at `t` (s since the first), the last
    command sent and the one before it."""

    m: Measured
    t: float
    command: Array
    before: Array


def drive(controller: Controller | ControllerFactory, arms: Arms, options: LoopOptions) -> DriveLog:
    """Run `controller` on `arms` from their measured state until the trajectory ends or
    something stops it (see the module docstring), then the controlled stop; `arms` is
    closed at the end whatever happened. Returns the log of every period.

    `controller`: a `Controller`, run as it is (its hard constraints at the limits it was
    built with), or a `coopik.drive.planning.ControllerFactory` (`CaseController`, what
    ``coopik drive`` passes), called once the arms are open with their own joint limits
    (`coopik.drive.arms.own_limits`), whose controller plans within them too. Arms at rest
    wait through the build (a few ms; the warm-up follows it either way).

    A KeyboardInterrupt (a caller without signal handlers) stops as SIGINT does; any other
    exception inside the loop still gets the controlled stop, then is raised (an exception of
    the factory's: the arms closed, nothing commanded)."""
    log = DriveLog(controller.dt)
    try:
        m = arms.open()
    except ArmFault as exc:
        log.fault(exc, 0.0)
        log.stopped_because, log.stop_message = _fault_reason(exc), str(exc)
        _close(arms, log)
        return log
    try:
        if not isinstance(controller, Controller):  # built for these arms' own limits
            controller = _built(controller, arms)
        log.controller = controller
        lockstep = bool(getattr(arms, "lockstep", False))
        log.paced = options.pace == "wall" or (options.pace == "auto" and not lockstep)
        stream = controller.stream(m.q)
        rehearse = stream.rehearse if options.rehearse else None
        clock = Clock(controller.dt, log.paced, options.spin, rehearse)
        nq = controller.system.nq
        last = _Last(m, 0.0, np.zeros(nq), np.zeros(nq))
        with stream, realtime(options.realtime) as granted:
            log.realtime = granted
            if options.on_start is not None:
                options.on_start(granted)
            stream.warm_up()
            try:
                _track(controller, arms, options, stream, clock, log, last)
            except KeyboardInterrupt:
                log.stopped_because, log.stop_message = "SIGINT", "KeyboardInterrupt"
            except BaseException as exc:
                log.stopped_because = "error"
                log.stop_message = f"{type(exc).__name__}: {exc}"
                _controlled_stop(controller, arms, log, clock, last)
                raise
            log.fast_steps, log.over_budget_steps = stream.fast_steps, stream.over_budget_steps
            log.rehearsals = clock.warmed
            _controlled_stop(controller, arms, log, clock, last)
    finally:
        _close(arms, log)
    return log


def _built(factory: ControllerFactory, arms: Arms) -> Controller:
    """`factory`'s controller for `arms`' own joint limits, checked to run at its period."""
    controller = factory(own_limits(arms))
    if controller.dt != factory.dt:
        raise ValueError(f"the factory built a controller at dt {controller.dt}, not {factory.dt}")
    return controller


def _track(
    controller: Controller,
    arms: Arms,
    options: LoopOptions,
    stream: Stream,
    clock: Clock,
    log: DriveLog,
    last: _Last,
) -> None:
    """The tracking periods, until something ends them (`log.stopped_because`, None at the
    trajectory's end); `last` follows what the stop must start from. The trajectory's time
    starts at the first period's reading, not at `arms.open`: a backend whose clock runs on
    (franky's) would otherwise begin the trajectory by the warm-up's robot time, from rest."""
    dt, t0 = controller.dt, None
    while True:
        start = clock.wait()
        try:
            last.m = arms.read()
        except ArmFault as exc:
            _stop_for(log, exc, last.t)
            return
        m = last.m
        if t0 is None:
            t0 = m.t
        t = last.t = m.t - t0
        if t >= options.duration - 0.5 * dt:
            return
        signum = options.interrupted()
        if signum is not None:
            log.stopped_because = signal.Signals(signum).name
            log.stop_message = f"{log.stopped_because} at t = {t:.3f} s"
            return
        sent = time.perf_counter_ns()
        step = stream.send(m.q if options.feedback else None, t)
        clock.note_work(time.perf_counter_ns() - sent)
        if options.on_step is not None:
            options.on_step(step.k)
        elapsed = time.perf_counter_ns() - start
        log.solve_seconds.append(step.outcome.seconds)
        log.status.append(step.status)
        late = elapsed > clock.period
        log.deadline_misses += late
        if not step.ok:
            log.stopped_because = _SOLVER_REASONS.get(step.status, "solver_failed")
            log.stop_message = stream.stopped_because or step.status.value
            return
        if late and log.deadline_misses > options.late_steps:
            log.stopped_because = "late_step"
            log.stop_message = (
                f"step {step.k} (t = {t:.3f} s) took {elapsed / 1e3:.0f} us, over the period "
                f"of {clock.period / 1e3:.0f} us ({log.deadline_misses} late, "
                f"{options.late_steps} allowed)"
            )
            return
        fault = None
        try:
            arms.command(step.qdot, HOLD_PERIODS * dt)
        except ArmFault as exc:  # taken as sent: the stop starts from it
            fault = exc
        error, distance = step.outcome.error, step.outcome.min_distance
        if not options.feedback:  # the step's were of the integrated state
            error, distance = _measured_error(controller, m.q, t)
        log.row(m, t, step.qdot, error, distance, TRACK, elapsed)
        last.before, last.command = last.command, step.qdot
        if fault is not None:
            _stop_for(log, fault, t)
            last.m = _read_or(arms, m, log, t)
            last.t = last.m.t - t0
            return


def _controlled_stop(
    controller: Controller, arms: Arms, log: DriveLog, clock: Clock, last: _Last
) -> None:
    """Both arms from `last.command` (the one before it: `last.before`) to rest, one command a
    period, each period's measured state logged (`last.m` for the first: already read). The
    stop rows' error is against the trajectory where the stop began (its time `last.t`): how
    far the braking carried the hands from it. The limits: the system's, lowered to the
    arms' own (`joint_limits`), kept in `log.limits`."""
    system = controller.system
    dt = controller.dt
    clock.warm = None  # nothing to rehearse in the stop
    m, t, t_stop = last.m, last.t, last.t
    t0 = m.t - t
    first = True
    log.limits = limits = joint_limits(arms, system.velocity_limit, system.acceleration_limit)
    for command in stop_commands(
        last.command, last.before, dt, limits.velocity, limits.acceleration, limits.jerk
    ):
        if not first:
            clock.wait()
            m = _read_or(arms, m, log, t)
            t = m.t - t0
        first = False
        error, distance = _measured_error(controller, m.q, t_stop)
        try:
            arms.command(command, HOLD_PERIODS * dt)
        except ArmFault as exc:  # the other arm still gets its stop: the backend's job
            log.fault(exc, t)
        log.row(m, t, command, error, distance, STOP, 0)


def _measured_error(controller: Controller, q: Array, t: float) -> tuple[Array, float]:
    """The primary task's error and the smallest watched distance at `q`, trajectory time
    `t`."""
    error, state = error_at(controller.primary, controller.system, q, t, controller.proximity)
    return error, _min_distance(state)


def _read_or(arms: Arms, m: Measured, log: DriveLog, t: float) -> Measured:
    """The arms' state, or `m` (the last one read) when reading faults (noted)."""
    try:
        return arms.read()
    except ArmFault as exc:
        log.fault(exc, t)
        return m


def _fault_reason(fault: ArmFault) -> str:
    return "connection" if fault.kind == "connection" else "fault"


def _stop_for(log: DriveLog, fault: ArmFault, t: float) -> None:
    log.fault(fault, t)
    log.stopped_because = _fault_reason(fault)
    log.stop_message = f"{fault} (t = {t:.3f} s)"


def _close(arms: Arms, log: DriveLog) -> None:
    try:
        arms.close()
    except ArmFault as exc:
        log.fault(exc, log.t[-1] if log.t else 0.0)
