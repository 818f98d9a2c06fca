"""Bounding capsules fitted to collision meshes, their slack, and a disk cache.

The collision kernels know capsules, so every ``<collision>`` mesh (and box) of a URDF is
replaced by capsules whose union holds its whole surface: a distance measured on the capsules
is never more than the same distance measured on the mesh (conservative).

**Slack.** The slack of a fit is the largest distance from a point on the surface of the
capsules' union to the mesh's surface (the one-sided Hausdorff distance from the union's
boundary to the mesh). Any distance to the mesh is at most the distance to the capsules plus
the slack (the distance to a set is 1-Lipschitz, and the closest point of the union to anything
outside it is on its boundary), so the slack is what the capsules can give away. `Fit` reports
an upper bound of it: the union's surface is sampled on a grid whose every point is within
``h`` of a sample (``h`` the grid spacing), each sample's distance to the mesh is over-read as
the distance to a near vertex of the mesh refined to edges of at most ``h_mesh`` (too far by
at most ``h_mesh / sqrt(3)`` plus 2%: the k-d tree's approximate search), and ``h`` is added
to the largest. Samples more than ``h`` deep in another capsule are not on the union's surface
and are skipped.

**The fit.** One capsule of least mean width ``2 r + L / 2`` (``L`` the segment length, the
average over directions of how far the capsule reaches out) holds the mesh (its convex hull's
vertices): for an axis, the best radius by a safeguarded Newton search (the mean width is
convex in ``r``), the segment's ends the tightest that enclose every point at that radius, so
containment holds by construction; the axis starts at the principal axis and is refined by
Nelder-Mead. While the worst slack exceeds `SLACK_TARGET` and fewer than `MAX_CAPSULES` are
used, the part of the capsule with the worst slack is cut in two at the middle of one of its
principal axes (the cut whose two capsules reach least beyond the part's convex hull), and each
half gets its own capsule; two cuts in a row that do not lower the worst slack end the fit (a
thick link: capsules as thick would not help), and the fit of least worst slack is kept. The
mesh is refined first (longest edges bisected) so a cut can split its long triangles: every
refined triangle lies whole in the capsule of its part, so the union holds the surface. A fit
that stays above `SLACK_TARGET` is loose (`coopik.shapes.LinkShape.loose`): scenarios measure
its link exactly.

`FitCache` keeps fitted capsules on disk, keyed by the mesh file's hash and `FIT_VERSION`.
"""

from __future__ import annotations

import hashlib
import json
import os
import tempfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

Array = NDArray[np.float64]

FIT_VERSION = 3
"""Part of every cache key: bump it when the fitting changes what it returns."""
CACHE_ENV = "COOPIK_CACHE_DIR"
"""Environment variable that relocates the fitted-shape cache."""
SLACK_TARGET = 0.02
"""The worst slack (m) a fit aims at; a fit that cannot get within it is loose."""
MAX_CAPSULES = 6
"""The most capsules one mesh gets."""
SPACING = 0.003
"""The finest sampling of surfaces for the slack (m); coarser where a surface is large."""
_MAX_TRIANGLES = 40_000  # a refined mesh's budget: the refinement is coarser past it
_CUT_SPACING = 0.01  # the longest edge of the triangles a cut sorts into parts (m)
_MAX_SAMPLES = 12_000  # a capsule surface's budget of samples
_EPS = 0.02  # the k-d tree's nearest neighbours may be this fraction farther (an over-read)
_PATIENCE = 2  # cuts in a row that do not lower the worst slack end the fit
_PAD = 1e-7  # metres added to every fitted radius: containment survives round-off


@dataclass(frozen=True)
class Fit:
    """Capsules ``(a_k, b_k, r_k)`` in the mesh's frame and their slack (m; module docstring):
    ``slack_worst`` its upper bound, ``slack_median`` the median over the union's surface."""

    a: Array  # (K, 3)
    b: Array  # (K, 3)
    radius: Array  # (K,)
    slack_median: float
    slack_worst: float

    def to_json(self) -> dict:
        """A JSON-ready form (the cache's)."""
        return {
            "a": self.a.tolist(),
            "b": self.b.tolist(),
            "radius": self.radius.tolist(),
            "slack": [self.slack_median, self.slack_worst],
        }

    @classmethod
    def from_json(cls, data: dict) -> Fit:
        """The inverse of `to_json`."""
        a = np.asarray(data["a"], dtype=float).reshape(-1, 3)
        b = np.asarray(data["b"], dtype=float).reshape(-1, 3)
        r = np.asarray(data["radius"], dtype=float).reshape(-1)
        if not (len(a) == len(b) == len(r) > 0):
            raise ValueError("a cached fit needs as many a, b and radius entries, at least one")
        return cls(a, b, r, float(data["slack"][0]), float(data["slack"][1]))


def hull_points(points: Array) -> Array:
    """The vertices of the convex hull of `points` (all of them when the hull is flat)."""
    from scipy.spatial import ConvexHull, QhullError  # scipy when a capsule is fitted

    points = np.asarray(points, dtype=float).reshape(-1, 3)
    if len(points) < 5:
        return points
    try:
        return points[ConvexHull(points).vertices]
    except QhullError:  # flat or degenerate: every point is kept, which is still exact
        return points


def _principal_frame(points: Array) -> tuple[Array, Array]:
    """Centroid and the principal axes (rows, largest variance first)."""
    centre = points.mean(axis=0)
    _, _, Vt = np.linalg.svd(points - centre, full_matrices=False)
    if Vt.shape[0] < 3:  # fewer than 3 points: complete the frame
        Vt = np.linalg.qr(np.vstack([Vt, np.eye(3)]).T)[0].T[:3]
    return centre, Vt


def _used(vertices: Array, triangles: NDArray[np.int64]) -> Array:
    """The vertices that the `triangles` (rows of indices into `vertices`) use, once each."""
    used = np.zeros(len(vertices), dtype=bool)
    used[triangles] = True
    return vertices[used]


def _on_line(points: Array, p: Array, u: Array) -> tuple[Array, Array]:
    """Coordinates along the unit axis ``u`` through ``p`` and squared distances to it."""
    rel = points - p
    t = rel @ u
    perp2 = np.maximum(np.einsum("ij,ij->i", rel, rel) - t * t, 0.0)
    return t, perp2


def _at_radius(t: Array, perp2: Array, r: float) -> tuple[float, float, float, float, float]:
    """The shortest capsule of radius ``r`` on the axis holding every point (its segment
    ``[t0, t1]``, a point of the axis when a sphere suffices), its mean width and that width's
    first and second derivatives in ``r``: ``(cost, slope, curvature, t0, t1)``. The ends are
    set by the points ``i``, ``j`` of largest ``t - s`` and least ``t + s``, ``s`` the half
    chord ``sqrt(r^2 - perp2)``; ``ds/dr = r / s`` and ``d^2 s / dr^2 = -perp2 / s^3``."""
    s = np.sqrt(np.maximum(r * r - perp2, 0.0))
    i, j = int(np.argmax(t - s)), int(np.argmin(t + s))
    t1, t0 = float(t[i] - s[i]), float(t[j] + s[j])
    if t1 <= t0:  # a sphere: the width is 2 r
        mid = 0.5 * (t0 + t1)
        return 2.0 * r, 2.0, 0.0, mid, mid
    cost = 2.0 * r + 0.5 * (t1 - t0)
    si, sj = float(s[i]), float(s[j])
    if min(si, sj) <= 0.0:  # a point on the rim: the width falls infinitely steeply
        return cost, -np.inf, 0.0, t0, t1
    slope = 2.0 - 0.5 * r * (1.0 / si + 1.0 / sj)
    curvature = 0.5 * (float(perp2[i]) / si**3 + float(perp2[j]) / sj**3)
    return cost, slope, curvature, t0, t1


def _best_on_axis(
    t: Array, perp2: Array, tol: float, above: float | None = None
) -> tuple[float, float, float, float]:
    """Radius and ends of least mean width on one axis, the width to `tol`:
    ``(cost, r, t0, t1)``, the best radius evaluated (its ends hold every point). The search
    starts `above` the least radius (the farthest point's distance) if given: the last axis's
    figure, close to this one's.

    The width is convex in ``r`` (a max of convex functions of it), so the sign of its slope
    brackets the minimum. A Newton step is taken where it stays in the bracket (it converges
    fast where the width is smooth); else the meeting point of the tangents at the bracket's
    ends (fast where the minimum is a kink, where the point setting an end changes, as it often
    is on a hull's vertices); without a tangent below the minimum yet, a point an eighth of the
    way up from the least radius (the width is steep there: the minimum is near it); without
    one above, the bracket's middle. The tangents meet below the minimum: the search ends when
    the best width is within `tol` of that, or the Newton step or the bracket is below `tol`."""
    lo = float(np.sqrt(perp2.max()))
    hi = lo + float(t.max() - t.min())  # a sphere of this radius holds every point
    r = lo + above if above is not None and 0.0 < above < hi - lo else 0.5 * (lo + hi)
    left = right = None  # (r, cost, slope) at the bracket's ends, once evaluated
    best = (np.inf, hi, 0.0, 0.0)
    while True:
        cost, slope, curvature, t0, t1 = _at_radius(t, perp2, r)
        if cost < best[0]:
            best = (cost, r, t0, t1)
        if slope >= 0.0:
            hi, right = r, (r, cost, slope)
        if slope <= 0.0:
            lo, left = r, (r, cost, slope)
        newton = r - slope / curvature if curvature > 0.0 else np.inf
        meet = _tangents_meet(left, right) if left and right and left[2] < right[2] else None
        if hi - lo <= tol or abs(newton - r) <= tol or (meet and best[0] - meet[1] <= tol):
            return best
        if lo < newton < hi:
            r = newton
        elif meet:
            r = meet[0]
        else:
            r = lo + 0.125 * (hi - lo) if left is None else 0.5 * (lo + hi)


def _tangents_meet(left: tuple, right: tuple) -> tuple[float, float]:
    """Where the tangents ``(r, cost, slope)`` of a convex function meet: ``(r, cost)``."""
    (r0, f0, g0), (r1, f1, g1) = left, right
    r = (f1 - f0 + g0 * r0 - g1 * r1) / (g0 - g1)
    return r, f0 + g0 * (r - r0)


def _fit_one(points: Array, refine: bool = True) -> tuple[Array, Array, float]:
    """The capsule of least mean width holding every point: ``(a, b, r)``; its axis the
    points' principal axis, moved by Nelder-Mead when `refine`. The points are best a convex
    hull's vertices (`hull_points`): the capsule holds their hull, and fewer points cost less."""
    from scipy.optimize import minimize

    centre, axes = _principal_frame(points)
    scale = float(np.ptp(points, axis=0).max()) or 1.0
    tol = 1e-4 * scale  # of the mean width: Nelder-Mead's, a sixteenth of it on one axis
    above = None  # the last axis's best radius over its least one: the next one's start

    def line(x: Array) -> tuple[Array, Array]:
        u = axes[0] + x[0] * axes[1] + x[1] * axes[2]
        return centre + scale * (x[2] * axes[1] + x[3] * axes[2]), u / np.linalg.norm(u)

    def fitted(p: Array, u: Array) -> tuple[float, float, float, float]:
        nonlocal above
        t, perp2 = _on_line(points, p, u)
        found = _best_on_axis(t, perp2, tol / 16, above)
        above = found[1] - float(np.sqrt(perp2.max()))
        return found

    def cost(x: Array) -> float:
        return fitted(*line(x))[0]

    x = np.zeros(4)
    if refine and len(points) > 1:
        simplex = np.vstack((x, np.diag([0.2, 0.2, 0.05, 0.05])))
        res = minimize(
            cost,
            x,
            method="Nelder-Mead",
            options={"initial_simplex": simplex, "xatol": 1e-3, "fatol": tol, "maxiter": 100},
        )
        x = res.x if res.fun <= cost(x) else x
    p, u = line(x)
    _, r, t0, t1 = fitted(p, u)
    a, b = p + t0 * u, p + t1 * u
    # Exact containment, whatever the round-off: grow r to the farthest point.
    r = max(r, float(segment_distances(points, a, b).max())) + _PAD
    return a, b, r


def segment_distances(points: Array, a: Array, b: Array) -> Array:
    """Distance of each point to the segment ``a``-``b``."""
    d = b - a
    dd = float(d @ d)
    s = np.clip((points - a) @ d / dd, 0.0, 1.0) if dd > 0 else np.zeros(len(points))
    return np.linalg.norm(points - (a + s[:, None] * d), axis=1)


class _Refined:
    """A mesh whose triangles are bisected at their longest edge until no edge exceeds a
    length, refinable again to a shorter one. Each edge's midpoint is made once, whichever
    triangles split the edge and whenever (edges keyed by their two vertices' rows, sorted for
    a binary search): no vertex repeats that did not repeat before (repeats would lengthen
    k-d tree leaves and hulls' inputs), and every vertex is one of a triangle's."""

    def __init__(self, vertices: Array) -> None:
        """`vertices`: the mesh's, each once."""
        self.vertices = vertices
        self._keys = np.empty(0, dtype=np.int64)
        self._rows = np.empty(0, dtype=np.int64)

    def refine(self, faces: NDArray[np.int64], h: float) -> NDArray[np.int64]:
        """`faces` (rows of vertex indices) bisected until no edge exceeds `h`."""
        done = []
        while len(faces):
            corners = self.vertices[faces]
            edges = np.linalg.norm(corners[:, [1, 2, 0]] - corners, axis=2)  # edge k: k to k+1
            short = edges.max(axis=1) <= h
            done.append(faces[short])
            f, k = faces[~short], edges.argmax(axis=1)[~short]
            f = np.take_along_axis(f, (k[:, None] + np.arange(3)) % 3, axis=1)  # longest: 0-1
            m = self._midpoints(f[:, 0], f[:, 1])
            faces = np.concatenate(
                (np.stack((f[:, 0], m, f[:, 2]), axis=1), np.stack((m, f[:, 1], f[:, 2]), axis=1))
            )
        return np.concatenate(done)

    def _midpoints(self, i: NDArray[np.int64], j: NDArray[np.int64]) -> NDArray[np.int64]:
        """The row of each edge ``i``-``j``'s midpoint, the ones not made yet appended."""
        key = (np.minimum(i, j) << 32) | np.maximum(i, j)  # rows below 2**31
        unique, inverse = np.unique(key, return_inverse=True)
        at = np.searchsorted(self._keys, unique)
        seen = at < len(self._keys)
        seen[seen] = self._keys[at[seen]] == unique[seen]
        fresh = unique[~seen]
        rows = np.empty(len(unique), dtype=np.int64)
        rows[seen] = self._rows[at[seen]]
        rows[~seen] = len(self.vertices) + np.arange(len(fresh))
        ends = self.vertices[fresh >> 32], self.vertices[fresh & 0xFFFFFFFF]
        self.vertices = np.concatenate((self.vertices, 0.5 * (ends[0] + ends[1])))
        keys = np.concatenate((self._keys, fresh))
        order = np.argsort(keys, kind="stable")  # two sorted runs: merged in linear time
        self._keys, self._rows = keys[order], np.concatenate((self._rows, rows[~seen]))[order]
        return rows[inverse]


def _area(corners: Array) -> float:
    cross = np.cross(corners[:, 1] - corners[:, 0], corners[:, 2] - corners[:, 0])
    return 0.5 * float(np.linalg.norm(cross, axis=1).sum())


def _capsule_surface(a: Array, b: Array, r: float) -> tuple[Array, float]:
    """Points on a capsule's surface with every surface point within ``h`` of one, and ``h``:
    rings ``h`` apart on the cylinder and on each hemisphere, points ``h`` apart on a ring."""
    d = b - a
    length = float(np.linalg.norm(d))
    u = d / length if length > 1e-12 else np.array([0.0, 0.0, 1.0])
    area = 4.0 * np.pi * r * r + 2.0 * np.pi * r * length
    h = max(SPACING, float(np.sqrt(2.0 * area / _MAX_SAMPLES)))
    e1 = np.cross(u, [1.0, 0.0, 0.0] if abs(u[0]) < 0.9 else [0.0, 1.0, 0.0])
    e1 /= np.linalg.norm(e1)
    e2 = np.cross(u, e1)

    def ring(radius: float, centre: Array) -> Array:
        n = max(1, int(np.ceil(2.0 * np.pi * radius / h)))
        angle = 2.0 * np.pi * np.arange(n) / n
        return centre + radius * (np.cos(angle)[:, None] * e1 + np.sin(angle)[:, None] * e2)

    out = [ring(r, a + z * u) for z in np.linspace(0.0, length, int(np.ceil(length / h)) + 1)]
    for polar in np.linspace(0.0, 0.5 * np.pi, int(np.ceil(0.5 * np.pi * r / h)) + 1)[1:]:
        rim, rise = r * np.cos(polar), r * np.sin(polar)
        out += [ring(rim, a - rise * u), ring(rim, b + rise * u)]
    return np.vstack(out), h


class _Slack:
    """The slack of capsules over one refined mesh (module docstring): the mesh's vertices in
    a k-d tree, each capsule's surface samples and their distances kept once computed (a
    sample's distance only once it is on the union's surface: many never are)."""

    def __init__(self, vertices: Array) -> None:
        """`vertices`: the refined mesh's, each once."""
        from scipy.spatial import cKDTree

        # Splits at the middle of a cell, not at a median, and cells not shrunk to their
        # points: on points of a surface, queried from off it, the searches are about 3 times
        # faster (the same nearest points, found in fewer cells).
        self.tree = cKDTree(vertices, balanced_tree=False, compact_nodes=False)
        self._samples: dict[tuple, tuple[Array, Array, float]] = {}

    def samples(self, capsule: tuple[Array, Array, float]) -> tuple[Array, Array, float]:
        """A capsule's surface samples, their distances to the mesh (over-read; NaN until
        `per_capsule` needs them) and spacing."""
        key = (*capsule[0], *capsule[1], capsule[2])
        if key not in self._samples:
            points, h = _capsule_surface(*capsule)
            self._samples[key] = (points, np.full(len(points), np.nan), h)
        return self._samples[key]

    def per_capsule(self, capsules: list[tuple[Array, Array, float]]) -> list[tuple[Array, float]]:
        """For each capsule, the distances of its samples on the union's surface, and ``h``."""
        out = []
        for k, capsule in enumerate(capsules):
            points, dist, h = self.samples(capsule)
            keep = np.ones(len(points), dtype=bool)
            for j, (a, b, r) in enumerate(capsules):
                if j != k:
                    keep &= segment_distances(points, a, b) >= r - h
            missing = keep & np.isnan(dist)
            if missing.any():
                dist[missing] = self.tree.query(points[missing], eps=_EPS)[0]
            out.append((dist[keep], h))
        return out


def _hull_gap(points: Array, a: Array, b: Array, r: float) -> float:
    """How far the capsule reaches beyond the points' convex hull, at worst over directions."""
    D = _DIRECTIONS
    h_caps = np.maximum(a @ D.T, b @ D.T) + r
    return float((h_caps - (points @ D.T).max(axis=0)).max())


def _directions(n: int = 300) -> Array:
    """`n` near-uniform unit vectors (a Fibonacci sphere)."""
    k = np.arange(n) + 0.5
    z = 1.0 - 2.0 * k / n
    phi = np.pi * (1.0 + 5**0.5) * k
    rho = np.sqrt(1.0 - z * z)
    return np.column_stack((rho * np.cos(phi), rho * np.sin(phi), z))


_DIRECTIONS = _directions()


def _split(
    vertices: Array, triangles: NDArray[np.int64], centroids: Array, part: NDArray[np.int64]
) -> tuple[list[NDArray[np.int64]], list[tuple[Array, Array, float]]] | None:
    """`part` (rows of the refined mesh's `triangles`, vertex indices) cut in two at the middle
    of one of its two main principal axes, and the two halves' capsules: the cut whose capsules
    (on their principal axes) reach least beyond their halves' hulls. None when no cut leaves a
    triangle on both sides."""
    _, axes = _principal_frame(centroids[part])
    best = None
    for axis in axes[:2]:
        t = centroids[part] @ axis
        below = t <= 0.5 * (t.min() + t.max())
        halves = [part[below], part[~below]]
        if min(len(h) for h in halves) == 0:
            continue
        points = [hull_points(_used(vertices, triangles[h])) for h in halves]
        capsules = [_fit_one(p, refine=False) for p in points]
        gap = max(_hull_gap(p, *c) for p, c in zip(points, capsules, strict=True))
        if best is None or gap < best[0]:
            best = (gap, halves, points)
    return None if best is None else (best[1], [_fit_one(p) for p in best[2]])


def _worst(per: list[tuple[Array, float]]) -> float:
    """The slack bound of capsules from `_Slack.per_capsule`'s distances and spacings."""
    return max(float(d.max()) + h if d.size else 0.0 for d, h in per)


def _checked(vertices: Array, triangles: NDArray[np.int64]) -> Array:
    """The mesh's triangles as corners ``(n, 3, 3)``; an error without any, or with a corner
    not finite (no search would end on it)."""
    V = np.asarray(vertices, dtype=float).reshape(-1, 3)
    T = np.asarray(triangles, dtype=np.int64).reshape(-1, 3)
    if len(T) == 0:
        raise ValueError("cannot fit capsules to a mesh without triangles")
    corners = V[T]
    if not np.isfinite(corners).all():
        raise ValueError("cannot fit capsules to a mesh with a vertex that is not finite")
    return corners


def _fine(corners: Array) -> float:
    """The refinement of a mesh's surface for the slack (`SPACING`, coarser on large ones)."""
    return max(SPACING, float(np.sqrt(4.0 * _area(corners) / _MAX_TRIANGLES)))


def fit_capsules(vertices: Array, triangles: NDArray[np.int64]) -> Fit:
    """Capsules whose union holds the mesh's surface, as few as keep the worst slack at most
    `SLACK_TARGET`, at most `MAX_CAPSULES` (module docstring); the fit of least worst slack."""
    mesh = _checked(vertices, triangles)
    fine = _fine(mesh)
    points, index = np.unique(mesh.reshape(-1, 3), axis=0, return_inverse=True)
    refined = _Refined(points)
    cut_faces = refined.refine(index.reshape(-1, 3), max(_CUT_SPACING, fine))
    cut_vertices = refined.vertices
    refined.refine(cut_faces, fine)
    slack = _Slack(refined.vertices)
    centroids = cut_vertices[cut_faces].mean(axis=1)
    parts = [np.arange(len(cut_faces))]
    capsules = [_fit_one(hull_points(cut_vertices))]
    per = slack.per_capsule(capsules)
    best, idle = (_worst(per), list(capsules), per), 0
    while best[0] > SLACK_TARGET and len(capsules) < MAX_CAPSULES and idle < _PATIENCE:
        k = int(np.argmax([_worst([p]) for p in per]))
        cut = _split(cut_vertices, cut_faces, centroids, parts[k])
        if cut is None:
            break
        parts[k : k + 1], capsules[k : k + 1] = cut
        per = slack.per_capsule(capsules)
        idle = 0 if _worst(per) < best[0] else idle + 1
        if idle == 0:
            best = (_worst(per), list(capsules), per)
    worst_slack, capsules, per = best
    distances = np.concatenate([d for d, _ in per])
    a = np.array([c[0] for c in capsules])
    b = np.array([c[1] for c in capsules])
    r = np.array([c[2] for c in capsules])
    return Fit(a, b, r, float(np.median(distances)), worst_slack)


def cache_dir() -> Path:
    """Where fitted shapes are kept: ``$COOPIK_CACHE_DIR``, else the user cache folder."""
    env = os.environ.get(CACHE_ENV)
    if env:
        return Path(env)
    base = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
    return Path(base) / "coopik" / "fits"


def box_key(half: Array) -> str:
    """The cache key of a box's fit: its half sides and the version."""
    digest = hashlib.sha256(np.asarray(half, dtype=float).tobytes())
    digest.update(f"box-fit{FIT_VERSION}".encode())
    return digest.hexdigest()


def convex_key(points: Array) -> str:
    """The cache key of a convex element's fit: its points and the version."""
    digest = hashlib.sha256(np.asarray(points, dtype=float).tobytes())
    digest.update(f"convex-fit{FIT_VERSION}".encode())
    return digest.hexdigest()


def file_key(path: str | Path, scale: Array) -> str:
    """The cache key of a mesh file read at `scale`: its content hash, the scale, the version."""
    digest = hashlib.sha256(Path(path).read_bytes())
    digest.update(np.asarray(scale, dtype=float).tobytes())
    digest.update(f"fit{FIT_VERSION}".encode())
    return digest.hexdigest()


class FitCache:
    """Fitted capsules on disk, one JSON file per key; unreadable entries are refitted."""

    def __init__(self, directory: str | Path | None = None) -> None:
        """Use `directory` (default `cache_dir()`); it is created on the first write."""
        self.directory = Path(directory) if directory is not None else cache_dir()

    def get(self, key: str) -> Fit | None:
        """The fit stored under `key`, or None."""
        try:
            return Fit.from_json(json.loads((self.directory / f"{key}.json").read_text()))
        except (OSError, ValueError, KeyError, TypeError, IndexError):
            return None

    def put(self, key: str, fit: Fit) -> None:
        """Store `fit` atomically; a cache that cannot be written is skipped (it is a cache)."""
        write_json_atomic(self.directory / f"{key}.json", fit.to_json())


def write_json_atomic(path: Path, data: object) -> None:
    """Write `data` as JSON to `path` through a temporary file (never half-written), making
    its folder; a failure is skipped: the callers' files are caches."""
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(dir=path.parent, suffix=".tmp")
    except OSError:
        return
    try:
        with os.fdopen(fd, "w") as f:
            json.dump(data, f)
        os.replace(tmp, path)
    except OSError:
        Path(tmp).unlink(missing_ok=True)
