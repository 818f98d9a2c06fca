"""ROS 2 messages in CDR, the ``cdr`` message encoding of MCAP's ``ros2`` profile, a whole
topic at a time.

`mcap_ros2`'s writer encodes each message field by field through its generic, schema-driven
encoder: about 50 ms for one state's 38 capsule markers on a loaded 2-core machine, more than
the control step it logs. A run's messages on one topic share one shape (the same frames,
names and counts; only times and numbers change), so a `Layout` encodes that shape once, with
the changing fields as named slots, and `Layout.render` writes the numbers of every message
into a copy of it per row in a few numpy assignments. Little-endian CDR: a 4-byte
encapsulation header, then the fields in definition order (`coopik.export.ros2_msgs`), each
primitive aligned to its size from the body's start. The tests decode every message back with
`mcap_ros2`'s decoder and compare the bytes with its encoder's.
"""

from __future__ import annotations

import struct
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

HEADER = b"\x00\x01\x00\x00"
"""The encapsulation header: CDR, little-endian, no options."""

_DTYPES = {"?": "?", "B": "u1", "i": "<i4", "I": "<u4", "f": "<f4", "d": "<f8"}
STAMP = ("sec", "nanosec")
"""The slots of every header's stamp (``builtin_interfaces/Time``)."""


class Layout:
    """One message shape's CDR body, with named slots for the values that change."""

    def __init__(self) -> None:
        self.body = bytearray()
        #: per slot name, each place it occurs: ``(byte offset, struct code, count)``.
        self.slots: dict[str, list[tuple[int, str, int]]] = {}

    def put(self, code: str, *values: float | int | bool, slot: str | None = None) -> Layout:
        """Primitives of one `struct` code (``? B i I f d``), aligned to their size; a
        `slot` names them for `render` (`values` are then placeholders)."""
        size = struct.calcsize(code)
        self.body += bytes(-len(self.body) % size)
        if slot is not None:
            self.slots.setdefault(slot, []).append((len(self.body), code, len(values)))
        self.body += struct.pack(f"<{len(values)}{code}", *values)
        return self

    def string(self, text: str) -> Layout:
        """A ``string``: its byte length with the terminating NUL, the bytes, the NUL."""
        data = text.encode("utf-8") + b"\0"
        self.put("I", len(data))
        self.body += data
        return self

    def strings(self, texts: Sequence[str]) -> Layout:
        """A ``string[]``: the count, then each string."""
        self.put("I", len(texts))
        for text in texts:
            self.string(text)
        return self

    def array(self, code: str, count: int, slot: str | None = None) -> Layout:
        """An unbounded array of `count` primitives (``float64[]``: code ``d``), a `slot`."""
        self.put("I", count)
        if count:
            self.put(code, *([0] * count), slot=slot)
        return self

    def header(self, frame_id: str) -> Layout:
        """A ``std_msgs/Header``: the stamp (slots `STAMP`), then `frame_id`."""
        return self.put("i", 0, slot=STAMP[0]).put("I", 0, slot=STAMP[1]).string(frame_id)

    def render(self, rows: int, **values: ArrayLike) -> NDArray[np.uint8]:
        """`rows` encoded messages (one a row, encapsulation header first): each slot's
        values broadcast to ``(rows, occurrences, count)``; slots not given keep the layout's
        placeholders."""
        out = np.tile(np.frombuffer(HEADER + bytes(self.body), np.uint8), (rows, 1))
        for name, given in values.items():
            places = self.slots.get(name, [])
            if not places:
                continue
            code, count = places[0][1], places[0][2]
            typed = np.broadcast_to(
                np.asarray(given).astype(_DTYPES[code]), (rows, len(places), count)
            )
            raw = np.ascontiguousarray(typed).view(np.uint8).reshape(rows, len(places), -1)
            for j, (offset, _, _) in enumerate(places):
                start = len(HEADER) + offset
                out[:, start : start + raw.shape[2]] = raw[:, j]
        return out


def stamps(ns: ArrayLike) -> dict[str, NDArray[np.int64]]:
    """The `STAMP` slot values (rows, 1, 1) of times in nanoseconds."""
    ns = np.asarray(ns, dtype=np.int64).reshape(-1, 1, 1)
    return {STAMP[0]: ns // 1_000_000_000, STAMP[1]: ns % 1_000_000_000}


def joint_states(
    ns: ArrayLike, names: Sequence[str], position: ArrayLike, velocity: ArrayLike
) -> NDArray[np.uint8]:
    """``sensor_msgs/JointState`` messages, one per row of `position` and `velocity`
    (rows, joints), stamped `ns`; no efforts, an empty frame id."""
    n = len(names)
    layout = Layout().header("").strings(names)
    layout.array("d", n, "position").array("d", n, "velocity").array("d", 0)
    position = np.asarray(position, dtype=float)
    return layout.render(
        len(position),
        **stamps(ns),
        position=position[:, None, :],
        velocity=np.asarray(velocity, dtype=float)[:, None, :],
    )


def tf_messages(
    ns: ArrayLike, frames: Sequence[tuple[str, str]], translation: ArrayLike, rotation: ArrayLike
) -> NDArray[np.uint8]:
    """``tf2_msgs/TFMessage`` messages, one per row, stamped `ns`: for each
    ``(parent, child)`` of `frames`, the child's pose in its parent, `translation`
    (rows, frames, 3) and `rotation` (rows, frames, 4) as quaternions ``[x, y, z, w]``."""
    layout = Layout().put("I", len(frames))
    for parent, child in frames:
        layout.header(parent).string(child)
        layout.put("d", 0, 0, 0, slot="translation").put("d", 0, 0, 0, 1, slot="rotation")
    translation = np.asarray(translation, dtype=float)
    return layout.render(len(translation), **stamps(ns), translation=translation, rotation=rotation)


@dataclass(frozen=True)
class Marker:
    """What stays the same of one ``visualization_msgs/Marker`` along a run: ADD, lasting
    forever, not frame-locked, one colour ``(r, g, b, a)``, `points` points and no texture,
    text or mesh. Its pose and scale are slots (`marker_arrays`)."""

    frame_id: str
    namespace: str
    ident: int
    kind: int
    colour: tuple[float, float, float, float]
    points: int = 0


def marker_arrays(
    ns: ArrayLike,
    markers: Sequence[Marker],
    pose: ArrayLike,
    scale: ArrayLike,
    points: ArrayLike = (),
) -> NDArray[np.uint8]:
    """``visualization_msgs/MarkerArray`` messages, one per row, stamped `ns`: `markers`
    with `pose` (rows, markers, 7: ``x y z qx qy qz qw``) and `scale` (rows, markers, 3);
    `points` (rows, markers with points, 3 p) for those with ``p`` points, all the same p."""
    layout = Layout().put("I", len(markers))
    for m in markers:
        layout.header(m.frame_id).string(m.namespace).put("i", m.ident, m.kind, 0)
        layout.put("d", 0, 0, 0, 0, 0, 0, 1, slot="pose").put("d", 1, 1, 1, slot="scale")
        layout.put("f", *m.colour).put("i", 0).put("I", 0).put("?", False)  # lifetime, locked
        layout.put("I", m.points)
        if m.points:  # each geometry_msgs/Point's x y z
            layout.put("d", *([0] * 3 * m.points), slot="points")
        layout.put("I", 0).string("")  # colors, texture_resource
        layout.put("i", 0).put("I", 0).string("").string("").put("I", 0)  # texture (empty)
        layout.put("I", 0).string("").string("")  # uv_coordinates, text, mesh_resource
        layout.string("").put("I", 0).put("?", False)  # mesh_file, use_embedded_materials
    pose = np.asarray(pose, dtype=float)
    extra = {"points": points} if any(m.points for m in markers) else {}
    return layout.render(len(pose), **stamps(ns), pose=pose, scale=scale, **extra)
