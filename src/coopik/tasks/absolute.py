"""The absolute task: the pose of the frame halfway between the hands (the held object's).

Cooperative manipulation describes a held object by two variables (Chiacchio, Chiaverini and
Siciliano 1996): the relative pose, coopik's primary task, and the absolute pose,
`coopik.DualArm.absolute_pose`. With the relative pose held by the primary task, this task moves
the object along its own world path, as a secondary task or as a priority level of its own.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from .base import Array, TaskRows
from .pose import PoseTarget, pose_error, tracked

if TYPE_CHECKING:
    from ..state import StepState

_COMPONENTS = ("x", "y", "z", "rx", "ry", "rz")


@dataclass
class AbsoluteTask:
    """``J_A qdot = ff + K e``: the absolute pose follows `target` (world axes).

    Attributes:
        target: ``t -> (T_world<-absolute desired, [v; omega] in world axes)``.
        position: include the three position rows.
        orientation: include the three orientation rows.
        position_gain: ``K`` for the position error (1/s).
        orientation_gain: ``K`` for the orientation error (1/s).
        weight: the rows' weight in ``Q``.
        name: the task's name (row labels, ``priority`` lists).
    """

    target: PoseTarget
    position: bool = True
    orientation: bool = True
    position_gain: float = 10.0
    orientation_gain: float = 10.0
    weight: float = 1.0
    name: str = "absolute"

    def __post_init__(self) -> None:
        if self.weight < 0:
            raise ValueError(f"AbsoluteTask weight must be >= 0, got {self.weight}")
        if not (self.position or self.orientation):
            raise ValueError("AbsoluteTask needs position, orientation or both")
        self._mask = np.repeat([self.position, self.orientation], 3)
        self._labels = tuple(
            f"{self.name}:{c}" for c, keep in zip(_COMPONENTS, self._mask, strict=True) if keep
        )

    def error(self, state: StepState) -> Array:
        """World pose error of the absolute frame (6, all components whatever the mask)."""
        T_desired, _ = self.target(state.t)
        return pose_error(T_desired, state.system.absolute_pose())

    def rows(self, state: StepState) -> TaskRows:
        """The selected rows of ``J_A qdot = ff + K e``."""
        e, target = tracked(
            self.target,
            state.t,
            state.system.absolute_pose(),
            self.position_gain,
            self.orientation_gain,
        )
        J = state.system.absolute_jacobian()
        weights = np.full(len(self._labels), self.weight)
        return TaskRows(J[self._mask], target[self._mask], weights, self._labels, e)
