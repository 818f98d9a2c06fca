"""Pose trajectories: waypoints joined on SE(3) with a smooth, rest-to-rest time scaling.

Between waypoints ``T_i`` (at ``t_i``) and ``T_{i+1}`` the pose is
``T(t) = T_i Exp(s(tau) xi)`` with ``xi = Log(T_i^-1 T_{i+1})`` (a screw motion) and the quintic
``s(tau) = 10 tau^3 - 15 tau^4 + 6 tau^5``, ``tau = (t - t_i) / (t_{i+1} - t_i)``, so velocity and
acceleration are zero at every waypoint. The feed-forward twist is ``[d/dt p; omega]`` in the
axes the poses are given in (pinocchio's ``[linear; angular]`` order).
"""

from __future__ import annotations

import bisect
import itertools
from collections.abc import Sequence

import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike, NDArray

Array = NDArray[np.float64]


def pose_from(
    position: ArrayLike,
    rpy: ArrayLike | None = None,
    quaternion: ArrayLike | None = None,
    axis_angle: ArrayLike | None = None,
) -> Array:
    """A 4x4 pose from a position (m) and at most one orientation.

    Args:
        position: ``[x, y, z]``.
        rpy: roll, pitch, yaw (rad), URDF convention ``R = Rz(yaw) Ry(pitch) Rx(roll)``.
        quaternion: ``[x, y, z, w]`` (normalised here; must not be zero).
        axis_angle: rotation vector ``theta * axis`` (rad).
    """
    given = [o is not None for o in (rpy, quaternion, axis_angle)]
    if sum(given) > 1:
        raise ValueError("give at most one of rpy, quaternion, axis_angle")
    T = np.eye(4)
    T[:3, 3] = _finite("position", position, 3)
    if rpy is not None:
        T[:3, :3] = pin.rpy.rpyToMatrix(_finite("rpy", rpy, 3))
    elif quaternion is not None:
        xyzw = _finite("quaternion", quaternion, 4)
        norm = np.linalg.norm(xyzw)
        if norm < 1e-12:
            raise ValueError("quaternion must not be zero")
        T[:3, :3] = pin.Quaternion(*(np.roll(xyzw / norm, 1))).toRotationMatrix()
    elif axis_angle is not None:
        T[:3, :3] = pin.exp3(_finite("axis_angle", axis_angle, 3))
    return T


OFFSET_FRAMES = ("hand1", "world")
"""The axes `offset_pose` takes an offset in."""


def offset_pose(
    T: ArrayLike, offset: ArrayLike, frame: str = "hand1", hand1: ArrayLike | None = None
) -> Array:
    """The relative pose `T` (hand 2 in hand 1's frame, ``T_{h1<-h2}``) moved by `offset`
    (4x4, e.g. from `pose_from`): hand 2's position moves by the offset's translation and hand 2
    turns about its own origin by the offset's rotation, both in hand 1's axes
    (``frame="hand1"``) or in the world's (``frame="world"``, with `hand1` hand 1's world pose,
    whose rotation turns world axes into hand 1's). (``offset @ T`` would also swing hand 2
    about hand 1's origin.)

    E.g. hand 2 15 cm closer along hand 1's z: ``offset_pose(T0, pose_from([0, 0, -0.15]))``.
    """
    T, D = _pose("T", T), _pose("offset", offset)
    rotation, translation = D[:3, :3], D[:3, 3]
    if frame == "world":
        if hand1 is None:
            raise ValueError("an offset in the world frame needs hand 1's world pose (hand1)")
        R1 = _pose("hand1", hand1)[:3, :3]
        rotation, translation = R1.T @ rotation @ R1, R1.T @ translation
    elif frame != "hand1":
        raise ValueError(f"frame must be one of {list(OFFSET_FRAMES)}, got {frame!r}")
    out = np.eye(4)
    out[:3, :3] = rotation @ T[:3, :3]
    out[:3, 3] = T[:3, 3] + translation
    return out


def _pose(name: str, value: ArrayLike) -> Array:
    """`value` as a finite 4x4 array, or a ValueError naming `name`."""
    arr = np.asarray(value, dtype=float)
    if arr.shape != (4, 4) or not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} must be a finite 4x4 pose, got shape {arr.shape}")
    return arr


def _finite(name: str, value: ArrayLike, size: int) -> Array:
    arr = np.asarray(value, dtype=float)
    if arr.shape != (size,) or not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} must be {size} finite numbers, got {np.asarray(value).tolist()}")
    return arr


def quintic(tau: float) -> tuple[float, float]:
    """Rest-to-rest time scaling ``s(tau)`` on [0, 1] and its derivative ``ds/dtau``."""
    tau = min(max(tau, 0.0), 1.0)
    s = tau**3 * (10.0 - 15.0 * tau + 6.0 * tau**2)
    ds = 30.0 * tau**2 * (1.0 - tau) ** 2
    return s, ds


class PoseTrajectory:
    """Waypoint poses at given times, joined by screw motions with quintic time scaling.

    Calling it at time ``t`` gives ``(T(t), twist(t))``; before the first time it holds the first
    pose and after the last it holds the last, both with zero twist.
    """

    def __init__(self, poses: Sequence[ArrayLike], times: Sequence[float]) -> None:
        """`poses`: 4x4 waypoints; `times`: one per pose, strictly increasing (s)."""
        if len(poses) != len(times) or len(poses) == 0:
            raise ValueError(
                f"need one time per pose and at least one pose, got {len(poses)} poses and "
                f"{len(times)} times"
            )
        self.times = np.asarray(times, dtype=float)
        if np.any(np.diff(self.times) <= 0):
            raise ValueError(
                f"waypoint times must be strictly increasing, got {self.times.tolist()}"
            )
        self.poses = [pin.SE3(np.asarray(T, dtype=float)) for T in poses]
        self._screws = [pin.log6(a.actInv(b)) for a, b in itertools.pairwise(self.poses)]
        # What a call reads, in the cheapest form (it runs once per control step): the times as
        # floats, each screw as a 6-vector and as the columns [linear, angular].
        self._times = [float(x) for x in self.times]
        self._xi = [xi.vector.copy() for xi in self._screws]
        self._xi_columns = [np.stack([xi.linear, xi.angular], axis=1) for xi in self._screws]

    @property
    def duration(self) -> float:
        """Time of the last waypoint (s)."""
        return float(self.times[-1])

    def waypoints(self) -> list[dict[str, float | list[float]]]:
        """The waypoints as plain numbers (JSON-ready): per waypoint its ``time`` (s),
        ``position`` (m), ``rpy`` and ``quaternion`` ``[x, y, z, w]`` (as `pose_from` reads
        them)."""
        return [
            {
                "time": float(t),
                "position": pose.translation.tolist(),
                "rpy": pin.rpy.matrixToRpy(pose.rotation).tolist(),
                "quaternion": pin.Quaternion(pose.rotation).coeffs().tolist(),
            }
            for t, pose in zip(self.times, self.poses, strict=True)
        ]

    def __call__(self, t: float) -> tuple[Array, Array]:
        """Pose (4x4) and twist ``[d/dt p; omega]`` (6) at time `t`."""
        times = self._times
        if t <= times[0] or len(times) == 1:
            return self.poses[0].homogeneous, np.zeros(6)
        if t >= times[-1]:
            return self.poses[-1].homogeneous, np.zeros(6)
        i = bisect.bisect_right(times, t) - 1
        span = times[i + 1] - times[i]
        s, ds = quintic((t - times[i]) / span)
        T = self.poses[i] * pin.exp6(self._xi[i] * s)
        # [R xi_linear, R xi_angular] * rate, as one product
        twist = (T.rotation @ self._xi_columns[i]).T.reshape(6) * (ds / span)
        return T.homogeneous, twist
