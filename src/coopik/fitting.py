"""Bounding capsules fitted to point sets (mesh vertices), their fit slack, and a disk cache.

The collision kernels know capsules, so every ``<collision>`` mesh of a URDF is replaced by
capsules that contain it. A capsule around a convex set is conservative for distances: the
distance between two capsules is never more than the distance between what they contain.
The fit makes them tight:

- the objective is the capsule's mean width ``2 r + L / 2`` (``L`` the segment length): the
  average, over directions, of how far the capsule reaches out, so minimising it minimises the
  average distance the controller gives away;
- for an axis (a line), the best radius is found by a bounded scalar search (the objective is
  convex in ``r``), with the segment's ends the tightest that enclose every vertex at that
  radius: containment holds by construction, not by tolerance;
- the axis starts at the principal axis of the vertices and is refined by Nelder-Mead over its
  direction and offset.

`fit_slack` reports how much farther out than the points' convex hull the capsules reach, by
direction (the support-function gap; its maximum over directions is the Hausdorff distance of
the two convex sets). `FitCache` keeps fitted capsules on disk, keyed by the mesh file's hash.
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

FIT_VERSION = 1
"""Part of every cache key: bump it when the fitting changes what it returns."""
CACHE_ENV = "COOPIK_CACHE_DIR"
"""Environment variable that relocates the fitted-shape cache."""
SPLIT_GAIN = 0.7
"""Two capsules replace one when their median slack is below this fraction of one's."""
_PAD = 1e-7  # metres added to every fitted radius: containment survives round-off


@dataclass(frozen=True)
class Fit:
    """Capsules ``(a_k, b_k, r_k)`` in the points' frame and their slack (m) over the hull."""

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


def _on_line(points: Array, p: Array, u: Array) -> tuple[Array, Array]:
    """Coordinates along the unit axis ``u`` through ``p`` and squared distances to it."""
    rel = points - p
    t = rel @ u
    perp2 = np.maximum(np.einsum("ij,ij->i", rel, rel) - t * t, 0.0)
    return t, perp2


def _ends(t: Array, perp2: Array, r: float) -> tuple[float, float]:
    """The shortest segment ``[t0, t1]`` on the axis whose capsule of radius `r` holds all."""
    s = np.sqrt(np.maximum(r * r - perp2, 0.0))
    t1, t0 = float(np.max(t - s)), float(np.min(t + s))
    if t1 < t0:  # a sphere on the axis suffices: any point of [t1, t0]
        mid = 0.5 * (t0 + t1)
        return mid, mid
    return t0, t1


def _best_on_axis(t: Array, perp2: Array) -> tuple[float, float, float, float]:
    """Radius and ends minimising the mean width on one axis: ``(cost, r, t0, t1)``."""
    from scipy.optimize import minimize_scalar  # scipy.optimize when a capsule is fitted

    r_min = float(np.sqrt(perp2.max()))
    span = float(t.max() - t.min())

    def cost(r: float) -> float:
        t0, t1 = _ends(t, perp2, r)
        return 2.0 * r + 0.5 * (t1 - t0)

    if span <= 1e-12:
        return cost(r_min), r_min, *_ends(t, perp2, r_min)
    res = minimize_scalar(
        cost, bounds=(r_min, r_min + span), method="bounded", options={"xatol": 1e-6}
    )
    r = float(res.x) if res.fun < cost(r_min) else r_min
    return cost(r), r, *_ends(t, perp2, r)


def _fit_one(points: Array) -> tuple[Array, Array, float]:
    """The tightest capsule (mean width) holding every point: ``(a, b, r)``."""
    from scipy.optimize import minimize

    points = hull_points(points)
    centre, axes = _principal_frame(points)
    scale = float(np.ptp(points, axis=0).max()) or 1.0

    def line(x: Array) -> tuple[Array, Array]:
        u = axes[0] + x[0] * axes[1] + x[1] * axes[2]
        return centre + scale * (x[2] * axes[1] + x[3] * axes[2]), u / np.linalg.norm(u)

    def cost(x: Array) -> float:
        p, u = line(x)
        return _best_on_axis(*_on_line(points, p, u))[0]

    x0 = np.zeros(4)
    if len(points) > 1:
        res = minimize(
            cost, x0, method="Nelder-Mead", options={"xatol": 1e-5, "fatol": 1e-7, "maxiter": 400}
        )
        x0 = res.x if res.fun <= cost(np.zeros(4)) else x0
    p, u = line(x0)
    t, perp2 = _on_line(points, p, u)
    _, r, t0, t1 = _best_on_axis(t, perp2)
    a, b = p + t0 * u, p + t1 * u
    # Exact containment, whatever the optimiser's round-off: grow r to the farthest point.
    r = max(r, float(segment_distances(points, a, b).max())) + _PAD
    return a, b, r


def segment_distances(points: Array, a: Array, b: Array) -> Array:
    """Distance of each point to the segment ``a``-``b``."""
    d = b - a
    dd = float(d @ d)
    s = np.clip((points - a) @ d / dd, 0.0, 1.0) if dd > 0 else np.zeros(len(points))
    return np.linalg.norm(points - (a + s[:, None] * d), axis=1)


def _directions(n: int = 1000) -> Array:
    """`n` near-uniform unit vectors (a Fibonacci sphere)."""
    k = np.arange(n) + 0.5
    z = 1.0 - 2.0 * k / n
    phi = np.pi * (1.0 + 5**0.5) * k
    rho = np.sqrt(1.0 - z * z)
    return np.column_stack((rho * np.cos(phi), rho * np.sin(phi), z))


_DIRECTIONS = _directions()


def fit_slack(points: Array, a: Array, b: Array, radius: Array) -> tuple[float, float]:
    """Median and worst, over 1000 directions, of how far the capsules reach beyond the hull.

    In direction ``d`` that is ``max_k (max(d.a_k, d.b_k) + r_k) - max_i d.p_i``: the distance
    a far obstacle on that side loses to the capsules. The worst is the Hausdorff distance of
    the capsules' hull and the points' hull (to the sampling of directions).
    """
    D = _DIRECTIONS
    h_points = (hull_points(points) @ D.T).max(axis=0)
    h_caps = (np.maximum(np.asarray(a) @ D.T, np.asarray(b) @ D.T) + radius[:, None]).max(axis=0)
    gap = h_caps - h_points
    return float(np.median(gap)), float(gap.max())


def fit_capsules(vertices: Array, triangles: NDArray[np.int64] | None = None) -> Fit:
    """One capsule holding every vertex, or two when two fit much better.

    With `triangles`, a split along the fitted axis gives each half every triangle that
    touches it, so the two capsules hold every triangle whole (the mesh surface), not only
    its vertices. Two are kept when their median slack is below `SPLIT_GAIN` times one's.
    """
    V = np.asarray(vertices, dtype=float).reshape(-1, 3)
    if len(V) == 0:
        raise ValueError("cannot fit a capsule to an empty mesh")
    a, b, r = _fit_one(V)
    one = Fit(a[None], b[None], np.array([r]), *fit_slack(V, a[None], b[None], np.array([r])))
    if triangles is None or len(triangles) < 8 or one.slack_median <= 1e-6:
        return one
    T = np.asarray(triangles, dtype=np.int64).reshape(-1, 3)
    axis = (b - a) / max(float(np.linalg.norm(b - a)), 1e-12)
    t = V @ axis
    cut = float(np.median(t))
    halves = [np.unique(T[(t[T] <= cut).any(axis=1)]), np.unique(T[(t[T] >= cut).any(axis=1)])]
    if min(len(h) for h in halves) < 4:
        return one
    parts = [_fit_one(V[h]) for h in halves]
    A = np.array([p[0] for p in parts])
    B = np.array([p[1] for p in parts])
    R = np.array([p[2] for p in parts])
    two = Fit(A, B, R, *fit_slack(V, A, B, R))
    return two if two.slack_median < SPLIT_GAIN * one.slack_median else one


def cache_dir() -> Path:
    """Where fitted shapes are kept: ``$COOPIK_CACHE_DIR``, else the user cache folder."""
    env = os.environ.get(CACHE_ENV)
    if env:
        return Path(env)
    base = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
    return Path(base) / "coopik" / "fits"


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
