"""The paper's figures from run results: distances over time (Figs. 3, 4) and 3D snapshots (Fig. 2),
and the joint speeds and accelerations over time.

Every function writes one PNG atomically (a temporary file renamed into place).
"""

from __future__ import annotations

import os
import tempfile
from collections.abc import Sequence
from pathlib import Path

import matplotlib

matplotlib.use("Agg")  # files only: no display is needed or wanted

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.figure import Figure

from .geometry import Box, Sphere
from .proximity import Proximity
from .results import CaseResult

ARM_COLOURS = {1: "tab:blue", 2: "tab:orange", 0: "tab:gray"}


def _save(fig: Figure, path: Path) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.stem}.", suffix=".png", dir=path.parent)
    os.close(fd)
    try:
        fig.savefig(tmp, dpi=110, bbox_inches="tight")
        os.replace(tmp, path)
    finally:
        plt.close(fig)
        if os.path.exists(tmp):
            os.remove(tmp)
    return path


def _over_time(
    results: Sequence[CaseResult], values: Sequence[np.ndarray], ylabel: str, title: str
) -> Figure:
    fig, ax = plt.subplots(figsize=(7, 4))
    for result, y in zip(results, values, strict=True):
        ax.plot(result.record.t, y, label=result.case)
    ax.axhline(0.0, color="k", lw=0.8, ls="--")
    ax.set_xlabel("time (s)")
    ax.set_ylabel(ylabel)
    ax.set_title(title)
    ax.grid(alpha=0.3)
    ax.legend()
    return fig


def plot_obstacle_distance(results: Sequence[CaseResult], path: str | Path) -> Path:
    """Minimum distance over all watched pairs against time, one curve per case (paper Fig. 3)."""
    fig = _over_time(
        results,
        [r.record.min_distance for r in results],
        "minimum distance to obstacles (m)",
        "Distance to obstacles (<= 0: collision)",
    )
    return _save(fig, Path(path))


def plot_joint_limit_distance(results: Sequence[CaseResult], path: str | Path) -> Path:
    """Smallest joint-limit margin against time, one curve per case (paper Fig. 4)."""
    fig = _over_time(
        results,
        [r.joint_margin.min(axis=1) for r in results],
        "minimum distance to joint limits (rad)",
        "Distance to joint limits (< 0: limit violated)",
    )
    return _save(fig, Path(path))


def plot_joint_speed(
    results: Sequence[CaseResult],
    path: str | Path,
    velocity_limit: np.ndarray | None = None,
) -> Path:
    """``||qdot||`` against time, one curve per case, on a log scale (spikes span decades).

    With `velocity_limit` (one per joint, e.g. ``system.velocity_limit``), the largest limit is
    drawn as a dashed line, and a second panel shows ``max_i |qdot_i| / velocity_limit_i``
    (above the dashed 1: some joint is over its limit).
    """
    panels = 1 if velocity_limit is None else 2
    fig, axes = plt.subplots(panels, 1, figsize=(7, 3.2 * panels + 0.8), sharex=True, squeeze=False)
    top = axes[0, 0]
    for result in results:
        top.plot(result.record.t, np.linalg.norm(result.record.qdot, axis=1), label=result.case)
    top.set_yscale("log")
    top.set_ylim(bottom=1e-3)  # the rest states' round-off speeds would swamp the scale
    top.set_ylabel("||qdot|| (rad/s)")
    top.set_title("Joint speed")
    if velocity_limit is not None:
        limit = np.asarray(velocity_limit, dtype=float)
        top.axhline(limit.max(), color="k", lw=0.8, ls="--", label="largest velocity limit")
        bottom = axes[1, 0]
        for result in results:
            bottom.plot(result.record.t, (np.abs(result.record.qdot) / limit).max(axis=1))
        bottom.axhline(1.0, color="k", lw=0.8, ls="--")
        bottom.set_yscale("log")
        bottom.set_ylim(bottom=1e-3)
        bottom.set_ylabel("max |qdot_i| / limit_i")
        bottom.grid(alpha=0.3)
    axes[-1, 0].set_xlabel("time (s)")
    top.grid(alpha=0.3)
    top.legend()
    return _save(fig, Path(path))


def plot_joint_acceleration(results: Sequence[CaseResult], path: str | Path) -> Path:
    """The commands' largest ``|qddot_i|`` against time (top) and the largest
    ``|qddot_i| / a_max_i`` (bottom; above the dashed 1 a robot rejects the command), one curve
    per case, from rest (`coopik.Record.joint_acceleration`); log scales."""
    fig, (top, bottom) = plt.subplots(2, 1, figsize=(7, 7.2), sharex=True)
    for result in results:
        record = result.record
        qddot = np.abs(record.joint_acceleration)
        t = record.t[: record.steps]
        top.plot(t, qddot.max(axis=1, initial=0.0), label=result.case)
        if result.acceleration_limit is not None:
            bottom.plot(t, (qddot / result.acceleration_limit).max(axis=1, initial=0.0))
    for ax in (top, bottom):
        ax.set_yscale("log")
        ax.grid(alpha=0.3)
    top.set_ylim(bottom=1e-3)
    top.set_ylabel("max |qddot_i| (rad/s^2)")
    top.set_title("Joint acceleration of the commands")
    top.legend()
    bottom.axhline(1.0, color="k", lw=0.8, ls="--")
    bottom.set_ylim(bottom=1e-4)
    bottom.set_ylabel("max |qddot_i| / a_max_i")
    bottom.set_xlabel("time (s)")
    return _save(fig, Path(path))


def _draw_state(ax, proximity: Proximity, q: np.ndarray) -> np.ndarray:
    """Draw the capsules of both arms (by arm colour, red in contact), the obstacles and the
    hand frames at `q`; return the drawn points, for common axis limits."""
    system = proximity.system
    system.update(q)
    a0, a1 = proximity.sensor_segments()
    pairs = proximity.read()
    touching = {
        name
        for label, d in zip(pairs.labels, pairs.distance, strict=True)
        if d <= 0
        for name in label.split("|")
    }
    for s, sensor in enumerate(proximity.sensors):
        colour = "red" if sensor.link in touching else ARM_COLOURS[system.arm_of(sensor.link)]
        ax.plot(
            *np.stack([a0[s], a1[s]]).T,
            color=colour,
            lw=2 + 60 * sensor.radius,
            solid_capstyle="round",
            alpha=0.85,
        )
    points = [a0, a1]
    for name, obstacle in proximity.obstacles.items():
        colour = "red" if name in touching else "dimgray"
        if isinstance(obstacle, Box):
            corners = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)])
            pts = (obstacle.rotation @ (corners * obstacle.half_extents).T).T + obstacle.center
            for i in range(8):
                for j in range(i + 1, 8):
                    if np.sum(corners[i] != corners[j]) == 1:
                        ax.plot(*pts[[i, j]].T, color=colour, lw=1)
            points.append(pts)
        elif isinstance(obstacle, Sphere):
            ax.scatter(*obstacle.center, s=4000 * obstacle.radius, color=colour, alpha=0.5)
            points.append(obstacle.center[None, :])
        else:
            ax.plot(
                *np.stack([obstacle.a, obstacle.b]).T,
                color=colour,
                lw=2 + 60 * obstacle.radius,
                alpha=0.5,
            )
            points.append(np.stack([obstacle.a, obstacle.b]))
    for T in system.hand_poses():
        for axis, colour in zip(range(3), ("r", "g", "b"), strict=True):
            ax.plot(*np.stack([T[:3, 3], T[:3, 3] + 0.08 * T[:3, axis]]).T, color=colour, lw=1)
    return np.vstack(points)


def plot_snapshots(
    results: Sequence[CaseResult],
    proximities: Sequence[Proximity],
    path: str | Path,
    times: Sequence[float] | None = None,
) -> Path:
    """The two arms drawn in 3D at a few instants, one row per case (paper Fig. 2).

    Default instants: the start, the moment the first case comes closest to collision, and
    the end.
    """
    if times is None:
        first = results[0].record
        times = [
            float(first.t[0]),
            float(first.t[np.argmin(first.min_distance)]),
            float(first.t[-1]),
        ]
    rows, cols = len(results), len(times)
    fig = plt.figure(figsize=(4 * cols, 3.6 * rows))
    axes, drawn = [], []
    for i, (result, proximity) in enumerate(zip(results, proximities, strict=True)):
        record = result.record
        for j, t in enumerate(times):
            k = int(np.argmin(np.abs(record.t - t)))
            ax = fig.add_subplot(rows, cols, i * cols + j + 1, projection="3d")
            drawn.append(_draw_state(ax, proximity, record.q[k]))
            ax.set_title(
                f"{result.case}, t = {record.t[k]:.2f} s\n"
                f"min distance {record.min_distance[k] * 100:.1f} cm",
                fontsize=9,
            )
            axes.append(ax)
    _common_cube(axes, np.vstack(drawn))
    fig.tight_layout()
    return _save(fig, Path(path))


def _common_cube(axes: list, points: np.ndarray) -> None:
    """The same equal-scale cube on every panel, so the snapshots compare at a glance."""
    low, high = points.min(axis=0), points.max(axis=0)
    centre, half = (low + high) / 2, (high - low).max() / 2 + 0.05
    for ax in axes:
        ax.set_xlim3d(centre[0] - half, centre[0] + half)
        ax.set_ylim3d(centre[1] - half, centre[1] + half)
        ax.set_zlim3d(centre[2] - half, centre[2] + half)
        ax.set_box_aspect((1, 1, 1))
        ax.set_xlabel("x (m)")
        ax.set_ylabel("y (m)")
        ax.set_zlabel("z (m)")
