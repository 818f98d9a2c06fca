"""`coopik.plots`: the capsule surfaces of the snapshots against the capsule's own geometry, and
what the snapshot figure shows (its legend, and red exactly on the shapes in contact)."""

from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np
import pytest
import yaml
from conftest import SCENARIOS
from matplotlib.colors import to_rgb
from mpl_toolkits.mplot3d.art3d import Poly3DCollection

from coopik import plots
from coopik.controller import Record
from coopik.geometry import Box
from coopik.problem import SolveStatus
from coopik.results import CaseResult
from coopik.runner import run_case
from coopik.scenario import load_scenario


def _segment_distance(points: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Distance of each point to the segment a-b (clamped projection)."""
    d = b - a
    t = np.zeros(len(points)) if d @ d == 0 else np.clip((points - a) @ d / (d @ d), 0, 1)
    return np.linalg.norm(points - (a + t[:, None] * d), axis=1)


def _area(quads: np.ndarray) -> float:
    """Total area of quadrilaterals, each split into two triangles."""
    a, b, c, d = (quads[:, i] for i in range(4))
    return 0.5 * float(
        np.linalg.norm(np.cross(b - a, c - a), axis=1).sum()
        + np.linalg.norm(np.cross(c - a, d - a), axis=1).sum()
    )


@pytest.mark.parametrize("length", [0.0, 0.05, 0.4])
def test_capsule_mesh_is_the_capsule_surface(length):
    rng = np.random.default_rng(3)
    a = rng.uniform(-1, 1, 3)
    axis = rng.standard_normal(3)
    b = a + length * axis / np.linalg.norm(axis)
    radius = 0.07
    quads, normals = plots.capsule_mesh(a, b, radius)
    # every corner on the surface, the normals unit and outward at the faces' centres
    np.testing.assert_allclose(_segment_distance(quads.reshape(-1, 3), a, b), radius, atol=1e-12)
    np.testing.assert_allclose(np.linalg.norm(normals, axis=1), 1.0, atol=1e-12)
    centres = quads.mean(axis=1)
    closest = _segment_distance(centres + 0.5 * radius * normals, a, b)
    assert np.all(closest > _segment_distance(centres, a, b))
    # closed: the area tends to the capsule's, 2 pi r L + 4 pi r^2, from below
    exact = 2 * np.pi * radius * length + 4 * np.pi * radius**2
    assert 0.9 * exact < _area(quads) < exact
    fine, _ = plots.capsule_mesh(a, b, radius, around=96, arc=24)
    assert abs(_area(fine) - exact) < 2e-3 * exact


def test_box_mesh_is_the_box_surface():
    rotation = np.linalg.qr(np.random.default_rng(5).standard_normal((3, 3)))[0]
    rotation *= np.linalg.det(rotation)  # a proper rotation
    box = Box(center=(0.1, -0.2, 0.3), half_extents=(0.1, 0.2, 0.3), rotation=rotation)
    quads, normals = plots._box_mesh(box)
    local = (quads.reshape(-1, 3) - box.center) @ box.rotation
    np.testing.assert_allclose(np.abs(local), np.broadcast_to(box.half_extents, local.shape))
    assert _area(quads) == pytest.approx(8 * (0.1 * 0.2 + 0.2 * 0.3 + 0.3 * 0.1))
    assert np.all(np.einsum("ij,ij->i", quads.mean(axis=1) - box.center, normals) > 0)


def _red_faces(fig) -> int:
    """Faces of the first panel's surfaces whose colour is a shade of pure red."""
    (surfaces,) = [c for c in fig.axes[0].collections if isinstance(c, Poly3DCollection)]
    rgb = surfaces.get_facecolor()[:, :3]
    return int(np.sum((rgb[:, 0] > 0) & (rgb[:, 1] == 0) & (rgb[:, 2] == 0)))


def test_snapshots_have_a_legend_and_red_only_on_contact(tmp_path):
    assert to_rgb(plots._CONTACT_COLOUR) == (1.0, 0.0, 0.0)
    document = yaml.safe_load((SCENARIOS / "paper.yaml").read_text())
    # A ball overlapping the Panda's first link at q0 (the arms are 10 cm apart there).
    ball_centre, ball_radius = np.array([0.0, 0.12, 0.2]), 0.08
    document["obstacles"] = {
        "ball": {"type": "sphere", "center": ball_centre.tolist(), "radius": ball_radius},
        "table": {"type": "box", "center": [0.4, 0, -0.2], "half_extents": [0.6, 0.4, 0.04]},
    }
    path = tmp_path / "ball.yaml"
    path.write_text(yaml.safe_dump(document))
    figures = {}
    for name, source in (
        ("paper", SCENARIOS / "paper.yaml"),
        ("ball", path),
        ("torso", SCENARIOS / "torso.yaml"),
    ):
        case = load_scenario(source).case("min-norm")
        result = run_case(case, duration=0.01)
        figures[name] = (plots.snapshot_figure([result], [case.proximity()], times=[0.0]), case)
    try:
        fig, case = figures["ball"]
        labels = [t.get_text() for t in fig.legends[0].get_texts()]
        assert labels[:2] == ["arm 1 (panda_hand_tcp)", "arm 2 (iiwa_tool)"]
        assert "in contact (distance <= 0)" in labels and "obstacle" in labels
        proximity = case.proximity()
        proximity.system.update(case.q0)
        a0, a1 = proximity.sensor_segments()
        in_contact = {
            sensor.link
            for s, sensor in enumerate(proximity.sensors)
            if _segment_distance(ball_centre[None], a0[s], a1[s])[0] <= sensor.radius + ball_radius
        }
        assert in_contact  # the ball does touch a link
        faces = len(plots.capsule_mesh(ball_centre, ball_centre, ball_radius)[0]) * (
            1 + sum(sensor.link in in_contact for sensor in proximity.sensors)
        )
        assert _red_faces(fig) == faces
        fig, _ = figures["paper"]
        assert _red_faces(fig) == 0
        labels = [t.get_text() for t in fig.legends[0].get_texts()]
        assert "obstacle" not in labels and "moved by both arms or neither" not in labels
        fig, _ = figures["torso"]  # its torso link belongs to neither arm alone
        assert "moved by both arms or neither" in [t.get_text() for t in fig.legends[0].get_texts()]
    finally:
        for fig, _ in figures.values():
            plt.close(fig)


# --- the curves over time ------------------------------------------------------------------------


def _result(case: str, margin: np.ndarray, distance: np.ndarray, qdot: np.ndarray) -> CaseResult:
    """A made-up run: `margin` (states, joints), `distance` (states,), `qdot` (states, joints)."""
    n, nq = margin.shape
    t = np.linspace(0.0, 2.0, n)
    record = Record(
        t=t,
        q=np.zeros((n, nq)),
        qdot=qdot,
        error=np.zeros((n, 6)),
        min_distance=distance,
        status=[SolveStatus.SOLVED] * (n - 1),
        step_seconds=np.zeros(n - 1),
    )
    joints = tuple(f"{case}_joint_{i}" for i in range(nq))
    return CaseResult(case, "closed-form", joints, tuple(f"e{i}" for i in range(6)), record, margin)


@pytest.fixture
def figures(monkeypatch) -> list:
    """The figures the ``plot_*`` functions would have written, in order (nothing on disk)."""
    made: list = []
    monkeypatch.setattr(plots, "_save", lambda fig, path: made.append(fig) or path)
    yield made
    for fig in made:
        plt.close(fig)


def _legend(ax) -> list[str]:
    return [t.get_text() for t in ax.get_legend().get_texts()]


def test_joint_limit_figure_names_each_cases_worst_joint(figures):
    t = np.linspace(0.0, 2.0, 201)
    # Case a: joint 2 dips through its limit at t = 0.5; case b: joint 0 is lowest at the end.
    a = np.column_stack([0.5 + 0 * t, 0.4 + 0 * t, 0.3 - 1.2 * np.exp(-((t - 0.5) ** 2) / 0.01)])
    b = np.column_stack([0.6 - 0.2 * t, 0.5 + 0 * t, 0.45 + 0 * t])
    results = [
        _result(name, margin, 0.1 + 0 * t, np.zeros_like(margin))
        for name, margin in (("a", a), ("b", b))
    ]
    plots.plot_joint_limit_distance(results, "unused.png")
    (ax,) = figures[0].axes
    names = {text.get_text(): text.xy for text in ax.texts}
    assert set(names) == {"a_joint_2", "b_joint_0"}
    np.testing.assert_allclose(names["a_joint_2"], (0.5, a[:, 2].min()))
    np.testing.assert_allclose(names["b_joint_0"], (2.0, 0.2))
    assert _legend(ax) == ["a", "b", "limit violated (< 0)", "lowest, and its joint"]
    assert "(rad)" in ax.get_ylabel() and ax.get_xlabel() == "time (s)"


def test_distance_and_speed_figures_say_what_is_bad(figures):
    t = np.linspace(0.0, 2.0, 101)
    qdot = np.column_stack([np.sin(t), 3.0 * np.sin(t)])  # joint 1 is over its limit of 2
    result = _result("a", np.ones((101, 2)), 0.05 - 0.1 * np.sin(t), qdot)
    plots.plot_obstacle_distance([result], "unused.png")
    plots.plot_joint_speed([result], "unused.png", velocity_limit=np.array([1.5, 2.0]))
    (distance,) = figures[0].axes
    assert _legend(distance) == ["a", "in contact (<= 0)"]
    assert "(m)" in distance.get_ylabel() and distance.get_xlabel() == "time (s)"
    top, bottom = figures[1].axes
    assert _legend(top) == ["a", "largest joint velocity limit"]
    assert "(rad/s)" in top.get_ylabel() and bottom.get_xlabel() == "time (s)"
    assert _legend(bottom) == ["over a limit"]
    (ratio,) = [line for line in bottom.get_lines() if len(line.get_xdata()) == len(t)]
    np.testing.assert_allclose(ratio.get_ydata(), 1.5 * np.sin(t))
