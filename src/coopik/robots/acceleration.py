"""Joint acceleration limits: the makers' published figures, and a stated rule where none is.

URDF has no field for accelerations, so the figures live here, by joint name, each with its
source. Units: rad/s^2 (m/s^2 for a prismatic joint).

* Franka Emika Panda (``panda_joint1`` .. ``panda_joint7``): 15, 7.5, 10, 12.5, 15, 20 and
  20 rad/s^2, Franka's "Robot and interface specifications" of the Franka Control Interface
  (frankaemika.github.io/docs/control_parameters.html), the same figures as libfranka's
  ``franka::kMaxJointAcceleration`` (``include/franka/rate_limiting.h``), which the robot's
  controller enforces on the commanded joint velocities.
* Franka Research 3 (``fr3_joint1`` .. ``fr3_joint7``, the joint names of franky-sim's
  ``fr3.urdf`` and of franka_description): 10 rad/s^2 on every joint, the FR3 table of the same
  "Robot and interface specifications" page (its jerk limit there: 5000 rad/s^3 per joint;
  velocities 2.62, 2.62, 2.62, 2.62, 5.26, 4.18 and 5.26 rad/s, the URDF's).
* KUKA LBR iiwa 14 R820 (``iiwa_joint_1`` .. ``iiwa_joint_7``): KUKA does not publish joint
  acceleration limits; its specification ("LBR iiwa" spec, the figures in ``iiwa14.urdf``)
  lists ranges, speeds and torques only. The figure is chosen conservatively by
  `FULL_SPEED_TIME`'s rule.
* Any other joint (a user's URDF): the same rule on its URDF velocity limit, or no limit
  (``inf``) when the URDF gives none.

`FULL_SPEED_TIME` is the time the Panda's slowest-accelerating joint takes to reach its
velocity limit (joint 2: 2.175 rad/s at 7.5 rad/s^2, 0.29 s), the smallest acceleration to
velocity ratio Franka publishes; a joint without a published figure gets
``velocity_limit / FULL_SPEED_TIME``, so it may take no less time to reach full speed than that
joint. For the iiwa 14: 4.5 to 8.1 rad/s^2, below every Panda figure but joint 2's.
"""

from __future__ import annotations

import re
from collections.abc import Sequence

import numpy as np

PUBLISHED: dict[str, float] = {
    # Franka Control Interface, "Robot and interface specifications" (ddq_max), rad/s^2
    "panda_joint1": 15.0,
    "panda_joint2": 7.5,
    "panda_joint3": 10.0,
    "panda_joint4": 12.5,
    "panda_joint5": 15.0,
    "panda_joint6": 20.0,
    "panda_joint7": 20.0,
    # the same page's Franka Research 3 table (ddq_max), rad/s^2
    **{f"fr3_joint{i}": 10.0 for i in range(1, 8)},
}
"""The makers' published joint acceleration limits, by URDF joint name."""

FULL_SPEED_TIME = 2.175 / 7.5
"""Seconds to full speed for a joint without a published figure (the Panda joint 2's ratio)."""

_ARM_PREFIX = re.compile(r"^arm[12]_")  # `DualArm.from_arms`'s prefix for two copies of a robot


def acceleration_limits(joint_names: Sequence[str], velocity_limit: np.ndarray) -> np.ndarray:
    """Each joint's acceleration limit: its published figure, else ``velocity_limit /
    FULL_SPEED_TIME``, else ``inf`` (no positive, finite URDF velocity limit either)."""
    out = np.empty(len(joint_names))
    for i, (name, speed) in enumerate(zip(joint_names, velocity_limit, strict=True)):
        published = PUBLISHED.get(_ARM_PREFIX.sub("", name))
        if published is not None:
            out[i] = published
        elif np.isfinite(speed) and speed > 0:
            out[i] = speed / FULL_SPEED_TIME
        else:
            out[i] = np.inf
    return out


def published_limits(joint_names: Sequence[str]) -> np.ndarray:
    """Per joint, whether its acceleration limit is a maker's published figure (`PUBLISHED`)
    rather than `FULL_SPEED_TIME`'s rule."""
    return np.array([_ARM_PREFIX.sub("", name) in PUBLISHED for name in joint_names], dtype=bool)
