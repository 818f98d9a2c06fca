"""Every ``<collision>`` of a URDF as link capsules: primitives as themselves, meshes fitted.

Pinocchio reads the URDF's collision geometry (``pin.buildGeomFromUrdfString``, which resolves
and loads the meshes through coal); each geometry object becomes one `LinkShape`:

- a sphere or a capsule is itself (zero slack);
- a cylinder is its capsule (the segment of its axis, swept by its radius: the shipped robots
  mean their cylinders so); its hemispherical caps are its slack, up to the radius;
- a mesh, a convex (a mesh the URDF's ``<collision_checking>`` names ``<convex>``, which
  pinocchio reads as its hull) and a box get the capsules whose union holds its surface
  (`coopik.fitting.fit_capsules`: up to `coopik.fitting.MAX_CAPSULES`, as few as keep the
  slack within `coopik.fitting.SLACK_TARGET`); a fit is cached on disk by the mesh file's
  hash (a box's by its sides). A shape whose fit stays looser is `LinkShape.loose`:
  scenarios measure its pairs exactly (`coopik.exact`).

Capsules are expressed in the frame of the link that carries them, the frame the proximity
layer places every step.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path
from threading import Lock

import coal
import numpy as np
import pinocchio as pin
from numpy.typing import NDArray

from .fitting import SLACK_TARGET, Fit, FitCache, box_key, convex_key, file_key, fit_capsules
from .geometry import LinkCapsule
from .packages import missing_mesh_error, search_dirs

Array = NDArray[np.float64]

__all__ = [
    "FITTED_KINDS",
    "LinkShape",
    "collision_geometry",
    "link_shapes",
    "mesh_arrays",
    "mesh_file_fit",
]

FITTED_KINDS = ("mesh", "box")
"""The `LinkShape.kind` values whose capsules are fitted (and may be `LinkShape.loose`)."""


@dataclass(frozen=True)
class LinkShape:
    """One ``<collision>`` element as coopik sees it.

    Attributes:
        link: the link (frame) it is fixed to.
        name: pinocchio's name of the geometry object (``<link>_<k>``).
        kind: ``"sphere"``, ``"capsule"``, ``"cylinder"``, ``"box"`` or ``"mesh"``.
        capsules: the capsule(s) standing for it, in the link frame.
        slack_median: median over the capsules' surface of its distance to the element (m;
            `coopik.fitting`), 0 for spheres and capsules.
        slack_worst: the largest such distance, an upper bound (m): what the capsules can
            give away on any distance measured to them.
        mesh: the mesh file, for meshes.
    """

    link: str
    name: str
    kind: str
    capsules: tuple[LinkCapsule, ...]
    slack_median: float
    slack_worst: float
    mesh: str | None = None
    geometry: coal.CollisionGeometry | None = field(default=None, compare=False, repr=False)
    placement: pin.SE3 = field(default_factory=pin.SE3.Identity, compare=False, repr=False)

    @property
    def loose(self) -> bool:
        """A fitted shape whose worst slack is above `coopik.fitting.SLACK_TARGET`: measured
        exactly in scenarios (a cylinder never: it is read as its capsule)."""
        return self.kind in FITTED_KINDS and self.slack_worst > SLACK_TARGET

    @cached_property
    def exact(self) -> coal.CollisionGeometry:
        """The element for exact distances: a mesh's convex hull (built on first use, coal),
        a primitive itself; in the frame `placement` puts in the link frame.

        coal cannot store some hulls (a hull vertex with more neighbours than its index type
        holds: "Too many neighbors", seen on Centauro's meshes); such a mesh is measured on its
        own triangles, as FCL and MoveIt measure meshes: exact outside it, but a shape wholly
        inside reads the distance to the surface, not a penetration."""
        if self.geometry is None:
            raise ValueError(f"{self.name!r} on link {self.link!r} carries no geometry")
        if isinstance(self.geometry, coal.BVHModelBase):
            try:
                self.geometry.buildConvexHull(True, "Qt")
            except RuntimeError:
                return self.geometry
            return self.geometry.convex
        return self.geometry


_MESHES = coal.CachedMeshLoader()
"""The meshes this process has read, by file and scale (coal reads a file again when its
modification time changes): a pair of the same arm, or a robot loaded again, reads each mesh
once (a Kinova arm's collision meshes: about half a second the first time, 2 ms after)."""
_MESHES_LOCK = Lock()  # coal's cache is not safe to fill from two threads at once


def collision_geometry(
    model: pin.Model,
    urdf_text: str,
    where: str,
    package_dirs: Sequence[str | Path] | None = None,
    urdf_dir: Path | None = None,
) -> pin.GeometryModel:
    """The URDF's collision geometry as pinocchio loads it (meshes resolved as pinocchio does).

    `where` names the URDF in errors; `urdf_dir` anchors relative mesh paths. A mesh that
    cannot be found raises `coopik.packages.MeshNotFoundError` naming mesh, link and folders.
    """
    dirs = search_dirs(package_dirs, urdf_dir)
    try:
        with _MESHES_LOCK:
            return pin.buildGeomFromUrdfString(
                model, urdf_text, pin.COLLISION, package_dirs=dirs, mesh_loader=_MESHES
            )
    except ValueError as exc:
        if "could not be found" in str(exc):
            raise missing_mesh_error(urdf_text, where, dirs, str(exc)) from None
        raise ValueError(f"{where}: collision geometry could not be read: {exc}") from None


def mesh_arrays(bvh: coal.BVHModelBase | coal.Convex) -> tuple[Array, NDArray[np.int64]]:
    """Vertices (m, scaled as loaded) and triangle indices of a coal mesh, or of a convex
    (pinocchio's reading of a mesh the URDF's ``<collision_checking>`` names ``<convex>``)."""
    if isinstance(bvh, coal.Convex):
        V = np.array(bvh.points(), dtype=float).reshape(-1, 3)
        polygons = (bvh.polygons(i) for i in range(bvh.num_polygons))
        return V, np.array([(t[0], t[1], t[2]) for t in polygons], dtype=np.int64).reshape(-1, 3)
    V = np.array(bvh.vertices(), dtype=float).reshape(-1, 3)
    T = np.empty((bvh.num_tris, 3), dtype=np.int64)
    for i in range(bvh.num_tris):
        tri = bvh.tri_indices(i)
        T[i] = (tri[0], tri[1], tri[2])
    return V, T


def mesh_file_fit(path: str | Path, scale: Sequence[float] = (1.0, 1.0, 1.0)) -> Fit:
    """The capsule(s) fitted to a mesh file (STL, OBJ, DAE; read by coal), in its own frame,
    cached like the URDF meshes' (a world obstacle given as a mesh)."""
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"mesh file {str(path)!r} not found")
    scale = np.asarray(scale, dtype=float)
    cache = FitCache()
    key = file_key(path, scale)
    fit = cache.get(key)
    if fit is None:
        try:
            bvh = coal.MeshLoader().load(str(path), scale)
        except (RuntimeError, ValueError) as exc:
            raise ValueError(f"mesh file {str(path)!r} could not be read: {exc}") from None
        fit = fit_capsules(*mesh_arrays(bvh))
        cache.put(key, fit)
    return fit


def _box_mesh(half: Array) -> tuple[Array, NDArray[np.int64]]:
    """A box's corners and its 12 triangles."""
    signs = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)], dtype=float)
    quads = [(0, 1, 3, 2), (4, 6, 7, 5), (0, 4, 5, 1), (2, 3, 7, 6), (0, 2, 6, 4), (1, 5, 7, 3)]
    T = [t for a, b, c, d in quads for t in ((a, b, c), (a, c, d))]
    return signs * half, np.array(T, dtype=np.int64)


def _cylinder_slack(radius: float, half: float) -> tuple[float, float]:
    """Median and worst slack of a cylinder's capsule (`coopik.fitting`), exactly: its side
    is the cylinder's (0), and a cap point at polar angle ``a`` is ``r cos a`` off the end
    face, uniform in ``[0, r]`` over the cap's area (Archimedes)."""
    on_side = half / (half + radius)  # side area 4 pi r h over the whole 4 pi r (h + r)
    median = 0.0 if on_side >= 0.5 else radius * (0.5 - on_side) / (1.0 - on_side)
    return median, radius


def _fit(geometry: coal.CollisionGeometry, obj: pin.GeometryObject, cache: FitCache) -> Fit:
    """The capsule(s) of one geometry in its own frame."""
    if isinstance(geometry, coal.Sphere):
        zero = np.zeros((1, 3))
        return Fit(zero, zero, np.array([geometry.radius]), 0.0, 0.0)
    if isinstance(geometry, (coal.Cylinder, coal.Capsule)):
        a, b = np.array([[0.0, 0.0, -geometry.halfLength]]), np.array([[0, 0, geometry.halfLength]])
        r = np.array([geometry.radius])
        if isinstance(geometry, coal.Capsule):
            return Fit(a, b, r, 0.0, 0.0)
        return Fit(a, b, r, *_cylinder_slack(geometry.radius, geometry.halfLength))
    if isinstance(geometry, coal.Box):
        half = np.asarray(geometry.halfSide, dtype=float)
        return _cached(cache, box_key(half), lambda: fit_capsules(*_box_mesh(half)))
    if isinstance(geometry, coal.Convex):  # the mesh's hull: fitted to the hull, keyed by it
        V, T = mesh_arrays(geometry)
        return _cached(cache, convex_key(V), lambda: fit_capsules(V, T))
    if isinstance(geometry, coal.BVHModelBase):
        key = file_key(obj.meshPath, obj.meshScale) if Path(obj.meshPath).is_file() else None
        return _cached(cache, key, lambda: fit_capsules(*mesh_arrays(geometry)))
    raise ValueError(f"unsupported collision geometry {type(geometry).__name__}")


def _cached(cache: FitCache, key: str | None, make: Callable[[], Fit]) -> Fit:
    """The fit `cache` holds under `key`, else `make`'s, then kept under `key` (None: a mesh
    without a file to key it by, fitted every time)."""
    fit = cache.get(key) if key else None
    if fit is None:
        fit = make()
        if key:
            cache.put(key, fit)
    return fit


_KINDS = {
    coal.Sphere: "sphere",
    coal.Capsule: "capsule",
    coal.Cylinder: "cylinder",
    coal.Box: "box",
}


def link_shapes(
    model: pin.Model, geometry: pin.GeometryModel, cache: FitCache | None = None
) -> list[LinkShape]:
    """Every geometry object of `geometry` (built on `model`) as a `LinkShape`.

    Errors name the link of a geometry coopik cannot represent.
    """
    cache = cache or FitCache()
    out = []
    for obj in geometry.geometryObjects:
        frame = model.frames[obj.parentFrame]
        try:
            fit = _fit(obj.geometry, obj, cache)
        except ValueError as exc:
            raise ValueError(f"link {frame.name!r} <collision> {obj.name!r}: {exc}") from None
        M = frame.placement.actInv(obj.placement)  # geometry frame in the link frame
        R, p = M.rotation, M.translation
        capsules = tuple(
            LinkCapsule(frame.name, R @ a + p, R @ b + p, float(r))
            for a, b, r in zip(fit.a, fit.b, fit.radius, strict=True)
        )
        kind = next((k for t, k in _KINDS.items() if isinstance(obj.geometry, t)), "mesh")
        out.append(
            LinkShape(
                frame.name,
                obj.name,
                kind,
                capsules,
                fit.slack_median,
                fit.slack_worst,
                obj.meshPath if kind == "mesh" else None,
                obj.geometry,
                M,
            )
        )
    return out
