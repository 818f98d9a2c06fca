"""What coopik sees of a URDF: chains, joints, hand candidates, collision shapes, a picture.

`robot_report` reads a URDF the way `coopik.DualArm` does (pinocchio for kinematics and
collision geometry, `coopik.shapes` for the capsules) and returns a `RobotReport`;
`RobotReport.text` is what ``coopik inspect`` prints, `draw_shapes` draws the fitted
capsules over the collision meshes at the neutral pose (the middle of every joint's range, 0
for a continuous joint), and `write_neutral_replay` writes the replay page of that pose.
"""

from __future__ import annotations

import re
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pinocchio as pin
from numpy.typing import NDArray

from .fitting import SLACK_TARGET
from .model import _urdf_text, frame_index
from .packages import EXAMPLE_ROBOT_PREFIX, INSTALLED_PREFIX
from .shapes import FITTED_KINDS, LinkShape, collision_geometry, link_shapes, mesh_arrays

Array = NDArray[np.float64]

__all__ = ["RobotReport", "draw_shapes", "neutral_q", "robot_report", "write_neutral_replay"]

MAX_DRAWN_TRIANGLES = 1500
"""Meshes with more triangles are drawn with an evenly spaced subset of them."""
HAND_WORDS = ("tcp", "tool", "ee", "eef", "effector", "flange", "hand", "palm", "gripper", "grasp")
"""Words (whole parts of a frame name, split at ``_``, ``-``, digits and case) that say a
frame is a hand or tool, the likeliest first."""
SENSOR_WORDS = ("camera", "accelerometer", "imu", "laser", "range", "led", "motor", "optical")
"""Words that name a sensor or a part, never a hand: such frames are not candidates."""
FINGER_WORDS = ("finger", "fingertip", "thumb", "index", "middle", "ring", "pinky", "knuckle")
"""Words that name a finger: a finger's link (G1's ``left_hand_thumb_2_link``, the end of
its chain) is a candidate, ranked after every hand frame that is not a finger's."""
MIN_ARM_JOINTS = 4
"""A frame moved by fewer joints (a caster wheel, a camera on a pan-tilt head) is no hand."""
MAX_CANDIDATES = 12
"""How many ranked hand candidates ``coopik inspect`` shows without ``--all-frames``."""


@dataclass(frozen=True)
class JointInfo:
    """One moving joint: name, kind (revolute, continuous, prismatic, ...) and limits."""

    name: str
    kind: str
    lower: float
    upper: float


@dataclass
class RobotReport:
    """A URDF as coopik sees it.

    Attributes:
        urdf: the file read.
        model: its pinocchio model.
        joints: the moving joints, in the order they would take in ``q``.
        chains: per leaf link, the moving joints from the root to it.
        hand_candidates: frames a user would pick as a hand, likeliest first
            (`rank_hands`): moved by at least `MIN_ARM_JOINTS` joints, named as a tool or
            hand (`HAND_WORDS`) or ending a chain.
        shapes: every ``<collision>`` as `coopik.shapes.LinkShape`.
        other_frames: every other link and tool frame (``coopik inspect --all-frames``).
    """

    urdf: Path
    model: pin.Model
    joints: list[JointInfo]
    chains: dict[str, list[str]]
    hand_candidates: list[str]
    shapes: list[LinkShape]
    other_frames: list[str] = field(default_factory=list)

    def text(self, all_frames: bool = False) -> str:
        """The report as plain text: one section per part; with `all_frames`, every frame
        after the hand candidates."""
        lines = [f"URDF {self.urdf}", "", f"joints ({len(self.joints)} degrees of freedom):"]
        for j in self.joints:
            limits = "no limits" if j.kind == "continuous" else f"[{j.lower:.4g}, {j.upper:.4g}]"
            lines.append(f"  {j.name:<32} {j.kind:<12} {limits}")
        lines += ["", "chains (root to each leaf link):"]
        lines += [
            f"  {leaf}: {' > '.join(joints) or '(fixed)'}" for leaf, joints in self.chains.items()
        ]
        shown = self.hand_candidates if all_frames else self.hand_candidates[:MAX_CANDIDATES]
        lines += ["", "candidate hand frames (likeliest first):"]
        lines.append(
            "  " + ", ".join(shown)
            if shown
            else f"  none (no frame is moved by {MIN_ARM_JOINTS} joints or more): a scenario's "
            "robots[].hand may name any frame"
        )
        hidden = len(self.hand_candidates) - len(shown) + len(self.other_frames)
        if all_frames and self.other_frames:
            lines += ["", "other frames:", "  " + ", ".join(self.other_frames)]
        elif hidden:
            lines.append(f"  ({hidden} other frames: --all-frames lists them)")
        fitted = [s for s in self.shapes if s.kind in FITTED_KINDS]
        lines += ["", f"collision shapes ({len(self.shapes)}, {len(fitted)} fitted):"]
        for s in self.shapes:
            source = Path(s.mesh).name if s.mesh else ""
            choice = "exact   " if s.loose else "capsules"
            lines.append(
                f"  {s.link:<32} {s.kind:<9} {len(s.capsules)} capsule(s)  slack median "
                f"{1e3 * s.slack_median:6.1f} mm, worst {1e3 * s.slack_worst:6.1f} mm  "
                f"{choice}  {source}"
            )
        if fitted:
            lines.append(
                f"  fit slack over the fitted shapes: median "
                f"{1e3 * float(np.median([s.slack_median for s in fitted])):.1f} mm, worst "
                f"{1e3 * max(s.slack_worst for s in fitted):.1f} mm"
            )
            loose = sorted({s.link for s in fitted if s.loose})
            lines.append(
                f"  worst slack above {1e3 * SLACK_TARGET:.0f} mm on {len(loose)} link(s), "
                "measured exactly in runs ('exact'; proximity.exact_above sets the limit, "
                "proximity.geometry: capsule keeps capsules)"
                + (f": {', '.join(loose)}" if loose else "")
            )
        without = sorted(
            {f.name for f in self.model.frames if f.type == pin.FrameType.BODY}
            - {s.link for s in self.shapes}
        )
        if without:
            lines.append(f"  links without collision geometry (not watched): {', '.join(without)}")
        return "\n".join(lines)


def _kind(joint: pin.JointModel) -> str:
    short = joint.shortname().removeprefix("JointModel")
    if short.startswith("RUB"):
        return "continuous"
    if short.startswith("R"):
        return "revolute"
    if short.startswith("P"):
        return "prismatic"
    return {"FreeFlyer": "floating", "Planar": "planar", "Spherical": "spherical"}.get(short, short)


def robot_report(urdf: str | Path, package_dirs: Sequence[str | Path] | None = None) -> RobotReport:
    """Read `urdf` (a path, a shipped robot, ``example-robot-data:<path>`` or
    ``installed:<package>/<path>``) for `RobotReport`."""
    text, path = _urdf_text(urdf)
    model = pin.buildModelFromXML(text)
    geometry = collision_geometry(model, text, str(path), package_dirs, path.parent)
    shapes = link_shapes(model, geometry)
    joints = []
    for j in range(1, model.njoints):
        joint, kind = model.joints[j], _kind(model.joints[j])
        lower = model.lowerPositionLimit[joint.idx_q] if joint.nq == 1 else -np.inf
        upper = model.upperPositionLimit[joint.idx_q] if joint.nq == 1 else np.inf
        joints.append(JointInfo(model.names[j], kind, float(lower), float(upper)))
    bodies = [f for f in model.frames if f.type == pin.FrameType.BODY]
    parents = {f.parentFrame for f in model.frames}
    leaves = [f for f in bodies if frame_index(model, f.name) not in parents]
    chains = {f.name: [model.names[j] for j in model.supports[f.parentJoint][1:]] for f in leaves}
    candidates, others = rank_hands(model, {f.name for f in leaves})
    return RobotReport(path, model, joints, chains, candidates, shapes, others)


def _words(name: str) -> list[str]:
    """The parts of a frame name: split at non-letters and at lower-to-upper case changes."""
    spaced = re.sub(r"([a-z])([A-Z])", r"\1 \2", name)
    return [w.lower() for w in re.split(r"[^A-Za-z]+", spaced) if w]


def rank_hands(model: pin.Model, leaves: set[str]) -> tuple[list[str], list[str]]:
    """The links and tool frames of `model` a user would pick as hands, likeliest first, and
    the others.

    A candidate is moved by at least `MIN_ARM_JOINTS` joints, is not named as a sensor
    (`SENSOR_WORDS`) and is named as a tool or hand (`HAND_WORDS`) or ends a chain (in
    `leaves`). Ranked fingers last (`FINGER_WORDS`), then by the best word it holds (a ``tcp``
    or ``tool`` before a ``gripper``), then the shorter name (``left_hand`` before
    ``left_hand_finger_tip``), then chain ends first, then more joints first (the frame
    furthest out along the arm), then by name.
    """
    scored, others = [], []
    for f in model.frames:
        if f.type not in (pin.FrameType.BODY, pin.FrameType.OP_FRAME) or f.name == "universe":
            continue
        joints = len(model.supports[f.parentJoint]) - 1
        words = _words(f.name)
        word = min((HAND_WORDS.index(w) for w in words if w in HAND_WORDS), default=None)
        sensor = any(w in SENSOR_WORDS for w in words)
        finger = any(w in FINGER_WORDS for w in words)
        if joints >= MIN_ARM_JOINTS and not sensor and (word is not None or f.name in leaves):
            rank = len(HAND_WORDS) if word is None else word
            scored.append(
                ((finger, rank, len(words), f.name not in leaves, -joints, f.name), f.name)
            )
        else:
            others.append(f.name)
    ranked = list(dict.fromkeys(name for _, name in sorted(scored)))
    return ranked, list(dict.fromkeys(n for n in others if n not in ranked))


def neutral_q(model: pin.Model) -> Array:
    """Pinocchio's configuration at the middle of every joint's range (angle 0 if continuous)."""
    q = pin.neutral(model)
    for j in range(1, model.njoints):
        joint = model.joints[j]
        if joint.nq == 1:
            i = joint.idx_q
            lo, hi = model.lowerPositionLimit[i], model.upperPositionLimit[i]
            q[i] = 0.5 * (lo + hi) if np.isfinite(lo) and np.isfinite(hi) else 0.0
    return q


def write_neutral_replay(
    urdf: str | Path,
    hands: tuple[str, str],
    package_dirs: Sequence[str | Path] | None,
    path: str | Path,
) -> Path:
    """The replay page (`coopik.replay`) of the robot standing still at the neutral pose.

    Builds the one-step scenario that holds the hands where they are and writes its page, so
    the capsules and visual meshes are drawn exactly as a run's replay draws them.
    """
    from .model import DualArm
    from .replay import write_replay
    from .runner import run_case
    from .scenario import scenario_from_document

    urdf = str(urdf)
    urdf = (
        urdf
        if urdf.startswith((EXAMPLE_ROBOT_PREFIX, INSTALLED_PREFIX)) or not Path(urdf).exists()
        else (str(Path(urdf).resolve()))
    )
    dirs = [str(Path(d).resolve()) for d in (package_dirs or ())]
    q0 = DualArm.from_urdf(urdf, hands, dirs).neutral()
    document = {
        "description": f"{urdf} at its neutral pose",
        "system": {"urdf": urdf, "hands": list(hands), "q0": q0.tolist(), "package_dirs": dirs},
        "task": {"mode": "cooperative", "waypoints": [{"time": 0.0, "current": True}]},
        "dt": 0.01,
        "duration": 0.01,
    }
    case = scenario_from_document(document, Path.cwd() / "inspect.yaml").case()
    return write_replay(run_case(case), case, path)


def _capsule_surface(a: Array, b: Array, r: float, n: int = 16) -> tuple[Array, Array, Array]:
    """A grid over a capsule's surface (for ``plot_surface``)."""
    axis = b - a
    length = float(np.linalg.norm(axis))
    e3 = axis / length if length > 1e-12 else np.array([0.0, 0.0, 1.0])
    e1 = np.cross(e3, [1.0, 0.0, 0.0] if abs(e3[0]) < 0.9 else [0.0, 1.0, 0.0])
    e1 /= np.linalg.norm(e1)
    e2 = np.cross(e3, e1)
    u = np.linspace(0, 2 * np.pi, n)
    v = np.concatenate((np.linspace(-np.pi / 2, 0, n // 2), np.linspace(0, np.pi / 2, n // 2)))
    shift = np.where(np.arange(v.size) < n // 2, 0.0, length)
    U, V = np.meshgrid(u, v)
    along = shift[:, None] + r * np.sin(V)
    P = (
        a[:, None, None]
        + r * np.cos(V) * (np.cos(U) * e1[:, None, None] + np.sin(U) * e2[:, None, None])
        + along * e3[:, None, None]
    )
    return P[0], P[1], P[2]


def draw_shapes(report: RobotReport, path: str | Path) -> Path:
    """Write a picture of the fitted capsules (colour) over the collision meshes (grey) at the
    neutral pose; returns `path`."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from mpl_toolkits.mplot3d.art3d import Poly3DCollection

    model = report.model
    data = model.createData()
    pin.framesForwardKinematics(model, data, neutral_q(model))
    fig = plt.figure(figsize=(8, 8))
    ax = fig.add_subplot(projection="3d")
    colours = plt.get_cmap("tab10")
    points = [np.zeros(3)]
    for k, shape in enumerate(report.shapes):
        M = data.oMf[frame_index(model, shape.link)]
        if shape.kind == "mesh" and shape.geometry is not None:
            V, T = mesh_arrays(shape.geometry)
            T = T[:: max(1, len(T) // MAX_DRAWN_TRIANGLES)]
            X = M * shape.placement
            W = V @ X.rotation.T + X.translation
            ax.add_collection3d(
                Poly3DCollection(W[T], facecolor="0.55", edgecolor="none", alpha=0.8)
            )
            points.append(W.min(axis=0))
            points.append(W.max(axis=0))
        for c in shape.capsules:
            a, b = M.act(c.a), M.act(c.b)
            X, Y, Z = _capsule_surface(a, b, c.radius)
            ax.plot_wireframe(X, Y, Z, color=colours(k % 10), alpha=0.6, linewidth=0.6)
            points += [a - c.radius, b + c.radius]
    P = np.array(points)
    centre, half = 0.5 * (P.min(axis=0) + P.max(axis=0)), 0.5 * float(np.ptp(P, axis=0).max())
    for setter, c in zip((ax.set_xlim, ax.set_ylim, ax.set_zlim), centre, strict=True):
        setter(c - half, c + half)
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_zlabel("z (m)")
    ax.set_title(f"{report.urdf.name}: fitted capsules over the collision meshes (neutral pose)")
    path = Path(path)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path
