"""The compiled distance kernels agree with `coopik.geometry`'s numpy ones, pair by pair.

Same algorithm, so the same closest points even when they are not unique: random pairs
(separated and overlapping) and the degenerate cases (parallel, collinear, zero-length and
crossing segments; segments inside, touching, parallel to and along the axes of boxes).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from coopik import geometry
from coopik.fast._geometry import capsule_box_into, capsule_capsule_into

ATOL = 1e-12


def _outputs(n: int) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    return (
        np.full(n, np.nan),
        np.full((n, 3), np.nan),
        np.full((n, 3), np.nan),
        np.full((n, 3), np.nan),
    )


def _assert_same(reference: geometry.PairDistances, fast: tuple[np.ndarray, ...]) -> None:
    distance, point_a, point_b, normal = fast
    np.testing.assert_allclose(distance, reference.distance, atol=ATOL, rtol=0)
    np.testing.assert_allclose(point_a, reference.point_a, atol=ATOL, rtol=0)
    np.testing.assert_allclose(point_b, reference.point_b, atol=ATOL, rtol=0)
    np.testing.assert_allclose(normal, reference.normal, atol=ATOL, rtol=0)


def _check_capsules(a0, a1, ra, b0, b1, rb) -> None:
    a0, a1, b0, b1 = (np.asarray(x, dtype=float).reshape(-1, 3) for x in (a0, a1, b0, b1))
    n = a0.shape[0]
    ra = np.broadcast_to(np.asarray(ra, dtype=float), (n,)).copy()
    rb = np.broadcast_to(np.asarray(rb, dtype=float), (n,)).copy()
    reference = geometry.capsule_capsule(a0, a1, ra, b0, b1, rb)
    fast = _outputs(n)
    for k in range(n):
        capsule_capsule_into(a0[k], a1[k], ra[k], b0[k], b1[k], rb[k], k, *fast)
    _assert_same(reference, fast)


def _check_boxes(a0, a1, ra, rotation, center, half) -> None:
    a0, a1, center, half = (
        np.asarray(x, dtype=float).reshape(-1, 3) for x in (a0, a1, center, half)
    )
    n = a0.shape[0]
    ra = np.broadcast_to(np.asarray(ra, dtype=float), (n,)).copy()
    rotation = np.broadcast_to(np.asarray(rotation, dtype=float), (n, 3, 3)).copy()
    center = np.broadcast_to(center, (n, 3)).copy()
    half = np.broadcast_to(half, (n, 3)).copy()
    reference = geometry.capsule_box(a0, a1, ra, rotation, center, half)
    fast = _outputs(n)
    for k in range(n):
        capsule_box_into(a0[k], a1[k], ra[k], rotation[k], center[k], half[k], k, *fast)
    _assert_same(reference, fast)


# --- capsule-capsule --------------------------------------------------------------------------


def test_capsule_capsule_random() -> None:
    rng = np.random.default_rng(20240601)
    n = 4000
    a0, a1, b0, b1 = (rng.uniform(-1.0, 1.0, (n, 3)) for _ in range(4))
    ra, rb = rng.uniform(0.01, 0.4, n), rng.uniform(0.01, 0.4, n)
    reference = geometry.capsule_capsule(a0, a1, ra, b0, b1, rb)
    assert np.any(reference.distance < 0) and np.any(reference.distance > 0)
    _check_capsules(a0, a1, ra, b0, b1, rb)


def test_capsule_capsule_random_near_degenerate() -> None:
    """Nearly parallel segments, short segments and near-crossings, at a random pose."""
    rng = np.random.default_rng(7)
    n = 1500
    a0 = rng.uniform(-1.0, 1.0, (n, 3))
    d1 = rng.normal(size=(n, 3))
    d2 = d1 * rng.choice([-1.0, 1.0, 0.5], (n, 1)) + rng.normal(scale=1e-7, size=(n, 3))
    b0 = a0 + rng.normal(scale=0.1, size=(n, 3))
    a1 = a0 + d1 * rng.choice([1.0, 1e-9, 0.0], (n, 1), p=[0.8, 0.1, 0.1])
    b1 = b0 + d2 * rng.choice([1.0, 1e-9, 0.0], (n, 1), p=[0.8, 0.1, 0.1])
    _check_capsules(a0, a1, 0.05, b0, b1, 0.1)


def _capsule_cases() -> dict[str, tuple[list[float], list[float], list[float], list[float]]]:
    """Degenerate segment pairs (a0, a1, b0, b1), in exactly representable coordinates."""
    return {
        "parallel overlapping": ([0, 0, 0], [2, 0, 0], [1, 1, 0], [3, 1, 0]),
        "parallel offset (disjoint)": ([0, 0, 0], [1, 0, 0], [2, 1, 0], [3, 1, 0]),
        "parallel contained": ([0, 0, 0], [4, 0, 0], [1, 0.5, 0.5], [2, 0.5, 0.5]),
        "anti-parallel overlapping": ([0, 0, 0], [2, 0, 0], [3, 1, 0], [1, 1, 0]),
        "anti-parallel offset": ([0, 0, 0], [1, 0, 0], [3, 0, 1], [2, 0, 1]),
        "parallel diagonal": ([0, 0, 0], [1, 1, 1], [0.5, 0, 0], [1.5, 1, 1]),
        "collinear overlapping": ([0, 0, 0], [2, 0, 0], [1, 0, 0], [3, 0, 0]),
        "collinear disjoint": ([0, 0, 0], [1, 0, 0], [2, 0, 0], [3, 0, 0]),
        "collinear touching ends": ([0, 0, 0], [1, 0, 0], [1, 0, 0], [2, 0, 0]),
        "collinear reversed": ([0, 0, 0], [0, 0, 2], [0, 0, 3], [0, 0, 1]),
        "coincident": ([0, 0, 0], [1, 2, 3], [0, 0, 0], [1, 2, 3]),
        "coincident reversed": ([0, 0, 0], [1, 2, 3], [1, 2, 3], [0, 0, 0]),
        "sphere A": ([0.5, 1, 0], [0.5, 1, 0], [0, 0, 0], [1, 0, 0]),
        "sphere B": ([0, 0, 0], [1, 0, 0], [2, 1, 0], [2, 1, 0]),
        "sphere A on segment B": ([0.5, 0, 0], [0.5, 0, 0], [0, 0, 0], [1, 0, 0]),
        "sphere B on segment A": ([0, 0, 0], [0, 1, 0], [0, 0.25, 0], [0, 0.25, 0]),
        "two spheres": ([0, 0, 0], [0, 0, 0], [1, 2, 2], [1, 2, 2]),
        "two coincident spheres": ([1, 1, 1], [1, 1, 1], [1, 1, 1], [1, 1, 1]),
        "crossing": ([-1, 0, 0], [1, 0, 0], [0, -1, 0], [0, 1, 0]),
        "crossing oblique": ([0, 0, 0], [2, 2, 0], [2, 0, 0], [0, 2, 0]),
        "crossing at end (T)": ([0, 0, 0], [0, 1, 0], [-1, 0, 0], [1, 0, 0]),
        "ends touching at an angle": ([0, 0, 0], [1, 0, 0], [1, 0, 0], [1, 1, 0]),
        "skew": ([-1, 0, 0], [1, 0, 0], [0, -1, 1], [0, 1, 1]),
        "skew beyond ends": ([0, 0, 0], [1, 0, 0], [2, -1, 1], [2, 1, 1]),
        "perpendicular end to end": ([0, 0, 0], [1, 0, 0], [2, 0, 0], [2, 0, 1]),
    }


@pytest.mark.parametrize("case", list(_capsule_cases()))
def test_capsule_capsule_degenerate(case: str) -> None:
    a0, a1, b0, b1 = _capsule_cases()[case]
    # Also swapped (A <-> B) and each segment reversed.
    _check_capsules(
        [a0, b0, a1, a0, b1],
        [a1, b1, a0, a1, b0],
        [0.1, 0.2, 0.1, 0.1, 0.2],
        [b0, a0, b0, b1, a1],
        [b1, a1, b1, b0, a0],
        [0.2, 0.1, 0.2, 0.2, 0.1],
    )


def test_capsule_capsule_degenerate_rotated() -> None:
    """The degenerate cases at random poses (no longer exact, still near-degenerate)."""
    rotations = Rotation.random(20, random_state=3).as_matrix()
    shifts = np.random.default_rng(3).uniform(-1.0, 1.0, (20, 3))
    rows = []
    for R, shift in zip(rotations, shifts, strict=True):
        for a0, a1, b0, b1 in _capsule_cases().values():
            rows.append([R @ np.asarray(x, dtype=float) + shift for x in (a0, a1, b0, b1)])
    a0, a1, b0, b1 = np.array(rows).transpose(1, 0, 2)
    _check_capsules(a0, a1, 0.1, b0, b1, 0.05)


def test_capsule_capsule_row_views_and_output_row() -> None:
    """End points as rows of 2-D arrays (also non-contiguous columns); only row k is written."""
    points = np.asfortranarray([[0.0, 0, 0], [1, 0, 0], [0.5, 1, 0], [0.5, 2, 0]])
    fast = _outputs(3)
    capsule_capsule_into(points[0], points[1], 0.1, points[2], points[3], 0.2, 1, *fast)
    reference = geometry.capsule_capsule(
        points[None, 0], points[None, 1], [0.1], points[None, 2], points[None, 3], [0.2]
    )
    assert np.isnan(fast[0][[0, 2]]).all() and np.isnan(fast[1][[0, 2]]).all()
    _assert_same(reference, tuple(x[1:2] for x in fast))
    assert fast[0][1] == pytest.approx(0.7, abs=1e-15)


# --- capsule-box ------------------------------------------------------------------------------


def test_capsule_box_random() -> None:
    rng = np.random.default_rng(20240602)
    n = 4000
    rotation = Rotation.random(n, random_state=11).as_matrix()
    center = rng.uniform(-0.5, 0.5, (n, 3))
    half = rng.uniform(0.05, 0.6, (n, 3))
    a0 = rng.uniform(-1.0, 1.0, (n, 3))
    a1 = a0 + rng.uniform(-1.0, 1.0, (n, 3)) * rng.choice([1.0, 0.0], (n, 1), p=[0.9, 0.1])
    ra = rng.uniform(0.01, 0.3, n)
    reference = geometry.capsule_box(a0, a1, ra, rotation, center, half)
    assert np.sum(reference.distance < -ra) > 100  # segments entering the box
    assert np.sum(reference.distance > 0) > 100
    _check_boxes(a0, a1, ra, rotation, center, half)


def _axis_rotations() -> list[np.ndarray]:
    """Identity, axis permutations and a few exact quarter turns: exact in floating point."""
    return [
        np.eye(3),
        np.array([[0.0, -1, 0], [1, 0, 0], [0, 0, 1]]),
        np.array([[0.0, 0, 1], [1, 0, 0], [0, 1, 0]]),
        np.array([[1.0, 0, 0], [0, 0, -1], [0, 1, 0]]),
        np.diag([-1.0, -1.0, 1.0]),
    ]


def _box_cases() -> dict[str, tuple[list[float], list[float]]]:
    """Degenerate segments (a0, a1) against the box of half extents (0.5, 1, 2) at the origin."""
    return {
        "inside": ([-0.25, 0.25, 0.5], [0.25, -0.5, -1]),
        "inside along x": ([-0.25, 0, 0], [0.25, 0, 0]),
        "inside off centre": ([0.375, 0.75, 1.5], [0.25, 0.5, 1.75]),
        "through centre along z": ([0, 0, -4], [0, 0, 4]),
        "along x, off centre, inside": ([-2, 0.5, 0.5], [2, 0.5, 0.5]),
        "along y, outside": ([1, -3, 0], [1, 3, 0]),
        "along z, beyond the face": ([0, 0, 3], [0, 0, 5]),
        "along z, ending on the face": ([0, 0, 2], [0, 0, 5]),
        "along z, entering the face": ([0, 0, 1.5], [0, 0, 5]),
        "endpoint on a face": ([0.5, 0, 0], [1.5, 0.25, 0]),
        "lying on a face": ([0.5, -0.5, -1], [0.5, 0.5, 1]),
        "lying on a face, sticking out": ([0.5, -3, 0], [0.5, 3, 0]),
        "parallel to a face, outside": ([1, -0.5, -1], [1, 0.5, 1]),
        "parallel to a face, long": ([0.75, -5, 0.5], [0.75, 5, 0.5]),
        "parallel to a face, inside": ([0.25, -0.5, -1], [0.25, 0.5, 1]),
        "on an edge": ([0.5, 1, -1], [0.5, 1, 1]),
        "along an edge, outside": ([1, 2, -1], [1, 2, 1]),
        "corner to corner": ([-0.5, -1, -2], [0.5, 1, 2]),
        "touching a corner": ([0.5, 1, 2], [1, 2, 3]),
        "outside a corner": ([1, 2, 3], [2, 3, 4]),
        "piercing two faces": ([-3, 0.25, 0.5], [3, 0.25, 0.5]),
        "piercing diagonally": ([-2, -2, 0], [2, 2, 0]),
        "point inside": ([0.25, 0.5, 1], [0.25, 0.5, 1]),
        "point at centre": ([0, 0, 0], [0, 0, 0]),
        "point on a face": ([0.5, 0, 0], [0.5, 0, 0]),
        "point on a corner": ([0.5, 1, 2], [0.5, 1, 2]),
        "point outside": ([1, 2, 3], [1, 2, 3]),
        "symmetric inside (tie)": ([0, -0.5, 0], [0, 0.5, 0]),
        "diagonal near face": ([0.25, -1.5, 0], [0.375, 1.5, 0]),
    }


@pytest.mark.parametrize("case", list(_box_cases()))
def test_capsule_box_degenerate(case: str) -> None:
    a0, a1 = (np.asarray(x, dtype=float) for x in _box_cases()[case])
    half = np.array([0.5, 1.0, 2.0])
    center = np.array([0.25, -0.5, 1.0])
    rows = []
    for R in _axis_rotations():
        for p0, p1 in ((a0, a1), (a1, a0)):
            rows.append((R @ p0 + center, R @ p1 + center, R))
    a0s, a1s, rotations = (np.array(x) for x in zip(*rows, strict=True))
    _check_boxes(a0s, a1s, 0.125, rotations, center, half)
    _check_boxes(a0s, a1s, 0.0, rotations, center, half)


def test_capsule_box_degenerate_rotated() -> None:
    """The degenerate cases under random rotations (rounding makes them near-degenerate)."""
    rotations = Rotation.random(20, random_state=5).as_matrix()
    half = np.array([0.5, 1.0, 2.0])
    center = np.array([-0.5, 0.25, 0.75])
    rows = []
    for R in rotations:
        for a0, a1 in _box_cases().values():
            rows.append((R @ np.asarray(a0, float) + center, R @ np.asarray(a1, float) + center, R))
    a0s, a1s, rots = (np.array(x) for x in zip(*rows, strict=True))
    _check_boxes(a0s, a1s, 0.1, rots, center, half)


def test_capsule_box_row_views() -> None:
    """Inputs as (non-contiguous) rows of 2-D arrays and a transposed rotation."""
    R = Rotation.from_euler("xyz", [0.3, -0.2, 1.1]).as_matrix()
    rotation = np.ascontiguousarray(R.T).T  # Fortran-ordered view of R
    points = np.asfortranarray([[0.0, 0, 2], [0.5, 0.25, -1], [0.1, 0.2, 0.3], [0.4, 0.5, 0.6]])
    fast = _outputs(2)
    capsule_box_into(points[0], points[1], 0.05, rotation, points[2], points[3], 0, *fast)
    reference = geometry.capsule_box(
        points[None, 0], points[None, 1], [0.05], R[None], points[None, 2], points[None, 3]
    )
    assert np.isnan(fast[0][1]) and np.isnan(fast[3][1]).all()
    _assert_same(reference, tuple(x[:1] for x in fast))
    assert reference.distance[0] < 0 and math.isclose(np.linalg.norm(fast[3][0]), 1.0)
