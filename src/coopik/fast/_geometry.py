"""Compiled twins of `coopik.geometry`'s distance kernels, one pair per call.

The fast control step runs its whole collision layer inside one numba kernel, so it cannot call
the vectorised numpy kernels `coopik.geometry.capsule_capsule` and `coopik.geometry.capsule_box`.
These are their scalar ports: the same algorithm branch for branch and constant for constant
(Ericson's folded three clamped steps; the exact kink-sorting minimiser of the segment-box
distance; the least-overlap separating axis, ties to the first; the deterministic
perpendicular), so that they pick the same closest points even when these are not unique.
They also round as the numpy kernels do here: ``np.matmul``'s dot products as FMA chains (as
OpenBLAS computes them), the ``np.einsum`` and ``np.linalg.norm`` sums in their orders; the
normal ``diff / gap`` of nearly touching shapes amplifies any rounding difference by
``1 / gap``. `coopik.geometry` stays the reference: change both together, and
`tests/test_fast_geometry.py` checks the two agree.

Each function writes pair ``k`` into preallocated outputs ``distance`` ``(P,)`` and
``point_a``, ``point_b``, ``normal`` ``(P, 3)``, with `coopik.geometry`'s conventions: signed
surface distance, normal from B towards A, ``point_a`` on A's surface, ``point_b`` on B's.
Inside they use only scalars (no allocation), and they are callable from njit code and Python.
"""

from __future__ import annotations

import math

from llvmlite import ir
from numba import types
from numba.extending import intrinsic

from coopik.geometry import _PARALLEL, _TINY_LENGTH

from ..jit import njit

__all__ = ["capsule_box_into", "capsule_capsule_at", "capsule_capsule_into"]

# Powers computed once in Python, exactly as the numpy kernels compute them.
_TINY2 = _TINY_LENGTH**2
_TINY4 = _TINY_LENGTH**4
_SQRT_PARALLEL = math.sqrt(_PARALLEL)
_NEG_TINY_SLOPE = -1e-30  # `_segment_box`'s cap on a piece's slope difference


@intrinsic
def _fma(typingctx, x, y, z):
    """``x * y + z`` rounded once (LLVM's ``llvm.fma``: the instruction, or libm's ``fma``)."""
    sig = types.float64(types.float64, types.float64, types.float64)

    def codegen(context, builder, signature, args):
        double = ir.DoubleType()
        fnty = ir.FunctionType(double, [double, double, double])
        fn = builder.module.declare_intrinsic("llvm.fma", [double], fnty)
        return builder.call(fn, args)

    return sig, codegen


@njit
def _dot(x0, x1, x2, y0, y1, y2):
    """``x . y`` as ``np.matmul`` rounds it here (OpenBLAS's kernels: an FMA chain)."""
    return _fma(x2, y2, _fma(x1, y1, x0 * y0))


@njit
def _hypot3(x, y, z):
    """``|v|`` as the reference's ``np.einsum("ij,ij->i", v, v)`` rounds it (x, z, then y)."""
    return math.sqrt((x * x + z * z) + y * y)


@njit
def _norm3(x, y, z):
    """``|v|`` as ``np.linalg.norm(v, axis=1)`` rounds it (x, y, then z)."""
    return math.sqrt(x * x + y * y + z * z)


@njit
def _unit_clip(x):
    """``x`` clamped to [0, 1] (``np.minimum(np.maximum(x, 0), 1)``)."""
    if x < 0.0:
        x = 0.0
    if x > 1.0:
        x = 1.0
    return x


@njit
def _max(x, y):
    """``np.maximum`` of two finite floats."""
    return x if x > y else y


@njit
def _min(x, y):
    """``np.minimum`` of two finite floats."""
    return x if x < y else y


@njit
def _unit_perpendicular(vx, vy, vz):
    """A unit vector perpendicular to ``v`` (``+z`` when ``v`` is 0): ``v x e_i`` normalised,
    ``i`` the first axis of least ``|v_i|``."""
    ax, ay, az = abs(vx), abs(vy), abs(vz)
    i = 0
    smallest = ax
    if ay < smallest:
        i = 1
        smallest = ay
    if az < smallest:
        i = 2
    if i == 0:  # v x e_x
        nx, ny, nz = 0.0, vz, -vy
    elif i == 1:  # v x e_y
        nx, ny, nz = -vz, 0.0, vx
    else:  # v x e_z
        nx, ny, nz = vy, -vx, 0.0
    norm = _norm3(nx, ny, nz)
    if norm > _TINY2:
        return nx / norm, ny / norm, nz / norm
    return 0.0, 0.0, 1.0


@njit
def _crossing_normal(d1x, d1y, d1z, d2x, d2y, d2z):
    """A unit normal for intersecting segments of directions ``d1`` (A) and ``d2`` (B):
    ``d1 x d2`` unless parallel, else a fixed perpendicular to ``d1`` (to ``d2`` when A is a
    point)."""
    nx = d1y * d2z - d1z * d2y
    ny = d1z * d2x - d1x * d2z
    nz = d1x * d2y - d1y * d2x
    norm = _norm3(nx, ny, nz)
    len1 = _norm3(d1x, d1y, d1z)
    if norm > _SQRT_PARALLEL * len1 * _norm3(d2x, d2y, d2z) + _TINY2:
        scale = _max(norm, _TINY2)
        return nx / scale, ny / scale, nz / scale
    if len1 > _TINY_LENGTH:
        return _unit_perpendicular(d1x, d1y, d1z)
    return _unit_perpendicular(d2x, d2y, d2z)


@njit
def capsule_capsule_into(a0, a1, ra, b0, b1, rb, k, distance, point_a, point_b, normal):
    """Signed distance of capsules A (``a0``-``a1``, ``ra``) and B (``b0``-``b1``, ``rb``) into
    row ``k`` of the outputs; `coopik.geometry.capsule_capsule` for one pair."""
    capsule_capsule_at(
        a0[0], a0[1], a0[2], a1[0], a1[1], a1[2], ra, b0[0], b0[1], b0[2], b1[0], b1[1], b1[2],
        rb, k, distance, point_a, point_b, normal,
    )  # fmt: skip


@njit
def capsule_capsule_at(
    a0x, a0y, a0z, a1x, a1y, a1z, ra, b0x, b0y, b0z, b1x, b1y, b1z, rb, k, distance, point_a,
    point_b, normal,
):  # fmt: skip
    """`capsule_capsule_into` on the end points' coordinates: a caller that holds them in
    arrays reads them straight, where taking each point as a view costs almost as much as the
    distance itself (reference counting)."""
    d1x, d1y, d1z = a1x - a0x, a1y - a0y, a1z - a0z
    d2x, d2y, d2z = b1x - b0x, b1y - b0y, b1z - b0z
    rx, ry, rz = a0x - b0x, a0y - b0y, a0z - b0z
    a = _dot(d1x, d1y, d1z, d1x, d1y, d1z)
    b = _dot(d1x, d1y, d1z, d2x, d2y, d2z)
    c = _dot(rx, ry, rz, d1x, d1y, d1z)
    e = _dot(d2x, d2y, d2z, d2x, d2y, d2z)
    f = _dot(rx, ry, rz, d2x, d2y, d2z)
    s = _unit_clip((b * f - c * e) / _max(a * e - b * b, _TINY4))
    t = _unit_clip((b * s + f) / _max(e, _TINY2))
    s = _unit_clip((b * t - c) / _max(a, _TINY2))
    cax, cay, caz = a0x + s * d1x, a0y + s * d1y, a0z + s * d1z
    cbx, cby, cbz = b0x + t * d2x, b0y + t * d2y, b0z + t * d2z
    dx, dy, dz = cax - cbx, cay - cby, caz - cbz
    gap = _hypot3(dx, dy, dz)
    if gap <= _TINY_LENGTH:
        nx, ny, nz = _crossing_normal(d1x, d1y, d1z, d2x, d2y, d2z)
    else:
        nx, ny, nz = dx / gap, dy / gap, dz / gap
    distance[k] = gap - ra - rb
    point_a[k, 0] = cax - ra * nx
    point_a[k, 1] = cay - ra * ny
    point_a[k, 2] = caz - ra * nz
    point_b[k, 0] = cbx + rb * nx
    point_b[k, 1] = cby + rb * ny
    point_b[k, 2] = cbz + rb * nz
    normal[k, 0] = nx
    normal[k, 1] = ny
    normal[k, 2] = nz


@njit
def _ends(p, d, h):
    """The parameter interval ``[u, v]`` on which ``p + t d`` lies in ``[-h, h]`` (0, 0 when
    ``|d|`` is tiny: no kinks)."""
    inv = 1.0 / d if abs(d) > _TINY_LENGTH else 0.0
    ta = (-h - p) * inv
    tb = (h - p) * inv
    return _min(ta, tb), _max(ta, tb)


@njit
def _slope(t, u0, u1, u2, v0, v1, v2, w0, w1, w2):
    """``g'(t) / 2`` of `_segment_box`: ``sum_i d_i^2 (t - clip(t, u_i, v_i))``."""
    return (
        (t - _min(_max(t, u0), v0)) * w0
        + (t - _min(_max(t, u1), v1)) * w1
        + (t - _min(_max(t, u2), v2)) * w2
    )


@njit
def _piece(k0, k1, below, above):
    """A piece's length times its clamped fraction before the root of ``g'``."""
    return (k1 - k0) * _unit_clip(below / _min(below - above, _NEG_TINY_SLOPE))


@njit
def _segment_box(px, py, pz, dx, dy, dz, hx, hy, hz):
    """Closest points of the segment ``p + t d`` (t in [0, 1]) and the box ``[-h, h]``,
    exactly: `coopik.geometry._segment_box` for one pair.

    Returns the segment point, the box point and the length of their difference.
    """
    u0, v0 = _ends(px, dx, hx)
    u1, v1 = _ends(py, dy, hy)
    u2, v2 = _ends(pz, dz, hz)
    # The kinks clamped to [0, 1] and sorted, by a 6-input sorting network.
    k0, k1, k2 = _unit_clip(u0), _unit_clip(u1), _unit_clip(u2)
    k3, k4, k5 = _unit_clip(v0), _unit_clip(v1), _unit_clip(v2)
    k0, k5 = _min(k0, k5), _max(k0, k5)
    k1, k3 = _min(k1, k3), _max(k1, k3)
    k2, k4 = _min(k2, k4), _max(k2, k4)
    k1, k2 = _min(k1, k2), _max(k1, k2)
    k3, k4 = _min(k3, k4), _max(k3, k4)
    k0, k3 = _min(k0, k3), _max(k0, k3)
    k2, k5 = _min(k2, k5), _max(k2, k5)
    k0, k1 = _min(k0, k1), _max(k0, k1)
    k2, k3 = _min(k2, k3), _max(k2, k3)
    k4, k5 = _min(k4, k5), _max(k4, k5)
    k1, k2 = _min(k1, k2), _max(k1, k2)
    k3, k4 = _min(k3, k4), _max(k3, k4)
    w0, w1, w2 = dx * dx, dy * dy, dz * dz
    s0 = _slope(k0, u0, u1, u2, v0, v1, v2, w0, w1, w2)
    s1 = _slope(k1, u0, u1, u2, v0, v1, v2, w0, w1, w2)
    s2 = _slope(k2, u0, u1, u2, v0, v1, v2, w0, w1, w2)
    s3 = _slope(k3, u0, u1, u2, v0, v1, v2, w0, w1, w2)
    s4 = _slope(k4, u0, u1, u2, v0, v1, v2, w0, w1, w2)
    s5 = _slope(k5, u0, u1, u2, v0, v1, v2, w0, w1, w2)
    t = k0 + (
        _piece(k0, k1, s0, s1)
        + _piece(k1, k2, s1, s2)
        + _piece(k2, k3, s2, s3)
        + _piece(k3, k4, s3, s4)
        + _piece(k4, k5, s4, s5)
    )
    sx, sy, sz = px + t * dx, py + t * dy, pz + t * dz
    bx, by, bz = _min(_max(sx, -hx), hx), _min(_max(sy, -hy), hy), _min(_max(sz, -hz), hz)
    ex, ey, ez = sx - bx, sy - by, sz - bz
    return sx, sy, sz, bx, by, bz, _hypot3(ex, ey, ez)


@njit
def _cross_overlap(m1, m2, d1, d2, ad1, ad2, h1, h2):
    """Overlap along ``d x e_i`` (``1``, ``2``: the next and previous axes after ``i``), and
    ``(m x d)_i`` and ``|d x e_i|``; the overlap is ``inf`` when ``d`` is along ``e_i``."""
    support = ad2 * h1 + ad1 * h2
    mxd = m1 * d2 - m2 * d1
    norm = math.sqrt(d1 * d1 + d2 * d2)
    if norm > _TINY_LENGTH:
        return (support - abs(mxd)) / _max(norm, _TINY_LENGTH), mxd, norm
    return math.inf, mxd, norm


@njit
def _segment_box_penetration(px, py, pz, dx, dy, dz, hx, hy, hz):
    """Penetration depth and push axis of the segment ``p + t d`` into the box ``[-h, h]``:
    `coopik.geometry._segment_box_penetration` for one pair (least overlap over the axes
    ``e_x, e_y, e_z, d x e_x, d x e_y, d x e_z``, ties to the first)."""
    mx, my, mz = px + 0.5 * dx, py + 0.5 * dy, pz + 0.5 * dz
    adx, ady, adz = abs(dx), abs(dy), abs(dz)
    best = hx + 0.5 * adx - abs(mx)
    axis = 0
    overlap = hy + 0.5 * ady - abs(my)
    if overlap < best:
        best, axis = overlap, 1
    overlap = hz + 0.5 * adz - abs(mz)
    if overlap < best:
        best, axis = overlap, 2
    overlap, mxd0, norm0 = _cross_overlap(my, mz, dy, dz, ady, adz, hy, hz)
    if overlap < best:
        best, axis = overlap, 3
    overlap, mxd1, norm1 = _cross_overlap(mz, mx, dz, dx, adz, adx, hz, hx)
    if overlap < best:
        best, axis = overlap, 4
    overlap, mxd2, norm2 = _cross_overlap(mx, my, dx, dy, adx, ady, hx, hy)
    if overlap < best:
        best, axis = overlap, 5
    if axis == 0:
        return best, -1.0 if mx < 0 else 1.0, 0.0, 0.0
    if axis == 1:
        return best, 0.0, -1.0 if my < 0 else 1.0, 0.0
    if axis == 2:
        return best, 0.0, 0.0, -1.0 if mz < 0 else 1.0
    if axis == 3:  # d x e_x = (0, d_z, -d_y)
        scale = (-1.0 if mxd0 < 0 else 1.0) / _max(norm0, _TINY_LENGTH)
        return best, 0.0 * scale, dz * scale, -dy * scale
    if axis == 4:  # d x e_y = (-d_z, 0, d_x)
        scale = (-1.0 if mxd1 < 0 else 1.0) / _max(norm1, _TINY_LENGTH)
        return best, -dz * scale, 0.0 * scale, dx * scale
    # d x e_z = (d_y, -d_x, 0)
    scale = (-1.0 if mxd2 < 0 else 1.0) / _max(norm2, _TINY_LENGTH)
    return best, dy * scale, -dx * scale, 0.0 * scale


@njit
def capsule_box_into(a0, a1, ra, rotation, center, half, k, distance, point_a, point_b, normal):
    """Signed distance of capsule A (``a0``-``a1``, ``ra``) and the box B (``rotation`` box to
    world, ``center``, half extents ``half``) into row ``k`` of the outputs;
    `coopik.geometry.capsule_box` for one pair."""
    R = rotation
    cx, cy, cz = center[0], center[1], center[2]
    hx, hy, hz = half[0], half[1], half[2]
    # Start point and direction in the box frame: R^T (a0 - center), R^T (a1 - a0).
    qx, qy, qz = a0[0] - cx, a0[1] - cy, a0[2] - cz
    px = _dot(qx, qy, qz, R[0, 0], R[1, 0], R[2, 0])
    py = _dot(qx, qy, qz, R[0, 1], R[1, 1], R[2, 1])
    pz = _dot(qx, qy, qz, R[0, 2], R[1, 2], R[2, 2])
    qx, qy, qz = a1[0] - a0[0], a1[1] - a0[1], a1[2] - a0[2]
    dx = _dot(qx, qy, qz, R[0, 0], R[1, 0], R[2, 0])
    dy = _dot(qx, qy, qz, R[0, 1], R[1, 1], R[2, 1])
    dz = _dot(qx, qy, qz, R[0, 2], R[1, 2], R[2, 2])
    sx, sy, sz, bx, by, bz, gap = _segment_box(px, py, pz, dx, dy, dz, hx, hy, hz)
    if gap <= _TINY_LENGTH:
        # Touching or entering: move the segment out along its axis of least overlap.
        depth, nx, ny, nz = _segment_box_penetration(px, py, pz, dx, dy, dz, hx, hy, hz)
        push = _max(depth, 0.0)
        ux, uy, uz = push * nx, push * ny, push * nz
        sx, sy, sz, bx, by, bz, _ = _segment_box(px + ux, py + uy, pz + uz, dx, dy, dz, hx, hy, hz)
        sx, sy, sz = sx - ux, sy - uy, sz - uz
        dist = (-depth if depth > 0 else gap) - ra
    else:
        scale = _max(gap, _TINY_LENGTH)
        nx, ny, nz = (sx - bx) / scale, (sy - by) / scale, (sz - bz) / scale
        dist = gap - ra
    # Back to the world frame: R times the segment point, the box point and the normal.
    wnx = _dot(nx, ny, nz, R[0, 0], R[0, 1], R[0, 2])
    wny = _dot(nx, ny, nz, R[1, 0], R[1, 1], R[1, 2])
    wnz = _dot(nx, ny, nz, R[2, 0], R[2, 1], R[2, 2])
    distance[k] = dist
    point_a[k, 0] = _dot(sx, sy, sz, R[0, 0], R[0, 1], R[0, 2]) + cx - ra * wnx
    point_a[k, 1] = _dot(sx, sy, sz, R[1, 0], R[1, 1], R[1, 2]) + cy - ra * wny
    point_a[k, 2] = _dot(sx, sy, sz, R[2, 0], R[2, 1], R[2, 2]) + cz - ra * wnz
    point_b[k, 0] = _dot(bx, by, bz, R[0, 0], R[0, 1], R[0, 2]) + cx
    point_b[k, 1] = _dot(bx, by, bz, R[1, 0], R[1, 1], R[1, 2]) + cy
    point_b[k, 2] = _dot(bx, by, bz, R[2, 0], R[2, 1], R[2, 2]) + cz
    normal[k, 0] = wnx
    normal[k, 1] = wny
    normal[k, 2] = wnz
