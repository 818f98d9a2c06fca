"""What a drive wrote: ``drive.json``'s numbers and the run folder's `CaseResult` of a
`DriveLog` (``trajectory.csv`` of the measured states beside the commands, ``metrics.json``).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..controller import Controller, Record
from ..exceedance import worst_pose_errors
from ..results import CaseResult
from ..runner import case_result, closest_pair
from ..scenario import Case
from .arms import joint_limits
from .loop import STOP, TRACK, DriveLog

DRIVE_JSON = "drive.json"


def _max(values: np.ndarray) -> float | None:
    return float(values.max()) if values.size else None


def command_spans(t: np.ndarray, dt: float) -> np.ndarray:
    """The robot time (s) each row's command change spans: since the row before (the first:
    one period), at least the period `dt`. A loop held up (a loaded machine) spreads its rows
    apart in robot time and the arms hold the last command meanwhile, so a change after a gap is
    judged over the gap, as the robot takes it; never over less than a period."""
    t = np.asarray(t, dtype=float)
    return np.maximum(dt, np.diff(t, prepend=t[0] - dt)) if t.size else np.zeros(0)


@dataclass
class DriveRecord(Record):
    """A drive's `Record`: rows at the robot's times (``t``), whose command changes are judged
    over the robot time they span (`command_spans`)."""

    def spans(self) -> np.ndarray:
        """`command_spans` of the solved steps' rows."""
        return command_spans(self.t[: self.steps], self.dt)


def summary(log: DriveLog, case: Case, backend: str) -> dict[str, Any]:
    """``drive.json``: the loop's timing (us, tracking steps), the measured tracking error
    (tracking rows), the commands against the limits the stop braked within (`DriveLog.limits`:
    the system's, lowered to the arms' own; every command sent, the stop's too, each change
    from the one before, from rest), why it stopped and the faults."""
    system = case.system
    dt = log.dt
    # no stop ran (the arms did not open): no commands either, the system's limits judge none
    limits = log.limits or joint_limits(None, system.velocity_limit, system.acceleration_limit)
    phase = np.array(log.phase)
    track, stop = phase == TRACK, phase == STOP
    commands = np.array(log.command).reshape(-1, system.nq)
    change = np.diff(np.vstack([np.zeros((1, system.nq)), commands]), axis=0)
    change /= command_spans(np.array(log.t), dt)[:, None] if log.t else 1.0  # rad/s^2
    error = np.array(log.error).reshape(len(log.error), -1) if log.error else np.zeros((0, 6))
    pos, rot = worst_pose_errors(error) if len(error) else (np.zeros(0), np.zeros(0))
    loop_us = np.array(log.loop_ns, dtype=float)[track] / 1e3
    return {
        "backend": backend,
        "case": case.name,
        "period_s": dt,
        "paced": log.paced,
        "rehearsals": log.rehearsals,
        "steps": len(log.t),
        "tracking_steps": int(track.sum()),
        "stop_steps": int(stop.sum()),
        "deadline_misses": log.deadline_misses,
        "loop_p50_us": float(np.median(loop_us)) if loop_us.size else None,
        "loop_p99_us": float(np.percentile(loop_us, 99)) if loop_us.size else None,
        "loop_max_us": _max(loop_us),
        "solve_p50_us": float(np.median(log.solve_seconds) * 1e6) if log.solve_seconds else None,
        "max_relative_error_m": _max(pos[track]),
        "max_relative_error_rad": _max(rot[track]),
        "stop_drift_m": _max(pos[stop]),
        "stop_drift_rad": _max(rot[stop]),
        "max_velocity_ratio": _max(np.abs(commands) / limits.velocity),
        "max_acceleration_ratio": _max(np.abs(change) / limits.acceleration),
        "stopped_because": log.stopped_because,
        "stop_message": log.stop_message or None,
        "faults": log.faults,
        "fast_steps": log.fast_steps,
        "over_budget_steps": log.over_budget_steps,
        "realtime": {"granted": log.realtime.granted, "refused": log.realtime.refused},
        "t_end_s": log.t[-1] if log.t else None,
    }


@dataclass(eq=False)
class DriveResult(CaseResult):
    """A `CaseResult` whose rows are a drive's periods: ``q`` measured, ``<joint>_dot`` the
    commands sent; the CSV adds the measured velocities (``<joint>_measured_dot``), the
    ``phase`` (0 tracking, 1 the stop) and ``loop_us`` (the step's time, 0 in the stop)."""

    measured_qdot: np.ndarray | None = None
    phase: np.ndarray | None = None
    loop_us: np.ndarray | None = None

    def columns(self) -> list[str]:
        """`CaseResult.columns`, then the measured velocities, the phase and the step time."""
        return [
            *super().columns(),
            *(f"{name}_measured_dot" for name in self.joint_names),
            "phase",
            "loop_us",
        ]

    def table(self) -> np.ndarray:
        """`CaseResult.table` with this class's columns."""
        return np.column_stack([super().table(), self.measured_qdot, self.phase, self.loop_us])

    def _exceedances(
        self, pos_err: np.ndarray, rot_err: np.ndarray, qddot: np.ndarray, units: Sequence[str]
    ) -> list[dict[str, Any]]:
        """`CaseResult._exceedances` with the primary-task error judged on the tracking rows
        only: a stop row's is how far the braking carried the hands from the trajectory where
        the stop began (``drive.json``'s ``stop_drift_m``), not a tracking error. Every command
        sent, the stop's too, is judged against the joint limits."""
        tracking = (np.asarray(self.phase) == 0.0)[:, None]
        pos_err, rot_err = np.where(tracking, pos_err, 0.0), np.where(tracking, rot_err, 0.0)
        return super()._exceedances(pos_err, rot_err, qddot, units)


def result(log: DriveLog, case: Case, controller: Controller) -> DriveResult:
    """The drive's rows as a run's result, for ``metrics.json``, the CSV and the figures. Its
    metrics are those of a run whose states are the measured ones and whose commands are
    those sent: ``steps`` counts the solved steps, ``stopped_because`` is the loop's message."""
    system = case.system
    q = np.array(log.q).reshape(-1, system.nq)
    record = DriveRecord(
        t=np.array(log.t),
        q=q,
        qdot=np.array(log.command).reshape(-1, system.nq),
        error=np.array(log.error).reshape(len(log.t), -1),
        min_distance=np.array(log.min_distance),
        status=list(log.status),
        step_seconds=np.array(log.solve_seconds),
        stopped_because=(log.stop_message or log.stopped_because) if log.stopped_because else None,
        dt=log.dt,
        fast_steps=log.fast_steps,
        over_budget_steps=log.over_budget_steps,
    )
    return case_result(
        case,
        controller,
        record,
        DriveResult,
        closest_pair=closest_pair(controller, record),
        measured_qdot=np.array(log.qdot).reshape(-1, system.nq),
        phase=(np.array(log.phase) == STOP).astype(float),
        loop_us=np.array(log.loop_ns, dtype=float) / 1e3,
    )
