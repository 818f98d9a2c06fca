"""A box held by both hands: its size, mass and grasps, checked against the start's hands.

The grasps are the object's pose in each hand's frame, ``G_k = T_{h_k<-o}``. Held rigidly by
both hands, the object fixes the hands' relative pose to ``G_1 G_2^-1``; a scenario whose start
disagrees with that cannot hold the object, and `held_object` says by how much.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin
from numpy.typing import NDArray

Array = NDArray[np.float64]

GRASP_POSITION_TOLERANCE = 1e-3
"""How far (m) the grasps' hand-to-hand offset may be from the start's relative pose."""
GRASP_ROTATION_TOLERANCE = 1e-3
"""How far (rad) the grasps' hand-to-hand rotation may be from the start's relative pose."""


@dataclass(frozen=True)
class HeldObject:
    """A solid box held by both hands.

    Attributes:
        size: full edge lengths (m), along the object frame's axes.
        mass: kg (uniform density).
        grasp1: the object's pose in hand 1's frame (4x4).
        grasp2: the object's pose in hand 2's frame (4x4).
    """

    size: Array
    mass: float
    grasp1: Array
    grasp2: Array

    @property
    def inertia(self) -> Array:
        """The principal moments of inertia of the box about its centre (kg m^2)."""
        a, b, c = self.size**2
        return self.mass / 12.0 * np.array([b + c, a + c, a + b])

    def relative_pose(self) -> Array:
        """The hands' relative pose ``T_{h1<-h2} = G_1 G_2^-1`` that the grasps impose."""
        return self.grasp1 @ np.linalg.inv(self.grasp2)


def held_object(
    size: Array, mass: float, grasp1: Array, grasp2: Array, start_relative_pose: Array
) -> HeldObject:
    """A `HeldObject`, or a ValueError naming the gap between its grasps and the start's hands."""
    held = HeldObject(np.asarray(size, dtype=float), float(mass), grasp1, grasp2)
    T = held.relative_pose()
    gap = np.linalg.norm(T[:3, 3] - start_relative_pose[:3, 3])
    turn = np.linalg.norm(pin.log3(T[:3, :3] @ start_relative_pose[:3, :3].T))
    if gap > GRASP_POSITION_TOLERANCE or turn > GRASP_ROTATION_TOLERANCE:
        raise ValueError(
            f"the grasps put hand 2 at {np.round(T[:3, 3], 4).tolist()} in hand 1's frame, the "
            f"start has it at {np.round(start_relative_pose[:3, 3], 4).tolist()}: a gap of "
            f"{gap:.4f} m and {turn:.4f} rad (allowed {GRASP_POSITION_TOLERANCE} m, "
            f"{GRASP_ROTATION_TOLERANCE} rad)"
        )
    return held
