"""Two cooperating arms as one pinocchio model: poses, relative and absolute Jacobians.

Conventions (part of the API):

- ``q = [theta_1; theta_2]``: arm 1's joints first (for a single URDF, pinocchio's tree order;
  `DualArm.joint_arm` says which arm each joint moves). Units: metres, radians, seconds.
- Twists are ``[linear; angular]`` (pinocchio's order).
- Absolute Jacobians are pinocchio's ``LOCAL_WORLD_ALIGNED``: the velocity of the frame's
  origin and its angular velocity, both expressed in the world frame.
- `DualArm.relative_pose` is ``T_{h1<-h2}``, hand 2's pose in hand 1's frame (paper eq. 1);
  `DualArm.relative_jacobian` maps ``qdot`` to ``[d/dt p; omega]`` where ``p`` is hand 2's
  origin in hand 1's frame and ``omega`` is hand 2's angular velocity relative to hand 1,
  expressed in hand 1's frame (paper eq. 3).
"""

from __future__ import annotations

import difflib
import math
import xml.etree.ElementTree as ET
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike, NDArray

from . import robots
from .geometry import LinkCapsule
from .packages import example_robot_hand, packaged_urdf
from .robots.acceleration import acceleration_limits
from .shapes import LinkShape, collision_geometry, link_shapes

Array = NDArray[np.float64]
_LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
PackageDirs = tuple[str | Path, ...] | list[str | Path] | None


def skew(v: Array) -> Array:
    """The 3x3 matrix ``[v]x`` with ``[v]x w = v x w``."""
    return np.array([[0.0, -v[2], v[1]], [v[2], 0.0, -v[0]], [-v[1], v[0], 0.0]])


def cross(a: Array, b: Array) -> Array:
    """Row-wise ``a x b`` of two (P, 3) arrays (several times faster than `np.cross` here)."""
    out = np.empty_like(a)
    out[:, 0] = a[:, 1] * b[:, 2] - a[:, 2] * b[:, 1]
    out[:, 1] = a[:, 2] * b[:, 0] - a[:, 0] * b[:, 2]
    out[:, 2] = a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0]
    return out


def as_se3(pose: ArrayLike | pin.SE3 | None, what: str = "pose") -> pin.SE3:
    """A 4x4 homogeneous matrix, a pinocchio `SE3` or None (identity) as an `SE3`."""
    if pose is None:
        return pin.SE3.Identity()
    if isinstance(pose, pin.SE3):
        return pose.copy()
    T = np.asarray(pose, dtype=float)
    if T.shape != (4, 4) or not np.all(np.isfinite(T)):
        raise ValueError(f"{what} must be a finite 4x4 homogeneous matrix or a pinocchio SE3")
    R = T[:3, :3]
    if not np.allclose(R.T @ R, np.eye(3), atol=1e-6) or np.linalg.det(R) < 0:
        raise ValueError(f"{what} has a rotation block that is not a rotation matrix")
    if not np.allclose(T[3], [0, 0, 0, 1]):
        raise ValueError(f"{what} must have last row [0, 0, 0, 1], got {T[3].tolist()}")
    return pin.SE3(R, T[:3, 3])


def _urdf_text(urdf: str | Path) -> tuple[str, Path]:
    """Read a URDF given as a shipped robot name, ``example-robot-data:<path under robots/>``,
    ``installed:<python package>/<path>`` (`coopik.packages`) or a file path; return (text,
    path), fixed joints renamed where they share a link's name (`distinct_fixed_joints`)."""
    text_path = Path(urdf)
    if str(urdf) in robots.names():
        text_path = robots.path(str(urdf))
    elif (packaged := packaged_urdf(str(urdf))) is not None:
        text_path = packaged
    elif not text_path.is_file():
        raise FileNotFoundError(
            f"URDF {str(urdf)!r} not found: give a path to a .urdf file or one of the shipped "
            f"robots {list(robots.names())}"
        )
    return distinct_fixed_joints(text_path.read_text()), text_path


def distinct_fixed_joints(urdf_text: str) -> str:
    """The URDF with each fixed joint that shares a link's name renamed ``<name>_joint``.

    A fixed joint never appears in ``q``, so its name is free to change; a shared name makes
    pinocchio's frames ambiguous (Unitree's Z1 names the fixed joint to its gripper link
    ``gripperStator``, like the link), which ``pinocchio.appendModel`` refuses. The text is
    returned unchanged when no name is shared.
    """
    root = ET.fromstring(urdf_text)
    links = {link.get("name") for link in root.iter("link")}
    names = links | {joint.get("name") for joint in root.iter("joint")}
    clashes = [j for j in root.iter("joint") if j.get("type") == "fixed" and j.get("name") in links]
    if not clashes:
        return urdf_text
    for joint in clashes:
        new = f"{joint.get('name')}_joint"
        while new in names:
            new += "_"
        names.add(new)
        joint.set("name", new)
    return ET.tostring(root, encoding="unicode")


def _prefixed(urdf_text: str, prefix: str) -> str:
    """The URDF with every link and joint name prefixed, so two copies of one robot can coexist."""
    root = ET.fromstring(urdf_text)
    for link in root.iter("link"):
        link.set("name", prefix + link.get("name", ""))
    for joint in root.iter("joint"):
        joint.set("name", prefix + joint.get("name", ""))
        for tag, attr in (("parent", "link"), ("child", "link"), ("mimic", "joint")):
            for ref in joint.findall(tag):
                ref.set(attr, prefix + ref.get(attr, ""))
    return ET.tostring(root, encoding="unicode")


def _names_in(urdf_text: str) -> set[str]:
    root = ET.fromstring(urdf_text)
    return {e.get("name", "") for e in root.iter() if e.tag in ("link", "joint")}


@dataclass(frozen=True)
class Arm:
    """One arm of a `DualArm`: its URDF, hand frame and base placement in the world.

    Attributes:
        urdf: a shipped robot name (see `coopik.robots.names`), a path to a URDF file,
            ``example-robot-data:<path under robots/ or name>`` or ``installed:<python
            package>/<path>`` (`coopik.packages`).
        hand: the hand (tool) frame; None takes a shipped robot's tool frame, or that of an
            arm of `coopik.packages.EXAMPLE_ROBOTS` (``"example-robot-data:ur5"``).
        base: the arm's base pose in the world (4x4 or `pinocchio.SE3`); None is identity.
        package_dirs: folders where the URDF's ``package://`` meshes are looked for (pinocchio
            also searches ``ROS_PACKAGE_PATH``); relative mesh paths are read from the URDF's
            folder.
        tool: a fixed offset of the controlled point from the hand frame (4x4 or `SE3`, in
            the hand frame); the hand is then a new frame ``<hand>_tool``.
    """

    urdf: str | Path
    hand: str | None = None
    base: ArrayLike | pin.SE3 | None = field(default=None, compare=False)
    package_dirs: PackageDirs = field(default=None, compare=False)
    tool: ArrayLike | pin.SE3 | None = field(default=None, compare=False)

    def hand_frame(self) -> str:
        """The hand frame name, defaulting to a shipped or example robot's tool frame."""
        if self.hand is not None:
            return self.hand
        if str(self.urdf) in robots.names():
            return robots.default_hand(str(self.urdf))
        hand = example_robot_hand(str(self.urdf))
        if hand is not None:
            return hand
        raise ValueError(f"Arm({str(self.urdf)!r}) needs hand=...: it is not a shipped robot")


class DualArm:
    """Two arms as one redundant system, read through a single pinocchio model.

    Build it with `DualArm.from_arms` (two URDFs) or `DualArm.from_urdf` (one URDF holding both
    arms). Call `update(q)` once per control step; every pose and Jacobian method reads from that
    pass (passing ``q`` to them updates first when ``q`` differs from the last update).
    """

    def __init__(
        self,
        model: pin.Model,
        hands: tuple[str, str],
        capsules: tuple[LinkCapsule, ...] = (),
        arm_of_frame: dict[str, int] | None = None,
        shapes: tuple[LinkShape, ...] = (),
    ) -> None:
        """Wrap a pinocchio model whose joints are all 1-DoF (revolute, continuous or
        prismatic); prefer the two constructors. `shapes` describes where `capsules` came
        from (`coopik.shapes.LinkShape`, for reports)."""
        self.model = model
        self.data = model.createData()
        self.hands = hands
        self.hand_ids = (self.frame_id(hands[0]), self.frame_id(hands[1]))
        for j in range(1, model.njoints):
            _check_joint(model, j)
            _check_limits(model, j)
        #: one coordinate of ``q`` per joint (an angle for a continuous joint): ``nq`` is the
        #: number of degrees of freedom, pinocchio's ``nv``, not its ``nq``.
        self.nq: int = model.nv
        self.joint_names: tuple[str, ...] = tuple(model.names[1:])
        #: which joints are continuous (no limits; cos/sin in pinocchio's configuration).
        self.continuous = np.array([model.joints[j].nq == 2 for j in range(1, model.njoints)])
        idx_q = np.array([model.joints[j].idx_q for j in range(1, model.njoints)], dtype=int)
        self._plain_v = np.flatnonzero(~self.continuous)
        self._plain_q = idx_q[~self.continuous]
        self._cos_q = idx_q[self.continuous]
        self._pin_q = pin.neutral(model)
        self.lower: Array = np.full(self.nq, -np.inf)
        self.upper: Array = np.full(self.nq, np.inf)
        self.lower[self._plain_v] = model.lowerPositionLimit[self._plain_q]
        self.upper[self._plain_v] = model.upperPositionLimit[self._plain_q]
        self.velocity_limit: Array = model.velocityLimit.copy()
        #: per joint, the unit of its coordinate: ``m`` for a prismatic joint, else ``rad``.
        self.joint_units: tuple[str, ...] = tuple(
            "m" if model.joints[j].shortname().removeprefix("JointModel").startswith("P") else "rad"
            for j in range(1, model.njoints)
        )
        #: per joint, rad/s^2 (m/s^2): the maker's published figure or a conservative rule
        #: (`coopik.robots.acceleration`)
        self.acceleration_limit: Array = acceleration_limits(self.joint_names, self.velocity_limit)
        supports = [set(model.supports[model.frames[h].parentJoint]) for h in self.hand_ids]
        #: which arm each joint moves: 1, 2, or 0 for a joint shared by both (a torso).
        self.joint_arm = np.array(
            [
                0 if (j in supports[0]) == (j in supports[1]) else (1 if j in supports[0] else 2)
                for j in range(1, model.njoints)
            ]
        )
        #: per frame (and a last all-zero row for "no frame", index -1): 1 on the columns of
        #: the joints that move it.
        self._moved_by = np.zeros((model.nframes + 1, self.nq))
        for f, frame in enumerate(model.frames):
            self._moved_by[f, [j - 1 for j in model.supports[frame.parentJoint] if j > 0]] = 1.0
        self._arm_of_frame = arm_of_frame or {}
        self.capsules: tuple[LinkCapsule, ...] = tuple(capsules)
        #: every collision element the capsules stand for, with its kind and fit slack.
        self.shapes: tuple[LinkShape, ...] = tuple(shapes)
        for capsule in self.capsules:
            self.frame_id(capsule.link)
        self._q: Array | None = None

    # ----------------------------------------------------------------------------- construction

    @classmethod
    def from_arms(cls, arm1: Arm, arm2: Arm) -> DualArm:
        """Two arms from two URDFs, each on its own base; arm 1's joints come first in ``q``.

        When the two URDFs share link or joint names (two copies of one robot), every name of
        arm k is prefixed with ``arm{k}_`` (hand frames included).
        """
        read = [_urdf_text(arm.urdf) for arm in (arm1, arm2)]
        texts = [text for text, _ in read]
        hands = [arm1.hand_frame(), arm2.hand_frame()]
        prefixes = ["", ""]
        if _names_in(texts[0]) & _names_in(texts[1]):
            prefixes = ["arm1_", "arm2_"]
            texts = [_prefixed(text, prefix) for text, prefix in zip(texts, prefixes, strict=True)]
            hands = [prefix + hand for prefix, hand in zip(prefixes, hands, strict=True)]
        model = pin.Model()
        shapes: list[LinkShape] = []
        arm_of_frame: dict[str, int] = {}
        # Two copies of one URDF load (and fit) its collision geometry once.
        loaded: dict[tuple[str, tuple[str, ...]], list[LinkShape]] = {}
        for k, (arm, text) in enumerate(zip((arm1, arm2), texts, strict=True), start=1):
            where = f"arm {k} ({arm.urdf})"
            arm_model = pin.buildModelFromXML(text)
            _check_frame(arm_model, hands[k - 1], where)
            if arm.tool is not None:
                hands[k - 1] = _add_tool(arm_model, hands[k - 1], arm.tool, where)
            original, path = read[k - 1]
            key = (str(path.resolve()), tuple(str(d) for d in arm.package_dirs or ()))
            if key not in loaded:
                own = pin.buildModelFromXML(original)
                loaded[key] = _shapes(own, original, where, arm.package_dirs, path)
            shapes.extend(_renamed(shape, prefixes[k - 1]) for shape in loaded[key])
            model = _appended(model, arm_model, as_se3(arm.base, f"arm {k} base"), where)
            arm_of_frame.update({f.name: k for f in arm_model.frames if f.name != "universe"})
        model = _lock_joints_off_paths(model, hands)
        capsules = tuple(c for shape in shapes for c in shape.capsules)
        return cls(model, (hands[0], hands[1]), capsules, arm_of_frame, tuple(shapes))

    @classmethod
    def from_urdf(
        cls,
        urdf: str | Path,
        hands: tuple[str, str],
        package_dirs: PackageDirs = None,
        joints: list[str] | None = None,
        locked: list[str] | None = None,
        tools: tuple[ArrayLike | pin.SE3 | None, ArrayLike | pin.SE3 | None] = (None, None),
    ) -> DualArm:
        """Both arms from one URDF (a dual-arm robot); joints off both hands' paths are locked.

        Joints on the paths from the root to both hands (a torso) appear once in ``q`` and act
        on both hands. Locked joints stay at pinocchio's neutral value (0, or angle 0).

        Args:
            urdf: a shipped robot name or a URDF path.
            hands: the two hand frames (any frames of the model).
            package_dirs: folders for ``package://`` meshes (see `Arm`).
            joints: when given, only these joints move (the rest are locked), e.g. a
                humanoid's torso and arms and not its legs.
            locked: joints locked in addition (names of the URDF).
            tools: per hand, a fixed tool offset in the hand frame or None (see `Arm`).
        """
        text, path = _urdf_text(urdf)
        model = pin.buildModelFromXML(text)
        hands = (hands[0], hands[1])
        for k, hand in enumerate(hands, start=1):
            _check_frame(model, hand, f"hand {k} of {path}")
        hands = tuple(  # type: ignore[assignment]
            hand if tool is None else _add_tool(model, hand, tool, f"hand {k} of {path}")
            for k, (hand, tool) in enumerate(zip(hands, tools, strict=True), start=1)
        )
        shapes = _shapes(model, text, str(path), package_dirs, path)
        extra = _chosen_locks(model, joints, locked, str(path))
        model = _lock_joints_off_paths(model, hands, extra)
        capsules = tuple(c for shape in shapes for c in shape.capsules)
        return cls(model, (hands[0], hands[1]), capsules, shapes=tuple(shapes))

    # ----------------------------------------------------------------------------------- lookup

    def frame_id(self, name: str) -> int:
        """The pinocchio frame index of `name`; an unknown name raises with close matches."""
        if self.model.existFrame(name):
            return frame_index(self.model, name)
        names = [f.name for f in self.model.frames]
        close = difflib.get_close_matches(name, names, n=3)
        hint = f" Did you mean {close}?" if close else ""
        raise ValueError(f"unknown frame {name!r} in the two-arm model.{hint}")

    def arm_of(self, frame: str) -> int:
        """Which arm a frame belongs to: 1 or 2, or 0 when it is moved by both (or neither)."""
        if frame in self._arm_of_frame:
            return self._arm_of_frame[frame]
        joint = self.model.frames[self.frame_id(frame)].parentJoint
        # The arm-only joints that move the frame: a link behind a shared torso still has one arm.
        arms = {int(self.joint_arm[j - 1]) for j in self.model.supports[joint] if j > 0} - {0}
        return arms.pop() if len(arms) == 1 else 0

    # ------------------------------------------------------------------------------- kinematics

    def check_q(self, q: ArrayLike) -> Array:
        """`q` as a finite float array of length `nq`, or a ValueError saying what is wrong."""
        q = np.asarray(q, dtype=float)
        if q.shape != (self.nq,):
            raise ValueError(f"q must have shape ({self.nq},), got {q.shape}")
        # the sum first: one reduction, and finite exactly when every entry is (short of overflow)
        if not math.isfinite(q.sum()) and not np.isfinite(q).all():
            raise ValueError(
                f"q has non-finite entries at {np.flatnonzero(~np.isfinite(q)).tolist()}"
            )
        return q

    def pinocchio_q(self, q: ArrayLike) -> Array:
        """Pinocchio's configuration for `q`: ``(cos, sin)`` for each continuous joint's angle.

        The same array as `q` when no joint is continuous.
        """
        q = np.asarray(q, dtype=float)
        if not self._cos_q.size:
            return q
        out = self._pin_q.copy()
        out[self._plain_q] = q[self._plain_v]
        angles = q[self.continuous]
        out[self._cos_q] = np.cos(angles)
        out[self._cos_q + 1] = np.sin(angles)
        return out

    def update(self, q: ArrayLike) -> None:
        """One kinematics pass at `q`: joint placements, frame placements, joint Jacobians."""
        q = self.check_q(q)
        pin.computeJointJacobians(self.model, self.data, self.pinocchio_q(q))
        pin.updateFramePlacements(self.model, self.data)
        self._q = q.copy()

    def _at(self, q: ArrayLike | None) -> None:
        if q is not None and (self._q is None or not np.array_equal(q, self._q)):
            self.update(q)
        elif self._q is None:
            raise RuntimeError("call update(q) (or pass q) before reading poses or Jacobians")

    @property
    def q(self) -> Array:
        """The configuration of the last `update` (a copy)."""
        return self._current_q().copy()

    def _current_q(self) -> Array:
        if self._q is None:
            raise RuntimeError("update(q) has not been called yet")
        return self._q

    def frame_pose(self, frame: str | int, q: ArrayLike | None = None) -> Array:
        """World pose (4x4) of a frame given by name or index."""
        self._at(q)
        fid = frame if isinstance(frame, int) else self.frame_id(frame)
        return self.data.oMf[fid].homogeneous

    def hand_poses(self, q: ArrayLike | None = None) -> tuple[Array, Array]:
        """World poses (4x4) of hand 1 and hand 2."""
        self._at(q)
        return self.frame_pose(self.hand_ids[0]), self.frame_pose(self.hand_ids[1])

    def relative_pose(self, q: ArrayLike | None = None) -> Array:
        """``T_{h1<-h2}`` (4x4): hand 2's pose in hand 1's frame (paper eq. 1)."""
        self._at(q)
        return (self.data.oMf[self.hand_ids[0]].actInv(self.data.oMf[self.hand_ids[1]])).homogeneous

    def frame_jacobian(self, frame: str | int, q: ArrayLike | None = None) -> Array:
        """6 x nq Jacobian of a frame, ``[v; omega]`` of its origin in world axes."""
        self._at(q)
        fid = frame if isinstance(frame, int) else self.frame_id(frame)
        return pin.getFrameJacobian(self.model, self.data, fid, _LWA)

    def hand_jacobian(self, hand: int, q: ArrayLike | None = None) -> Array:
        """Absolute Jacobian of hand 1 or 2 (paper eq. 6): 6 x nq, world axes.

        Columns of joints that do not move the hand are zero.
        """
        if hand not in (1, 2):
            raise ValueError(f"hand must be 1 or 2, got {hand}")
        return self.frame_jacobian(self.hand_ids[hand - 1], q)

    def relative_jacobian(self, q: ArrayLike | None = None) -> Array:
        """``J_R`` (6 x nq): maps ``qdot`` to hand 2's twist relative to hand 1 (paper eq. 3).

        ``J_R = [R1^T (J2_v - J1_v + [p2 - p1]x J1_w); R1^T (J2_w - J1_w)]`` with world-aligned
        hand Jacobians ``J1``, ``J2``, hand 1's rotation ``R1`` and hand origins ``p1``, ``p2``.
        """
        self._at(q)
        h1, h2 = self.hand_ids
        J1 = pin.getFrameJacobian(self.model, self.data, h1, _LWA)
        J2 = pin.getFrameJacobian(self.model, self.data, h2, _LWA)
        M1, M2 = self.data.oMf[h1], self.data.oMf[h2]
        R1t = M1.rotation.T
        J = np.empty((6, self.nq))
        J[:3] = R1t @ (J2[:3] - J1[:3] + skew(M2.translation - M1.translation) @ J1[3:])
        J[3:] = R1t @ (J2[3:] - J1[3:])
        return J

    def point_jacobian(
        self, frame: str | int, point: ArrayLike, q: ArrayLike | None = None
    ) -> Array:
        """3 x nq Jacobian of the velocity of a point fixed to a frame's body (paper eq. 4).

        Args:
            frame: the frame (link) the point moves with, by name or index.
            point: the point's current position in the world (m).
        """
        self._at(q)
        fid = frame if isinstance(frame, int) else self.frame_id(frame)
        return self.point_jacobians(np.array([fid]), np.asarray(point, dtype=float)[None])[0]

    def point_jacobians(self, frames: NDArray[np.int64], points: Array) -> Array:
        """(P, 3, nq) Jacobians of P points, each fixed to the body of ``frames[p]``.

        Reads the world-frame joint Jacobian of the last update: column ``j`` moves a point
        ``p`` at ``v_j + omega_j x p`` if joint ``j`` supports the body, else not at all. A
        frame index of -1 stands for a point fixed in the world (zero Jacobian).
        """
        Jv, Jw = self.data.J[:3], self.data.J[3:]
        px, py, pz = (points[:, i : i + 1] for i in range(3))
        J = np.empty((len(points), 3, self.nq))
        J[:, 0] = Jv[0] + Jw[1] * pz - Jw[2] * py
        J[:, 1] = Jv[1] + Jw[2] * px - Jw[0] * pz
        J[:, 2] = Jv[2] + Jw[0] * py - Jw[1] * px
        J *= self._moved_by[frames][:, None, :]
        return J

    def normal_rows(self, frames: NDArray[np.int64], points: Array, normals: Array) -> Array:
        """(P, nq) rows ``n_p^T J_p``: the speed of each point along its unit normal.

        Equal to ``einsum("pi,pij->pj", normals, point_jacobians(frames, points))`` without
        forming the Jacobians: ``n . (v_j + omega_j x p) = n . v_j + (p x n) . omega_j``.
        """
        Jv, Jw = self.data.J[:3], self.data.J[3:]
        return (normals @ Jv + cross(points, normals) @ Jw) * self._moved_by[frames]

    def neutral(self) -> Array:
        """The middle of every joint's range (0 for a continuous joint)."""
        mid = np.zeros(self.nq)
        plain = self._plain_v
        mid[plain] = 0.5 * (self.lower[plain] + self.upper[plain])
        return mid

    def joint_limit_margin(self, q: ArrayLike | None = None) -> Array:
        """Per joint, the distance to the nearer limit (rad or m); negative when violated.

        ``inf`` for a continuous joint (no limit). Without `q`, at the configuration of the
        last update.
        """
        q = self.check_q(q) if q is not None else self._current_q()
        return np.minimum(self.upper - q, q - self.lower)

    # ------------------------------------------------------------ absolute (object) pose

    def absolute_pose(self, q: ArrayLike | None = None) -> Array:
        """The absolute pose (4x4, world): the frame halfway between the hands.

        Its origin is the midpoint of the hand origins; its orientation is hand 1's turned by
        half the relative rotation, ``R1 exp3(log3(R1^T R2) / 2)`` (Chiacchio, Chiaverini and
        Siciliano 1996; Adorno's cooperative dual task-space). Undefined, like every "half
        rotation", when the relative rotation is a half turn (hands facing): ``log3`` then
        picks one of the two halves.
        """
        self._at(q)
        M1, M2 = self.data.oMf[self.hand_ids[0]], self.data.oMf[self.hand_ids[1]]
        T = np.eye(4)
        T[:3, 3] = 0.5 * (M1.translation + M2.translation)
        T[:3, :3] = M1.rotation @ pin.exp3(0.5 * pin.log3(M1.rotation.T @ M2.rotation))
        return T

    def absolute_jacobian(self, q: ArrayLike | None = None) -> Array:
        """``J_A`` (6 x nq): ``qdot`` to ``[d/dt p_a; omega_a]`` of `absolute_pose`, world axes.

        ``v_a = (v1 + v2) / 2`` and ``omega_a = (I - M) omega_1 + M omega_2`` with
        ``M = 1/2 R1 E Jr(phi/2) Jr(phi)^-1 R^T R1^T``, where ``R = R1^T R2 = exp3(phi)``,
        ``E = exp3(phi/2)`` and ``Jr`` is SO(3)'s right Jacobian: ``phi``'s rate is
        ``Jl(phi)^-1`` times the relative angular velocity ``R1^T (omega_2 - omega_1)`` and
        ``Jl(x) = exp3(x) Jr(x)``. ``M`` is ``I/2`` for a small relative rotation and
        unbounded near a half turn.
        """
        self._at(q)
        h1, h2 = self.hand_ids
        J1 = pin.getFrameJacobian(self.model, self.data, h1, _LWA)
        J2 = pin.getFrameJacobian(self.model, self.data, h2, _LWA)
        R1 = self.data.oMf[h1].rotation
        R = R1.T @ self.data.oMf[h2].rotation
        half = 0.5 * pin.log3(R)
        M = 0.5 * R1 @ pin.exp3(half) @ pin.Jexp3(half) @ pin.Jlog3(R) @ R.T @ R1.T
        J = np.empty((6, self.nq))
        J[:3] = 0.5 * (J1[:3] + J2[:3])
        J[3:] = J1[3:] + M @ (J2[3:] - J1[3:])
        return J


FRAME_PREFERENCE = (
    pin.FrameType.BODY,
    pin.FrameType.OP_FRAME,
    pin.FrameType.FIXED_JOINT,
    pin.FrameType.JOINT,
    pin.FrameType.SENSOR,
)
"""Which frame a name means when several share it (a URDF may name a link and a joint alike,
as Unitree's Z1 does): the link first, then a tool frame, then a joint's."""


def frame_index(model: pin.Model, name: str) -> int:
    """The index of the frame `name` in `model`, by type (`FRAME_PREFERENCE`) when a link and
    a joint share the name; `model.nframes` when there is none."""
    for kind in FRAME_PREFERENCE:
        if model.existFrame(name, kind):
            return model.getFrameId(name, kind)
    return model.nframes


def _add_tool(model: pin.Model, hand: str, tool: ArrayLike | pin.SE3, where: str) -> str:
    """Add the frame ``<hand>_tool`` at `tool` (in the hand frame) to `model`; its name."""
    parent = frame_index(model, hand)
    frame = model.frames[parent]
    name = f"{hand}_tool"
    placement = frame.placement * as_se3(tool, f"tool of {where}")
    model.addFrame(pin.Frame(name, frame.parentJoint, parent, placement, pin.FrameType.OP_FRAME))
    return name


def _appended(model: pin.Model, arm: pin.Model, base: pin.SE3, where: str) -> pin.Model:
    """`arm` appended to `model` at `base`; a ValueError naming the names pinocchio cannot
    tell apart (a moving joint named like a link) instead of its "Several frames match"."""
    try:
        return pin.appendModel(model, arm, 0, base)
    except ValueError as exc:
        if "Several frames match" not in str(exc):
            raise
        names = [f.name for f in arm.frames]
        shared = sorted({n for n in names if names.count(n) > 1})
        raise ValueError(
            f"{where}: a link and a moving joint share the name(s) {shared}; pinocchio cannot "
            "join two arms whose frames are ambiguous: rename the joint in the URDF"
        ) from None


def _check_frame(model: pin.Model, frame: str, where: str) -> None:
    if not model.existFrame(frame):
        names = [f.name for f in model.frames]
        close = difflib.get_close_matches(frame, names, n=3)
        hint = f" Did you mean {close}?" if close else f" Frames: {names}"
        raise ValueError(f"unknown hand frame {frame!r} in {where}.{hint}")


_KIND = {"FreeFlyer": "floating", "Planar": "planar", "Spherical": "spherical"}


def _check_joint(model: pin.Model, j: int) -> None:
    """A ValueError unless joint `j` has one degree of freedom (revolute, continuous, prismatic)."""
    joint = model.joints[j]
    if joint.nv == 1 and joint.nq in (1, 2):
        return
    short = joint.shortname().removeprefix("JointModel")
    kind = next((v for k, v in _KIND.items() if short.startswith(k)), short)
    raise ValueError(
        f"joint {model.names[j]!r} is a {kind} joint ({joint.nv} degrees of freedom) on the path "
        "to a hand: coopik moves revolute, continuous and prismatic joints; lock it "
        "(from_urdf(..., locked=[...])) or give hands below it"
    )


def _check_limits(model: pin.Model, j: int) -> None:
    """A ValueError naming joint `j` when its URDF velocity or effort limit is zero or missing:
    the limits bound the commands coopik checks (and MuJoCo's torques), so a zero is a defect
    of the URDF, not a limit."""
    v = model.joints[j].idx_v
    for what, value in (("velocity", model.velocityLimit[v]), ("effort", model.effortLimit[v])):
        if not (np.isfinite(value) and value > 0):
            raise ValueError(
                f"joint {model.names[j]!r} has {what} limit {value:g} in its URDF (zero or "
                f'missing): give <limit {what}="..."/> a positive value, or lock the joint'
            )


def _shapes(
    model: pin.Model, text: str, where: str, package_dirs: PackageDirs, path: Path
) -> list[LinkShape]:
    """The URDF's collision shapes, meshes looked for in `package_dirs` and its folder."""
    geometry = collision_geometry(model, text, where, package_dirs, path.parent)
    return link_shapes(model, geometry)


def _renamed(shape: LinkShape, prefix: str) -> LinkShape:
    """`shape` on the link ``prefix + link`` (its capsules new objects, as each arm's are)."""
    capsules = tuple(replace(c, link=prefix + c.link) for c in shape.capsules)
    return replace(shape, link=prefix + shape.link, name=prefix + shape.name, capsules=capsules)


def _chosen_locks(
    model: pin.Model, joints: list[str] | None, locked: list[str] | None, where: str
) -> set[int]:
    """Joint indices to lock: all but `joints` (when given), and `locked`."""
    names = list(model.names[1:])
    for name in [*(joints or []), *(locked or [])]:
        if name not in names:
            close = difflib.get_close_matches(name, names, n=3)
            hint = f" Did you mean {close}?" if close else f" Joints: {names}"
            raise ValueError(f"unknown joint {name!r} in {where}.{hint}")
    out = {model.getJointId(n) for n in (locked or [])}
    if joints is not None:
        out |= {j for j in range(1, model.njoints) if model.names[j] not in joints}
    return out


def _lock_joints_off_paths(
    model: pin.Model, hands: list[str] | tuple[str, str], extra: set[int] | None = None
) -> pin.Model:
    """Lock (at neutral) every joint that moves neither hand, and the joints in `extra`."""
    keep: set[int] = set()
    for hand in hands:
        keep.update(model.supports[model.frames[frame_index(model, hand)].parentJoint])
    locked = [j for j in range(1, model.njoints) if j not in keep or j in (extra or set())]
    if not locked:
        return model
    return pin.buildReducedModel(model, locked, pin.neutral(model))
