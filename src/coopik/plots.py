"""The paper's figures from run results: distances over time (Figs. 3, 4) and 3D snapshots (Fig. 2),
and the joint speeds and accelerations over time.

Every ``plot_*`` function writes one PNG atomically (a temporary file renamed into place).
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
from matplotlib.lines import Line2D
from matplotlib.patches import Patch
from matplotlib.ticker import MaxNLocator
from mpl_toolkits.mplot3d.art3d import Poly3DCollection

from .geometry import Box, Sphere
from .proximity import Proximity
from .results import CaseResult

ARM_COLOURS = {1: "tab:blue", 2: "tab:orange", 0: "tab:gray"}


def _save(fig: Figure, path: Path, tight: bool = True) -> Path:
    """Write `fig` to `path` atomically and close it; `tight` crops to what is drawn (which lays
    the figure out once more than drawing it)."""
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.stem}.", suffix=".png", dir=path.parent)
    os.close(fd)
    try:
        fig.savefig(tmp, dpi=110, bbox_inches="tight" if tight else None)
        os.replace(tmp, path)
    finally:
        plt.close(fig)
        if os.path.exists(tmp):
            os.remove(tmp)
    return path


_BAD = {"color": "tab:red", "alpha": 0.08, "lw": 0}
"""The shading of a plot's bad region (collision, limit violated, over a limit)."""


def _legend_outside(ax, handles: list | None = None) -> None:
    """The legend to the right of `ax`, where it hides no curve."""
    ax.legend(handles=handles, loc="upper left", bbox_to_anchor=(1.01, 1.0), frameon=False)


def _shade(ax, low: float | None, high: float | None, label: str) -> None:
    """Shade the band `low`..`high` of `ax` (None: the axis's edge) as bad, labelled `label`,
    where it is in view; the limits stay as they were."""
    bottom, top = ax.get_ylim()
    low, high = bottom if low is None else low, top if high is None else high
    if low < high:
        ax.axhspan(low, high, label=label, **_BAD)
    ax.set_ylim(bottom, top)


def _units(results: Sequence[CaseResult], rad: str, m: str) -> str:
    """The unit of a joint axis: ``(rad)``, or ``(rad; m for prismatic joints)`` when a case
    has a prismatic joint (`CaseResult.joint_units`)."""
    prismatic = any("m" in r.joint_units for r in results)
    return f"({rad}; {m} for prismatic joints)" if prismatic else f"({rad})"


def _over_time(
    results: Sequence[CaseResult],
    values: Sequence[np.ndarray],
    ylabel: str,
    title: str,
    below_zero: str | None = None,
) -> Figure:
    """One curve per case against time, a dashed zero line; with `below_zero`, the band below
    zero is shaded as bad and named so in the legend."""
    fig, ax = plt.subplots(figsize=(7, 4))
    for result, y in zip(results, values, strict=True):
        ax.plot(result.record.t, y, label=result.case)
    ax.axhline(0.0, color="k", lw=0.8, ls="--")
    if below_zero is not None:
        _shade(ax, None, 0.0, below_zero)
    ax.set_xlabel("time (s)")
    ax.set_ylabel(ylabel)
    ax.set_title(title)
    ax.grid(alpha=0.3)
    _legend_outside(ax)
    return fig


def plot_obstacle_distance(results: Sequence[CaseResult], path: str | Path) -> Path:
    """Minimum distance over all watched pairs against time, one curve per case (paper Fig. 3).

    The watched pairs are arm against arm and arm against world obstacles (`Proximity`).
    """
    fig = _over_time(
        results,
        [r.record.min_distance for r in results],
        "smallest distance of any watched pair (m)",
        "Distance between the arms and to obstacles",
        below_zero="in contact (<= 0)",
    )
    return _save(fig, Path(path))


def plot_joint_limit_distance(results: Sequence[CaseResult], path: str | Path) -> Path:
    """Smallest joint-limit margin against time, one curve per case (paper Fig. 4).

    Each curve's lowest point is marked and named by its joint.
    """
    margins = [r.joint_margin.min(axis=1) for r in results]
    fig = _over_time(
        results,
        margins,
        "smallest distance of any joint to its limit " + _units(results, "rad", "m"),
        "Distance to joint limits",
        below_zero="limit violated (< 0)",
    )
    ax = fig.axes[0]
    curves = ax.get_lines()[: len(results)]  # the cases' curves come first
    for result, margin, line in zip(results, margins, curves, strict=True):
        k = int(np.argmin(margin))
        i = int(np.argmin(result.joint_margin[k]))
        joint = result.joint_names[i]
        if result.joint_units and result.joint_units[i] == "m":
            joint += " (m)"
        t = result.record.t[k]
        ax.plot(t, margin[k], "o", ms=4, color=line.get_color())
        ax.annotate(
            joint,
            (t, margin[k]),
            xytext=(3, 5),
            textcoords="offset points",
            fontsize=8,
            color=line.get_color(),
        )
    handles, _ = ax.get_legend_handles_labels()
    marker = Line2D([], [], ls="", marker="o", ms=4, color="0.4", label="lowest, and its joint")
    _legend_outside(ax, [*handles, marker])
    return _save(fig, Path(path))


def plot_joint_speed(
    results: Sequence[CaseResult],
    path: str | Path,
    velocity_limit: np.ndarray | Sequence[np.ndarray] | None = None,
) -> Path:
    """``||qdot||`` against time, one curve per case, on a log scale (spikes span decades).

    With `velocity_limit` (one array per joint, e.g. ``system.velocity_limit``, shared by every
    case; or a list of such arrays, one per case, for cases that differ in joints), the largest
    limit is drawn as a dashed line, and a second panel shows ``max_i |qdot_i| /
    velocity_limit_i`` of each case on its own joints (above the dashed 1, shaded: some joint is
    over its limit).
    """
    limits: list[np.ndarray] | None = None
    if isinstance(velocity_limit, np.ndarray):
        limits = [velocity_limit] * len(results)
    elif velocity_limit is not None:
        limits = [np.asarray(v, dtype=float) for v in velocity_limit]
    panels = 1 if limits is None else 2
    fig, axes = plt.subplots(panels, 1, figsize=(7, 3.2 * panels + 0.8), sharex=True, squeeze=False)
    top = axes[0, 0]
    floor = 1e-3  # the rest states' round-off speeds would swamp the scale
    for result in results:
        speed = np.linalg.norm(result.record.qdot, axis=1)
        top.plot(result.record.t, np.maximum(speed, floor), label=result.case)
    top.set_yscale("log")
    top.set_ylim(bottom=floor)  # speeds below the floor (a run from rest) sit on the axis
    top.set_ylabel(r"$\|\dot q\|$ " + _units(results, "rad/s", "m/s"))
    top.set_title("Joint speed")
    if limits is not None:
        largest = max(float(np.max(limit)) for limit in limits)
        top.axhline(largest, color="k", lw=0.8, ls="--", label="largest joint velocity limit")
        bottom = axes[1, 0]
        for result, limit in zip(results, limits, strict=True):
            bottom.plot(result.record.t, (np.abs(result.record.qdot) / limit).max(axis=1))
        bottom.axhline(1.0, color="k", lw=0.8, ls="--")
        bottom.set_yscale("log")
        bottom.set_ylim(bottom=1e-3)
        _shade(bottom, 1.0, None, "over a limit")
        bottom.set_ylabel("fastest joint's speed\nas a fraction of its limit")
        bottom.grid(alpha=0.3)
        _legend_outside(bottom)
    axes[-1, 0].set_xlabel("time (s)")
    top.grid(alpha=0.3)
    _legend_outside(top)
    return _save(fig, Path(path))


_CONTACT_COLOUR = "red"
_OBSTACLE_COLOUR, _OBSTACLE_ALPHA = "dimgray", 0.45  # see-through: arms behind stay visible
_HAND_AXIS_COLOURS = ("darkred", "green", "navy")
"""The hand frames' x, y, z axes: the usual red, green, blue, darker than the contact red."""
_VIEW = (20.0, -70.0)
"""Elevation and azimuth (degrees) of the snapshots' camera."""
_LIGHT = np.array([0.3, -0.5, 0.8]) / np.linalg.norm([0.3, -0.5, 0.8])
"""Direction towards the light that shades the capsules (world frame, from above and in front)."""


def capsule_mesh(
    a: np.ndarray, b: np.ndarray, radius: float, around: int = 12, arc: int = 3
) -> tuple[np.ndarray, np.ndarray]:
    """Quadrilaterals covering the surface of the capsule of segment ``a``-``b`` and `radius`.

    The capsule's profile (a half circle at ``a``, the straight side, a half circle at ``b``)
    revolved `around` times about the segment, with `arc` steps per quarter circle. A zero-length
    segment gives a sphere. Returns the ``(M, 4, 3)`` corners and the ``(M, 3)`` unit outward
    normals at the faces' centres (for shading).
    """
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    length = float(np.linalg.norm(b - a))
    axis = (b - a) / length if length > 1e-12 else np.array([0.0, 0.0, 1.0])
    e1 = np.cross(axis, [1.0, 0.0, 0.0] if abs(axis[0]) < 0.9 else [0.0, 1.0, 0.0])
    e1 /= np.linalg.norm(e1)
    e2 = np.cross(axis, e1)
    # Profile: elevation phi from -pi/2 (the pole beyond a) to pi/2 (the pole beyond b); the
    # ring at phi = 0 appears twice, at a and at b, and the band between them is the side.
    quarter = np.linspace(0.0, np.pi / 2, arc + 1)
    phi = np.concatenate([quarter - np.pi / 2, quarter])
    centre = np.concatenate([np.zeros(arc + 1), np.full(arc + 1, length)])
    theta = np.linspace(0.0, 2 * np.pi, around + 1)

    def surface(phi_, centre_, theta_):
        radial = np.cos(theta_)[..., None] * e1 + np.sin(theta_)[..., None] * e2
        normal = np.cos(phi_)[..., None] * radial + np.sin(phi_)[..., None] * axis
        return a + centre_[..., None] * axis + radius * normal, normal

    P, TH = np.meshgrid(np.arange(len(phi)), theta, indexing="ij")
    points, _ = surface(phi[P], centre[P], TH)
    quads = np.stack(
        [points[:-1, :-1], points[1:, :-1], points[1:, 1:], points[:-1, 1:]], axis=2
    ).reshape(-1, 4, 3)
    # Face centres' normals: mid-elevation (the side band, phi 0 to 0, is radial) and mid-angle.
    mid_phi = 0.5 * (phi[:-1] + phi[1:])
    mid_centre = 0.5 * (centre[:-1] + centre[1:])
    mid_theta = 0.5 * (theta[:-1] + theta[1:])
    MP, MT = np.meshgrid(np.arange(len(mid_phi)), mid_theta, indexing="ij")
    _, normals = surface(mid_phi[MP], mid_centre[MP], MT)
    return quads, normals.reshape(-1, 3)


def _box_mesh(box: Box) -> tuple[np.ndarray, np.ndarray]:
    """The six faces of `box` as ``(6, 4, 3)`` corners and ``(6, 3)`` outward normals."""
    quads, normals = [], []
    square = np.array([[-1, -1], [1, -1], [1, 1], [-1, 1]], dtype=float)
    for k in range(3):
        i, j = (k + 1) % 3, (k + 2) % 3
        for sign in (-1.0, 1.0):
            local = np.zeros((4, 3))
            local[:, k], local[:, i], local[:, j] = sign, square[:, 0], square[:, 1]
            quads.append((box.rotation @ (local * box.half_extents).T).T + box.center)
            normals.append(sign * box.rotation[:, k])
    return np.array(quads), np.array(normals)


def _shaded(colour: str, normals: np.ndarray, alpha: float) -> np.ndarray:
    """One RGBA per face: `colour` lit by `_LIGHT` (Lambert, with ambient light)."""
    rgb = np.array(matplotlib.colors.to_rgb(colour))
    light = 0.45 + 0.55 * np.clip(normals @ _LIGHT, 0.0, 1.0)
    return np.column_stack([light[:, None] * rgb, np.full(len(normals), alpha)])


def plot_joint_acceleration(results: Sequence[CaseResult], path: str | Path) -> Path:
    """The commands' largest ``|qddot_i|`` against time (top) and the largest
    ``|qddot_i| / a_max_i`` (bottom; above the dashed 1 a robot rejects the command), one curve
    per case, from rest (`coopik.Record.joint_acceleration`); log scales."""
    fig, (top, bottom) = plt.subplots(2, 1, figsize=(7, 7.2), sharex=True)
    for result in results:
        record = result.record
        qddot = np.abs(record.joint_acceleration)
        t = record.t[: record.steps]
        # values below each axis' floor (at rest) sit on the axis: a log scale has no zero
        top.plot(t, np.maximum(qddot.max(axis=1, initial=0.0), 1e-3), label=result.case)
        if result.acceleration_limit is not None:
            ratio = (qddot / result.acceleration_limit).max(axis=1, initial=0.0)
            bottom.plot(t, np.maximum(ratio, 1e-4))
    for ax in (top, bottom):
        ax.set_yscale("log")
        ax.grid(alpha=0.3)
    top.set_ylim(bottom=1e-3)
    top.set_ylabel("max |qddot_i| " + _units(results, "rad/s^2", "m/s^2"))
    top.set_title("Joint acceleration of the commands")
    top.legend()
    bottom.axhline(1.0, color="k", lw=0.8, ls="--")
    bottom.set_ylim(bottom=1e-4)
    bottom.set_ylabel("max |qddot_i| / a_max_i")
    bottom.set_xlabel("time (s)")
    return _save(fig, Path(path))


def _draw_state(ax, proximity: Proximity, q: np.ndarray) -> np.ndarray:
    """Draw the capsules of both arms (by arm colour, red in contact), the obstacles, the
    closest pair and the hand frames at `q`; return the drawn points, for common axis limits.

    All surfaces go into one collection, so that matplotlib orders their faces by depth
    together (separate collections are ordered whole, and hide each other wrongly).
    """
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
    quads, colours = [], []
    for s, sensor in enumerate(proximity.sensors):
        colour = (
            _CONTACT_COLOUR if sensor.link in touching else ARM_COLOURS[system.arm_of(sensor.link)]
        )
        faces, normals = capsule_mesh(a0[s], a1[s], sensor.radius)
        quads.append(faces)
        colours.append(_shaded(colour, normals, 1.0))
    for name, obstacle in proximity.obstacles.items():
        if isinstance(obstacle, Box):
            faces, normals = _box_mesh(obstacle)
        elif isinstance(obstacle, Sphere):
            faces, normals = capsule_mesh(obstacle.center, obstacle.center, obstacle.radius)
        else:
            faces, normals = capsule_mesh(obstacle.a, obstacle.b, obstacle.radius)
        colour = _CONTACT_COLOUR if name in touching else _OBSTACLE_COLOUR
        quads.append(faces)
        colours.append(_shaded(colour, normals, _OBSTACLE_ALPHA))
    faces = np.concatenate(quads)
    ax.add_collection3d(
        Poly3DCollection(faces, facecolors=np.concatenate(colours), edgecolors="none")
    )
    # Drawn after the surfaces and never hidden by them (computed_zorder off): the lines say
    # where the closest pair is and how the hands are turned, which is why the panel is there.
    ax.computed_zorder = False
    if pairs.distance.size:
        k = int(np.argmin(pairs.distance))
        ax.plot(*np.stack([pairs.point_a[k], pairs.point_b[k]]).T, "k:", lw=1.5, marker=".")
    for T in system.hand_poses():
        for axis, colour in zip(range(3), _HAND_AXIS_COLOURS, strict=True):
            ax.plot(*np.stack([T[:3, 3], T[:3, 3] + 0.1 * T[:3, axis]]).T, color=colour, lw=1.5)
    return faces.reshape(-1, 3)


def _snapshot_legend(proximity: Proximity) -> list:
    """Legend entries of the snapshots: the arms, contact, obstacles, closest pair, hand axes."""
    hands = proximity.system.hands
    entries = [Patch(color=ARM_COLOURS[k], label=f"arm {k} ({hands[k - 1]})") for k in (1, 2)]
    if any(proximity.system.arm_of(sensor.link) == 0 for sensor in proximity.sensors):
        entries.append(Patch(color=ARM_COLOURS[0], label="moved by both arms or neither"))
    entries.append(Patch(color=_CONTACT_COLOUR, label="in contact (distance <= 0)"))
    if proximity.obstacles:
        entries.append(Patch(color=_OBSTACLE_COLOUR, alpha=_OBSTACLE_ALPHA, label="obstacle"))
    entries.append(Line2D([], [], color="k", ls=":", marker=".", label="closest pair"))
    entries.extend(
        Line2D([], [], color=c, lw=1.5, label=f"hand {axis} axis")
        for axis, c in zip("xyz", _HAND_AXIS_COLOURS, strict=True)
    )
    return entries


def snapshot_figure(
    results: Sequence[CaseResult],
    proximities: Sequence[Proximity],
    times: Sequence[float] | None = None,
) -> Figure:
    """The two arms drawn in 3D at a few instants, one row per case (paper Fig. 2).

    Link capsules are drawn as shaded capsules, blue for arm 1 and orange for arm 2, red while
    in contact; the dotted segment joins the closest pair's witness points. Default instants:
    the start, the moment the first case comes closest to collision, and the end (two panels
    when the closest moment is the start or the end).
    """
    if times is None:
        first = results[0].record
        instants = (0, int(np.argmin(first.min_distance)), len(first.t) - 1)
        times = [float(first.t[k]) for k in sorted(set(instants))]
    rows, cols = len(results), len(times)
    legend = _snapshot_legend(proximities[0])
    columns = min(4, cols + 1)
    band = LEGEND_ROW_IN * -(-len(legend) // columns)  # the legend's rows
    fig = plt.figure(figsize=(3.6 * cols, 3.4 * rows + band))
    axes, drawn = [], []
    for i, (result, proximity) in enumerate(zip(results, proximities, strict=True)):
        record = result.record
        for j, t in enumerate(times):
            k = int(np.argmin(np.abs(record.t - t)))
            ax = fig.add_subplot(rows, cols, i * cols + j + 1, projection="3d")
            ax.view_init(elev=_VIEW[0], azim=_VIEW[1])
            drawn.append(_draw_state(ax, proximity, record.q[k]))
            ax.set_title(
                f"{result.case}, t = {record.t[k]:.2f} s\n"
                f"min distance {record.min_distance[k] * 100:.1f} cm",
                fontsize=9,
            )
            axes.append(ax)
    _common_cube(axes, np.vstack(drawn))
    _snapshot_margins(fig, band)
    fig.legend(
        handles=legend,
        loc="upper center",
        ncol=columns,
        fontsize=8,
        frameon=False,
    )
    return fig


SNAPSHOT_MARGINS_IN = {"left": 0.0, "right": 0.25, "bottom": 0.5, "top": 0.45}
"""The snapshots' margins (inches) around the panels: the first titles above (the legend's band
comes on top of that), the x labels below, the z labels right. Fixed rather than measured
(``tight_layout``, a tight bounding box): measuring them lays out every 3D panel's ticks
again, about half the figure's time."""
LEGEND_ROW_IN = 0.3
"""The height of one row of the snapshots' legend (inches, at its font size 8)."""


def _snapshot_margins(fig: Figure, band: float) -> None:
    """Place the snapshot panels within `SNAPSHOT_MARGINS_IN` under the legend's `band`
    (inches), 0.38 of a panel's height apart (its two-line title) and 0.08 of its width."""
    width, height = fig.get_figwidth(), fig.get_figheight()
    m = SNAPSHOT_MARGINS_IN
    fig.subplots_adjust(
        left=m["left"] / width,
        right=1 - m["right"] / width,
        bottom=m["bottom"] / height,
        top=1 - (m["top"] + band) / height,
        wspace=0.08,
        hspace=0.38,
    )


def plot_snapshots(
    results: Sequence[CaseResult],
    proximities: Sequence[Proximity],
    path: str | Path,
    times: Sequence[float] | None = None,
) -> Path:
    """Write `snapshot_figure` to `path`."""
    return _save(snapshot_figure(results, proximities, times), Path(path), tight=False)


def _common_cube(axes: list, points: np.ndarray) -> None:
    """The same equal-scale cube on every panel, so the snapshots compare at a glance."""
    low, high = points.min(axis=0), points.max(axis=0)
    centre, half = (low + high) / 2, (high - low).max() / 2 + 0.02
    for ax in axes:
        ax.set_xlim3d(centre[0] - half, centre[0] + half)
        ax.set_ylim3d(centre[1] - half, centre[1] + half)
        ax.set_zlim3d(centre[2] - half, centre[2] + half)
        ax.set_box_aspect((1, 1, 1), zoom=1.2)
        for axis, name in zip((ax.xaxis, ax.yaxis, ax.zaxis), "xyz", strict=True):
            axis.set_major_locator(MaxNLocator(4))
            axis.set_label_text(f"{name} (m)", fontsize=8)
            axis.labelpad = -4
        ax.tick_params(labelsize=7, pad=-2)
