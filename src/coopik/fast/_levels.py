"""The null-space hierarchy's level rows, in numba: every secondary task's weighted rows.

`coopik.solvers.hierarchy.HierarchySolver` splits the flat problem's secondary rows into
priority levels by task and projects level by level (`_kernels.null_space`), which needs the
rows themselves (their SVDs, the rank cutoff ``rcond ||W_k J_k||_F``), not the normal
equations the flat step adds them to. Each writer here takes a task's rows from the same
kernels as its normal-equation twin in `coopik.fast._kernels` (`posture_target`,
`joint_limit_targets`, `obstacle_pushes`, `relative_point_rows` and `along_normal`,
`hand_task_rows`) and stores them as `Level.weighted_rows` does: ``w r`` into ``A``, ``w z``
into ``b`` (``z`` times the start ramp ``factor``), the level into ``level``, rows of zero
weight left out, in the task's row order.
"""

from __future__ import annotations

import numpy as np

from ..jit import njit
from . import _kernels as k

TASK_POSTURE, TASK_LIMITS, TASK_OBSTACLES, TASK_HAND, TASK_PYTHON = range(5)
"""Kinds of the task table of `secondary_levels` (its first column)."""


@njit
def put_row(row, w, z, lvl, A, b, level, r):
    """Row `r` of the levels: ``w row`` into ``A[r]``, ``w z`` into ``b[r]``, `lvl` into
    ``level[r]``; returns the next free row. A row of zero weight is left out, as
    `Level.weighted_rows` drops it."""
    if not w > 0.0:
        return r
    for j in range(row.size):
        A[r, j] = w * row[j]
    b[r] = w * z
    level[r] = lvl
    return r + 1


@njit
def put_unit_row(i, w, z, lvl, A, b, level, r):
    """`put_row` of the unit row ``e_i``."""
    if not w > 0.0:
        return r
    A[r, :] = 0.0
    A[r, i] = w
    b[r] = w * z
    level[r] = lvl
    return r + 1


@njit
def posture_levels(q, reference, gain, weight, factor, lvl, A, b, level, r):
    """`Posture.rows` from row `r` at level `lvl`; returns the next free row."""
    for i in range(q.size):
        z = k.posture_target(gain, reference[i], q[i]) * factor
        r = put_unit_row(i, weight, z, lvl, A, b, level, r)
    return r


@njit
def joint_limit_levels(q, lower, upper, params, factor, lvl, A, b, level, r):
    """`JointLimitAvoidance.rows` from row `r` at level `lvl`; returns the next free row."""
    joint = np.empty(q.size, dtype=np.int64)
    wz = np.empty((q.size, 2))
    for j in range(k.joint_limit_targets(q, lower, upper, params, joint, wz)):
        r = put_unit_row(joint[j], wz[j, 0], wz[j, 1] * factor, lvl, A, b, level, r)
    return r


@njit
def obstacle_levels(
    J, moved, pair_frames, params, distance, point_a, point_b, normal, factor, lvl, A, b, level, r
):
    """`ObstacleAvoidance.rows` (point or normal form, as ``params[OBS_POINT]``) from row `r`
    at level `lvl`; returns the next free row."""
    n = J.shape[1]
    ra = np.empty(3 * n)
    row = np.empty(n)
    pair = np.empty(distance.size, dtype=np.int64)
    push = np.empty((distance.size, 2))
    point = params[k.OBS_POINT] != 0.0
    for i in range(k.obstacle_pushes(params, distance, pair, push)):
        p, w, alpha = pair[i], push[i, 0], push[i, 1]
        k.relative_point_rows(J, moved, pair_frames, point_a, point_b, p, ra)
        nk = normal[p]
        if point:
            for c in range(3):
                z = alpha * nk[c] * factor
                r = put_row(ra[c * n : (c + 1) * n], w, z, lvl, A, b, level, r)
        else:
            k.along_normal(ra, nk, row)
            r = put_row(row, w, alpha * factor, lvl, A, b, level, r)
    return r


@njit
def hand_levels(J, P, moved, params, target, twist, factor, lvl, A, b, level, r):
    """`HandPose.rows` (its selected rows; ``params``: one row of ``hands``, its ``HAND_*``
    fields) from row `r` at level `lvl`; returns the next free row."""
    Jh = np.empty((6, J.shape[1]))
    z = np.empty(6)
    error = np.empty(6)
    k.hand_task_rows(J, P, moved, params, target, twist, Jh, z, error)
    for i in range(6):
        if params[k.HAND_MASK + i] != 0.0:
            r = put_row(Jh[i], params[k.WEIGHT], z[i] * factor, lvl, A, b, level, r)
    return r


FIXED = (
    "moved", "lower", "upper", "posture_ref", "posture", "limits", "obstacles", "hands",
    "pair_frames",
)  # fmt: skip
"""The fixed data `secondary_levels` takes as its tuple ``fixed``: the arrays of these names
in `coopik.fast._kernels.FIXED`."""


@njit
def secondary_levels(q, J, P, hand_T, hand_twist, fixed, pairs, tasks, python, factor, A, b, level):
    """Every secondary task's weighted rows into ``A, b``, their levels into `level`, in the
    order of `tasks` (the controller's); returns the row count.

    ``q, J, P, hand_T, hand_twist``: `_kernels.assemble`'s per-step inputs; `fixed`: see
    `FIXED`; ``pairs = (distance, point_a, point_b, normal)``: the pair readings
    (`_kernels.sensor_pairs`). ``tasks[t] = (kind, index, lvl)``: a `TASK_*` kind, the task's
    row of ``hands`` (`TASK_HAND`) or its place among the Python tasks (`TASK_PYTHON`), and its
    level. ``python = (J, target, weights, levels, start)``: the Python tasks' rows stacked,
    task ``i``'s from ``start[i]`` to ``start[i + 1]``, each row with its own level (a task's
    rows are split by their labels, as `HierarchySolver.hierarchy` does).
    """
    moved, lower, upper, posture_ref, posture, limits, obstacles, hands, pair_frames = fixed
    distance, point_a, point_b, normal = pairs
    py_J, py_z, py_w, py_level, py_start = python
    r = 0
    for t in range(tasks.shape[0]):
        kind, index, lvl = tasks[t, 0], tasks[t, 1], tasks[t, 2]
        if kind == TASK_POSTURE:
            r = posture_levels(q, posture_ref, posture[1], posture[2], factor, lvl, A, b, level, r)
        elif kind == TASK_LIMITS:
            r = joint_limit_levels(q, lower, upper, limits, factor, lvl, A, b, level, r)
        elif kind == TASK_OBSTACLES:
            r = obstacle_levels(
                J, moved, pair_frames, obstacles, distance, point_a, point_b, normal, factor,
                lvl, A, b, level, r,
            )  # fmt: skip
        elif kind == TASK_HAND:
            r = hand_levels(
                J, P, moved, hands[index], hand_T[index], hand_twist[index], factor, lvl, A, b,
                level, r,
            )  # fmt: skip
        else:
            for i in range(py_start[index], py_start[index + 1]):
                r = put_row(py_J[i], py_w[i], py_z[i] * factor, py_level[i], A, b, level, r)
    return r
