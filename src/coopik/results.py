"""A case's results: metrics from the record, and files written all at once or not at all."""

from __future__ import annotations

import csv
import json
import math
import os
import re
import shutil
import tempfile
from collections.abc import Sequence
from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from .exceedance import exceedances, pose_error_norms
from .export import MCAP_FILE
from .problem import SolveStatus
from .sim import SIM_FILES

if TYPE_CHECKING:  # the controller (pinocchio, the solvers) only when a run is made
    from .controller import Record

TRAJECTORY_CSV = "trajectory.csv"
TRAJECTORY_NPZ = "trajectory.npz"
METRICS_JSON = "metrics.json"

SAFE_NAME = re.compile(r"[A-Za-z0-9][A-Za-z0-9_.+-]{0,63}")
"""A name that may become a file or folder name: 1-64 letters, digits and ``_ . + -``,
starting with a letter or digit (so never empty, ``.``, ``..``, hidden or a path)."""


def check_name(name: str, what: str = "case name") -> str:
    """`name` itself when it is safe as a file name (`SAFE_NAME`), else a ValueError naming
    `what`: case names become folders under ``--out``, so a path in one would write (and
    replace) files outside it."""
    if not isinstance(name, str) or SAFE_NAME.fullmatch(name) is None:
        raise ValueError(
            f"{what} {str(name)[:80]!r} is not a safe file name: use 1-64 letters, digits and "
            "'_.+-', starting with a letter or digit (no separators, not '.' or '..')"
        )
    return name


def umask() -> int:
    """The process's umask (read without changing it for longer than the call)."""
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


def follow_umask(path: Path) -> None:
    """Give `path` the permissions an ordinary ``open``/``mkdir`` would (0666 or 0777 less the
    umask): `tempfile`'s staging files and folders are owner-only."""
    mode = 0o777 if path.is_dir() else 0o666
    os.chmod(path, mode & ~umask())


def json_safe(value: Any) -> Any:
    """`value` with every non-finite float replaced by None, so that ``json.dumps`` writes
    valid JSON (``Infinity`` and ``NaN`` are not)."""
    if isinstance(value, float):
        return value if math.isfinite(value) else None
    if isinstance(value, dict):
        return {k: json_safe(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [json_safe(v) for v in value]
    return value


def dumps_json(document: Any) -> str:
    """`document` as indented, strictly valid JSON (non-finite floats as null)."""
    return json.dumps(json_safe(document), indent=2, allow_nan=False) + "\n"


@dataclass(eq=False)
class CaseResult:
    """What one case produced: the record, and what it needs to be read back.

    Attributes:
        case: the case name.
        solver: the solver's name.
        joint_names: one per column of ``q``.
        error_labels: one per column of the primary task error (e.g. ``relative:x``).
        record: the run's `Record`.
        joint_margin: (states, nq) distance of every joint to its nearer limit (rad, or m for
            a prismatic joint: `joint_units`).
        scenario: the scenario file the case came from (recorded so a replay can rebuild it).
        constraint_steps: per hard constraint name, the steps at which one of its rows was
            active (held with equality); see `coopik.runner.active_constraint_steps`.
        acceleration_limit: per joint, the system's acceleration limit (rad/s^2), or None.
        watched: what the proximity layer watched (`coopik.Proximity.summary`), or empty.
        velocity_limit: per joint, the URDF velocity limit (rad/s or m/s), or None.
        acceleration_published: per joint, whether `acceleration_limit` is a maker's figure.
        joint_units: per joint, ``rad`` or ``m`` (a prismatic joint); empty: all ``rad``.
        closest_pair: the watched pair at the run's smallest distance: ``pair`` (``a|b``),
            ``distance`` (m) and ``t`` (s); empty when nothing is watched.
        relative_waypoints: the relative task's waypoints as the run resolved them (``current``
            and ``offset`` ones included; `coopik.PoseTrajectory.waypoints`), or None.
    """

    case: str
    solver: str
    joint_names: tuple[str, ...]
    error_labels: tuple[str, ...]
    record: Record
    joint_margin: np.ndarray
    scenario: str = ""
    constraint_steps: dict[str, list[int]] = field(default_factory=dict)
    acceleration_limit: np.ndarray | None = None
    watched: dict[str, Any] = field(default_factory=dict)
    velocity_limit: np.ndarray | None = None
    acceleration_published: np.ndarray | None = None
    joint_units: tuple[str, ...] = ()
    closest_pair: dict[str, Any] = field(default_factory=dict)
    relative_waypoints: list[dict[str, Any]] | None = None

    def __post_init__(self) -> None:
        check_name(self.case)

    @cached_property
    def metrics(self) -> dict[str, Any]:
        """The run's summary numbers (JSON-ready); distances in m, angles in rad.

        Joint speeds: ``max_joint_speed`` is the largest ``|qdot_i|`` (rad/s or m/s),
        ``max_joint_speed_norm`` the largest ``||qdot||`` over the run; ``damped_steps`` says
        which steps ended DAMPED (`damped_steps`). ``stopped_because`` is why the run ended
        early and ``stopped_at`` its last step and time (both None when it did not);
        ``active_constraints`` gives, per hard constraint, the ``count`` and the ``steps`` at
        which one of its rows was active; joint-limit margins leave continuous joints out (None
        when every joint is continuous); ``watched`` is what the collision layer watched
        (`coopik.Proximity.summary`); ``relative_waypoints`` the relative task's waypoints as
        resolved for the run (`CaseResult`); ``relaxed_steps`` counts the RELAXED steps and
        ``max_relaxation`` is their largest ``||J_R qdot - xdot_R||`` (the ``relax`` policy,
        `coopik.Controller`).

        Smoothness: ``max_joint_acceleration`` is the largest ``|qddot_i|`` of the commands
        (`Record.joint_acceleration`, from rest), ``max_acceleration_ratio`` the largest
        ``|qddot_i| / a_max_i`` (None without `acceleration_limit`; above 1: a command the
        robot rejects). ``fast_steps`` counts the steps the compiled kernel answered,
        ``fast_declined`` says why the others were the reference's (`Record.fast_declined`;
        None when there were none) and ``over_budget_steps`` counts those over the
        controller's ``step_budget`` (`Record`).
        """
        r = self.record
        pos_err, rot_err = pose_error_norms(r.error)
        margin = self.joint_margin.min(axis=1)  # inf where every joint is continuous
        worst_state = int(np.argmin(margin))
        worst_joint = self.joint_names[int(np.argmin(self.joint_margin[worst_state]))]
        limited = bool(np.isfinite(margin[worst_state]))
        d_min = float(np.min(r.min_distance))  # inf when no pair is watched
        seconds = r.step_seconds * 1e6
        qddot = r.joint_acceleration
        statuses = {s.value: sum(1 for x in r.status if x == s) for s in SolveStatus}
        units = self.joint_units or ("rad",) * len(self.joint_names)
        exceeded = self._exceedances(pos_err, rot_err, qddot, units)
        return {
            "scenario": self.scenario,
            "case": self.case,
            "steps": r.steps,
            "solver": self.solver,
            "completed": bool(r.status)
            and r.stopped_because is None
            and r.status[-1] in (SolveStatus.SOLVED, SolveStatus.DAMPED, SolveStatus.RELAXED),
            "stopped_because": r.stopped_because,
            "stopped_at": (
                {"step": r.steps - 1, "t": float(r.t[-1])} if r.stopped_because else None
            ),
            "status_counts": statuses,
            "min_obstacle_distance": d_min if np.isfinite(d_min) else None,
            "collided": bool(d_min <= 0.0),
            "min_joint_limit_margin": float(margin[worst_state]) if limited else None,
            "min_joint_limit_margin_joint": worst_joint if limited else None,
            "min_joint_limit_margin_unit": (
                units[self.joint_names.index(worst_joint)] if limited else None
            ),
            "joint_units": dict(zip(self.joint_names, units, strict=True)),
            "closest_pair": self.closest_pair or None,
            "joint_limits_violated": bool(margin[worst_state] < 0.0),
            "max_position_error": float(pos_err.max()),
            "max_orientation_error": float(rot_err.max()),
            "final_position_error": float(pos_err[-1].max()),
            "final_orientation_error": float(rot_err[-1].max()),
            "max_joint_speed": float(np.abs(r.qdot).max()),
            "max_joint_speed_norm": float(np.linalg.norm(r.qdot, axis=1).max()),
            "max_joint_acceleration": float(np.abs(qddot).max(initial=0.0)),
            "max_acceleration_ratio": self._acceleration_ratio(qddot),
            "max_velocity_ratio": (
                None
                if self.velocity_limit is None
                else float((np.abs(r.qdot) / self.velocity_limit).max(initial=0.0))
            ),
            "limits_exceeded": exceeded,
            "within_limits": not any(e["fails"] for e in exceeded),
            "fast_steps": r.fast_steps,
            "over_budget_steps": r.over_budget_steps,
            "fast_declined": r.fast_declined,
            "damped_steps": damped_steps(r.status),
            "relaxed_steps": sum(1 for x in r.status if x == SolveStatus.RELAXED),
            "max_relaxation": float(r.relaxation.max(initial=0.0)),
            "steps_with_active_rows": {
                name: int(np.count_nonzero(counts)) for name, counts in r.active_rows.items()
            },
            "active_constraints": {
                name: {"count": len(steps), "steps": list(steps)}
                for name, steps in self.constraint_steps.items()
            },
            "watched": self.watched,
            "relative_waypoints": self.relative_waypoints,
            "step_time_us": {
                "median": float(np.median(seconds)),
                "p90": float(np.percentile(seconds, 90)),
            },
        }

    def _exceedances(
        self, pos_err: np.ndarray, rot_err: np.ndarray, qddot: np.ndarray, units: Sequence[str]
    ) -> list[dict[str, Any]]:
        """`coopik.exceedance.exceedances` of the run (only the error without limits)."""
        n = len(self.joint_names)
        limits = (
            self.velocity_limit if self.velocity_limit is not None else np.full(n, np.inf),
            self.acceleration_limit if self.acceleration_limit is not None else np.full(n, np.inf),
            (
                self.acceleration_published
                if self.acceleration_published is not None
                else np.zeros(n, dtype=bool)
            ),
        )
        r = self.record
        return exceedances((pos_err, rot_err), r.t, r.qdot, qddot, limits, self.joint_names, units)

    def _acceleration_ratio(self, qddot: np.ndarray) -> float | None:
        """The largest ``|qddot_i| / a_max_i`` (None without acceleration limits)."""
        if self.acceleration_limit is None:
            return None
        return float((np.abs(qddot) / self.acceleration_limit).max(initial=0.0))

    def columns(self) -> list[str]:
        """The CSV header: ``t``, joint positions, joint velocities, primary task error, then
        ``min_distance`` (the smallest watched pair distance, m; inf when none is watched) and
        ``min_joint_margin`` (the smallest distance of a revolute joint to its nearer limit,
        rad), and with prismatic joints ``min_joint_margin_m`` (theirs, m): one unit a column."""
        return (
            ["t"]
            + list(self.joint_names)
            + [f"{name}_dot" for name in self.joint_names]
            + ["err_" + label.replace(":", "_") for label in self.error_labels]
            + ["min_distance", "min_joint_margin"]
            + (["min_joint_margin_m"] if "m" in self.joint_units else [])
        )

    def table(self) -> np.ndarray:
        """The CSV body: one row per recorded state."""
        r = self.record
        metres = np.array([u == "m" for u in self.joint_units], dtype=bool)
        metres = metres if metres.size else np.zeros(len(self.joint_names), dtype=bool)
        margins = [self.joint_margin[:, ~metres].min(axis=1, initial=np.inf)]
        if metres.any():
            margins.append(self.joint_margin[:, metres].min(axis=1))
        return np.column_stack([r.t, r.q, r.qdot, r.error, r.min_distance, *margins])

    def save(self, directory: str | Path) -> Path:
        """Write ``directory/<case>/`` (CSV, NPZ, metrics) atomically; returns that folder.

        Files go to a temporary folder beside the target, which replaces the target only once
        everything is written: an interrupted save leaves the previous results (or nothing).
        A target folder holding files coopik did not write keeps them (`replace_dir`).
        Permissions follow the umask. (``coopik run`` saves into a fresh staging folder and
        publishes with `coopik.outputs.OutputFolder`, which keeps files it did not write.)
        """
        parent = Path(directory)
        parent.mkdir(parents=True, exist_ok=True)
        target = parent / check_name(self.case)
        staging = Path(tempfile.mkdtemp(prefix=f".{self.case}.", dir=parent))
        try:
            follow_umask(staging)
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
            (staging / METRICS_JSON).write_text(dumps_json(self.metrics))
            replace_dir(staging, target)
        except BaseException:
            shutil.rmtree(staging, ignore_errors=True)
            raise
        return target


SHOWN_PAIRS = 4
"""How many of the pairs measured exactly `watched_line` names (metrics.json lists them all)."""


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
    if w.get("self_collision"):
        counts = w["self_collision"]["counts"]
        line += f"; {counts.get('watched', 0)} of {sum(counts.values())} self pairs watched"
    exact = w.get("measured_exactly")
    if exact:  # a loose fit's pairs (proximity.exact_above) and start contacts through the fit
        named = ", ".join(exact[:SHOWN_PAIRS]) + (", ..." if len(exact) > SHOWN_PAIRS else "")
        line += (
            f"; {len(exact)} pair(s) measured exactly (a fit looser than exact_above, or in "
            f"contact at q0 through the fit; metrics.json watched.measured_exactly): {named}"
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


CASE_FILES = (TRAJECTORY_CSV, TRAJECTORY_NPZ, METRICS_JSON, "replay.html", MCAP_FILE, *SIM_FILES)
"""The files coopik writes in a case folder (``replay.html``: `coopik.replay.REPLAY_HTML`; the
MCAP log and the physics check's files, which a rerun without them must not keep as a user's)."""


def replace_dir(source: Path, target: Path) -> None:
    """Move `source` to `target`, replacing an existing `target` folder whole when it holds
    only `CASE_FILES`; otherwise file by file, keeping the files coopik did not write."""
    if target.is_dir() and any(p.name not in CASE_FILES for p in target.iterdir()):
        for path in source.iterdir():
            os.replace(path, target / path.name)
        source.rmdir()
    elif target.exists():
        old = Path(tempfile.mkdtemp(prefix=f".{target.name}.old.", dir=target.parent))
        os.replace(target, old / target.name)
        os.replace(source, target)
        shutil.rmtree(old, ignore_errors=True)
    else:
        os.replace(source, target)
