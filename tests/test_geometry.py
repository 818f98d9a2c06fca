"""`coopik.geometry` against independent truth.

- Segment-segment and separated segment-box distances: the distance from a point of one
  segment to the other shape is convex along the segment, so a dense grid refined by bounded
  Brent (`minimize_scalar`) gives the exact minimum; the point-segment and point-box distances
  here are written independently of the kernels.
- Penetration depth of a segment into a box: the distance from the origin to the boundary of
  the Minkowski difference ``box - segment``, from the facets Qhull finds for the convex hull
  of its 16 vertices (no separating-axis enumeration, unlike the kernel).
- coal's GJK/EPA signed distance, on random cases.
"""

from __future__ import annotations

import dataclasses
import math

import coal
import numpy as np
import pinocchio as pin
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.optimize import minimize_scalar
from scipy.spatial import ConvexHull
from scipy.spatial.transform import Rotation

from coopik.geometry import (
    Box,
    Capsule,
    LinkCapsule,
    PairDistances,
    Sphere,
    capsule_box,
    capsule_capsule,
    capsules_from_urdf,
)

TOL = 1e-8  # distances (m); the brute-force minimum is exact to ~1e-12
GRID = np.linspace(0.0, 1.0, 2001)


# --- independent truth ------------------------------------------------------------------------


def point_segment_distance(p: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Distance from points ``p`` (..., 3) to the segment ``a``-``b``."""
    d = b - a
    dd = float(d @ d)
    t = np.zeros(p.shape[:-1]) if dd == 0 else np.clip((p - a) @ d / dd, 0.0, 1.0)
    return np.linalg.norm(p - (a + t[..., None] * d), axis=-1)


def box_signed_distance(p: np.ndarray, R: np.ndarray, c: np.ndarray, h: np.ndarray) -> np.ndarray:
    """Signed distance from points ``p`` (..., 3) to the box (negative inside)."""
    u = np.abs((p - c) @ R) - h
    return np.linalg.norm(np.maximum(u, 0.0), axis=-1) + np.minimum(u.max(axis=-1), 0.0)


def minimise_along(f, a0: np.ndarray, a1: np.ndarray) -> float:
    """min over s in [0, 1] of the convex ``f(a0 + s (a1 - a0))``: grid, then bounded Brent."""
    values = f(a0 + GRID[:, None] * (a1 - a0))
    k = int(np.argmin(values))
    lo, hi = GRID[max(k - 1, 0)], GRID[min(k + 1, len(GRID) - 1)]
    refined = minimize_scalar(
        lambda s: float(f((a0 + s * (a1 - a0))[None])[0]),
        bounds=(lo, hi),
        method="bounded",
        options={"xatol": 1e-13},
    )
    return min(float(values[k]), float(refined.fun))


def segment_segment_truth(a0, a1, b0, b1) -> float:
    return minimise_along(lambda p: point_segment_distance(p, b0, b1), a0, a1)


def segment_box_truth(a0, a1, R, c, h) -> float:
    """Signed distance of a segment and a box: minus the penetration depth when they overlap."""
    deepest = minimise_along(lambda p: box_signed_distance(p, R, c, h), a0, a1)
    if deepest > 0:
        return deepest
    corners = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)]) * h
    ends = np.array([a0, a1]) - c
    # Minkowski difference box - segment, in world orientation; origin inside when they overlap.
    vertices = (corners @ R.T)[:, None, :] - ends[None, :, :]
    hull = ConvexHull(vertices.reshape(-1, 3))
    return -float(np.min(-hull.equations[:, 3]))  # equations: n.x + offset <= 0, |n| = 1


def check_witnesses(res: PairDistances, a0, a1, ra, on_b) -> None:
    """Witness points on the surfaces, unit normal, ``point_a - point_b = distance * normal``."""
    assert np.all(np.isfinite(res.normal))
    np.testing.assert_allclose(np.linalg.norm(res.normal, axis=1), 1.0, atol=1e-12)
    for i in range(len(res)):
        assert point_segment_distance(res.point_a[i], a0[i], a1[i]) == pytest.approx(
            ra[i], abs=1e-9
        )
        assert on_b(i, res.point_b[i]) == pytest.approx(0.0, abs=1e-9)
    np.testing.assert_allclose(
        res.point_a - res.point_b, res.distance[:, None] * res.normal, atol=1e-9
    )
    separated = res.distance > 0
    np.testing.assert_allclose(
        np.linalg.norm(res.point_a - res.point_b, axis=1)[separated],
        res.distance[separated],
        atol=1e-9,
    )


def rotations(rng: np.random.Generator, n: int) -> np.ndarray:
    return Rotation.random(n, random_state=rng).as_matrix()


# --- capsule-capsule --------------------------------------------------------------------------

KINDS = ["general", "parallel", "collinear", "crossing", "point_a", "point_b", "points", "near"]


def capsule_pairs(rng: np.random.Generator, kind: str, n: int):
    """``n`` random capsule pairs of one kind: end points and radii."""
    a0 = rng.uniform(-1, 1, (n, 3))
    da = rng.normal(scale=0.6, size=(n, 3))
    b0 = rng.uniform(-1, 1, (n, 3))
    db = rng.normal(scale=0.6, size=(n, 3))
    if kind in ("parallel", "near"):
        db = da * rng.uniform(-2, 2, (n, 1))
        if kind == "near":
            db += rng.normal(scale=1e-9, size=(n, 3))
    elif kind == "collinear":
        b0 = a0 + da * rng.uniform(-2, 2, (n, 1))
        db = da * rng.uniform(-2, 2, (n, 1))
    elif kind == "crossing":
        x = rng.uniform(-1, 1, (n, 3))
        a0 = x - rng.uniform(0, 1, (n, 1)) * da
        b0 = x - rng.uniform(0, 1, (n, 1)) * db
    if kind in ("point_a", "points"):
        da[:] = 0
    if kind in ("point_b", "points"):
        db[:] = 0
    return a0, a0 + da, rng.uniform(0.01, 0.2, n), b0, b0 + db, rng.uniform(0.01, 0.2, n)


@pytest.mark.parametrize("kind", KINDS)
def test_capsule_capsule_against_brute_force(kind: str) -> None:
    rng = np.random.default_rng(KINDS.index(kind))
    a0, a1, ra, b0, b1, rb = capsule_pairs(rng, kind, 60)
    res = capsule_capsule(a0, a1, ra, b0, b1, rb)
    truth = np.array([segment_segment_truth(*args) for args in zip(a0, a1, b0, b1, strict=True)])
    np.testing.assert_allclose(res.distance, truth - ra - rb, atol=TOL)
    check_witnesses(res, a0, a1, ra, lambda i, p: point_segment_distance(p, b0[i], b1[i]) - rb[i])


def test_capsule_capsule_crossing_normal_is_perpendicular_to_a() -> None:
    rng = np.random.default_rng(7)
    # Exactly crossing segments (through a common point at a grid value), parallel overlapping
    # ones, a point on a segment and coincident points.
    x = np.array([0.25, -0.5, 0.125])
    a0 = x - np.array([[0.5, 0, 0], [0, 0, 0.25], [0, 0, 0], [0, 0, 0], [0.5, 0.5, 0]])
    a1 = x + np.array([[0.5, 0, 0], [0, 0, 0.75], [0, 0, 0], [0, 0, 0], [0.5, 0.5, 0]])
    b0 = x - np.array([[0, 0.5, 0], [0, 0, 0.5], [0, 1, 0], [0, 0, 0], [0.25, 0.25, 0]])
    b1 = x + np.array([[0, 0.25, 0], [0, 0, 0.5], [0, 1, 0], [0, 0, 0], [1, 1, 0]])
    ra, rb = rng.uniform(0.01, 0.1, 5), rng.uniform(0.01, 0.1, 5)
    res = capsule_capsule(a0, a1, ra, b0, b1, rb)
    np.testing.assert_allclose(res.distance, -ra - rb, atol=1e-12)
    np.testing.assert_allclose(np.linalg.norm(res.normal, axis=1), 1.0)
    np.testing.assert_allclose(np.einsum("ij,ij->i", res.normal, a1 - a0), 0.0, atol=1e-12)
    np.testing.assert_allclose(res.normal[0], [0, 0, 1])  # x cross y
    check_witnesses(res, a0, a1, ra, lambda i, p: point_segment_distance(p, b0[i], b1[i]) - rb[i])
    again = capsule_capsule(a0, a1, ra, b0, b1, rb)
    np.testing.assert_array_equal(again.normal, res.normal)  # deterministic


coords = st.floats(-1.0, 1.0, allow_nan=False, allow_subnormal=False)
vectors = st.tuples(coords, coords, coords).map(np.array)
radii = st.floats(0.001, 0.3)


@st.composite
def capsule_pair(draw):
    kind = draw(st.sampled_from(KINDS))
    a0, da, b0, db = (draw(vectors) for _ in range(4))
    if kind in ("parallel", "near", "collinear"):
        db = da * draw(st.floats(-2, 2))
        if kind == "near":
            db = db + draw(vectors) * 1e-9
        if kind == "collinear":
            b0 = a0 + da * draw(st.floats(-2, 2))
    elif kind == "crossing":
        x = draw(vectors)
        a0 = x - draw(st.floats(0, 1)) * da
        b0 = x - draw(st.floats(0, 1)) * db
    if kind in ("point_a", "points"):
        da = np.zeros(3)
    if kind in ("point_b", "points"):
        db = np.zeros(3)
    return a0, a0 + da, draw(radii), b0, b0 + db, draw(radii)


@settings(max_examples=300, deadline=None)
@given(pair=capsule_pair())
def test_capsule_capsule_hypothesis(pair) -> None:
    a0, a1, ra, b0, b1, rb = (np.atleast_1d(np.asarray(x, dtype=float))[None] for x in pair)
    ra, rb = ra[:, 0], rb[:, 0]
    res = capsule_capsule(a0, a1, ra, b0, b1, rb)
    truth = segment_segment_truth(a0[0], a1[0], b0[0], b1[0])
    assert res.distance[0] == pytest.approx(truth - ra[0] - rb[0], abs=TOL)
    check_witnesses(res, a0, a1, ra, lambda i, p: point_segment_distance(p, b0[i], b1[i]) - rb[i])


def test_capsule_capsule_batch_equals_rows_and_symmetry() -> None:
    rng = np.random.default_rng(3)
    a0, a1, ra, b0, b1, rb = capsule_pairs(rng, "general", 40)
    res = capsule_capsule(a0, a1, ra, b0, b1, rb)
    for i in (0, 17, 39):
        row = capsule_capsule(
            a0[i : i + 1], a1[i : i + 1], ra[i : i + 1], b0[i : i + 1], b1[i : i + 1], rb[i : i + 1]
        )
        np.testing.assert_allclose(row.distance, res.distance[i : i + 1], atol=1e-15)
        np.testing.assert_allclose(row.normal, res.normal[i : i + 1], atol=1e-15)
    swapped = capsule_capsule(b0, b1, rb, a0, a1, ra)
    np.testing.assert_allclose(swapped.distance, res.distance, atol=1e-12)
    np.testing.assert_allclose(swapped.normal, -res.normal, atol=1e-9)


def test_sphere_sphere_and_sphere_capsule_closed_form() -> None:
    c1, c2 = np.array([[0.0, 0, 0]]), np.array([[1.0, 2, 2]])
    res = capsule_capsule(c1, c1, [0.5], c2, c2, [0.25])
    assert res.distance[0] == pytest.approx(3 - 0.75)
    np.testing.assert_allclose(res.normal[0], -c2[0] / 3, atol=1e-12)
    np.testing.assert_allclose(res.point_a[0], -0.5 * res.normal[0], atol=1e-12)
    # A sphere beside the middle of a capsule along x.
    res = capsule_capsule(
        [[-1.0, 0, 0]], [[1.0, 0, 0]], [0.1], [[0.3, 0.5, 0]], [[0.3, 0.5, 0]], [0.2]
    )
    assert res.distance[0] == pytest.approx(0.2)
    np.testing.assert_allclose(res.normal[0], [0, -1, 0], atol=1e-12)
    np.testing.assert_allclose(res.point_b[0], [0.3, 0.3, 0], atol=1e-12)


# --- capsule-box ------------------------------------------------------------------------------

BOX_KINDS = ["general", "inside", "crossing", "axis", "face_parallel", "on_face", "point"]


def capsule_box_cases(rng: np.random.Generator, kind: str, n: int):
    """``n`` random capsule-box pairs of one kind (capsule end points, radius, box)."""
    R = rotations(rng, n)
    c = rng.uniform(-0.3, 0.3, (n, 3))
    h = rng.uniform(0.05, 0.6, (n, 3))
    p0 = rng.uniform(-1.2, 1.2, (n, 3))  # box frame
    p1 = rng.uniform(-1.2, 1.2, (n, 3))
    if kind == "inside":
        p0, p1 = (rng.uniform(-1, 1, (n, 3)) * h for _ in range(2))
    elif kind == "crossing":
        p0 = rng.uniform(-0.9, 0.9, (n, 3)) * h
    elif kind == "axis":  # along a box axis, so d x e_i vanishes for that axis
        p1 = p0.copy()
        axis = rng.integers(0, 3, n)
        p1[np.arange(n), axis] += rng.uniform(-1.5, 1.5, n)
    elif kind in ("face_parallel", "on_face"):
        axis = rng.integers(0, 3, n)
        level = rng.choice([-1.0, 1.0], n) * h[np.arange(n), axis]
        if kind == "face_parallel":
            level *= rng.uniform(0.5, 2.0, n)
        p0[np.arange(n), axis] = level
        p1[np.arange(n), axis] = level
    elif kind == "point":
        p1 = p0.copy()
        p0[: n // 2] = rng.uniform(-1, 1, (n // 2, 3)) * h[: n // 2]  # half of them inside
        p1[: n // 2] = p0[: n // 2]
    a0 = np.einsum("nij,nj->ni", R, p0) + c
    a1 = np.einsum("nij,nj->ni", R, p1) + c
    return a0, a1, rng.uniform(0.005, 0.15, n), R, c, h


@pytest.mark.parametrize("kind", BOX_KINDS)
def test_capsule_box_against_brute_force(kind: str) -> None:
    rng = np.random.default_rng(100 + BOX_KINDS.index(kind))
    a0, a1, ra, R, c, h = capsule_box_cases(rng, kind, 50)
    res = capsule_box(a0, a1, ra, R, c, h)
    truth = np.array([segment_box_truth(*args) for args in zip(a0, a1, R, c, h, strict=True)])
    np.testing.assert_allclose(res.distance, truth - ra, atol=TOL)
    # Never deeper than the deepest point of the segment alone would say, and never positive
    # when a sample of the segment is inside the box.
    deepest = np.array(
        [
            box_signed_distance(a0[i] + GRID[:, None] * (a1[i] - a0[i]), R[i], c[i], h[i]).min()
            for i in range(len(ra))
        ]
    )
    assert np.all(res.distance <= deepest - ra + TOL)
    check_witnesses(res, a0, a1, ra, lambda i, p: box_signed_distance(p, R[i], c[i], h[i]))
    if kind in ("inside", "crossing"):
        assert np.all(res.distance < -ra)


@st.composite
def capsule_box_case(draw):
    kind = draw(st.sampled_from(BOX_KINDS))
    seed = draw(st.integers(0, 2**32 - 1))
    scale = draw(st.sampled_from([1e-3, 1.0, 10.0]))
    a0, a1, ra, R, c, h = capsule_box_cases(np.random.default_rng(seed), kind, 1)
    return a0 * scale, a1 * scale, ra * scale, R, c * scale, h * scale


@settings(max_examples=200, deadline=None)
@given(case=capsule_box_case())
def test_capsule_box_hypothesis(case) -> None:
    a0, a1, ra, R, c, h = case
    res = capsule_box(a0, a1, ra, R, c, h)
    size = float(np.max(np.abs(np.concatenate((a0, a1, c, h)))))
    truth = segment_box_truth(a0[0], a1[0], R[0], c[0], h[0])
    assert res.distance[0] == pytest.approx(truth - ra[0], abs=TOL * max(size, 1.0))
    check_witnesses(res, a0, a1, ra, lambda i, p: box_signed_distance(p, R[i], c[i], h[i]))


def coal_capsule_box(a0, a1, ra, R, c, h):
    """coal's signed distance and normal (B -> A) for each pair."""
    request = coal.DistanceRequest()
    request.gjk_tolerance = 1e-12
    request.epa_tolerance = 1e-12
    distance, normal = [], []
    for i in range(len(ra)):
        axis = a1[i] - a0[i]
        length = float(np.linalg.norm(axis))
        z = axis / length
        x = np.cross(z, [1.0, 0, 0] if abs(z[0]) < 0.9 else [0, 1.0, 0])
        x /= np.linalg.norm(x)
        frame = coal.Transform3s(np.column_stack((x, np.cross(z, x), z)), 0.5 * (a0[i] + a1[i]))
        result = coal.DistanceResult()
        distance.append(
            coal.distance(
                coal.Capsule(ra[i], length),
                frame,
                coal.Box(*(2 * h[i])),
                coal.Transform3s(R[i], c[i]),
                request,
                result,
            )
        )
        normal.append(-np.asarray(result.normal))
    return np.array(distance), np.array(normal)


def test_capsule_box_against_coal() -> None:
    rng = np.random.default_rng(5)
    cases = [capsule_box_cases(rng, kind, 200) for kind in ("general", "inside", "crossing")]
    a0, a1, ra, R, c, h = (np.concatenate(parts) for parts in zip(*cases, strict=True))
    res = capsule_box(a0, a1, ra, R, c, h)
    distance, normal = coal_capsule_box(a0, a1, ra, R, c, h)
    np.testing.assert_allclose(res.distance, distance, atol=1e-8)
    assert np.sum(res.distance < -ra) > 300  # many segments penetrate
    # The separation vector of disjoint convex sets is unique, so normals must agree there.
    apart = res.distance > 1e-6
    np.testing.assert_allclose(res.normal[apart], normal[apart], atol=1e-6)


def test_capsule_box_closed_form_and_batch() -> None:
    R = np.eye(3)[None].repeat(4, axis=0)
    c = np.zeros((4, 3))
    h = np.array([[0.1, 0.2, 0.3]] * 4)
    a0 = np.array([[0.5, 0, -1], [0.05, -0.1, 0], [0, 0, 0.3], [0.3, 0.4, 0.5]])
    a1 = np.array([[0.5, 0, 1], [0.05, 0.1, 0], [0, 0, 0.3], [0.3, 0.4, 0.5]])
    ra = np.array([0.1, 0.01, 0.05, 0.02])
    res = capsule_box(a0, a1, ra, R, c, h)
    # Beside the +x face; inside, pushed out through +x (0.05 deep); a sphere centre on the
    # +z face; a sphere off the corner.
    np.testing.assert_allclose(res.distance, [0.3, -0.06, -0.05, math.sqrt(0.2**2 * 3) - 0.02])
    np.testing.assert_allclose(res.normal[:3], [[1, 0, 0], [1, 0, 0], [0, 0, 1]], atol=1e-12)
    np.testing.assert_allclose(res.point_b[3], [0.1, 0.2, 0.3])
    for i in range(4):
        row = capsule_box(
            a0[i : i + 1], a1[i : i + 1], ra[i : i + 1], R[i : i + 1], c[i : i + 1], h[i : i + 1]
        )
        np.testing.assert_allclose(row.distance, res.distance[i : i + 1], atol=1e-15)
        np.testing.assert_allclose(row.point_a, res.point_a[i : i + 1], atol=1e-15)


def test_empty_batches() -> None:
    none = np.zeros((0, 3))
    res = capsule_capsule(none, none, np.zeros(0), none, none, np.zeros(0))
    assert res.distance.shape == (0,) and res.normal.shape == (0, 3)
    res = capsule_box(none, none, np.zeros(0), np.zeros((0, 3, 3)), none, none)
    assert res.distance.shape == (0,) and res.point_b.shape == (0, 3)


# --- URDF -------------------------------------------------------------------------------------

URDF = """<?xml version="1.0"?>
<robot name="two_links">
  <link name="base"/>
  <link name="upper">
    <visual><geometry><mesh filename="upper.stl"/></geometry></visual>
    <collision>
      <origin xyz="0.1 0.0 0.2" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.05" length="0.4"/></geometry>
    </collision>
    <collision>
      <origin xyz="0 0 0.5" rpy="0.3 -0.2 1.1"/>
      <geometry><capsule radius="0.04" length="0.2"/></geometry>
    </collision>
    <collision><geometry><mesh filename="upper_collision.stl"/></geometry></collision>
  </link>
  <link name="hand">
    <collision>
      <origin xyz="0.01 0.02 0.03"/>
      <geometry><sphere radius="0.07"/></geometry>
    </collision>
    <collision><geometry><box size="0.1 0.1 0.1"/></geometry></collision>
  </link>
</robot>
"""


def test_capsules_from_urdf(tmp_path) -> None:
    capsules = capsules_from_urdf(URDF)
    assert [(c.link, c.radius) for c in capsules] == [
        ("upper", 0.05),
        ("upper", 0.04),
        ("hand", 0.07),
    ]
    np.testing.assert_allclose(capsules[0].a, [-0.1, 0, 0.2], atol=1e-12)
    np.testing.assert_allclose(capsules[0].b, [0.3, 0, 0.2], atol=1e-12)
    # URDF rpy is fixed-axis x, y, z (Rz Ry Rx), which scipy calls extrinsic "xyz"
    axis = Rotation.from_euler("xyz", [0.3, -0.2, 1.1]).as_matrix()[:, 2]
    np.testing.assert_allclose(capsules[1].a, [0, 0, 0.5] - 0.1 * axis, atol=1e-12)
    np.testing.assert_allclose(capsules[1].b, [0, 0, 0.5] + 0.1 * axis, atol=1e-12)
    np.testing.assert_allclose(capsules[2].a, [0.01, 0.02, 0.03])
    np.testing.assert_allclose(capsules[2].b, [0.01, 0.02, 0.03])
    path = tmp_path / "robot.urdf"
    path.write_text(URDF)
    for source in (path, str(path)):
        assert [c.link for c in capsules_from_urdf(source)] == ["upper", "upper", "hand"]
    assert [c.link for c in LinkCapsule.from_urdf(URDF)] == ["upper", "upper", "hand"]


def test_capsules_from_urdf_errors_name_the_link() -> None:
    bad = URDF.replace('<sphere radius="0.07"/>', '<sphere radius="big"/>')
    with pytest.raises(ValueError, match=r"link 'hand'.*radius"):
        capsules_from_urdf(bad)
    bad = URDF.replace('xyz="0.01 0.02 0.03"', 'xyz="0.01 0.02"')
    with pytest.raises(ValueError, match=r"link 'hand'.*xyz"):
        capsules_from_urdf(bad)
    with pytest.raises(ValueError, match="not well-formed"):
        capsules_from_urdf("<robot><link></robot>")


# --- shapes -----------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("build", "field"),
    [
        (lambda: Sphere(center=(0, 0), radius=1), "Sphere.center"),
        (lambda: Sphere(center=(0, 0, math.nan), radius=1), "Sphere.center"),
        (lambda: Sphere(center=(0, 0, 0), radius=0), "Sphere.radius"),
        (lambda: Sphere(center=(0, 0, 0), radius=math.inf), "Sphere.radius"),
        (lambda: Capsule(a=(0, 0, 0, 0), b=(1, 0, 0), radius=0.1), "Capsule.a"),
        (lambda: Capsule(a=(0, 0, 0), b=(1, math.inf, 0), radius=0.1), "Capsule.b"),
        (lambda: Capsule(a=(0, 0, 0), b=(1, 0, 0), radius=-0.1), "Capsule.radius"),
        (lambda: Capsule(a=(0, 0, 0), b=(1, 0, 0), radius="thin"), "Capsule.radius"),
        (lambda: Box(center=(0, 0), half_extents=(1, 1, 1)), "Box.center"),
        (lambda: Box(center=(0, 0, 0), half_extents=(1, 0, 1)), "Box.half_extents"),
        (
            lambda: Box(center=(0, 0, 0), half_extents=(1, 1, 1), rotation=np.ones((3, 3))),
            "Box.rotation",
        ),
        (
            lambda: Box(center=(0, 0, 0), half_extents=(1, 1, 1), rotation=-np.eye(3)),
            "Box.rotation",
        ),
        (lambda: Box(center=(0, 0, 0), half_extents=(1, 1, 1), rotation=np.eye(2)), "Box.rotation"),
        (lambda: LinkCapsule(link="", a=(0, 0, 0), b=(0, 0, 1), radius=0.1), "LinkCapsule.link"),
        (lambda: LinkCapsule(link="l", a=(0, 0, 0), b=(0, 0), radius=0.1), "LinkCapsule.b"),
        (lambda: LinkCapsule(link="l", a=(0, 0, 0), b=(0, 0, 1), radius=0), "LinkCapsule.radius"),
    ],
)
def test_shape_validation_names_the_field(build, field: str) -> None:
    with pytest.raises(ValueError, match=field.replace(".", r"\.")):
        build()


def test_shapes_are_frozen_arrays() -> None:
    box = Box(
        center=[0, 0, 1], half_extents=[0.1, 0.2, 0.3], rotation=pin.rpy.rpyToMatrix(0.1, 0.2, 0.3)
    )
    assert box.center.dtype == float and box.center.shape == (3,)
    np.testing.assert_array_equal(Box(center=(0, 0, 0), half_extents=(1, 1, 1)).rotation, np.eye(3))
    sphere = Sphere(center=[1, 2, 3], radius=1)
    assert isinstance(sphere.radius, float)
    with pytest.raises(dataclasses.FrozenInstanceError):
        sphere.radius = 2.0  # type: ignore[misc]
