"""What a finished case exceeded: primary-task error over its tolerance, commands over the
robot's velocity or acceleration limits.

A case that exceeds a limit by more than its margin is not reported as plain "completed": its
``metrics.json`` lists each exceedance (`exceedances`) and ``coopik run`` exits with status 3.
Every exceedance over the limit itself is listed; ``fails`` says whether it is beyond the margin.

- Primary task error: `POSITION_TOLERANCE` (m) and `ORIENTATION_TOLERANCE` (rad), the largest
  error of any pose block over the run (a tracking task this far off is not done).
- Joint speed: ``|qdot_i| / v_max_i`` above ``1 + VELOCITY_MARGIN`` (URDF limits).
- Joint acceleration (`coopik.Record.joint_acceleration`): ``|qddot_i| / a_max_i`` above
  ``1 + VELOCITY_MARGIN`` for a maker's published limit, above `ESTIMATED_ACCELERATION_FACTOR`
  for a limit from `coopik.robots.acceleration`'s rule, which is conservative (for the iiwa 14
  it gives 4.5-8.1 rad/s^2, below every Panda figure but one): a command a few times over an
  estimate is reported, not failed.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

POSITION_TOLERANCE = 0.01
"""m: the largest primary-task position error of a case that did its task."""
ORIENTATION_TOLERANCE = 0.02
"""rad: the largest primary-task orientation error of a case that did its task."""
VELOCITY_MARGIN = 0.1
"""A command may exceed a URDF velocity limit (or a published acceleration limit) by 10%."""
ESTIMATED_ACCELERATION_FACTOR = 3.0
"""A command fails an estimated acceleration limit only beyond three times it."""


def _entry(what: str, value: float, limit: float, allowed: float, **where: Any) -> dict[str, Any]:
    return {
        "what": what,
        "value": value,
        "limit": limit,
        "ratio": value / limit,
        "fails": bool(value > allowed),
        **where,
    }


def _worst_joint(
    what: str,
    values: np.ndarray,
    limits: np.ndarray,
    factors: np.ndarray,
    t: np.ndarray,
    joints: Sequence[str],
    units: Sequence[str],
    per_second: str,
) -> list[dict[str, Any]]:
    """The worst ``|values| / limits`` over the run, as one entry, when it is above 1."""
    if values.size == 0:
        return []
    ratio = np.abs(values) / limits
    k, i = np.unravel_index(int(np.argmax(ratio)), ratio.shape)
    if not ratio[k, i] > 1.0:
        return []
    value, limit = float(abs(values[k, i])), float(limits[i])
    return [
        _entry(
            what,
            value,
            limit,
            limit * float(factors[i]),
            joint=joints[i],
            unit=f"{units[i]}{per_second}",
            t=float(t[k]),
        )
    ]


def pose_error_norms(error: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Per state and pose block of a primary-task error (states, 6 per pose: ``[position;
    rotation]``), the position norm (m) and the rotation norm (rad), each (states, poses)."""
    blocks = np.asarray(error, dtype=float).reshape(len(error), -1, 6)
    return np.linalg.norm(blocks[:, :, :3], axis=2), np.linalg.norm(blocks[:, :, 3:], axis=2)


def worst_pose_errors(error: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Per state (at least one), the largest position (m) and rotation (rad) error norm over the
    error's pose blocks (`pose_error_norms`), each (states,)."""
    position, rotation = pose_error_norms(error)
    return position.max(axis=1), rotation.max(axis=1)


def error_exceedances(
    pose_errors: tuple[np.ndarray, np.ndarray], t: np.ndarray
) -> list[dict[str, Any]]:
    """The primary-task errors over `POSITION_TOLERANCE` or `ORIENTATION_TOLERANCE`: one entry
    each (always ``fails``) at its worst state, `pose_errors` as in `exceedances` (`t`: (N,))."""
    out = []
    for what, errors, tolerance, unit in (
        ("primary position error", pose_errors[0], POSITION_TOLERANCE, "m"),
        ("primary orientation error", pose_errors[1], ORIENTATION_TOLERANCE, "rad"),
    ):
        worst = float(errors.max(initial=0.0))
        if worst > tolerance:
            k = int(np.argmax(errors.max(axis=1)))
            out.append(_entry(what, worst, tolerance, tolerance, unit=unit, t=float(t[k])))
    return out


def exceedances(
    pose_errors: tuple[np.ndarray, np.ndarray],
    t: np.ndarray,
    qdot: np.ndarray,
    qddot: np.ndarray,
    limits: tuple[np.ndarray, np.ndarray, np.ndarray],
    joints: Sequence[str],
    units: Sequence[str],
) -> list[dict[str, Any]]:
    """Every limit the run went over (see the module docstring).

    Args:
        pose_errors: per state and pose block, the position (m) and orientation (rad) error.
        t: the recorded times (s); ``qdot`` (one row per step) and ``qddot`` start at ``t[0]``.
        qdot: (steps, nq) commands.
        qddot: (steps, nq) the commands' accelerations.
        limits: per joint, the velocity limit, the acceleration limit and whether the latter
            is published (`coopik.robots.acceleration.published_limits`).
        joints: the joint names; `units`: per joint ``rad`` or ``m``.
    """
    out = error_exceedances(pose_errors, t)
    velocity, acceleration, published = limits
    n = len(joints)
    steps = t[: len(qdot)]
    out += _worst_joint(
        "joint speed", qdot, velocity, np.full(n, 1 + VELOCITY_MARGIN), steps, joints, units, "/s"
    )
    factors = np.where(published, 1 + VELOCITY_MARGIN, ESTIMATED_ACCELERATION_FACTOR)
    out += _worst_joint(
        "joint acceleration", qddot, acceleration, factors, steps, joints, units, "/s^2"
    )
    return out
