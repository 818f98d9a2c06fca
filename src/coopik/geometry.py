"""Signed distances between capsules, spheres and boxes, vectorised over pairs.

Every link of both arms carries a capsule (a segment swept by a radius); obstacles are spheres,
capsules and boxes. At every control step (~1 kHz) the collision layer needs, for each pair, the
signed distance, the two witness points and the unit normal. Python call overhead dominates at
that rate, so each kernel takes all pairs of one kind as ``(N, 3)`` arrays and never loops over
pairs in Python; a sphere is a capsule whose end points coincide.

Conventions, shared by all kernels (the distance is coal's signed distance; coal's normal points
the other way, from A to B):

- ``distance`` is the signed surface distance, ``<= 0`` when the shapes touch or overlap; when
  they overlap it is minus the penetration depth (the shortest translation that separates them).
- ``normal`` is the unit vector from B towards A: moving A along it increases the distance.
- ``point_a - point_b == distance * normal``, with ``point_a`` on A's surface and ``point_b``
  on B's surface.

`capsules_from_urdf` reads the link capsules from the ``<collision>`` elements of a URDF.
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike, NDArray

Array = NDArray[np.float64]

__all__ = [
    "Box",
    "Capsule",
    "LinkCapsule",
    "PairDistances",
    "Sphere",
    "capsule_box",
    "capsule_capsule",
    "capsules_from_urdf",
]

_TINY_LENGTH = 1e-12
"""Segments shorter than this (metres) are points; closer points than this have no direction."""
_PARALLEL = 1e-12
"""Segments whose ``sin^2`` of the angle between them is below this are treated as parallel."""
_EYE = np.eye(3)


@dataclass(frozen=True, eq=False)
class PairDistances:
    """Distances of ``N`` shape pairs (A, B), one row per pair.

    Attributes:
        distance: ``(N,)`` signed surface distance in metres; ``<= 0`` means touching or
            penetrating (minus the penetration depth).
        point_a: ``(N, 3)`` witness point on A's surface, world frame.
        point_b: ``(N, 3)`` witness point on B's surface, world frame.
        normal: ``(N, 3)`` unit vector from B towards A (the direction that moves A away from B).
    """

    distance: Array
    point_a: Array
    point_b: Array
    normal: Array

    def __len__(self) -> int:
        return self.distance.shape[0]


def capsule_capsule(
    a0: ArrayLike, a1: ArrayLike, ra: ArrayLike, b0: ArrayLike, b1: ArrayLike, rb: ArrayLike
) -> PairDistances:
    """Signed distances between capsules A (``a0``-``a1``, ``ra``) and B (``b0``-``b1``, ``rb``).

    End points are ``(N, 3)`` world coordinates, radii ``(N,)``; a sphere is a capsule with equal
    end points. The closest points of the two segments are Ericson's clamped solution
    (*Real-Time Collision Detection*, 5.1.9) with its case analysis folded into three clamped
    steps: ``s`` on the common perpendicular, the ``t`` closest to it, the ``s`` closest to that.
    Divisions are by ``max(x, tiny)``: for parallel segments or a zero-length A or B the
    quotient is then arbitrary but clamped, which still ends at a closest pair, never NaN. When
    the segments intersect, the normal is perpendicular to A (to both when not parallel).
    """
    a0 = np.asarray(a0, dtype=float)
    b0 = np.asarray(b0, dtype=float)
    ra = np.asarray(ra, dtype=float)
    rb = np.asarray(rb, dtype=float)
    d1 = np.subtract(a1, a0)
    d2 = np.subtract(b1, b0)
    # All the dot products in one product: rows d1, d2, a0 - b0 against columns d1, d2.
    V = np.concatenate((d1, d2, a0 - b0), axis=1).reshape(-1, 3, 3)
    G = V @ V[:, :2].transpose(0, 2, 1)
    a, b, c = G[:, 0, 0], G[:, 0, 1], G[:, 2, 0]
    e, f = G[:, 1, 1], G[:, 2, 1]
    s = _unit_clip((b * f - c * e) / np.maximum(a * e - b * b, _TINY_LENGTH**4))
    t = _unit_clip((b * s + f) / np.maximum(e, _TINY_LENGTH**2))
    s = _unit_clip((b * t - c) / np.maximum(a, _TINY_LENGTH**2))
    ca = a0 + s[:, None] * d1
    cb = b0 + t[:, None] * d2
    diff = ca - cb
    gap = np.sqrt(np.einsum("ij,ij->i", diff, diff))
    normal = diff / np.maximum(gap, _TINY_LENGTH)[:, None]
    crossing = gap <= _TINY_LENGTH
    if crossing.any():
        normal[crossing] = _crossing_normal(d1[crossing], d2[crossing])
    return PairDistances(
        distance=gap - ra - rb,
        point_a=ca - ra[:, None] * normal,
        point_b=cb + rb[:, None] * normal,
        normal=normal,
    )


def _unit_clip(x: Array) -> Array:
    """``x`` clamped to [0, 1] in place (``np.clip`` costs twice as much on small arrays)."""
    return np.minimum(np.maximum(x, 0.0, out=x), 1.0, out=x)


def _crossing_normal(d1: Array, d2: Array) -> Array:
    """A unit normal for intersecting segments with directions ``d1`` (A) and ``d2`` (B).

    ``d1 x d2`` when the segments are not parallel, else a fixed perpendicular to ``d1`` (or to
    ``d2`` when A is a point; ``+z`` when both are points).
    """
    n = np.cross(d1, d2)
    norm = np.linalg.norm(n, axis=1)
    len1 = np.linalg.norm(d1, axis=1)
    crossed = norm > math.sqrt(_PARALLEL) * len1 * np.linalg.norm(d2, axis=1) + _TINY_LENGTH**2
    along = np.where((len1 > _TINY_LENGTH)[:, None], d1, d2)
    return np.where(
        crossed[:, None], n / np.maximum(norm, _TINY_LENGTH**2)[:, None], _unit_perpendicular(along)
    )


def _unit_perpendicular(v: Array) -> Array:
    """A unit vector perpendicular to each row of ``v`` (``+z`` for zero rows), deterministic."""
    n = np.cross(v, _EYE[np.argmin(np.abs(v), axis=1)])
    norm = np.linalg.norm(n, axis=1)
    ok = norm > _TINY_LENGTH**2
    return np.where(ok[:, None], n / np.maximum(norm, _TINY_LENGTH**2)[:, None], _EYE[2])


def capsule_box(
    a0: ArrayLike,
    a1: ArrayLike,
    ra: ArrayLike,
    box_rotation: ArrayLike,
    box_translation: ArrayLike,
    half_extents: ArrayLike,
) -> PairDistances:
    """Signed distances between capsules A (``a0``-``a1``, ``ra``) and oriented boxes B.

    Capsules as in `capsule_capsule`; box ``i`` has orientation ``box_rotation[i]`` ``(3, 3)``
    (box frame to world), centre ``box_translation[i]`` and ``half_extents[i]`` (all > 0).
    Exact, in the box frame (see `_segment_box` and `_segment_box_penetration`): the closest
    points of the segment and the box, minus the radius; a segment that touches or enters the
    box is first moved out along its separating axis of least overlap, the penetration depth.
    """
    ra = np.asarray(ra, dtype=float)
    R = np.asarray(box_rotation, dtype=float)
    centre = np.asarray(box_translation, dtype=float)
    h = np.asarray(half_extents, dtype=float)
    # Start point and direction in the box frame (row vectors: v^T R is (R^T v)^T).
    local = np.concatenate((a0 - centre, np.subtract(a1, a0)), axis=1).reshape(-1, 2, 3) @ R
    p0 = local[:, 0]
    d = local[:, 1]
    on_segment, on_box, diff, gap = _segment_box(p0, d, h)
    normal = diff / np.maximum(gap, _TINY_LENGTH)[:, None]
    distance = gap - ra
    contact = gap <= _TINY_LENGTH
    if contact.any():
        k = np.flatnonzero(contact)
        depth, axis = _segment_box_penetration(p0[k], d[k], h[k])
        shift = np.maximum(depth, 0.0)[:, None] * axis
        moved, on_box[k], _, _ = _segment_box(p0[k] + shift, d[k], h[k])
        on_segment[k] = moved - shift
        normal[k] = axis
        distance[k] = np.where(depth > 0, -depth, gap[k]) - ra[k]
    # Back to the world frame: rows (segment point, box point, normal) times R^T.
    world = np.concatenate((on_segment, on_box, normal), axis=1).reshape(-1, 3, 3)
    world = world @ R.transpose(0, 2, 1)
    normal = world[:, 2]
    return PairDistances(
        distance=distance,
        point_a=world[:, 0] + centre - ra[:, None] * normal,
        point_b=world[:, 1] + centre,
        normal=normal,
    )


def _segment_box(p0: Array, d: Array, h: Array) -> tuple[Array, Array, Array, Array]:
    """Closest points of segments ``p0 + t d`` (t in [0, 1]) and boxes ``[-h, h]``, exactly.

    ``g(t) = |p(t) - clip(p(t), -h, h)|^2`` is convex and piecewise quadratic:
    ``g'(t)/2 = sum_i d_i^2 (t - clip(t, u_i, v_i))``, where ``[u_i, v_i]`` is the parameter
    interval on which ``p_i(t)`` lies in ``[-h_i, h_i]``, is piecewise linear and
    non-decreasing, with kinks at the ``u_i, v_i``. Its values at the kinks clamped to [0, 1],
    sorted, bracket the minimiser; summing each piece's length times the clamped fraction of it
    before the root (1 below zero, 0 above) gives the minimiser exactly, without a search.
    Returns the segment point, the box point, their difference and its length.
    """
    inv_d = 1.0 / np.where(np.abs(d) > _TINY_LENGTH, d, np.inf)  # 0: p_i constant, no kinks
    ta = (-h - p0) * inv_d
    tb = (h - p0) * inv_d
    ends = np.concatenate((np.minimum(ta, tb), np.maximum(ta, tb)), axis=1).T  # (6, N): u, v
    kinks = np.sort(_unit_clip(ends.copy()), axis=0)
    outside = kinks - np.minimum(np.maximum(kinks, ends[:3, None, :]), ends[3:, None, :])
    slope = np.einsum("ikn,ni->kn", outside, d * d)
    below = slope[:-1]
    # below / (below - above) is the fraction of a piece before its root; with the denominator
    # capped below zero, a piece wholly below zero (or flat and below) counts fully, one above
    # not at all.
    frac = _unit_clip(below / np.minimum(below - slope[1:], -1e-30))
    t = kinks[0] + np.einsum("kn,kn->n", kinks[1:] - kinks[:-1], frac)
    on_segment = p0 + t[:, None] * d
    on_box = np.minimum(np.maximum(on_segment, -h), h)
    diff = on_segment - on_box
    return on_segment, on_box, diff, np.sqrt(np.einsum("ij,ij->i", diff, diff))


_NEXT = np.array([1, 2, 0, 4, 5, 3, 7, 8, 6, 10, 11, 9])
"""Column ``i + 1 (mod 3)`` of each 3-block: with `_PREV`, gives cross products by columns."""
_PREV = np.array([2, 0, 1, 5, 3, 4, 8, 6, 7, 11, 9, 10])
_SKEW = np.array([6, 2, 4, 5, 6, 0, 1, 3, 6])
"""Indices into ``(d, -d, 0)`` of the rows ``d x e_x``, ``d x e_y``, ``d x e_z``."""


def _segment_box_penetration(p0: Array, d: Array, h: Array) -> tuple[Array, Array]:
    """Penetration depth and push direction of segments ``p0 + t d`` into boxes ``[-h, h]``.

    The shortest translation separating a segment and a box is along a facet normal of their
    Minkowski difference, a zonotope whose facet normals are the box's face normals ``e_i`` and
    ``d x e_i`` (no more: a segment has no faces). Along a unit axis ``n`` the overlap is
    ``h.|n| + |n.d|/2 - |n.m|`` (``m`` the segment's midpoint); the depth is the least overlap
    and the push its axis, signed towards the segment. Depth ``<= 0`` means separated or
    touching (the axis is then the most separating one). For ``d x e_i`` the term ``n.d`` is 0.
    """
    n = p0.shape[0]
    mid = p0 + 0.5 * d
    ad = np.abs(d)
    W = np.concatenate((ad, h, mid, d), axis=1)
    W1 = W[:, _NEXT].reshape(n, 4, 3)
    W2 = W[:, _PREV].reshape(n, 4, 3)
    support = W2[:, 0] * W1[:, 1] + W1[:, 0] * W2[:, 1]  # h.|d x e_i|
    mxd = W1[:, 2] * W2[:, 3] - W2[:, 2] * W1[:, 3]  # (m x d)_i = m.(d x e_i)
    norm = np.sqrt(W1[:, 3] ** 2 + W2[:, 3] ** 2)  # |d x e_i|, 0 when d is along e_i
    usable = norm > _TINY_LENGTH
    overlap = np.empty((n, 6))
    overlap[:, :3] = h + 0.5 * ad - np.abs(mid)
    overlap[:, 3:] = np.where(
        usable, (support - np.abs(mxd)) / np.maximum(norm, _TINY_LENGTH), np.inf
    )
    best = np.argmin(overlap, axis=1)
    rows = np.arange(n)
    axes = np.zeros((n, 6, 3))
    axes[:, (0, 1, 2), (0, 1, 2)] = np.where(mid < 0, -1.0, 1.0)
    skew = np.concatenate((d, -d, np.zeros((n, 1))), axis=1)[:, _SKEW].reshape(n, 3, 3)
    scale = np.where(mxd < 0, -1.0, 1.0) / np.maximum(norm, _TINY_LENGTH)
    axes[:, 3:] = skew * scale[:, :, None]
    return overlap[rows, best], axes[rows, best]


# --- shapes -----------------------------------------------------------------------------------


def _point(cls: str, name: str, value: ArrayLike) -> Array:
    """`value` as a finite ``(3,)`` float array; errors name ``cls.name``."""
    arr = np.asarray(value, dtype=float)
    if arr.shape != (3,):
        raise ValueError(f"{cls}.{name} must have shape (3,), got shape {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{cls}.{name} must be finite, got {arr}")
    return arr


def _positive(cls: str, name: str, value: float) -> float:
    """`value` as a finite float > 0; errors name ``cls.name``."""
    try:
        number = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{cls}.{name} must be a number > 0, got {value!r}") from None
    if not (math.isfinite(number) and number > 0):
        raise ValueError(f"{cls}.{name} must be a finite number > 0, got {value!r}")
    return number


def _rotation(cls: str, name: str, value: ArrayLike) -> Array:
    """`value` as a ``(3, 3)`` rotation matrix (orthonormal, det +1, to 1e-6)."""
    arr = np.asarray(value, dtype=float)
    if arr.shape != (3, 3):
        raise ValueError(f"{cls}.{name} must have shape (3, 3), got shape {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{cls}.{name} must be finite, got {arr.tolist()}")
    if np.max(np.abs(arr.T @ arr - _EYE)) > 1e-6 or np.linalg.det(arr) < 0:
        raise ValueError(
            f"{cls}.{name} must be a rotation matrix (orthonormal, det +1), got {arr.tolist()}"
        )
    return arr


@dataclass(frozen=True, eq=False)
class Sphere:
    """A spherical obstacle: ``center`` (world, metres) and ``radius`` > 0."""

    center: Array
    radius: float

    def __post_init__(self) -> None:
        object.__setattr__(self, "center", _point("Sphere", "center", self.center))
        object.__setattr__(self, "radius", _positive("Sphere", "radius", self.radius))


@dataclass(frozen=True, eq=False)
class Capsule:
    """A capsule obstacle: segment ``a``-``b`` (world, metres) swept by ``radius`` > 0."""

    a: Array
    b: Array
    radius: float

    def __post_init__(self) -> None:
        object.__setattr__(self, "a", _point("Capsule", "a", self.a))
        object.__setattr__(self, "b", _point("Capsule", "b", self.b))
        object.__setattr__(self, "radius", _positive("Capsule", "radius", self.radius))


@dataclass(frozen=True, eq=False)
class Box:
    """A box obstacle: ``center`` (world), ``half_extents`` (all > 0) along the columns of
    ``rotation`` (box frame to world; identity by default)."""

    center: Array
    half_extents: Array
    rotation: Array = field(default_factory=lambda: np.eye(3))

    def __post_init__(self) -> None:
        object.__setattr__(self, "center", _point("Box", "center", self.center))
        half = _point("Box", "half_extents", self.half_extents)
        if np.any(half <= 0):
            raise ValueError(f"Box.half_extents must all be > 0, got {half}")
        object.__setattr__(self, "half_extents", half)
        object.__setattr__(self, "rotation", _rotation("Box", "rotation", self.rotation))


@dataclass(frozen=True, eq=False)
class LinkCapsule:
    """A capsule fixed to robot link ``link``: segment ``a``-``b`` in the link frame, ``radius``."""

    link: str
    a: Array
    b: Array
    radius: float

    def __post_init__(self) -> None:
        if not isinstance(self.link, str) or not self.link:
            raise ValueError(f"LinkCapsule.link must be a non-empty link name, got {self.link!r}")
        object.__setattr__(self, "a", _point("LinkCapsule", "a", self.a))
        object.__setattr__(self, "b", _point("LinkCapsule", "b", self.b))
        object.__setattr__(self, "radius", _positive("LinkCapsule", "radius", self.radius))

    @classmethod
    def from_urdf(cls, urdf: str | Path) -> list[LinkCapsule]:
        """The link capsules of a URDF; see `capsules_from_urdf`."""
        return capsules_from_urdf(urdf)


# --- URDF -------------------------------------------------------------------------------------


def capsules_from_urdf(urdf: str | Path) -> list[LinkCapsule]:
    """The capsule of every ``<collision>`` of every ``<link>`` of a URDF, in document order.

    `urdf` is the URDF text (a string starting with ``<``) or a path to it. A ``<cylinder>`` or
    ``<capsule>`` of ``radius`` and ``length`` becomes the segment of that length along the
    collision origin's z axis, centred at the origin (a cylinder is over-approximated by its
    capsule, which is safe for collision avoidance); a ``<sphere>`` becomes a zero-length
    segment at the origin. Meshes and boxes are skipped. Errors name the link.
    """
    text = urdf if isinstance(urdf, str) and urdf.lstrip().startswith("<") else None
    try:
        root = ET.fromstring(text) if text is not None else ET.parse(Path(urdf)).getroot()
    except ET.ParseError as exc:
        raise ValueError(f"URDF is not well-formed XML: {exc}") from None
    capsules = []
    for link in root.iter("link"):
        name = link.get("name", "")
        for collision in link.findall("collision"):
            geometry = collision.find("geometry")
            if geometry is None:
                continue
            shape = next(
                (
                    geometry.find(tag)
                    for tag in ("cylinder", "capsule", "sphere")
                    if geometry.find(tag) is not None
                ),
                None,
            )
            if shape is None:
                continue  # mesh or box
            where = f"link {name!r} <collision>"
            radius = _attribute(shape, "radius", where)
            length = 0.0 if shape.tag == "sphere" else _attribute(shape, "length", where)
            if length < 0:
                raise ValueError(f"{where} <{shape.tag}> length must be >= 0, got {length}")
            origin = collision.find("origin")
            xyz = _triple(origin, "xyz", where)
            R = pin.rpy.rpyToMatrix(*_triple(origin, "rpy", where))  # URDF: Rz Ry Rx
            half = 0.5 * length * R[:, 2]
            capsules.append(LinkCapsule(link=name, a=xyz - half, b=xyz + half, radius=radius))
    return capsules


def _attribute(element: ET.Element, name: str, where: str) -> float:
    """The float attribute `name` of `element`; errors say `where`."""
    value = element.get(name)
    try:
        return float(value)  # type: ignore[arg-type]
    except (TypeError, ValueError):
        raise ValueError(f"{where} <{element.tag}> needs a numeric {name}, got {value!r}") from None


def _triple(origin: ET.Element | None, name: str, where: str) -> Array:
    """The ``xyz`` or ``rpy`` attribute of an ``<origin>`` (zeros when absent)."""
    value = None if origin is None else origin.get(name)
    if value is None:
        return np.zeros(3)
    try:
        arr = np.array([float(x) for x in value.split()])
    except ValueError:
        arr = np.empty(0)
    if arr.shape != (3,) or not np.all(np.isfinite(arr)):
        raise ValueError(f"{where} <origin> {name} must be 3 numbers, got {value!r}")
    return arr
