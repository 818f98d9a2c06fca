"""A run as an MCAP log with ROS 2 message types, for Foxglove, PlotJuggler and rosbag2.

`write_mcap` writes one case's run (its recorded ``t``, ``q``, ``qdot``) to ``run.mcap``:

- ``/arm1/joint_states``, ``/arm2/joint_states`` (``sensor_msgs/msg/JointState``): every
  recorded state, each arm's joints by their URDF names, ``position`` (rad, m) and ``velocity``
  (the command ``qdot`` of the step starting there); joints shared by both arms (a torso) on
  ``/torso/joint_states``;
- ``/tf`` (``tf2_msgs/msg/TFMessage``): every recorded state, ``world`` -> each hand frame,
  and the primary task's target: hand 1 -> ``<hand 2>_target`` (hand 2's desired pose in hand
  1's frame) in cooperative mode, ``world`` -> ``<hand k>_target`` in independent mode;
- ``/tf_static`` (once): ``world`` -> each arm's root link (its base placement) and, with a
  held object, hand 1 -> ``object`` (the grasp, rigid in hand 1's frame);
- ``/capsules`` (``visualization_msgs/msg/MarkerArray``): the watched capsules in the world
  frame, each a ``CYLINDER`` (id ``2 i``) and a two-point ``SPHERE_LIST`` for its caps
  (id ``2 i + 1``), namespace ``capsules``, coloured by arm; at most `MARKER_RATE` times a
  second of run time (every recorded state of a slower run), plus the last state;
- ``/obstacles`` (``MarkerArray``, once): the world obstacles, namespace ``obstacles``.

Time: a message's log time, publish time and header stamp are the run's ``t`` counted from
the Unix epoch (``t = 0`` is 1970-01-01T00:00:00Z), so the same run writes the same file.
"""

from __future__ import annotations

import os
import secrets
from collections.abc import Callable, Iterable, Iterator, Sequence
from contextlib import contextmanager
from pathlib import Path
from typing import IO, Any

import numpy as np
from mcap.well_known import MessageEncoding, Profile, SchemaEncoding
from mcap.writer import Writer
from numpy.typing import ArrayLike, NDArray
from scipy.spatial.transform import Rotation

from .. import __version__
from ..geometry import Box, Capsule, Sphere
from ..results import follow_umask
from ..scenario import Case
from ..tasks import IndependentTask, RelativeTask
from . import MCAP_FILE
from .cdr import Marker, joint_states, marker_arrays, tf_messages
from .ros2_msgs import datatype, schema_text

Array = NDArray[np.float64]

WORLD_FRAME = "world"
"""The fixed frame of the log's transforms and markers."""
MARKER_RATE = 30.0
"""The capsule markers' highest rate (Hz of run time): a viewer draws no faster, and the
markers are most of the file (about 530 bytes a capsule before compression)."""

CYLINDER, SPHERE_LIST, SPHERE, CUBE = 3, 7, 2, 1
"""``visualization_msgs/Marker`` types."""
ALPHA = 0.6
ARM_COLOURS = {
    0: (0.5, 0.5, 0.5, ALPHA),
    1: (0.12, 0.47, 0.71, ALPHA),
    2: (1.0, 0.5, 0.05, ALPHA),
}
"""RGBA per arm (0: moved by both, a torso), as the replay page draws them."""
OBSTACLE_COLOUR = (0.55, 0.55, 0.55, ALPHA)

JOINT_TOPICS = {1: "/arm1/joint_states", 2: "/arm2/joint_states", 0: "/torso/joint_states"}
"""The JointState topic of each arm's joints (0: the joints both arms share)."""
JOINT_STATE = "sensor_msgs/JointState"
TF_MESSAGE = "tf2_msgs/TFMessage"
MARKER_ARRAY = "visualization_msgs/MarkerArray"
_IDENTITY = (0.0, 0.0, 0.0, 1.0)


def nanoseconds(t: Array) -> NDArray[np.int64]:
    """Run times (s) as log times: integer nanoseconds from the Unix epoch."""
    return np.rint(np.asarray(t, dtype=float) * 1e9).astype(np.int64)


def marker_states(t: Array, rate: float = MARKER_RATE) -> NDArray[np.int64]:
    """The recorded states that get capsule markers: every ``round(1 / (rate dt))``-th from
    the first (every state when ``dt >= 1 / rate``), plus the last."""
    t = np.asarray(t, dtype=float)
    spacing = np.diff(t)
    dt = float(np.median(spacing)) if spacing.size else 0.0
    every = max(1, round(1.0 / (rate * dt))) if dt > 0 else 1
    return np.unique(np.append(np.arange(0, len(t), every), len(t) - 1))


def quaternions(R: Array) -> Array:
    """Rotation matrices (..., 3, 3) as quaternions (..., 4) ``[x, y, z, w]``."""
    R = np.asarray(R, dtype=float)
    return Rotation.from_matrix(R.reshape(-1, 3, 3)).as_quat().reshape(*R.shape[:-2], 4)


def capsule_poses(a: Array, b: Array, radius: Array) -> tuple[Array, Array, Array]:
    """Capsules from `a` to `b` (..., n, 3) as `capsule_markers` draws them: per capsule
    the cylinder's then the caps' pose (..., 2 n, 7) and scale (..., 2 n, 3), and the caps'
    points (..., n, 6). The cylinder's z axis turns onto the capsule's by the shortest turn."""
    axis = b - a
    length = np.linalg.norm(axis, axis=-1)
    u = axis / np.where(length > 0, length, 1.0)[..., None]
    quat = np.stack([-u[..., 1], u[..., 0], np.zeros_like(length), 1.0 + u[..., 2]], axis=-1)
    quat[u[..., 2] < -1.0 + 1e-12] = (1.0, 0.0, 0.0, 0.0)  # straight down: half a turn about x
    quat[length == 0] = _IDENTITY
    quat /= np.linalg.norm(quat, axis=-1, keepdims=True)
    d = np.broadcast_to(2.0 * np.asarray(radius, dtype=float), length.shape)
    body = np.concatenate([(a + b) / 2, quat], axis=-1)
    caps = np.broadcast_to(np.array([0.0, 0.0, 0.0, *_IDENTITY]), body.shape)
    pose = np.stack([body, caps], axis=-2).reshape(*length.shape[:-1], -1, 7)
    scale = np.stack(
        [np.stack([d, d, length], axis=-1), np.stack([d, d, d], axis=-1)], axis=-2
    ).reshape(*length.shape[:-1], -1, 3)
    return pose, scale, np.concatenate([a, b], axis=-1)


def capsule_markers(
    space: str, colours: Sequence[tuple[float, float, float, float]], first: int = 0
) -> list[Marker]:
    """Two markers per capsule, from id `first` on: a ``CYLINDER`` along its axis (id
    ``2 i``) and a ``SPHERE_LIST`` of its two caps (id ``2 i + 1``), in the world frame."""
    out = []
    for i, colour in enumerate(colours):
        ident = first + 2 * i
        out.append(Marker(WORLD_FRAME, space, ident, CYLINDER, colour))
        out.append(Marker(WORLD_FRAME, space, ident + 1, SPHERE_LIST, colour, points=2))
    return out


def obstacle_markers(case: Case) -> tuple[list[Marker], Array, Array, Array]:
    """The world obstacles as markers (a ``SPHERE``, a capsule as `capsule_markers`, a
    ``CUBE``), with their poses (markers, 7), scales (markers, 3) and points (capsules, 6)."""
    markers: list[Marker] = []
    poses, scales, points = [], [], []
    for o in case.proximity().obstacles.values():
        ident = len(markers)
        if isinstance(o, Capsule):
            pose, scale, caps = capsule_poses(o.a[None], o.b[None], np.array([o.radius]))
            markers += capsule_markers("obstacles", [OBSTACLE_COLOUR], ident)
            poses += list(pose)
            scales += list(scale)
            points += list(caps)
            continue
        if isinstance(o, Sphere):
            kind, quat, scale = SPHERE, _IDENTITY, np.full(3, 2.0 * o.radius)
        elif isinstance(o, Box):
            kind, quat, scale = CUBE, quaternions(o.rotation), 2.0 * o.half_extents
        else:
            continue
        markers.append(Marker(WORLD_FRAME, "obstacles", ident, kind, OBSTACLE_COLOUR))
        poses.append(np.concatenate([o.center, quat]))
        scales.append(scale)
    return markers, np.array(poses), np.array(scales), np.array(points).reshape(-1, 6)


def target_frames(case: Case) -> list[tuple[str, str, Callable[[float], Any]]]:
    """The primary task's targets as ``(parent, child, t -> (pose, ...))``: hand 1 ->
    ``<hand 2>_target`` (cooperative), or ``world`` -> ``<hand k>_target`` (independent)."""
    primary = case.primary()
    hands = case.system.hands
    if isinstance(primary, RelativeTask):
        return [(hands[0], f"{hands[1]}_target", primary.target)]
    if isinstance(primary, IndependentTask):
        return [
            (WORLD_FRAME, f"{hands[0]}_target", primary.hand1.target),
            (WORLD_FRAME, f"{hands[1]}_target", primary.hand2.target),
        ]
    return []


def static_frames(case: Case) -> tuple[list[tuple[str, str]], Array]:
    """``world`` -> each root link of the model (the base placements) and, with a held
    object, hand 1 -> ``object`` (its grasp): the ``(parent, child)`` pairs and the poses."""
    frames, poses = [], []
    for frame in case.system.model.frames:
        if frame.parentJoint == 0 and frame.name not in ("universe", WORLD_FRAME):
            frames.append((WORLD_FRAME, frame.name))
            poses.append(frame.placement.homogeneous)
    held = case.held_object()
    if held is not None:
        frames.append((case.system.hands[0], "object"))
        poses.append(held.grasp1)
    return frames, np.array(poses).reshape(-1, 4, 4)


def _check_run(case: Case, t: Array, q: Array, qdot: Array) -> None:
    """A ValueError when the arrays are not one run of `case`'s system."""
    n, nq = len(t), case.system.nq
    if n == 0:
        raise ValueError(f"case {case.name!r}: the run recorded no state")
    for name, x in (("q", q), ("qdot", qdot)):
        if x.shape != (n, nq):
            raise ValueError(
                f"case {case.name!r}: {name} has shape {x.shape}, expected {(n, nq)} "
                f"({n} states of {nq} joints)"
            )


def _tf(ns: ArrayLike, frames: Sequence[tuple[str, str]], H: Array) -> NDArray[np.uint8]:
    """`tf_messages` of poses `H` (rows, frames, 4, 4)."""
    return tf_messages(ns, frames, H[..., :3, 3], quaternions(H[..., :3, :3]))


def topics(
    case: Case, t: Array, q: Array, qdot: Array, rate: float = MARKER_RATE
) -> list[tuple[str, str, NDArray[np.int64], NDArray[np.uint8]]]:
    """Every topic of the log of one run of `case`: ``(topic, type, the states it has a
    message at, the messages, one a row)``."""
    t, q, qdot = (np.asarray(x, dtype=float) for x in (t, q, qdot))
    _check_run(case, t, q, qdot)
    system = case.system
    proximity = case.proximity()
    ns = nanoseconds(t)
    every = np.arange(len(t))
    first = every[:1]
    out = []

    frames, H = static_frames(case)
    out.append(("/tf_static", TF_MESSAGE, first, _tf(ns[:1], frames, H[None])))
    markers, pose, scale, points = obstacle_markers(case)
    if markers:
        arrays = marker_arrays(ns[:1], markers, pose[None], scale[None], points[None])
        out.append(("/obstacles", MARKER_ARRAY, first, arrays))

    for arm, topic in JOINT_TOPICS.items():
        idx = np.flatnonzero(system.joint_arm == arm)
        if idx.size:
            names = [system.joint_names[j] for j in idx]
            messages = joint_states(ns, names, q[:, idx], qdot[:, idx])
            out.append((topic, JOINT_STATE, every, messages))

    marked = marker_states(t, rate)
    hands = np.empty((len(t), 2, 4, 4))
    a0, a1 = (np.empty((len(marked), len(proximity.sensors), 3)) for _ in range(2))
    row = 0
    for k in range(len(t)):
        system.update(q[k])
        hands[k] = system.hand_poses()
        if row < len(marked) and marked[row] == k:
            a0[row], a1[row] = proximity.sensor_segments()
            row += 1
    targets = target_frames(case)
    goals = [np.array([target(tk)[0] for tk in t.tolist()]) for _, _, target in targets]
    frames = [(WORLD_FRAME, system.hands[0]), (WORLD_FRAME, system.hands[1])]
    frames += [(parent, child) for parent, child, _ in targets]
    poses = np.stack([hands[:, 0], hands[:, 1], *goals], axis=1)
    out.append(("/tf", TF_MESSAGE, every, _tf(ns, frames, poses)))

    sensors = proximity.sensors
    if sensors:
        colours = [ARM_COLOURS.get(system.arm_of(s.link), ARM_COLOURS[0]) for s in sensors]
        pose, scale, points = capsule_poses(a0, a1, np.array([s.radius for s in sensors]))
        arrays = marker_arrays(
            ns[marked], capsule_markers("capsules", colours), pose, scale, points
        )
        out.append(("/capsules", MARKER_ARRAY, marked, arrays))
    return out


def write_log(
    output: IO[bytes], case: Case, t: Array, q: Array, qdot: Array, rate: float = MARKER_RATE
) -> None:
    """Write the MCAP log of one run of `case` (states `t`, `q`, commands `qdot`) to
    `output`, a binary stream, in time order (see the module's docstring for what it holds)."""
    streams = topics(case, t, q, qdot, rate)
    ns = nanoseconds(np.asarray(t, dtype=float)).tolist()
    writer = Writer(output)
    writer.start(profile=Profile.ROS2, library=f"coopik {__version__}")
    schemas = {
        kind: writer.register_schema(
            datatype(kind), SchemaEncoding.ROS2, schema_text(kind).encode()
        )
        for kind in {kind for _, kind, _, _ in streams}
    }
    channels = [
        writer.register_channel(topic, MessageEncoding.CDR, schemas[kind])
        for topic, kind, _, _ in streams
    ]
    at = [{k: row for row, k in enumerate(states.tolist())} for _, _, states, _ in streams]
    for k, stamp in enumerate(ns):
        for channel, rows, (_, _, _, messages) in zip(channels, at, streams, strict=True):
            row = rows.get(k)
            if row is not None:
                data = messages[row].tobytes()
                writer.add_message(
                    channel, log_time=stamp, data=data, publish_time=stamp, sequence=row
                )
    writer.finish()


@contextmanager
def _atomic(path: Path) -> Iterator[IO[bytes]]:
    """A binary file written beside `path` and renamed into place once the block ends
    (removed when it raises); the umask's permissions."""
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.{secrets.token_hex(6)}.tmp")
    try:
        with open(tmp, "xb") as f:
            yield f
        follow_umask(tmp)
        os.replace(tmp, path)
    finally:
        tmp.unlink(missing_ok=True)


def write_mcap(
    path: str | Path, case: Case, t: Array, q: Array, qdot: Array, rate: float = MARKER_RATE
) -> Path:
    """Write the MCAP log of one run of `case` to `path` (atomically); returns `path`."""
    path = Path(path)
    with _atomic(path) as f:
        write_log(f, case, t, q, qdot, rate)
    return path


def write_mcaps(
    runs: Iterable[tuple[Case, Array, Array, Array, Path]],
    checkpoint: Callable[[], None] | None = None,
) -> list[Path]:
    """Write ``folder/run.mcap`` (`MCAP_FILE`) for each ``(case, t, q, qdot, folder)``;
    returns the paths. Every run is checked before the first file; `checkpoint` is called
    after each file (``coopik run``'s interrupt check)."""
    runs = list(runs)
    for case, t, q, qdot, _ in runs:
        _check_run(case, *(np.asarray(x, dtype=float) for x in (t, q, qdot)))
    out = []
    for case, t, q, qdot, folder in runs:
        out.append(write_mcap(Path(folder) / MCAP_FILE, case, t, q, qdot))
        if checkpoint is not None:
            checkpoint()
    return out
