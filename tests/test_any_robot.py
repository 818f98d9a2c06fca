"""Robots coopik does not ship (example-robot-data): loading, continuous joints, fitted shapes.

Truth is independent of coopik: finite differences for Jacobians, coal's exact distances on
the URDFs' own collision meshes (BVH, as pinocchio loads them) for the capsules.
"""

from __future__ import annotations

import os
import shutil

import coal
import numpy as np
import pinocchio as pin
import pytest
import yaml
from conftest import random_q
from test_model import _fd_jacobian

import coopik
from coopik.fitting import FitCache, fit_capsules, segment_distances
from coopik.packages import (
    EXAMPLE_ROBOTS,
    MeshNotFoundError,
    example_robot_data_dir,
    example_robot_urdf,
    installed_urdf,
)
from coopik.scenario import scenario_from_document
from coopik.shapes import collision_geometry, mesh_arrays

try:
    example_robot_data_dir()
except ModuleNotFoundError:  # the robots extra (part of the test extra) is not installed
    pytest.skip("example-robot-data is not installed", allow_module_level=True)
MESH_ROBOTS = ("ur5", "panda", "xarm7", "kinova")
ROBOT_PAIRS = [
    pytest.param(name, marks=() if name in ("ur5", "kinova") else pytest.mark.slow)
    for name in MESH_ROBOTS
]
"""`robot_pair`'s robots: UR5 and Kinova (continuous joints) in the default run, the others
`slow` (`python -m pytest -m slow`): 10 s of CPU each, fitting included."""
pytestmark = pytest.mark.xdist_group("any_robot")  # one worker loads `robot_pair`'s robots
# (fitted shapes go to the run's own cache: tests/conftest.py)


def facing_pair(name: str, gap: float = 0.9) -> coopik.DualArm:
    """Two copies of an example-robot-data arm, arm 2 turned to face arm 1 `gap` m away."""
    urdf, hand = EXAMPLE_ROBOTS[name]
    base2 = np.eye(4)
    base2[:3, :3] = np.diag([-1.0, -1.0, 1.0])
    base2[:3, 3] = [gap, 0.0, 0.0]
    arm = f"example-robot-data:{urdf}"
    return coopik.DualArm.from_arms(coopik.Arm(arm, hand), coopik.Arm(arm, hand, base=base2))


@pytest.fixture(scope="module", params=ROBOT_PAIRS)
def robot_pair(request) -> tuple[str, coopik.DualArm]:
    return request.param, facing_pair(request.param)


# --------------------------------------------------------------------------------- loading


def test_package_dirs_resolve_meshes_and_missing_ones_are_named(monkeypatch, tmp_path):
    monkeypatch.delenv("ROS_PACKAGE_PATH", raising=False)
    monkeypatch.delenv("AMENT_PREFIX_PATH", raising=False)
    source = example_robot_urdf("ur5")
    copy = tmp_path / "ur5.urdf"  # outside the package: its meshes are not found by default
    shutil.copy(source, copy)
    with pytest.raises(MeshNotFoundError) as error:
        coopik.DualArm.from_urdf(copy, hands=("tool0", "base_link"))
    message = str(error.value)
    assert "ur5/collision/base.stl" in message
    assert "'base_link'" in message
    assert str(tmp_path) in message
    share = example_robot_data_dir()
    system = coopik.DualArm.from_urdf(copy, ("tool0", "base_link"), package_dirs=[share])
    assert len(system.shapes) == 8  # 7 meshes and the end link's box
    monkeypatch.setenv("ROS_PACKAGE_PATH", str(share))
    via_env = coopik.DualArm.from_urdf(copy, hands=("tool0", "base_link"))
    assert [s.name for s in via_env.shapes] == [s.name for s in system.shapes]


def test_a_urdf_inside_an_installed_package_is_read_from_it():
    # coopik itself is an installed package holding URDFs
    assert installed_urdf("installed:coopik/robots/panda.urdf") == coopik.robots.path("panda")
    arm = coopik.Arm("installed:coopik/robots/panda.urdf", "panda_hand_tcp")
    system = coopik.DualArm.from_arms(arm, arm)
    assert system.nq == 14
    with pytest.raises(ModuleNotFoundError, match=r"no installed Python package 'no_such_pkg'"):
        installed_urdf("installed:no_such_pkg/robot.urdf")
    with pytest.raises(FileNotFoundError, match=r"has no file 'robots/nothing\.urdf'"):
        installed_urdf("installed:coopik/robots/nothing.urdf")


def test_relative_mesh_paths_are_read_from_the_urdf_folder(tmp_path):
    mesh = example_robot_data_dir() / "example-robot-data/robots/ur_description/meshes/ur5"
    shutil.copy(mesh / "collision" / "wrist3.stl", tmp_path / "wrist3.stl")
    (tmp_path / "one.urdf").write_text(
        """<robot name="one"><link name="base"/><link name="tip">
        <collision><geometry><mesh filename="wrist3.stl"/></geometry></collision></link>
        <joint name="j" type="revolute"><parent link="base"/><child link="tip"/>
        <axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
        </robot>"""
    )
    arm = coopik.Arm(tmp_path / "one.urdf", "tip")
    system = coopik.DualArm.from_arms(arm, arm)
    assert [s.kind for s in system.shapes] == ["mesh", "mesh"]


def test_a_mesh_read_once_is_read_again_when_the_file_changes(tmp_path):
    """Meshes are kept per process (`coopik.shapes`): a second load gives the same vertices,
    and a file rewritten since is read again, not the kept mesh."""
    ur5 = example_robot_data_dir() / "example-robot-data/robots/ur_description/meshes/ur5"
    urdf = tmp_path / "one.urdf"
    urdf.write_text(
        """<robot name="one"><link name="base"/><link name="tip">
        <collision><geometry><mesh filename="part.stl"/></geometry></collision></link>
        <joint name="j" type="revolute"><parent link="base"/><child link="tip"/>
        <axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
        </robot>"""
    )
    model = pin.buildModelFromUrdf(str(urdf))

    def vertices() -> np.ndarray:
        geometry = collision_geometry(model, urdf.read_text(), str(urdf), None, tmp_path)
        return mesh_arrays(geometry.geometryObjects[0].geometry)[0]

    shutil.copy(ur5 / "collision" / "wrist3.stl", tmp_path / "part.stl")
    first = vertices()
    np.testing.assert_array_equal(vertices(), first)
    shutil.copy(ur5 / "collision" / "upperarm.stl", tmp_path / "part.stl")
    stamp = (tmp_path / "part.stl").stat().st_mtime_ns + 10**9  # a clock of 1 s resolution
    os.utime(tmp_path / "part.stl", ns=(stamp, stamp))
    second = vertices()
    assert second.shape != first.shape or not np.array_equal(second, first)
    assert np.ptp(second, axis=0).max() > 2 * np.ptp(first, axis=0).max()  # the upper arm


def test_every_collision_element_gets_a_shape(robot_pair):
    name, system = robot_pair
    objects = _geometry_objects(name, system)
    assert len(system.shapes) == len(objects)  # one per <collision> pinocchio reads, both arms
    assert {s.link for s in system.shapes} == {link for link, _, _ in objects}
    for shape in system.shapes:
        assert shape.capsules, shape
        assert shape.kind in ("mesh", "box", "cylinder", "sphere", "capsule")
        assert 0 <= shape.slack_median <= shape.slack_worst
    assert any(shape.kind == "mesh" for shape in system.shapes)


def _geometry_objects(
    name: str, system: coopik.DualArm
) -> list[tuple[str, coal.CollisionGeometry, pin.SE3]]:
    """Pinocchio's own collision objects of both arms of a `facing_pair`: (link in `system`,
    BVH mesh or primitive, placement in the link)."""
    path = example_robot_urdf(name)
    text = path.read_text()
    model = pin.buildModelFromXML(text)
    geometry = collision_geometry(model, text, str(path), None, path.parent)
    out = []
    for prefix in ("arm1_", "arm2_"):
        for obj in geometry.geometryObjects:
            frame = model.frames[obj.parentFrame]
            out.append((prefix + frame.name, obj.geometry, frame.placement.actInv(obj.placement)))
    assert all(system.model.existFrame(link) for link, _, _ in out)
    return out


# ------------------------------------------------------------------------------ continuous


def test_continuous_joints_are_one_angle_without_limits():
    system = facing_pair("kinova")
    assert system.nq == 12  # pinocchio's nq is 18 (cos, sin), coopik's is the dof count
    assert system.model.nq == 18
    assert system.continuous.sum() == 6
    assert np.all(np.isinf(system.lower[system.continuous]))
    assert np.all(np.isinf(system.upper[system.continuous]))
    assert np.all(np.isfinite(system.neutral()))
    q = system.neutral()
    q[0] = 0.3
    T = system.hand_poses(q)[0].copy()
    q[0] = 0.3 + 2 * np.pi  # a full turn of a continuous joint is the same pose
    np.testing.assert_allclose(system.hand_poses(q)[0], T, atol=1e-12)
    assert np.all(np.isinf(system.joint_limit_margin(q)[system.continuous]))


def test_continuous_joints_get_no_limit_row_and_no_bound():
    system = facing_pair("kinova")
    q = system.neutral()
    q[system.continuous] = 50.0  # far from anything: still no limit
    state = coopik.StepState.at(system, q)
    rows = coopik.JointLimitAvoidance(margin=10.0).rows(state)
    limited = {system.joint_names[i] for i in np.flatnonzero(~system.continuous)}
    assert set(label.split(":", 1)[1] for label in rows.labels) == limited
    bounds = coopik.JointPositionLimits(dt=0.01).rows(state)
    assert np.all(np.isinf(bounds.lb[system.continuous]))
    assert np.all(np.isinf(bounds.ub[system.continuous]))
    assert np.all(np.isfinite(bounds.lb[~system.continuous]))


@pytest.mark.parametrize("name", ["kinova", "ur5"])
def test_jacobians_match_finite_differences_on_real_robots(name):
    system = facing_pair(name)
    rng = np.random.default_rng(7)
    for _ in range(8):
        q = random_q(system, rng)
        J_fd = _fd_jacobian(lambda x: system.relative_pose(x), q)
        np.testing.assert_allclose(system.relative_jacobian(q), J_fd, atol=1e-6)
        for hand in (1, 2):
            J_fd = _fd_jacobian(lambda x, h=hand: system.hand_poses(x)[h - 1], q)
            np.testing.assert_allclose(system.hand_jacobian(hand, q), J_fd, atol=1e-6)
        # a point on a link: the rows the obstacle task and the dampers are built from
        link = system.capsules[rng.integers(len(system.capsules))].link
        local = rng.uniform(-0.1, 0.1, 3)

        def point(x, link=link, local=local):
            T = system.frame_pose(link, x)
            return T[:3, :3] @ local + T[:3, 3]

        J_fd = np.column_stack(
            [(point(q + 1e-6 * e) - point(q - 1e-6 * e)) / 2e-6 for e in np.eye(system.nq)]
        )
        np.testing.assert_allclose(system.point_jacobian(link, point(q), q), J_fd, atol=1e-6)


# ------------------------------------------------------------------------------------ errors


def test_bad_input_names_the_item(tmp_path):
    urdf = "example-robot-data:" + EXAMPLE_ROBOTS["ur5"][0]
    with pytest.raises(ValueError, match="unknown hand frame 'tool9'"):
        coopik.DualArm.from_urdf(urdf, hands=("tool9", "base_link"))
    with pytest.raises(ValueError, match="unknown joint 'elbow'"):
        coopik.DualArm.from_urdf(urdf, hands=("tool0", "base_link"), joints=["elbow"])
    (tmp_path / "float.urdf").write_text(
        """<robot name="f"><link name="world"/><link name="body"/><link name="tip"/>
        <joint name="free" type="floating"><parent link="world"/><child link="body"/></joint>
        <joint name="j" type="revolute"><parent link="body"/><child link="tip"/>
        <axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
        </robot>"""
    )
    with pytest.raises(ValueError, match="'free' is a floating joint"):
        coopik.DualArm.from_urdf(tmp_path / "float.urdf", hands=("tip", "world"))
    locked = coopik.DualArm.from_urdf(tmp_path / "float.urdf", ("tip", "world"), locked=["free"])
    assert locked.joint_names == ("j",)


@pytest.mark.parametrize(
    ("first", "hands", "nq"),
    [  # UR5 and Kinova: `robot_pair`'s fits (the cache); the xArm (10 s of fitting) slow
        ("ur5", ("arm1_tool0", "arm2_j2s6s200_end_effector"), 12),  # names shared: prefixed
        pytest.param("xarm7", ("link_eef", "j2s6s200_end_effector"), 13, marks=pytest.mark.slow),
    ],
)
def test_example_robots_by_name_take_their_hand(first, hands, nq):
    system = coopik.DualArm.from_arms(
        coopik.Arm(f"example-robot-data:{first}"), coopik.Arm("example-robot-data:kinova")
    )
    assert system.hands == hands
    assert system.nq == nq
    with pytest.raises(ValueError, match="needs hand="):
        coopik.Arm(example_robot_urdf("ur5")).hand_frame()  # a plain path: no default


def test_joints_choose_the_moving_chain():
    urdf = "example-robot-data:" + EXAMPLE_ROBOTS["ur5"][0]
    chosen = ["shoulder_pan_joint", "elbow_joint", "wrist_3_joint"]
    system = coopik.DualArm.from_urdf(urdf, hands=("tool0", "base_link"), joints=chosen)
    assert system.joint_names == tuple(chosen)
    assert len(system.shapes) == 8  # locked links keep their shapes


# ------------------------------------------------------------------------------------ fitting


def _inside_union(points: np.ndarray, capsules) -> np.ndarray:
    """Whether each point is in at least one capsule ``(a, b, r)`` (to round-off)."""
    return np.any([segment_distances(points, a, b) <= r + 1e-12 for a, b, r in capsules], axis=0)


def _capsules(fit) -> list:
    return list(zip(fit.a, fit.b, fit.radius, strict=True))


def _on_triangles(V: np.ndarray, T: np.ndarray, n: int, rng) -> np.ndarray:
    """`n` points drawn on each triangle (uniform barycentric coordinates)."""
    w = rng.dirichlet(np.ones(3), size=(len(T), n))
    return np.einsum("tnk,tkd->tnd", w, V[T]).reshape(-1, 3)


def _rod(length: float, width: float) -> tuple[np.ndarray, np.ndarray]:
    """A square rod along a tilted axis: its 8 corners and 12 triangles."""
    from coopik.shapes import _box_mesh

    V, T = _box_mesh(np.array([0.5 * length, 0.5 * width, 0.5 * width]))
    tilt = pin.rpy.rpyToMatrix(0.3, -0.2, 0.9)
    return V @ tilt.T, T


def test_a_thin_rod_gets_one_tight_capsule_that_holds_its_surface():
    V, T = _rod(0.4, 0.03)
    fit = fit_capsules(V, T)
    assert len(fit.radius) == 1
    assert _inside_union(_on_triangles(V, T, 50, np.random.default_rng(3)), _capsules(fit)).all()
    r = fit.radius[0]
    assert 0.0212 <= r < 0.03  # at least the square's half diagonal, 21.2 mm
    assert 0.33 < np.linalg.norm(fit.b[0] - fit.a[0]) < 0.41
    # every capsule point is within r of the axis inside the rod, and the middle of a side is
    # r - 15 mm from it: the slack is in [r - 15 mm, r]; the bound a few mm above at most
    assert r - 0.015 <= fit.slack_worst <= r + 0.008
    assert 0 < fit.slack_median < fit.slack_worst


def test_an_l_shape_gets_capsules_that_hold_its_surface_and_reach_little_beyond():
    from coopik.shapes import _box_mesh

    V1, T1 = _box_mesh(np.array([0.25, 0.01, 0.01]))
    V2, T2 = _box_mesh(np.array([0.01, 0.25, 0.01]))
    V = np.vstack((V1 + np.array([0.25, 0, 0]), V2 + np.array([0, 0.25, 0])))  # 0.5 m legs
    T = np.vstack((T1, T2 + len(V1)))
    fit = fit_capsules(V, T)
    assert len(fit.radius) >= 2
    assert _inside_union(_on_triangles(V, T, 100, np.random.default_rng(4)), _capsules(fit)).all()
    # one capsule round the L reaches more than 10 cm from it; capsules along the legs, their
    # half diagonal (14 mm) and a little more
    assert fit.slack_worst < 0.03


def _widths_on_a_grid(t: np.ndarray, perp2: np.ndarray, radii: np.ndarray) -> np.ndarray:
    """Brute force: for each radius, the mean width ``2 r + L / 2`` of the shortest capsule on
    the axis holding every point (a point within ``r`` of the segment ``[t0, t1]``)."""
    s = np.sqrt(np.maximum(radii[:, None] ** 2 - perp2[None, :], 0.0))
    length = np.maximum((t - s).max(axis=1) - (t + s).min(axis=1), 0.0)
    return 2.0 * radii + 0.5 * length


@pytest.mark.parametrize("seed", range(6))
def test_the_radius_on_an_axis_is_the_least_mean_width_a_dense_grid_finds(seed):
    """Point clouds (elongated, flat, a ball; hull vertices or not) on axes near and far from
    their own: the search's width is within its tolerance of a 40001-radius grid's least (the
    grid's least is above the true one by at most 2 spacings: the width rises at most 2 per
    metre of radius past its minimum), and its capsule holds every point."""
    from coopik.fitting import _best_on_axis

    rng = np.random.default_rng(seed)
    points = rng.normal(size=(300, 3)) * rng.uniform(0.005, 0.3, size=3)
    if seed % 2:
        from coopik.fitting import hull_points

        points = hull_points(points)
    u = rng.normal(size=3) + (np.array([5.0, 0.0, 0.0]) if seed < 3 else 0.0)
    u /= np.linalg.norm(u)
    rel = points - rng.normal(size=3) * 0.01
    t = rel @ u
    perp2 = np.maximum(np.einsum("ij,ij->i", rel, rel) - t * t, 0.0)
    scale = float(np.ptp(points, axis=0).max())
    tol = 1e-6 * scale
    cost, r, t0, t1 = _best_on_axis(t, perp2, tol)
    lo = np.sqrt(perp2.max())
    radii = np.linspace(lo, lo + np.ptp(t), 40001)
    least = _widths_on_a_grid(t, perp2, radii).min()
    spacing = radii[1] - radii[0]
    assert least - 2.0 * spacing - 1e-12 <= cost <= least + tol
    assert cost == pytest.approx(2.0 * r + 0.5 * (t1 - t0), abs=1e-12)
    along = np.clip(t, t0, t1) - t
    assert np.all(along**2 + perp2 <= r * r * (1.0 + 1e-9) + 1e-18)


def test_a_refined_mesh_repeats_no_vertex_and_refining_in_two_steps_is_refining_once():
    """The rod's 12 triangles bisected to 2 cm edges, then to 7 mm, give the triangles refining
    to 7 mm at once gives; no edge is longer, the area is the rod's, and no vertex is made
    twice (a shared edge's midpoint is one vertex) nor left unused."""
    from coopik.fitting import _Refined

    V, T = _rod(0.4, 0.03)

    def corner_sets(vertices: np.ndarray, faces: np.ndarray) -> list:
        return sorted(tuple(sorted(map(tuple, vertices[f].round(12)))) for f in faces)

    twice = _Refined(V)
    faces = twice.refine(twice.refine(T, 0.02), 0.007)
    once = _Refined(V)
    at_once = once.refine(T, 0.007)
    assert corner_sets(twice.vertices, faces) == corner_sets(once.vertices, at_once)
    corners = twice.vertices[faces]
    assert np.linalg.norm(corners[:, [1, 2, 0]] - corners, axis=2).max() <= 0.007
    area = (
        0.5
        * np.linalg.norm(
            np.cross(corners[:, 1] - corners[:, 0], corners[:, 2] - corners[:, 0]), axis=1
        ).sum()
    )
    assert area == pytest.approx(2 * 0.4 * 0.03 * 2 + 2 * 0.03**2, rel=1e-9)
    assert len(np.unique(twice.vertices, axis=0)) == len(twice.vertices)
    assert set(np.unique(faces)) == set(range(len(twice.vertices)))


def test_real_meshes_are_held_and_their_slack_is_what_brute_force_measures(robot_pair):
    """Every vertex of arm 1's fitted elements, and points on its triangles, lie in the union
    of its capsules; the slack brute force measures (benchmarks/fit.py: points on the union's
    surface, coal's distance to the element) is at most the bound the fit reports, at most
    1 cm below it, and at most 2 cm unless the shape is left to be measured exactly."""
    from conftest import load_benchmark

    measured_slack = load_benchmark("fit").measured_slack
    _, system = robot_pair
    rng = np.random.default_rng(8)
    shapes = [s for s in system.shapes if s.link.startswith("arm1_") and s.kind != "sphere"]
    shapes = [s for s in shapes if s.kind != "capsule"]
    assert len(shapes) >= 6
    for shape in shapes:
        caps = [(c.a, c.b, c.radius) for c in shape.capsules]
        if isinstance(shape.geometry, coal.BVHModelBase):
            V, T = mesh_arrays(shape.geometry)
            M = shape.placement
            V = V @ M.rotation.T + M.translation  # the link frame, the capsules'
            assert _inside_union(V, caps).all(), shape.name
            assert _inside_union(_on_triangles(V, T, 4, rng), caps).all(), shape.name
        brute = measured_slack(shape, spacing=0.006)
        assert brute <= shape.slack_worst + 1e-4, (shape.name, brute, shape.slack_worst)
        assert shape.slack_worst - brute <= 0.01, (shape.name, brute, shape.slack_worst)
        assert brute <= 0.02 or shape.loose, (shape.name, brute)


def test_fits_are_cached_by_mesh_file(tmp_path, monkeypatch):
    monkeypatch.setenv("COOPIK_CACHE_DIR", str(tmp_path / "cache"))
    facing_pair("ur5")
    files = list((tmp_path / "cache").glob("*.json"))
    assert len(files) == 8  # one per distinct mesh file (both arms share them), and the box
    cached = FitCache(tmp_path / "cache")
    assert all(cached.get(f.stem) is not None for f in files)


# ------------------------------------------------------------------- distances against coal


def _link_pair_distances(
    name: str, system: coopik.DualArm, q: np.ndarray
) -> dict[tuple[str, str], tuple[float, float]]:
    """Per link pair (arm 1, arm 2): coopik's capsule distance and coal's exact mesh distance."""
    system.update(q)
    proximity = coopik.Proximity(system)
    readings = proximity.read()
    capsule: dict[tuple[str, str], float] = {}
    for label, d in zip(readings.labels, readings.distance, strict=True):
        key = tuple(label.split("|"))
        capsule[key] = min(capsule.get(key, np.inf), float(d))
    exact: dict[tuple[str, str], float] = {}
    objects = _geometry_objects(name, system)
    request, result = coal.DistanceRequest(), coal.DistanceResult()
    for la, ga, Ma in objects:
        for lb, gb, Mb in objects:
            if (la, lb) not in capsule:
                continue
            Ta = pin.SE3(system.data.oMf[system.frame_id(la)]) * Ma
            Tb = pin.SE3(system.data.oMf[system.frame_id(lb)]) * Mb
            result.clear()
            d = coal.distance(
                ga,
                coal.Transform3s(Ta.rotation, Ta.translation),
                gb,
                coal.Transform3s(Tb.rotation, Tb.translation),
                request,
                result,
            )
            exact[(la, lb)] = min(exact.get((la, lb), np.inf), float(d))
    return {k: (capsule[k], exact[k]) for k in exact}


def test_capsule_distances_never_exceed_coal_mesh_distances(robot_pair):
    name, system = robot_pair
    rng = np.random.default_rng(11)
    slack = []
    for _ in range(6):
        q = random_q(system, rng, shrink=0.6)
        for (la, lb), (d_capsule, d_exact) in _link_pair_distances(name, system, q).items():
            if d_exact <= 0:  # touching meshes: the capsules must touch too
                assert d_capsule <= 1e-3, (la, lb)
                continue
            assert d_capsule <= d_exact + 1e-3, (la, lb, d_capsule, d_exact)
            slack.append(d_exact - d_capsule)
    assert len(slack) > 50
    assert np.median(slack) <= 0.03, np.median(slack)


def test_mesh_geometry_measures_the_hulls_and_capsules_stay_below(robot_pair):
    """Proximity(geometry="mesh"): coal on the URDF elements (hulls); capsules never above."""
    name, system = robot_pair
    capsules = coopik.Proximity(system)
    exact = coopik.Proximity(system, geometry="mesh")
    assert exact.summary()["geometry"] == "mesh"
    rng = np.random.default_rng(5)
    slack = []
    for _ in range(4):
        q = random_q(system, rng, shrink=0.6)
        meshes = _link_pair_distances(name, system, q)  # BVH truth, per link pair
        system.update(q)
        hull: dict[tuple[str, str], float] = {}
        readings = exact.read()
        for label, d in zip(readings.labels, readings.distance, strict=True):
            key = tuple(label.split("|"))
            hull[key] = min(hull.get(key, np.inf), float(d))
        np.testing.assert_allclose(
            np.linalg.norm(readings.point_a - readings.point_b, axis=1),
            np.abs(readings.distance),
            atol=1e-6,
        )
        capsule = capsules.read()
        for (la, lb), (d_capsule, d_mesh) in meshes.items():
            d_hull = hull[(la, lb)]
            assert d_hull <= d_mesh + 1e-5  # a hull holds its mesh (to GJK tolerance)
            # the capsules hold the mesh's surface (not its hull: they may be tighter in a hollow)
            assert d_capsule <= d_mesh + 1e-3
            if d_hull > 0:
                slack.append(d_hull - d_capsule)
        assert capsule.min_distance <= exact.read().min_distance + 1e-3
    assert np.median(slack) <= 0.03


# two UR5s (`facing_pair`) whose forearms' convex hulls overlap while the meshes stay apart
HULLS_OVERLAP = [-0.15, -0.6, 1.4, -1.57, -1.57, 0.0]
FOREARMS = ("arm1_forearm_link", "arm2_forearm_link")


def test_hulls_that_overlap_where_the_meshes_do_not_read_the_meshes_gap(tmp_path):
    """The UR5 forearm is concave: at `HULLS_OVERLAP` the two hulls overlap, the meshes are
    over 1 cm apart (coal on pinocchio's BVH meshes). The exact reading is the meshes' gap, and
    the start check lets the scenario run instead of calling it a contact on the meshes."""
    system = facing_pair("ur5")
    q = np.array(HULLS_OVERLAP + HULLS_OVERLAP)
    mesh_gap = _link_pair_distances("ur5", system, q)[FOREARMS][1]
    system.update(q)
    hulls = [sh.exact for sh in system.shapes if sh.link in FOREARMS]
    placed = [
        pin.SE3(system.data.oMf[system.frame_id(sh.link)]) * sh.placement
        for sh in system.shapes
        if sh.link in FOREARMS
    ]
    hull_gap = coal.distance(
        hulls[0],
        coal.Transform3s(placed[0].rotation, placed[0].translation),
        hulls[1],
        coal.Transform3s(placed[1].rotation, placed[1].translation),
        coal.DistanceRequest(),
        coal.DistanceResult(),
    )
    assert hull_gap < 0.0 < 0.01 < mesh_gap  # the configuration is the case in point
    label = "|".join(FOREARMS)
    reading = coopik.Proximity(system, geometry="mesh").exact_distances([label])[label]
    assert reading == pytest.approx(mesh_gap, abs=1e-6)
    urdf = "example-robot-data:" + EXAMPLE_ROBOTS["ur5"][0]
    facing = {"position": [0.9, 0.0, 0.0], "rpy": [0.0, 0.0, float(np.pi)]}
    document = {
        "robots": [
            {"urdf": urdf, "q0": HULLS_OVERLAP},
            {"urdf": urdf, "q0": HULLS_OVERLAP, "base": facing},
        ],
        "task": {"mode": "cooperative", "waypoints": [{"time": 0.0, "current": True}]},
        "dt": 0.01,
        "duration": 0.02,
    }
    (tmp_path / "s.yaml").write_text(yaml.safe_dump(document))
    coopik.load_scenario(tmp_path / "s.yaml")  # no ScenarioError: nothing touches at q0


@pytest.mark.parametrize("first", ["mesh", "sphere"])
def test_an_element_inside_a_mesh_still_reads_a_contact(first):
    """A 5 mm sphere in the middle of a UR5 forearm touches none of its triangles (their
    distance is positive): the reading stays the hull's, a contact, not the gap to the
    surface the sphere is behind; with the mesh first (a world sphere against arm 2's forearm)
    and with the sphere first (a sensor sphere on arm 1 inside arm 2's forearm)."""
    from coopik.geometry import LinkCapsule, Sphere

    system = facing_pair("ur5")
    system.update(system.neutral())
    forearm = FOREARMS[1]
    (la, mesh, M) = next(o for o in _geometry_objects("ur5", system) if o[0] == forearm)
    placed = pin.SE3(system.data.oMf[system.frame_id(la)]) * M
    V = np.asarray(mesh.vertices()).reshape(-1, 3)
    inside = placed.act(0.5 * (V.min(axis=0) + V.max(axis=0)))  # the middle of its box
    probe, where = coal.Sphere(0.005), coal.Transform3s(np.eye(3), inside)
    X = coal.Transform3s(placed.rotation, placed.translation)
    assert not coal.collide(mesh, X, probe, where, coal.CollisionRequest(), coal.CollisionResult())
    assert coal.distance(mesh, X, probe, where, coal.DistanceRequest(), coal.DistanceResult()) > 0
    if first == "mesh":
        obstacles, sensors, label = {"probe": Sphere(inside, 0.005)}, None, f"{la}|probe"
    else:
        host = "arm1_wrist_3_link"
        local = pin.SE3(system.data.oMf[system.frame_id(host)]).actInv(inside)
        sphere = LinkCapsule(host, local, local, 0.005)
        obstacles, label = {}, f"{host}|{la}"
        sensors = (sphere, *[c for c in system.capsules if c.link == la])
    proximity = coopik.Proximity(
        system, sensors, obstacles, arm_pairs=first == "sphere", geometry="mesh"
    )
    assert proximity.exact_distances([label])[label] < 0.0


def test_a_convex_collision_element_is_fitted_and_inspected(capsys):
    """simple_humanoid's ``<collision_checking><convex name="box"/>`` makes pinocchio read
    that mesh as a coal Convex: it gets capsules holding every hull point, and inspect shows
    it (it was refused as an unsupported geometry)."""
    from coopik.cli import main
    from coopik.shapes import link_shapes

    rel = "simple_humanoid_description/urdf/simple_humanoid.urdf"
    assert main(["inspect", f"example-robot-data:{rel}"]) == 0
    assert "collision shapes (2, 1 fitted)" in capsys.readouterr().out
    path = example_robot_urdf(rel)
    model = pin.buildModelFromUrdf(str(path))
    geometry = collision_geometry(model, path.read_text(), str(path), None, path.parent)
    shape = next(s for s in link_shapes(model, geometry) if isinstance(s.geometry, coal.Convex))
    assert shape.kind == "mesh" and shape.capsules
    # the hull's points in the link frame, where the capsules are
    P = np.asarray(shape.geometry.points()).reshape(-1, 3)
    P = P @ shape.placement.rotation.T + shape.placement.translation
    outside = []
    for c in shape.capsules:
        d = c.b - c.a
        t = np.clip((P - c.a) @ d / max(float(d @ d), 1e-300), 0.0, 1.0)
        outside.append(np.linalg.norm(P - (c.a + t[:, None] * d), axis=1) - c.radius)
    size = float(np.ptp(P, axis=0).max())
    assert np.min(outside, axis=0).max() <= 1e-9 * size  # each point in some capsule


def test_ur5_pair_scenario_min_norm_collides_avoidance_does_not():
    """configs/scenarios/ur5_pair.yaml against coal's exact distances on the UR5 meshes."""
    from conftest import SCENARIOS

    scenario = coopik.load_scenario(SCENARIOS / "ur5_pair.yaml")
    request = coal.CollisionRequest()
    for name, collides in (("min-norm", True), ("avoidance", False)):
        case = scenario.case(name)
        result = coopik.run_case(case)
        assert result.metrics["completed"]
        # tracked within a few mm while avoidance bends the path (hands 0.1-0.3 m apart)
        assert result.metrics["max_position_error"] < 5e-3
        watched = {c.link for c in case.sensors()}
        objects = [o for o in _geometry_objects("ur5", case.system) if o[0] in watched]
        for _, g, _ in objects:
            g.computeLocalAABB()  # coal's bounding sphere of each mesh (aabb_center, _radius)
        system = case.system
        hits, closest = 0, np.inf
        for q in result.record.q[::4]:
            system.update(q)
            placed = [
                (link, g, pin.SE3(system.data.oMf[system.frame_id(link)]) * M)
                for link, g, M in objects
            ]
            for la, ga, Ta in placed:
                for lb, gb, Tb in placed:
                    if not (la.startswith("arm1_") and lb.startswith("arm2_")):
                        continue
                    apart = np.linalg.norm(Ta.act(ga.aabb_center) - Tb.act(gb.aabb_center))
                    if apart - ga.aabb_radius - gb.aabb_radius > 0.05:
                        continue  # bounding spheres 5 cm apart: no contact, and closest > 0.05
                    Xa = coal.Transform3s(Ta.rotation, Ta.translation)
                    Xb = coal.Transform3s(Tb.rotation, Tb.translation)
                    if coal.collide(ga, Xa, gb, Xb, request, coal.CollisionResult()):
                        hits += 1
                    else:
                        d = coal.distance(
                            ga, Xa, gb, Xb, coal.DistanceRequest(), coal.DistanceResult()
                        )
                        closest = min(closest, d)
        assert (hits > 0) == collides, (name, hits)
        if not collides:
            assert closest > 0.05
        assert result.metrics["collided"] == collides
        # min-norm watches the links up to the forearms, avoidance every link, wrists included
        # (capsules per arm: 19 on those four links, 25 on all eight)
        fitted, pairs = (8, 19 * 19) if name == "min-norm" else (16, 25 * 25)
        assert result.watched["fitted"] == fitted and result.watched["pairs"] == pairs


def test_avoidance_that_watches_nothing_is_refused():
    from conftest import SCENARIOS

    document = yaml.safe_load((SCENARIOS / "ur5_pair.yaml").read_text())
    document["cases"]["avoidance"] = {}  # the file's sensors, not the case's own
    document["sensors"] = {"links": ["arm1_forearm_link"]}  # one arm only: no pair
    with pytest.raises(coopik.ScenarioError, match="no pair is watched"):
        scenario_from_document(document, SCENARIOS / "ur5_pair.yaml")
    document["sensors"] = {"links": ["arm1_tool0"]}
    with pytest.raises(coopik.ScenarioError, match="no capsule on link 'arm1_tool0'"):
        scenario_from_document(document, SCENARIOS / "ur5_pair.yaml")


def test_cli_names_a_missing_mesh_and_exits_2(tmp_path, monkeypatch, capsys):
    from conftest import SCENARIOS

    from coopik.cli import main

    monkeypatch.delenv("ROS_PACKAGE_PATH", raising=False)
    shutil.copy(example_robot_urdf("ur5"), tmp_path / "ur5.urdf")
    document = yaml.safe_load((SCENARIOS / "ur5_pair.yaml").read_text())
    for robot in document["robots"]:
        robot["urdf"] = "ur5.urdf"
    (tmp_path / "s.yaml").write_text(yaml.safe_dump(document))
    assert main(["run", str(tmp_path / "s.yaml"), "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err.strip()
    assert "ur5/collision/base.stl" in err and "link 'base_link'" in err  # the URDF's name
    assert not (tmp_path / "out").exists()
    document["robots"][0]["package_dirs"] = [str(example_robot_data_dir())]
    document["robots"][1]["package_dirs"] = [str(example_robot_data_dir())]
    (tmp_path / "s.yaml").write_text(yaml.safe_dump(document))
    case = coopik.load_scenario(tmp_path / "s.yaml").case()
    assert case.system.nq == 12
    # the replay page finds the visual meshes through the same package_dirs
    from coopik.meshes import case_meshes

    meshes, drawn, _, warnings = case_meshes(case)
    assert not warnings and len(drawn) == 14 and meshes  # 7 visual meshes per arm


def test_a_tool_offset_moves_the_controlled_point():
    urdf = "example-robot-data:" + EXAMPLE_ROBOTS["ur5"][0]
    tool = np.eye(4)
    tool[:3, 3] = [0.0, 0.0, 0.12]
    plain = coopik.DualArm.from_arms(coopik.Arm(urdf, "tool0"), coopik.Arm(urdf, "wrist_2_link"))
    tooled = coopik.DualArm.from_arms(
        coopik.Arm(urdf, "tool0", tool=tool), coopik.Arm(urdf, "wrist_2_link")
    )
    assert tooled.hands[0] == "arm1_tool0_tool"
    q = random_q(plain, np.random.default_rng(2))
    np.testing.assert_allclose(tooled.hand_poses(q)[0], plain.hand_poses(q)[0] @ tool, atol=1e-12)
    J_fd = _fd_jacobian(lambda x: tooled.relative_pose(x), q)
    np.testing.assert_allclose(tooled.relative_jacobian(q), J_fd, atol=1e-6)
    single = coopik.DualArm.from_urdf(urdf, ("tool0", "base_link"), tools=(tool, None))
    assert single.hands == ("tool0_tool", "base_link")


# ------------------------------------------------------------------------------------ inspect


def test_inspect_lists_joints_shapes_and_draws_them(tmp_path, capsys):
    from coopik.cli import main

    urdf = "example-robot-data:" + EXAMPLE_ROBOTS["kinova"][0]
    picture = tmp_path / "kinova.png"
    hands = ["j2s6s200_end_effector", "j2s6s200_link_base"]
    assert main(["inspect", urdf, "--hands", *hands, "--picture", str(picture)]) == 0
    out = capsys.readouterr().out
    assert "j2s6s200_joint_1                 continuous   no limits" in out
    assert "j2s6s200_joint_2                 revolute" in out
    assert "collision shapes (11, 11 fitted)" in out
    # each shape says how runs measure it: "exact" exactly where its worst slack is over 2 cm
    rows = [line for line in out.splitlines() if "capsule(s)  slack median" in line]
    assert len(rows) == 11
    exact = set()
    for row in rows:
        worst = float(row.split("worst")[1].split("mm")[0])
        assert (row.split("mm")[-1].split()[0] == "exact") == (worst > 20.0), row
        exact |= {row.split()[0]} if worst > 20.0 else set()
    assert f"on {len(exact)} link(s), measured exactly" in out
    assert "j2s6s200_end_effector" in out.split("candidate hand frames (likeliest first):")[1]
    assert "6 joints move them" in out
    assert picture.stat().st_size > 10_000


def test_inspect_writes_the_replay_of_the_neutral_pose(tmp_path, capsys):
    from coopik.cli import main

    urdf = "example-robot-data:" + EXAMPLE_ROBOTS["ur5"][0]
    page = tmp_path / "ur5.html"
    assert main(["inspect", urdf, "--picture", "none", "--html", str(page)]) == 2
    assert "--html needs --hands" in capsys.readouterr().err
    args = ["inspect", urdf, "--hands", "tool0", "base_link", "--picture", "none"]
    assert main([*args, "--html", str(page)]) == 0
    text = page.read_text(encoding="utf-8")
    assert "coopik-replay-data" in text and "shoulder.dae" in text  # its visual meshes


def test_inspect_bad_input_exits_2(tmp_path, capsys, monkeypatch):
    from coopik.cli import main

    monkeypatch.delenv("ROS_PACKAGE_PATH", raising=False)
    urdf = "example-robot-data:" + EXAMPLE_ROBOTS["ur5"][0]
    none = ["--picture", "none"]
    assert main(["inspect", urdf, "--hands", "tool0", "nowhere", *none]) == 2
    assert "unknown hand frame 'nowhere'" in capsys.readouterr().err
    assert main(["inspect", str(tmp_path / "missing.urdf"), *none]) == 2
    assert "missing.urdf" in capsys.readouterr().err
    shutil.copy(example_robot_urdf("ur5"), tmp_path / "ur5.urdf")
    assert main(["inspect", str(tmp_path / "ur5.urdf"), *none]) == 2
    err = capsys.readouterr().err
    assert "base.stl" in err and "link 'base_link'" in err and err.count("\n") == 1
    share = str(example_robot_data_dir())
    assert main(["inspect", str(tmp_path / "ur5.urdf"), "--package-dir", share, *none]) == 0


def test_fast_step_matches_the_reference_with_continuous_joints():
    from conftest import SCENARIOS
    from test_fast import assert_same_along

    document = yaml.safe_load((SCENARIOS / "ur5_pair.yaml").read_text())
    urdf, hand = EXAMPLE_ROBOTS["kinova"]
    for robot, q0 in zip(
        document["robots"],
        ([0.3, 2.6, 1.2, -0.5, 2.4, 0.4], [-0.4, 2.9, 1.0, 0.7, 2.2, -0.3]),
        strict=True,
    ):
        robot.update(urdf=f"example-robot-data:{urdf}", hand=hand, q0=q0)
    document["sensors"] = {
        "links": [f"arm{k}_j2s6s200_link_{i}" for k in (1, 2) for i in range(1, 6)]
    }
    document["cases"]["avoidance"] = {}  # these sensors, not the UR5 case's own
    document["secondary"]["joint_limits"] = {"margin": 3.0, "gain": 0.1}  # every limited joint
    document["task"]["waypoints"][1]["time"] = 0.5
    document["duration"] = 0.5
    case = scenario_from_document(document, SCENARIOS / "ur5_pair.yaml").case("avoidance")
    system = case.system
    assert system.continuous.sum() == 6
    steps = assert_same_along(case.controller(fast=False), case.q0, case.spec.duration)
    assert steps == 100
    record = case.controller().run(case.q0, case.spec.duration)
    rows = record.active_rows["joint_limits"]
    assert rows.min() == rows.max() == 6  # the 6 limited joints, never a continuous one


def test_a_mesh_obstacle_is_watched_as_capsules_holding_it(tmp_path):
    import trimesh
    from conftest import SCENARIOS

    rod = trimesh.creation.cylinder(radius=0.03, height=0.5, sections=24)
    rod.export(tmp_path / "rod.stl")
    document = yaml.safe_load((SCENARIOS / "ur5_pair.yaml").read_text())
    for robot in document["robots"]:
        robot["urdf"] = f"example-robot-data:{EXAMPLE_ROBOTS['ur5'][0]}"
    pose = {"position": [0.45, 0.0, 0.6], "rpy": [1.5707963267948966, 0.0, 0.0]}
    document["obstacles"] = {"rod": {"type": "mesh", "file": "rod.stl", **pose}}
    document["cases"] = {"avoidance": {"duration": 0.05}}
    (tmp_path / "s.yaml").write_text(yaml.safe_dump(document))
    case = coopik.load_scenario(tmp_path / "s.yaml").case()
    capsules = list(case.obstacles().values())
    assert set(case.obstacles()) <= {"rod", *(f"rod#{k}" for k in range(len(capsules)))}
    world = rod.vertices @ coopik.pose_from(pose["position"], pose["rpy"])[:3, :3].T
    world += pose["position"]
    caps = [(c.a, c.b, c.radius) for c in capsules]
    assert _inside_union(_on_triangles(world, rod.faces, 20, np.random.default_rng(2)), caps).all()
    assert max(c.radius for c in capsules) < 0.04
    ends = np.array([p for c in capsules for p in (c.a, c.b)])
    assert np.abs(ends[:, [0, 2]] - [0.45, 0.6]).max() < 1e-6  # on the rod's axis, world y
    reach = np.ptp(ends[:, 1]) + 2 * max(c.radius for c in capsules)
    assert 0.5 <= reach < 0.56
    assert case.proximity().summary()["obstacles"] == len(capsules)
    document["obstacles"]["rod"]["file"] = "nothing.stl"
    (tmp_path / "s.yaml").write_text(yaml.safe_dump(document))
    with pytest.raises(coopik.ScenarioError, match=r"obstacles\.rod\.file: mesh file .*nothing"):
        coopik.load_scenario(tmp_path / "s.yaml")


def test_run_summary_and_metrics_say_what_is_watched(tmp_path, capsys):
    import json

    from conftest import SCENARIOS

    from coopik.cli import main

    scenario = str(SCENARIOS / "ur5_pair.yaml")
    args = ["run", scenario, "--case", "min-norm", "--duration", "0.05", "--out", str(tmp_path)]
    args.append("--no-figures")
    assert main(args) == 0
    out = capsys.readouterr().out
    assert "min-norm: watched 361 pairs, 38 capsules from 8 collision shapes, 0 obstacles" in out
    assert "8 fitted shapes, slack median" in out
    metrics = json.loads((tmp_path / "min-norm" / "metrics.json").read_text())
    assert metrics["watched"]["pairs"] == 361 and metrics["watched"]["geometry"] == "capsule"
    assert 0 < metrics["watched"]["fit_slack_median"] <= metrics["watched"]["fit_slack_worst"]


def test_the_summary_counts_the_pairs_measured_exactly_and_says_why():
    """A loose fit's pairs are measured exactly too, not only start contacts; a robot like
    iCub has dozens, so the line counts them and names the first few (metrics.json has all)."""
    from types import SimpleNamespace

    from coopik.results import watched_line

    exact = [f"link{i}|other" for i in range(40)]
    watched = {"pairs": 50, "capsules": 9, "shapes": 9, "obstacles": 0}
    watched |= {"fit_slack_median": None, "measured_exactly": exact}
    line = watched_line(SimpleNamespace(case="c", watched=watched))
    assert "40 pair(s) measured exactly" in line and "looser than exact_above" in line
    assert "link0|other" in line and "link39|other" not in line
    assert "watched.measured_exactly" in line


def test_a_mesh_without_triangles_or_with_a_vertex_not_finite_is_refused():
    V, T = _rod(0.3, 0.05)
    with pytest.raises(ValueError, match="without triangles"):
        fit_capsules(V, T[:0])
    V[T[5, 1]] = np.nan
    with pytest.raises(ValueError, match="not finite"):
        fit_capsules(V, T)


def test_the_cache_round_trips_and_ignores_what_it_cannot_read(tmp_path):
    fit = fit_capsules(*_rod(0.3, 0.05))
    cache = FitCache(tmp_path / "fits")
    assert cache.get("k") is None
    cache.put("k", fit)
    back = cache.get("k")
    assert back is not None
    np.testing.assert_array_equal(back.a, fit.a)
    assert back.slack_worst == fit.slack_worst
    (tmp_path / "fits" / "k.json").write_text("{not json")
    assert cache.get("k") is None  # refitted, not an error
    blocked = tmp_path / "file"
    blocked.write_text("")
    FitCache(blocked / "fits").put("k", fit)  # cannot be created: skipped silently


def test_summary_of_a_run_that_watches_nothing_and_has_only_continuous_joints(tmp_path):
    # three joints an arm: a six-row relative task on fewer joints is refused before it runs
    from coopik.cli.run import summary_rows, summary_table

    (tmp_path / "spin.urdf").write_text(
        """<robot name="spin"><link name="base"/><link name="a"/><link name="b"/><link name="c"/>
        <joint name="j1" type="continuous"><parent link="base"/><child link="a"/>
        <axis xyz="0 0 1"/><limit effort="10" velocity="2"/></joint>
        <joint name="j2" type="continuous"><parent link="a"/><child link="b"/>
        <origin xyz="0.3 0 0"/><axis xyz="0 1 0"/><limit effort="10" velocity="2"/></joint>
        <joint name="j3" type="continuous"><parent link="b"/><child link="c"/>
        <origin xyz="0.3 0 0"/><axis xyz="1 0 0"/><limit effort="10" velocity="2"/></joint>
        </robot>"""
    )
    document = {
        "robots": [
            {"urdf": "spin.urdf", "hand": "c", "q0": [0.1, 0.2, 0.3]},
            {
                "urdf": "spin.urdf",
                "hand": "c",
                "q0": [0.3, 0.4, 0.5],
                "base": {"position": [1.0, 0.0, 0.0]},
            },
        ],
        "task": {"mode": "cooperative", "waypoints": [{"time": 0.0, "current": True}]},
        "dt": 0.01,
        "duration": 0.03,
    }
    (tmp_path / "s.yaml").write_text(yaml.safe_dump(document))
    result = coopik.run_case(coopik.load_scenario(tmp_path / "s.yaml").case())
    metrics = result.metrics
    assert metrics["min_joint_limit_margin"] is None and metrics["min_obstacle_distance"] is None
    assert metrics["watched"]["pairs"] == 0
    row = summary_rows([result])[0]
    assert row[3] == "-" and row[5] == "-"  # min distance, min joint margin: nothing to show
    assert summary_table([result])  # and the plain table does not raise on them


@pytest.mark.slow  # 30 s of CPU (47 meshes fitted); the torso robot and the UR5's `joints` are fast
def test_a_humanoid_moves_its_torso_and_arms_and_sees_every_shape():
    """TALOS: legs and head locked by joints=[...]; every <collision> watched (4 before)."""
    joints = ["torso_1_joint", "torso_2_joint"]
    joints += [f"arm_{side}_{i}_joint" for side in ("left", "right") for i in range(1, 8)]
    system = coopik.DualArm.from_urdf(
        "example-robot-data:talos_data/robots/talos_reduced.urdf",
        ("gripper_left_base_link", "gripper_right_base_link"),
        joints=joints,
    )
    assert system.joint_names == tuple(joints)
    assert system.joint_arm.tolist() == [0, 0] + [1] * 7 + [2] * 7  # the torso is shared
    kinds = [shape.kind for shape in system.shapes]
    assert len(kinds) == 52 and kinds.count("mesh") == 47 and kinds.count("cylinder") == 4
    assert len(coopik.Proximity(system)) > 200
    q = random_q(system, np.random.default_rng(8))
    J_fd = _fd_jacobian(lambda x: system.relative_pose(x), q)
    np.testing.assert_allclose(system.relative_jacobian(q), J_fd, atol=1e-6)


def test_fast_step_reads_pinocchio_placements_in_place(robot_pair):
    """The compiled step reads ``data.oMf`` through one strided view (`_placements`): on each
    real robot its poses are every frame's ``homogeneous`` after a kinematics pass."""
    from coopik.fast import _kernels
    from coopik.fast.step import _placements

    _, system = robot_pair
    view = _placements(system)
    assert view is not None
    rng = np.random.default_rng(4)
    lower, upper = np.maximum(system.lower, -3.0), np.minimum(system.upper, 3.0)
    for _ in range(3):
        system.update(rng.uniform(lower, upper))
        frames = np.arange(len(system.data.oMf), dtype=np.int64)
        gathered = np.zeros((frames.size, 4, 4))
        _kernels.gather_poses(view, frames, gathered)
        expected = np.array([pose.homogeneous for pose in system.data.oMf])
        np.testing.assert_array_equal(gathered, expected)


def test_a_mesh_whose_hull_coal_cannot_store_is_measured_on_its_triangles():
    """A cone of 400 rim vertices: its apex has 400 hull neighbours, more than coal's hull
    stores ("Too many neighbors", as on Centauro's meshes). The element is then measured on
    its own triangles, exactly from outside."""
    from coopik.geometry import LinkCapsule
    from coopik.shapes import LinkShape

    n = 400
    angle = np.linspace(0.0, 2.0 * np.pi, n, endpoint=False)
    points = np.vstack([np.c_[np.cos(angle), np.sin(angle), np.zeros(n)], [0, 0, 1], [0, 0, 0]])
    triangles = [t for i in range(n) for t in ([i, (i + 1) % n, n], [(i + 1) % n, i, n + 1])]
    cone = coal.BVHModelOBBRSS()
    cone.beginModel(len(triangles), len(points))
    cone.addVertices(points)
    cone.addTriangles(np.array(triangles))
    cone.endModel()
    with pytest.raises(RuntimeError, match="neighbors"):  # what coal says of its hull
        coal.BVHModelOBBRSS(cone).buildConvexHull(True, "Qt")
    capsule = LinkCapsule("cone", np.zeros(3), np.array([0.0, 0.0, 1.0]), 1.0)
    shape = LinkShape("cone", "cone_0", "mesh", (capsule,), 0.0, 0.0, geometry=cone)
    sphere, where = coal.Sphere(0.1), coal.Transform3s()
    where.setTranslation(np.array([0.0, 0.0, 2.0]))  # 1 m above the apex, radius 0.1
    result = coal.DistanceResult()
    distance = coal.distance(
        shape.exact, coal.Transform3s(), sphere, where, coal.DistanceRequest(), result
    )
    assert distance == pytest.approx(0.9, abs=1e-9)
