"""Pose tasks: the relative task (primary), absolute hand poses (primary or secondary).

All pose errors are ``[p_d - p_c; log3(R_d R_c^T)]``: the position error and the rotation
vector that turns the current orientation into the desired one, both in the axes the poses are
given in (hand 1's for the relative task, the world's for absolute tasks). ``xdot = ff + K e``
therefore drives the error to zero (paper eq. 14 with its sign fixed, see the README).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
import pinocchio as pin

from .base import Array, TaskRows

if TYPE_CHECKING:
    from ..state import StepState

PoseTarget = Callable[[float], tuple[Array, Array]]
"""A target as a function of time: ``t -> (T_desired (4x4), feed-forward twist (6))``."""


_RELATIVE_LABELS = tuple(f"relative:{c}" for c in ("x", "y", "z", "rx", "ry", "rz"))


def pose_error(T_desired: Array, T_current: Array) -> Array:
    """``[p_d - p_c; log3(R_d R_c^T)]`` (6), in the axes both poses are expressed in."""
    e = np.empty(6)
    e[:3] = T_desired[:3, 3] - T_current[:3, 3]
    e[3:] = pin.log3(T_desired[:3, :3] @ T_current[:3, :3].T)
    return e


def constant_target(T: Array) -> PoseTarget:
    """A target that holds pose `T` (zero feed-forward twist)."""
    T = np.array(T, dtype=float)
    zero = np.zeros(6)
    return lambda t: (T, zero)


def tracked(
    target: PoseTarget, t: float, current: Array, position_gain: float, orientation_gain: float
) -> tuple[Array, Array]:
    """``(e, ff + K e)`` for a pose `current` that follows `target` at time `t`: the pose error
    ``e = pose_error(T_desired, current)`` (6) and the commanded twist, the target's
    feed-forward twist plus the feedback ``K e`` (``K``: the position gain on the three position
    rows, the orientation gain on the three rotation rows, both in 1/s)."""
    if position_gain < 0 or orientation_gain < 0:
        raise ValueError(f"gains must be >= 0, got {position_gain}, {orientation_gain}")
    T_desired, twist = target(t)
    e = pose_error(T_desired, current)
    gains = np.repeat([position_gain, orientation_gain], 3)
    return e, np.asarray(twist, dtype=float) + gains * e


@dataclass
class RelativeTask:
    """Primary task: hand 2's pose in hand 1's frame follows `target` (paper eq. 1-3).

    ``xdot_R = twist_ff + K e`` with ``e = pose_error(T_target, T_{h1<-h2})``: the feedback on
    the pose error keeps the relative pose on its path (no drift from integrating velocities).

    Attributes:
        target: ``t -> (T_{h1<-h2} desired, [pdot; omega] in hand 1's axes)``.
        position_gain: ``K`` for the position error (1/s).
        orientation_gain: ``K`` for the orientation error (1/s).
    """

    target: PoseTarget
    position_gain: float = 10.0
    orientation_gain: float = 10.0

    def error(self, state: StepState) -> Array:
        """Relative pose error (6): position (m) then rotation vector (rad), hand 1's axes."""
        T_desired, _ = self.target(state.t)
        return pose_error(T_desired, state.system.relative_pose())

    def rows(self, state: StepState) -> TaskRows:
        """``(J_R, xdot_R)`` at the current state."""
        e, xdot = tracked(
            self.target,
            state.t,
            state.system.relative_pose(),
            self.position_gain,
            self.orientation_gain,
        )
        return TaskRows(state.system.relative_jacobian(), xdot, np.ones(6), _RELATIVE_LABELS, e)


@dataclass
class HandPose:
    """A hand's absolute (world) position and/or orientation (paper eq. 6, 13, 14).

    As a secondary task its rows carry `weight`; two of them stacked make the primary task of
    independent operation (each hand on its own target).

    Attributes:
        hand: 1 or 2.
        target: ``t -> (T_world<-hand desired, [v; omega] in world axes)``.
        position: include the three position rows.
        orientation: include the three orientation rows.
        position_gain: ``K`` for the position error (1/s).
        orientation_gain: ``K`` for the orientation error (1/s).
        weight: the rows' weight in ``Q`` when used as a secondary task.
    """

    hand: int
    target: PoseTarget
    position: bool = True
    orientation: bool = True
    position_gain: float = 10.0
    orientation_gain: float = 10.0
    weight: float = 1.0

    def __post_init__(self) -> None:
        if self.weight < 0:
            raise ValueError(f"HandPose weight must be >= 0, got {self.weight}")
        if self.hand not in (1, 2):
            raise ValueError(f"hand must be 1 or 2, got {self.hand}")
        if not (self.position or self.orientation):
            raise ValueError("HandPose needs position, orientation or both")
        self._mask = np.repeat([self.position, self.orientation], 3)

    @property
    def name(self) -> str:
        """``hand<k>_pose``, or ``_position`` / ``_orientation`` for a partial task."""
        if self.position and self.orientation:
            part = "pose"
        else:
            part = "position" if self.position else "orientation"
        return f"hand{self.hand}_{part}"

    def error(self, state: StepState) -> Array:
        """World pose error of the hand (6, all components whatever the mask)."""
        T_desired, _ = self.target(state.t)
        return pose_error(T_desired, state.system.hand_poses()[self.hand - 1])

    def rows(self, state: StepState) -> TaskRows:
        """The selected rows of ``J_A qdot = ff + K e`` in world axes."""
        e, target = tracked(
            self.target,
            state.t,
            state.system.hand_poses()[self.hand - 1],
            self.position_gain,
            self.orientation_gain,
        )
        J = state.system.hand_jacobian(self.hand)
        labels = tuple(
            f"{self.name}:{c}"
            for c, keep in zip(("x", "y", "z", "rx", "ry", "rz"), self._mask, strict=True)
            if keep
        )
        weights = np.full(len(labels), self.weight)
        return TaskRows(J[self._mask], target[self._mask], weights, labels, e)


@dataclass
class IndependentTask:
    """Primary task for independent operation: each hand follows its own absolute target."""

    hand1: HandPose
    hand2: HandPose

    def error(self, state: StepState) -> Array:
        """Both hands' world pose errors (12)."""
        return np.concatenate([self.hand1.error(state), self.hand2.error(state)])

    def rows(self, state: StepState) -> TaskRows:
        """The two hands' rows stacked (12 x nq for full poses)."""
        a, b = self.hand1.rows(state), self.hand2.rows(state)
        return TaskRows(
            np.vstack([a.J, b.J]),
            np.concatenate([a.target, b.target]),
            np.ones(len(a.labels) + len(b.labels)),
            a.labels + b.labels,
            np.concatenate([a.error, b.error]),
        )
