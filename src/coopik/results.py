"""A case's results: metrics from the record, and files written all at once or not at all."""

from __future__ import annotations

import csv
import json
import os
import shutil
import tempfile
from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path
from typing import Any

import numpy as np

from .controller import Record
from .problem import SolveStatus

TRAJECTORY_CSV = "trajectory.csv"
TRAJECTORY_NPZ = "trajectory.npz"
METRICS_JSON = "metrics.json"


@dataclass(eq=False)
class CaseResult:
    """What one case produced: the record, and what it needs to be read back.

    Attributes:
        case: the case name.
        solver: the solver's name.
        joint_names: one per column of ``q``.
        error_labels: one per column of the primary task error (e.g. ``relative:x``).
        record: the run's `Record`.
        joint_margin: (states, nq) distance of every joint to its nearer limit (rad).
        scenario: the scenario file the case came from (recorded so a replay can rebuild it).
        watched: what the proximity layer watched (`coopik.Proximity.summary`), or empty.
    """

    case: str
    solver: str
    joint_names: tuple[str, ...]
    error_labels: tuple[str, ...]
    record: Record
    joint_margin: np.ndarray
    scenario: str = ""
    watched: dict[str, Any] = field(default_factory=dict)

    @cached_property
    def metrics(self) -> dict[str, Any]:
        """The run's summary numbers (JSON-ready); distances in m, angles in rad.

        Joint speeds: ``max_joint_speed`` is the largest ``|qdot_i|`` (rad/s or m/s),
        ``max_joint_speed_norm`` the largest ``||qdot||`` over the run; ``damped_steps`` says
        which steps ended DAMPED (`damped_steps`). ``stopped_because`` is why the run ended
        early (None when it did not); joint-limit margins leave continuous joints out (None
        when every joint is continuous); ``watched`` is what the collision layer watched
        (`coopik.Proximity.summary`); ``relaxed_steps`` counts the RELAXED steps and
        ``max_relaxation`` is their largest ``||J_R qdot - xdot_R||`` (the ``relax`` policy,
        `coopik.Controller`).
        """
        r = self.record
        blocks = r.error.reshape(len(r.error), -1, 6)  # one [position; rotation] per pose
        pos_err = np.linalg.norm(blocks[:, :, :3], axis=2)
        rot_err = np.linalg.norm(blocks[:, :, 3:], axis=2)
        margin = self.joint_margin.min(axis=1)  # inf where every joint is continuous
        worst_state = int(np.argmin(margin))
        worst_joint = self.joint_names[int(np.argmin(self.joint_margin[worst_state]))]
        limited = bool(np.isfinite(margin[worst_state]))
        d_min = float(np.min(r.min_distance))  # inf when no pair is watched
        seconds = r.step_seconds * 1e6
        statuses = {s.value: sum(1 for x in r.status if x == s) for s in SolveStatus}
        return {
            "scenario": self.scenario,
            "case": self.case,
            "steps": r.steps,
            "solver": self.solver,
            "completed": bool(r.status)
            and r.stopped_because is None
            and r.status[-1] in (SolveStatus.SOLVED, SolveStatus.DAMPED, SolveStatus.RELAXED),
            "stopped_because": r.stopped_because,
            "status_counts": statuses,
            "min_obstacle_distance": d_min if np.isfinite(d_min) else None,
            "collided": bool(d_min <= 0.0),
            "min_joint_limit_margin": float(margin[worst_state]) if limited else None,
            "min_joint_limit_margin_joint": worst_joint if limited else None,
            "joint_limits_violated": bool(margin[worst_state] < 0.0),
            "max_position_error": float(pos_err.max()),
            "max_orientation_error": float(rot_err.max()),
            "final_position_error": float(pos_err[-1].max()),
            "final_orientation_error": float(rot_err[-1].max()),
            "max_joint_speed": float(np.abs(r.qdot).max()),
            "max_joint_speed_norm": float(np.linalg.norm(r.qdot, axis=1).max()),
            "damped_steps": damped_steps(r.status),
            "relaxed_steps": sum(1 for x in r.status if x == SolveStatus.RELAXED),
            "max_relaxation": float(r.relaxation.max(initial=0.0)),
            "steps_with_active_rows": {
                name: int(np.count_nonzero(counts)) for name, counts in r.active_rows.items()
            },
            "watched": self.watched,
            "step_time_us": {
                "median": float(np.median(seconds)),
                "p90": float(np.percentile(seconds, 90)),
            },
        }

    def columns(self) -> list[str]:
        """The CSV header: ``t``, joint positions, joint velocities, primary task error."""
        return (
            ["t"]
            + list(self.joint_names)
            + [f"{name}_dot" for name in self.joint_names]
            + ["err_" + label.replace(":", "_") for label in self.error_labels]
        )

    def table(self) -> np.ndarray:
        """The CSV body: one row per recorded state."""
        r = self.record
        return np.column_stack([r.t, r.q, r.qdot, r.error])

    def save(self, directory: str | Path) -> Path:
        """Write ``directory/<case>/`` (CSV, NPZ, metrics) atomically; returns that folder.

        Files go to a temporary folder beside the target, which replaces the target only once
        everything is written: an interrupted save leaves the previous results (or nothing).
        """
        parent = Path(directory)
        parent.mkdir(parents=True, exist_ok=True)
        target = parent / self.case
        staging = Path(tempfile.mkdtemp(prefix=f".{self.case}.", dir=parent))
        try:
            with open(staging / TRAJECTORY_CSV, "w", newline="") as f:
                writer = csv.writer(f)
                writer.writerow(self.columns())
                writer.writerows(self.table().tolist())
            r = self.record
            np.savez_compressed(
                staging / TRAJECTORY_NPZ,
                t=r.t,
                q=r.q,
                qdot=r.qdot,
                error=r.error,
                min_distance=r.min_distance,
                joint_margin=self.joint_margin,
                joint_names=np.array(self.joint_names),
                error_labels=np.array(self.error_labels),
            )
            (staging / METRICS_JSON).write_text(json.dumps(self.metrics, indent=2) + "\n")
            replace_dir(staging, target)
        except BaseException:
            shutil.rmtree(staging, ignore_errors=True)
            raise
        return target


def watched_line(result: CaseResult) -> str:
    """One line saying what a case's collision layer watched, e.g. for the CLI summary."""
    w = result.watched
    if not w:
        return f"{result.case}: no proximity layer"
    line = (
        f"{result.case}: watched {w['pairs']} pairs, {w['capsules']} capsules from "
        f"{w['shapes']} collision shapes, {w['obstacles']} obstacles"
    )
    if w["fit_slack_median"] is not None:
        line += (
            f"; {w['fitted']} fitted shapes, slack median {1e3 * w['fit_slack_median']:.1f} mm, "
            f"worst {1e3 * w['fit_slack_worst']:.1f} mm"
        )
    return line


def damped_steps(status: list[SolveStatus]) -> dict[str, int | None]:
    """Which steps ended DAMPED: their ``count`` and the ``first`` and ``last`` step index
    (None when there is none)."""
    steps = [k for k, s in enumerate(status) if s == SolveStatus.DAMPED]
    return {
        "count": len(steps),
        "first": steps[0] if steps else None,
        "last": steps[-1] if steps else None,
    }


def replace_dir(source: Path, target: Path) -> None:
    """Move `source` to `target`, replacing an existing `target` folder."""
    if target.exists():
        old = Path(tempfile.mkdtemp(prefix=f".{target.name}.old.", dir=target.parent))
        os.replace(target, old / target.name)
        os.replace(source, target)
        shutil.rmtree(old, ignore_errors=True)
    else:
        os.replace(source, target)
