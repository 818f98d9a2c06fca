"""Exact distances on demand: every watched pair measured by coal on the collision elements.

The capsule kernels are the fast default; with ``Proximity(..., geometry="mesh")`` each pair is
measured instead between the URDF's own elements, a mesh by its convex hull, a primitive as
itself (`coopik.shapes.LinkShape.exact`), with coal's GJK/EPA (signed: minus the penetration
depth when they overlap). A hull is a lower bound: a concave mesh's hull can overlap another
element the mesh itself does not touch (two UR10 forearms 10 mm apart, their hulls 21 mm deep
in each other). So an overlap of a hull is confirmed on the mesh's own triangles: if those do
not touch, and neither nearest point lies behind its triangle's face (which an element wholly
inside a mesh would), the reading is their distance (positive). A sensor capsule given directly
(not from a URDF element) is measured as that capsule. One coal call per pair, from Python:
tens of microseconds each, for checks and for runs where the margin matters more than the
rate.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import coal
import numpy as np
import pinocchio as pin
from numpy.typing import NDArray

from .geometry import Box, Capsule, LinkCapsule, Sphere
from .model import DualArm
from .shapes import LinkShape

Array = NDArray[np.float64]
Obstacle = Sphere | Capsule | Box
_TINY = 1e-12


def _segment_frame(a: Array, b: Array) -> pin.SE3:
    """A placement whose origin is the segment's middle and whose z axis runs along it."""
    d = b - a
    length = float(np.linalg.norm(d))
    z = d / length if length > _TINY else np.array([0.0, 0.0, 1.0])
    R = pin.Quaternion.FromTwoVectors(np.array([0.0, 0.0, 1.0]), z).matrix()
    return pin.SE3(R, 0.5 * (a + b))


def capsule_element(capsule: LinkCapsule) -> tuple[coal.CollisionGeometry, pin.SE3]:
    """A link capsule as a coal capsule and its placement in the link frame."""
    length = float(np.linalg.norm(capsule.b - capsule.a))
    return coal.Capsule(capsule.radius, length), _segment_frame(capsule.a, capsule.b)


def obstacle_element(obstacle: Obstacle) -> tuple[coal.CollisionGeometry, pin.SE3]:
    """A world obstacle as a coal shape and its world placement."""
    if isinstance(obstacle, Sphere):
        return coal.Sphere(obstacle.radius), pin.SE3(np.eye(3), obstacle.center)
    if isinstance(obstacle, Capsule):
        length = float(np.linalg.norm(obstacle.b - obstacle.a))
        return coal.Capsule(obstacle.radius, length), _segment_frame(obstacle.a, obstacle.b)
    return coal.Box(*(2.0 * obstacle.half_extents)), pin.SE3(obstacle.rotation, obstacle.center)


Element = tuple[str, coal.CollisionGeometry, pin.SE3, coal.CollisionGeometry | None]
"""(link, coal geometry, placement in the link frame, the mesh's triangles when the geometry is
their hull, else None)."""


def sensor_elements(system: DualArm, sensors: Sequence[LinkCapsule]) -> list[Element]:
    """One exact element per URDF element with a sensor capsule, and per capsule given
    directly."""
    owner: dict[int, LinkShape] = {id(c): shape for shape in system.shapes for c in shape.capsules}
    out: list[Element] = []
    seen: set[int] = set()
    for capsule in sensors:
        shape = owner.get(id(capsule))
        if shape is None or shape.geometry is None:
            out.append((capsule.link, *capsule_element(capsule), None))
        elif id(shape) not in seen:
            seen.add(id(shape))
            hull = shape.exact
            triangles = shape.geometry if hull is not shape.geometry else None
            out.append((shape.link, hull, shape.placement, triangles))
    return out


class ExactPairs:
    """Given pairs of `sensor_elements`: link against link, or link against a world obstacle."""

    def __init__(
        self,
        system: DualArm,
        sensors: Sequence[LinkCapsule],
        obstacles: Mapping[str, Obstacle],
        pairs: Sequence[tuple[str, str]],
    ) -> None:
        """Build every element pair of `pairs` once (``(link, link)`` or ``(link, obstacle
        name)``, each element of the first against each of the second); `read` measures them
        at the system's last update."""
        self.system = system
        on_link: dict[str, list[tuple[object, pin.SE3, object]]] = {}
        for link, geometry, placement, triangles in sensor_elements(system, sensors):
            on_link.setdefault(link, []).append((geometry, placement, triangles))
        # (label, frame a, geometry a, placement a, frame b or -1, geometry b, placement b)
        self._pairs: list[tuple[str, int, object, pin.SE3, int, object, pin.SE3]] = []
        # per pair, (triangles a, triangles b) when a hull stands for either (else None)
        self._triangles: list[tuple[object, object] | None] = []
        for la, lb in pairs:
            fa = system.frame_id(la)
            if lb in obstacles:
                others = [(-1, *obstacle_element(obstacles[lb]), None)]
            else:
                fb = system.frame_id(lb)
                others = [(fb, g, M, t) for g, M, t in on_link.get(lb, [])]
            for ga, Ma, ta in on_link.get(la, []):
                for fb, gb, Mb, tb in others:
                    self._pairs.append((f"{la}|{lb}", fa, ga, Ma, fb, gb, Mb))
                    hulls = ta is not None or tb is not None
                    self._triangles.append(
                        (ga if ta is None else ta, gb if tb is None else tb) if hulls else None
                    )
        self.labels = tuple(p[0] for p in self._pairs)
        # each mesh's vertices (link frame, as loaded), read once for `_behind`
        self._vertices = {
            id(mesh): np.asarray(mesh.vertices(), dtype=float).reshape(-1, 3)
            for pair in self._triangles
            if pair
            for mesh in pair
            if isinstance(mesh, coal.BVHModelBase)
        }
        self._collision_request = coal.CollisionRequest()
        self._request = coal.DistanceRequest()
        self._result = coal.DistanceResult()

    def _world(self, frame: int, placement: pin.SE3) -> coal.Transform3s:
        M = self.system.data.oMf[frame] * placement if frame >= 0 else placement
        return coal.Transform3s(M.rotation, M.translation)

    def read(self) -> tuple[Array, Array, Array, Array, NDArray[np.int64], NDArray[np.int64]]:
        """Distances, points on a and b, normals (b towards a) and frames of every pair."""
        n = len(self._pairs)
        distance, pa, pb, normal = np.zeros(n), np.zeros((n, 3)), np.zeros((n, 3)), np.zeros((n, 3))
        result = self._result
        for k, (_, fa, ga, Ma, fb, gb, Mb) in enumerate(self._pairs):
            result.clear()
            d = coal.distance(
                ga, self._world(fa, Ma), gb, self._world(fb, Mb), self._request, result
            )
            pa[k], pb[k] = result.getNearestPoint1(), result.getNearestPoint2()
            apart = self._on_triangles(k) if d <= 0.0 and self._triangles[k] else None
            if apart is not None:
                d, pa[k], pb[k] = apart
            distance[k] = d
            gap = pa[k] - pb[k]
            size = float(np.linalg.norm(gap))
            # coal's normal points from a to b; ours from b towards a
            normal[k] = gap / size if size > 1e-9 and d > 0 else -np.asarray(result.normal)
        frames_a = np.array([p[1] for p in self._pairs], dtype=np.int64)
        frames_b = np.array([p[4] for p in self._pairs], dtype=np.int64)
        return distance, pa, pb, normal, frames_a, frames_b

    def _on_triangles(self, k: int) -> tuple[float, Array, Array] | None:
        """Pair `k`, whose hull overlaps, on the meshes' own triangles: their distance and
        nearest points when they are apart; None (the hull's reading stands) when they touch,
        or when a nearest point lies behind its triangle's face (the other element may be
        wholly inside that mesh, whose triangles it then does not cross)."""
        _, fa, _, Ma, fb, _, Mb = self._pairs[k]
        ta, tb = self._triangles[k]
        Xa, Xb = self._world(fa, Ma), self._world(fb, Mb)
        if coal.collide(ta, Xa, tb, Xb, self._collision_request, coal.CollisionResult()):
            return None
        result = coal.DistanceResult()
        d = float(coal.distance(ta, Xa, tb, Xb, self._request, result))
        pa, pb = result.getNearestPoint1(), result.getNearestPoint2()
        # coal puts a mesh's triangle in b1 unless both are meshes (b2 is then -1), either order
        meshes = isinstance(ta, coal.BVHModelBase) and isinstance(tb, coal.BVHModelBase)
        on_b = result.b2 if meshes else result.b1
        if self._behind(ta, Xa, result.b1, pb - pa) or self._behind(tb, Xb, on_b, pa - pb):
            return None
        return d, pa, pb

    def _behind(self, geometry: object, X: coal.Transform3s, triangle: int, out: Array) -> bool:
        """Whether `out` (from a nearest point on triangle `triangle` of mesh `geometry` placed
        at `X`) points behind that triangle's face (its normal by the file's vertex order,
        outwards on a closed mesh); never for a primitive."""
        if not isinstance(geometry, coal.BVHModelBase):
            return False
        V = self._vertices[id(geometry)]
        t = geometry.tri_indices(triangle)
        a, b, c = V[t[0]], V[t[1]], V[t[2]]
        normal = X.getRotation() @ np.cross(b - a, c - a)
        return float(normal @ out) <= 0.0
