"""The compiled step: task rows, their normal equations and the range-space solve, in numba.

Each function is the twin of a numpy reference elsewhere in coopik, computing the same maths
in one compiled call instead of dozens of small numpy calls (whose overhead, not their
arithmetic, sets the reference step's time):

- `log3`: ``pinocchio.log3``; `frame_jacobian`: `DualArm.frame_jacobian` read from the
  world-frame joint Jacobian ``data.J``; `relative_rows`: `RelativeTask.rows`;
  `independent_rows`: `IndependentTask.rows`;
  `hand_rows`: `HandPose.rows`; `posture_rows`, `joint_limit_rows`, `obstacle_rows`: the
  secondary tasks of the same names; `sensor_pairs`: `Proximity.read`;
- `range_space`: ``closed-form``'s range-space path (`coopik.solvers.closed_form`), with an
  exact condition test that is never laxer than the reference's; `singular_closed_form`: its
  adaptive damping and robust (Chiaverini) variants;
- `qp_cost`: `coopik.solvers._common.assemble_qp`'s cost (its ``P, q``, which the inequalities
  do not change); `joint_bounds`: the bounds of `JointPositionLimits`, `JointVelocityLimits`
  and `JointAccelerationLimits`, intersected as `coopik.assemble.stack_rows` does;
  `damper_rows`: `CollisionDampers.rows`. Answers are judged by `coopik.solvers.verdict`, the
  reference's own row-by-row test;
- `null_space`: `coopik.solvers.hierarchy`'s recursive null-space projection, on the rows
  that `coopik.fast._levels` writes per priority level from the same kernels as the
  normal equations' (`posture_target`, `joint_limit_targets`, `obstacle_pushes`, `along_normal`,
  `hand_task_rows`).

Rows are not stacked (but for the hierarchy, whose levels' SVDs need them): each row ``r``
with weight ``w`` and target ``z`` goes straight into the normal equations,
``H += w^2 r r'`` and ``g += w^2 z r`` (``H = J_C' Q^2 J_C``, ``g = J_C' Q^2 zdot``), which is
all either solver needs. Conventions are coopik's: twists
``[linear; angular]``, Jacobians world-aligned, units SI.
"""

from __future__ import annotations

import math

import numpy as np

from ..jit import njit
from ..solvers.verdict import ROW_TOL, inequalities_met, rows_met
from ._geometry import capsule_box_into, capsule_capsule_at

# Layout of the small parameter arrays (see coopik.fast.step, which fills them).
WEIGHT, RAMP_START, RAMP_FULL, IS_RAMP = 0, 1, 2, 3
"""A weight: constant ``WEIGHT``, or a `Ramp` (``IS_RAMP`` = 1) from ``RAMP_START`` to
``RAMP_FULL``; the weight fields lead every task's parameters."""
OBS_ON, OBS_ACTIVATION, OBS_GAIN, OBS_FLOOR, OBS_POINT = 4, 5, 6, 7, 8
JL_ON, JL_MARGIN, JL_GAIN, JL_FLOOR = 4, 5, 6, 7
HAND_FRAME, HAND_KP, HAND_KO, HAND_MASK = 4, 5, 6, 7
"""A hand-pose task: its weight, the hand (0 or 1), its gains, then a 6-entry row mask."""
PAIR_ARMS, PAIR_ROUND, PAIR_BOX = 0, 1, 2
"""Pair kinds: sensor against sensor, against a sphere or capsule obstacle, against a box."""
SKIP_MARGIN = 1e-9
"""m: `sensor_pairs` skips a pair only when its lower bound exceeds the reach by this much, far
more than the bound's rounding (~1e-16 m), so no pair within reach is ever skipped."""
RCOND_MARGIN = 10.0
"""The fast solve needs a lower bound of the reciprocal condition number this many times above
the reference's threshold on LAPACK's estimate (which is never below the exact value), so that
whenever it answers, the reference took the same (range-space) path."""


@njit
def weight_at(params, distance):
    """A task weight (`WEIGHT`, `RAMP_START`, `RAMP_FULL`, `IS_RAMP` of `params`) at a distance."""
    if params[IS_RAMP] == 0.0:
        return params[WEIGHT]
    s = (params[RAMP_START] - distance) / (params[RAMP_START] - params[RAMP_FULL])
    return params[WEIGHT] * min(max(s, 0.0), 1.0)


@njit
def log3(R, out, o):
    """``pinocchio.log3(R)`` into ``out[o:o+3]``: the rotation vector of rotation matrix `R`."""
    vx = R[2, 1] - R[1, 2]
    vy = R[0, 2] - R[2, 0]
    vz = R[1, 0] - R[0, 1]
    s = 0.5 * math.sqrt(vx * vx + vy * vy + vz * vz)  # sin(theta)
    c = 0.5 * (R[0, 0] + R[1, 1] + R[2, 2] - 1.0)  # cos(theta)
    theta = math.atan2(s, c)
    if c > -0.99:
        # theta / (2 sin theta), by its series where sin theta is tiny
        f = 0.5 + theta * theta / 12.0 if theta < 1e-4 else 0.5 * theta / s
        out[o], out[o + 1], out[o + 2] = f * vx, f * vy, f * vz
        return
    # Near pi: the axis from the diagonal of R = c I + (1 - c) a a' + s [a]x, its signs from
    # the largest component's off-diagonal terms.
    k = 0
    if R[1, 1] > R[k, k]:
        k = 1
    if R[2, 2] > R[k, k]:
        k = 2
    a = np.empty(3)
    a[k] = math.sqrt(max((R[k, k] - c) / (1.0 - c), 0.0))
    for i in range(3):
        if i != k:
            a[i] = 0.5 * (R[i, k] + R[k, i]) / ((1.0 - c) * a[k])
    v = (vx, vy, vz)
    if v[k] < 0.0:  # s [a]x's antisymmetric part is 2 s a: its sign fixes the axis's
        a = -a
    out[o], out[o + 1], out[o + 2] = theta * a[0], theta * a[1], theta * a[2]


@njit
def exp6(xi, R, p):
    """``pinocchio.exp6(xi)`` into `R` (3x3) and `p` (3): the pose reached by the twist
    ``xi = [v; omega]`` in unit time (Rodrigues, and the series where ``theta`` is tiny)."""
    wx, wy, wz = xi[3], xi[4], xi[5]
    t2 = wx * wx + wy * wy + wz * wz
    theta = math.sqrt(t2)
    if theta < 1e-4:
        a, b, c = 1.0 - t2 / 6.0, 0.5 - t2 / 24.0, 1.0 / 6.0 - t2 / 120.0
    else:
        a = math.sin(theta) / theta
        b = (1.0 - math.cos(theta)) / t2
        c = (theta - math.sin(theta)) / (t2 * theta)
    W = np.array(((0.0, -wz, wy), (wz, 0.0, -wx), (-wy, wx, 0.0)))
    W2 = np.empty((3, 3))  # W W = w w' - |w|^2 I, without a BLAS call
    W2[0, 0], W2[1, 1], W2[2, 2] = wx * wx - t2, wy * wy - t2, wz * wz - t2
    W2[0, 1] = W2[1, 0] = wx * wy
    W2[0, 2] = W2[2, 0] = wx * wz
    W2[1, 2] = W2[2, 1] = wy * wz
    for i in range(3):
        p[i] = xi[i]
        for j in range(3):
            R[i, j] = a * W[i, j] + b * W2[i, j] + (1.0 if i == j else 0.0)
    v = np.empty(3)
    for i in range(3):  # V v, V = I + b W + c W^2
        v[i] = xi[i]
        for j in range(3):
            v[i] += (b * W[i, j] + c * W2[i, j]) * xi[j]
    p[:] = v


@njit
def trajectory_at(times, poses, screws, t, T, twist):
    """`coopik.PoseTrajectory` at `t` into `T` (4x4) and `twist` (6): the waypoint `poses` at
    `times`, joined by the screws ``Log(T_i^-1 T_{i+1})`` with quintic timing."""
    twist[:] = 0.0
    last = times.size - 1
    if t <= times[0] or last == 0:
        T[:] = poses[0]
        return
    if t >= times[last]:
        T[:] = poses[last]
        return
    i = np.searchsorted(times, t, side="right") - 1
    span = times[i + 1] - times[i]
    tau = min(max((t - times[i]) / span, 0.0), 1.0)
    s = tau**3 * (10.0 - 15.0 * tau + 6.0 * tau**2)
    rate = 30.0 * tau**2 * (1.0 - tau) ** 2 / span
    xi = screws[i]
    Re = np.empty((3, 3))
    pe = np.empty(3)
    exp6(xi * s, Re, pe)
    Ti = poses[i]
    T[:] = 0.0
    T[3, 3] = 1.0
    for r in range(3):
        T[r, 3] = Ti[r, 3]
        for c in range(3):
            T[r, 3] += Ti[r, c] * pe[c]
            for k in range(3):
                T[r, c] += Ti[r, k] * Re[k, c]
    for r in range(3):
        for c in range(3):
            twist[r] += T[r, c] * xi[c] * rate
            twist[3 + r] += T[r, c] * xi[3 + c] * rate


@njit
def gather_poses(placements, frames, P):
    """``P[i]`` (4x4): the placement of frame ``frames[i]`` from pinocchio's placements read in
    place (`coopik.fast.step._placements`: rotation column-major, then translation)."""
    for i in range(frames.size):
        row = placements[frames[i]]
        for c in range(3):
            for r in range(3):
                P[i, r, c] = row[3 * c + r]
            P[i, c, 3] = row[9 + c]
            P[i, 3, c] = 0.0
        P[i, 3, 3] = 1.0


@njit
def frame_jacobian(J, moved, p, out):
    """`out` (6, n): the world-aligned Jacobian of a frame at world position `p`.

    Column ``j`` of the world-frame joint Jacobian ``J`` moves the point at
    ``v_j + omega_j x p`` if ``moved[j]`` (joint j supports the frame), else not at all.
    """
    for j in range(J.shape[1]):
        m = moved[j]
        wx, wy, wz = J[3, j], J[4, j], J[5, j]
        out[0, j] = (J[0, j] + wy * p[2] - wz * p[1]) * m
        out[1, j] = (J[1, j] + wz * p[0] - wx * p[2]) * m
        out[2, j] = (J[2, j] + wx * p[1] - wy * p[0]) * m
        out[3, j] = wx * m
        out[4, j] = wy * m
        out[5, j] = wz * m


@njit
def pose_error(T_desired, R, p, out):
    """``[p_d - p; log3(R_d R')]`` into `out` (6): `coopik.tasks.pose_error`."""
    E = np.empty((3, 3))
    for i in range(3):
        out[i] = T_desired[i, 3] - p[i]
        for j in range(3):
            E[i, j] = (
                T_desired[i, 0] * R[j, 0] + T_desired[i, 1] * R[j, 1] + T_desired[i, 2] * R[j, 2]
            )
    log3(E, out, 3)


@njit
def rotate_back(R, X, out):
    """``out = R' X`` for a 3x3 `R` and a (3, k) `X` (no BLAS call: the operands are views)."""
    for i in range(3):
        for j in range(X.shape[1]):
            out[i, j] = R[0, i] * X[0, j] + R[1, i] * X[1, j] + R[2, i] * X[2, j]


@njit
def relative_rows(J, P, moved, target, twist, gains, JR, xdot, error):
    """`RelativeTask.rows`: ``J_R`` into `JR` (6, n), ``xdot_R`` into `xdot`, the error.

    `P[0]`, `P[1]`: the hands' world poses; `moved[0]`, `moved[1]`: their supporting joints.
    """
    n = J.shape[1]
    J1 = np.empty((6, n))
    J2 = np.empty((6, n))
    R1, p1 = P[0, :3, :3], P[0, :3, 3]
    R2, p2 = P[1, :3, :3], P[1, :3, 3]
    frame_jacobian(J, moved[0], p1, J1)
    frame_jacobian(J, moved[1], p2, J2)
    d = p2 - p1
    D = np.empty((6, n))
    for j in range(n):
        wx, wy, wz = J1[3, j], J1[4, j], J1[5, j]
        D[0, j] = J2[0, j] - J1[0, j] + d[1] * wz - d[2] * wy
        D[1, j] = J2[1, j] - J1[1, j] + d[2] * wx - d[0] * wz
        D[2, j] = J2[2, j] - J1[2, j] + d[0] * wy - d[1] * wx
        for i in range(3, 6):
            D[i, j] = J2[i, j] - J1[i, j]
    rotate_back(R1, D[:3], JR[:3])
    rotate_back(R1, D[3:], JR[3:])
    R12 = np.empty((3, 3))
    p12 = np.empty((3, 1))
    rotate_back(R1, R2, R12)
    rotate_back(R1, d.reshape(3, 1), p12)
    pose_error(target, R12, p12[:, 0], error)
    for i in range(6):
        xdot[i] = twist[i] + gains[i // 3] * error[i]


@njit
def independent_rows(J, P, moved, hands, hand_T, hand_twist, JR, xdot, error):
    """`IndependentTask.rows` for two full hand poses: their world rows into `JR` (12, n),
    ``twist + K e`` into `xdot`, both errors into `error` (12). ``hands[0], hands[1]`` hold
    the two `HandPose` tasks' ``HAND_*`` fields, ``hand_T[:2], hand_twist[:2]`` their targets."""
    n = J.shape[1]
    Jh = np.empty((6, n))
    for h in range(2):
        f = int(hands[h, HAND_FRAME])
        frame_jacobian(J, moved[f], P[f, :3, 3], Jh)
        pose_error(hand_T[h], P[f, :3, :3], P[f, :3, 3], error[6 * h : 6 * h + 6])
        for i in range(6):
            JR[6 * h + i] = Jh[i]
            gain = hands[h, HAND_KP] if i < 3 else hands[h, HAND_KO]
            xdot[6 * h + i] = hand_twist[h, i] + gain * error[6 * h + i]


@njit
def add_row(H, g, row, w, z):
    """``H += w^2 row row'`` (upper triangle) and ``g += w^2 z row``."""
    w2 = w * w
    if w2 == 0.0:
        return
    n = row.size
    for i in range(n):
        ri = w2 * row[i]
        if ri == 0.0:
            continue
        g[i] += ri * z
        for j in range(i, n):
            H[i, j] += ri * row[j]


@njit
def hand_task_rows(J, P, moved, params, target, twist, Jh, z, error):
    """`HandPose.rows` before its mask: all six rows into `Jh` (6, n), their targets
    ``twist + K e`` into `z` (6), the error into `error` (6)."""
    k = int(params[HAND_FRAME])
    frame_jacobian(J, moved[k], P[k, :3, 3], Jh)
    pose_error(target, P[k, :3, :3], P[k, :3, 3], error)
    for i in range(6):
        gain = params[HAND_KP] if i < 3 else params[HAND_KO]
        z[i] = twist[i] + gain * error[i]


@njit
def hand_rows(J, P, moved, params, target, twist, H, g, error):
    """`HandPose.rows` as a secondary task: its selected rows into ``H, g``; its error."""
    Jh = np.empty((6, J.shape[1]))
    z = np.empty(6)
    hand_task_rows(J, P, moved, params, target, twist, Jh, z, error)
    for i in range(6):
        if params[HAND_MASK + i] != 0.0:
            add_row(H, g, Jh[i], params[WEIGHT], z[i])


@njit
def null_space(JR, xdot, A, b, level, levels, damping, rcond, dropped, cutoffs):
    """`coopik.solvers.hierarchy`'s recursive null-space projection (``_null_space``):
    level 0 is ``J_R qdot = xdot`` (undamped), level ``k >= 1`` the rows of ``A, b`` whose
    `level` is ``k`` (weighted already), damped by `damping`; ``levels`` is the number of
    secondary levels. Singular values at or below ``rcond ||W_k J_k||_F`` count as zero, the
    damped pseudoinverse applies to all of them. Per level, the number of dropped nonzero
    directions into `dropped` and the cutoff into `cutoffs`; returns ``qdot``."""
    n = JR.shape[1]
    qdot = np.zeros(n)
    Z = np.eye(n)
    dropped[:] = 0  # every level's, those after the freedom runs out included
    cutoffs[:] = 0.0
    for k in range(levels + 1):
        if Z.shape[1] == 0:
            break
        if k == 0:
            WJ, Wx, lam = JR.copy(), xdot.copy(), 0.0
        else:
            keep = level == k
            WJ, Wx, lam = A[keep], b[keep], damping
        m = WJ.shape[0]
        if m == 0:
            continue
        M = WJ @ Z
        r = WJ @ qdot
        for i in range(m):
            r[i] = Wx[i] - r[i]
        u, s, vt = np.linalg.svd(M)
        cutoff = rcond * np.sqrt(np.sum(WJ * WJ))
        cutoffs[k] = cutoff
        rank = 0
        y = np.zeros(s.size)
        for i in range(s.size):
            if s[i] > cutoff:
                rank += 1
            elif s[i] > 0.0:
                dropped[k] += 1
            if lam > 0.0:
                f = s[i] / (s[i] * s[i] + lam * lam)
            else:
                f = 1.0 / s[i] if s[i] > cutoff else 0.0
            y[i] = f * (u[:, i] @ r)
        qdot += Z @ (np.ascontiguousarray(vt[: s.size].T) @ y)
        Z = Z @ np.ascontiguousarray(vt[rank:].T)
    return qdot


@njit
def posture_target(gain, reference, q):
    """`Posture.rows`' target of a joint's unit row: ``gain (q_ref - q)``."""
    return gain * (reference - q)


@njit
def posture_rows(q, reference, gain, weight, H, g):
    """`Posture.rows`: the unit rows ``e_i`` with targets ``gain (q_ref - q)``."""
    w2 = weight * weight
    for i in range(q.size):
        H[i, i] += w2
        g[i] += w2 * posture_target(gain, reference[i], q[i])


@njit
def joint_limit_rows(q, lower, upper, params, H, g):
    """`JointLimitAvoidance.rows` into ``H, g``; returns the number of rows (joints inside
    the margin)."""
    joint = np.empty(q.size, dtype=np.int64)
    wz = np.empty((q.size, 2))
    rows = joint_limit_targets(q, lower, upper, params, joint, wz)
    for r in range(rows):
        i = joint[r]
        w2 = wz[r, 0] * wz[r, 0]
        H[i, i] += w2
        g[i] += w2 * wz[r, 1]
    return rows


@njit
def joint_limit_targets(q, lower, upper, params, joint, wz):
    """`JointLimitAvoidance.rows`: the joints inside the margin into `joint`, their unit rows'
    weights and targets into ``wz[:, 0]``, ``wz[:, 1]``; returns their number. One call for
    every joint: a kernel call per joint costs more than its arithmetic."""
    rows = 0
    for i in range(q.size):
        d = min(upper[i] - q[i], q[i] - lower[i])
        if d < params[JL_MARGIN]:
            mid = 0.5 * (lower[i] + upper[i])
            joint[rows] = i
            wz[rows, 0] = weight_at(params, d)
            wz[rows, 1] = params[JL_GAIN] * np.sign(mid - q[i]) / max(d, params[JL_FLOOR])
            rows += 1
    return rows


@njit
def _bounding_sphere(a, b, radius, out, i):
    """Centre and radius of a sphere holding the capsule ``a``-``b`` (`radius`): row ``i`` of
    `out` (``(k, 4)``: centre, radius)."""
    half = 0.0
    for c in range(3):
        out[i, c] = 0.5 * (a[c] + b[c])
        half += (b[c] - a[c]) * (b[c] - a[c])
    out[i, 3] = 0.5 * math.sqrt(half) + radius


@njit
def _pair_into(kind, s, o, a, b, caps, round_obstacles, boxes, k, distance, pa, pb, normal):
    """Pair ``k``'s exact reading (`capsule_capsule_at` or `capsule_box_into`), reading the
    points in place (a view per point costs almost as much as the distance)."""
    r = caps[s, 6]
    if kind == PAIR_ARMS:
        capsule_capsule_at(
            a[s, 0], a[s, 1], a[s, 2], b[s, 0], b[s, 1], b[s, 2], r, a[o, 0], a[o, 1], a[o, 2],
            b[o, 0], b[o, 1], b[o, 2], caps[o, 6], k, distance, pa, pb, normal,
        )  # fmt: skip
    elif kind == PAIR_ROUND:
        ob = round_obstacles
        capsule_capsule_at(
            a[s, 0], a[s, 1], a[s, 2], b[s, 0], b[s, 1], b[s, 2], r, ob[o, 0], ob[o, 1],
            ob[o, 2], ob[o, 3], ob[o, 4], ob[o, 5], ob[o, 6], k, distance, pa, pb, normal,
        )  # fmt: skip
    else:
        box = boxes[o]
        capsule_box_into(a[s], b[s], r, box[:3], box[3], box[4], k, distance, pa, pb, normal)


@njit
def sensor_pairs(
    P, cap_frame, caps, pairs, round_obstacles, boxes, reach, distance, point_a, point_b, normal
):
    """`Proximity.read` for the pairs a step uses: returns the smallest pair distance.

    Capsule ``s`` has link-frame end points ``caps[s, :3]``, ``caps[s, 3:6]``, radius
    ``caps[s, 6]`` on the link posed at ``P[cap_frame[s]]``; pair ``k`` is
    ``(kind, sensor, other)`` with `PAIR_ARMS`, `PAIR_ROUND` or `PAIR_BOX`; a round obstacle
    is ``(a, b, radius)`` (7) in the world, a box (5, 3) its rotation's rows, centre and half
    extents.

    Every pair closer than `reach` (inf: all), and every pair that could be the closest, is read
    exactly, as `Proximity.read` reads it. The others, farther than `reach` by the distance of
    their shapes' bounding spheres (a lower bound of the true distance), are not read: their
    ``distance`` is that bound and their points and normal NaN. No row of the step reads them
    (a task's or damper's rows start below `reach`), and the smallest distance is exact.
    """
    S = caps.shape[0]
    a = np.empty((S, 3))
    b = np.empty((S, 3))
    sphere = np.empty((S, 4))
    for s in range(S):
        M = P[cap_frame[s]]
        for i in range(3):
            a[s, i] = M[i, 3] + M[i, 0] * caps[s, 0] + M[i, 1] * caps[s, 1] + M[i, 2] * caps[s, 2]
            b[s, i] = M[i, 3] + M[i, 0] * caps[s, 3] + M[i, 1] * caps[s, 4] + M[i, 2] * caps[s, 5]
        _bounding_sphere(a[s], b[s], caps[s, 6], sphere, s)
    other = np.empty((round_obstacles.shape[0] + boxes.shape[0], 4))
    for o in range(round_obstacles.shape[0]):
        ob = round_obstacles[o]
        _bounding_sphere(ob[:3], ob[3:6], ob[6], other, o)
    for o in range(boxes.shape[0]):
        i = round_obstacles.shape[0] + o
        other[i, :3] = boxes[o, 3]
        h = boxes[o, 4]
        other[i, 3] = math.sqrt(h[0] * h[0] + h[1] * h[1] + h[2] * h[2])
    smallest = math.inf
    unread = np.zeros(pairs.shape[0], dtype=np.bool_)
    for k in range(pairs.shape[0]):
        kind, s, o = pairs[k, 0], pairs[k, 1], pairs[k, 2]
        if reach < math.inf:  # the bounding spheres' distance: a lower bound of the pair's
            B, i = (sphere, o) if kind == PAIR_ARMS else (other, o)
            if kind == PAIR_BOX:
                i += round_obstacles.shape[0]
            dx, dy, dz = sphere[s, 0] - B[i, 0], sphere[s, 1] - B[i, 1], sphere[s, 2] - B[i, 2]
            bound = math.sqrt(dx * dx + dy * dy + dz * dz) - sphere[s, 3] - B[i, 3]
            if bound > reach + SKIP_MARGIN:
                distance[k] = bound
                unread[k] = True
                continue
        _pair_into(kind, s, o, a, b, caps, round_obstacles, boxes, k, distance, point_a, point_b,
                   normal)  # fmt: skip
        smallest = min(smallest, distance[k])
    for k in range(pairs.shape[0]):
        if not unread[k]:
            continue
        if distance[k] - SKIP_MARGIN < smallest:  # it could be the closest: read it
            kind, s, o = pairs[k, 0], pairs[k, 1], pairs[k, 2]
            _pair_into(kind, s, o, a, b, caps, round_obstacles, boxes, k, distance, point_a,
                       point_b, normal)  # fmt: skip
            smallest = min(smallest, distance[k])
        else:
            point_a[k, :] = np.nan
            point_b[k, :] = np.nan
            normal[k, :] = np.nan
    return smallest


@njit
def obstacle_rows(J, moved, pair_frames, params, distance, point_a, point_b, normal, H, g):
    """`ObstacleAvoidance.rows` of the pairs inside the activation distance into ``H, g``;
    returns the number of rows (1 per pair, 3 with the point form).

    `pair_frames[k]`: the rows of `moved` of pair k's two shapes (-1: a world obstacle).
    """
    n = J.shape[1]
    ra = np.empty(3 * n)
    row = np.empty(n)
    pair = np.empty(distance.size, dtype=np.int64)
    push = np.empty((distance.size, 2))
    point = params[OBS_POINT] != 0.0
    active = obstacle_pushes(params, distance, pair, push)
    for r in range(active):
        k = pair[r]
        w, alpha = push[r, 0], push[r, 1]
        relative_point_rows(J, moved, pair_frames, point_a, point_b, k, ra)
        nk = normal[k]
        if point:
            for c in range(3):
                add_row(H, g, ra[c * n : (c + 1) * n], w, alpha * nk[c])
        else:
            along_normal(ra, nk, row)
            add_row(H, g, row, w, alpha)
    return 3 * active if point else active


@njit
def obstacle_pushes(params, distance, pair, push):
    """`ObstacleAvoidance.rows`: the pairs inside the activation distance into `pair`, their
    rows' weights and ``alpha`` into ``push[:, 0]``, ``push[:, 1]``; returns their number
    (one call for every pair, see `joint_limit_targets`). A pair's rows are those of
    ``J_a - J_b`` (`relative_point_rows`): the point form's three with targets ``alpha n``,
    or the normal form's ``n' (J_a - J_b)`` (`along_normal`) with target ``alpha``."""
    active = 0
    for k in range(distance.size):
        d = distance[k]
        if d < params[OBS_ACTIVATION]:
            pair[active] = k
            push[active, 0] = weight_at(params, d)
            push[active, 1] = max(
                params[OBS_GAIN] * (params[OBS_ACTIVATION] / max(d, params[OBS_FLOOR]) - 1.0), 0.0
            )
            active += 1
    return active


@njit
def along_normal(ra, nk, row):
    """`row` (n) = ``n' (J_a - J_b)`` from the point rows `ra` (3 n) and the normal `nk`."""
    n = row.size
    for j in range(n):
        row[j] = nk[0] * ra[j] + nk[1] * ra[n + j] + nk[2] * ra[2 * n + j]


@njit
def relative_point_rows(J, moved, pair_frames, point_a, point_b, k, ra):
    """`ra` (3 n): the rows ``x, y, z`` of ``J_a - J_b``, the point Jacobians of pair k's
    witness points (a world obstacle's side, frame -1, contributes nothing)."""
    n = J.shape[1]
    ra[:] = 0.0
    for side in range(2):
        f = pair_frames[k, side]
        if f < 0:
            continue
        p = point_a[k] if side == 0 else point_b[k]
        sign = 1.0 if side == 0 else -1.0
        mv = moved[f]
        for j in range(n):
            m = mv[j] * sign
            if m == 0.0:
                continue
            wx, wy, wz = J[3, j], J[4, j], J[5, j]
            ra[j] += (J[0, j] + wy * p[2] - wz * p[1]) * m
            ra[n + j] += (J[1, j] + wz * p[0] - wx * p[2]) * m
            ra[2 * n + j] += (J[2, j] + wx * p[1] - wy * p[0]) * m


@njit
def damper_rows(J, moved, pair_frames, params, distance, point_a, point_b, normal, G, h, pair):
    """`CollisionDampers.rows` into ``G[:p], h[:p]``: per pair closer than the influence
    distance, ``-n' (J_a - J_b) qdot <= xi (d - d_s) / (d_i - d_s)``, its pair into
    ``pair[:p]``; returns ``p``.

    `params`: (on, influence distance, safety distance, xi).
    """
    n = J.shape[1]
    ra = np.empty(3 * n)
    d_i, d_s, xi = params[1], params[2], params[3]
    rows = 0
    for k in range(distance.size):
        d = distance[k]
        if not d < d_i:
            continue
        relative_point_rows(J, moved, pair_frames, point_a, point_b, k, ra)
        nk = normal[k]
        for j in range(n):
            G[rows, j] = -(nk[0] * ra[j] + nk[1] * ra[n + j] + nk[2] * ra[2 * n + j])
        h[rows] = xi * (d - d_s) / (d_i - d_s)
        pair[rows] = k
        rows += 1
    return rows


POS_ON, POS_MARGIN, POS_RATE, POS_BRAKING, VEL_ON, VEL_SCALE, ACC_ON, ACC_STEP = range(8)
"""Layout of `joint_bounds`'s parameters: position limits (on, margin, ``gain / dt``,
braking), velocity limits (on, scale), acceleration limits (on,
`JointAccelerationLimits.step_factor`)."""


@njit
def joint_bounds(q, qdot_prev, lower, upper, a_max, v_max, params, lb, ub):
    """The intersected bounds of `JointPositionLimits`, `JointVelocityLimits` and
    `JointAccelerationLimits` (those switched on in `params`) into ``lb, ub``."""
    for i in range(q.size):
        lo, hi = -np.inf, np.inf
        if params[POS_ON] != 0.0:
            to_lower = max(q[i] - lower[i] - params[POS_MARGIN], 0.0)
            to_upper = max(upper[i] - params[POS_MARGIN] - q[i], 0.0)
            lo, hi = -params[POS_RATE] * to_lower, params[POS_RATE] * to_upper
            if params[POS_BRAKING] > 0.0:
                stop = 2.0 * params[POS_BRAKING] * a_max[i]
                lo = max(lo, -math.sqrt(stop * to_lower))
                hi = min(hi, math.sqrt(stop * to_upper))
        if params[VEL_ON] != 0.0:
            limit = params[VEL_SCALE] * v_max[i]
            lo, hi = max(lo, -limit), min(hi, limit)
        if params[ACC_ON] != 0.0:
            change = params[ACC_STEP] * a_max[i]
            lo, hi = max(lo, qdot_prev[i] - change), min(hi, qdot_prev[i] + change)
        lb[i], ub[i] = lo, hi


DAQP_FIXED = (
    "lower", "upper", "a_max", "v_max", "bound_params", "bounded", "moved", "pair_frames",
    "damper_params", "cost", "P", "f", "A", "bupper", "blower", "row_pair", "guess",
    "lb", "ub",
)  # fmt: skip
"""`daqp_problem`'s fixed data and buffers, its tuple ``fixed``, in this order: the joint
limits, the bound and damper parameters (`joint_bounds`, `damper_rows`), ``cost`` = (penalty,
eps), the QP's buffers in daqp's layout, each damper row's pair, the working-set guess
(`active_set_first`) and the joint bounds as ``inequalities_met`` reads them."""


@njit
def daqp_problem(H, g, J, q, qdot_prev, damping, distance, point_a, point_b, normal, JR, xdot,
                 fixed):  # fmt: skip
    """The fast step's QP for daqp: `qp_cost` into ``P``, ``f``, and the constraints in daqp's
    layout (`coopik.solvers.direct._daqp_rows`): the simple bounds first (`joint_bounds`, all
    ``n`` when ``bounded``, else none), then the primary rows ``JR x = xdot`` (equalities:
    both bounds ``xdot``), then `damper_rows`' ``G x <= h`` (lower bound -inf). ``A`` has a
    row per primary row and pair, ``bupper`` and ``blower`` ``n`` more (see `DAQP_FIXED`).

    Returns the number of damper rows, and `active_set_first`'s answer on the working set
    ``guess`` and whether it is the QP's and passes the reference's verdict (the primary rows
    and every inequality to `ROW_TOL` of its scale): then daqp need not run."""
    (lower, upper, a_max, v_max, bound_params, bounded, moved, pair_frames, damper_params, cost,
     P, f, A, bupper, blower, row_pair, guess, lb, ub) = fixed  # fmt: skip
    qp_cost(H, g, JR, xdot, damping, cost[0], cost[1], P, f)
    n, m = q.size, JR.shape[0]
    nb = n if bounded else 0
    if bounded:
        joint_bounds(q, qdot_prev, lower, upper, a_max, v_max, bound_params, blower, bupper)
    for i in range(m):
        A[i] = JR[i]
        bupper[nb + i] = xdot[i]
        blower[nb + i] = xdot[i]
    rows = 0
    if damper_params[0] != 0.0:
        rows = damper_rows(J, moved, pair_frames, damper_params, distance, point_a, point_b,
                           normal, A[m:], bupper[nb + m :], row_pair)  # fmt: skip
        blower[nb + m : nb + m + rows] = -np.inf
    x, free = active_set_first(P, f, JR, xdot, A, bupper, blower, nb, rows, row_pair, guess)
    if free:
        G, h = A[m : m + rows], bupper[nb + m : nb + m + rows]
        free = rows_met(JR, x, xdot, ROW_TOL) and inequalities_met(x, G, h, lb, ub, ROW_TOL)
    return rows, x, free


@njit
def assemble_daqp(q, J, P, t, target, twist, hand_T, hand_twist, fixed, out, factor, qdot_prev,
                  damping, daqp_fixed):  # fmt: skip
    """`assemble`, the secondary targets scaled by `factor` (the start ramp), then
    `daqp_problem`, in one call."""
    assemble(q, J, P, t, target, twist, hand_T, hand_twist, fixed, out)
    distance, point_a, point_b, normal, H, g, JR, xdot = out[:8]
    g *= factor
    return daqp_problem(H, g, J, q, qdot_prev, damping, distance, point_a, point_b, normal, JR,
                        xdot, daqp_fixed)  # fmt: skip


UPPER, LOWER = 1, -1
"""A working-set entry: the bound or row held at its upper value, or a bound at its lower."""
ACTIVE_TOL = 1e-9
"""`active_set`'s tolerance: a guess only, which `active_set_first` verifies."""


@njit
def active_set_first(P, f, JR, xdot, A, bupper, blower, nb, p, row_pair, guess):
    """The QP of `daqp_problem` on a guessed working set, and whether that is its answer.

    ``guess[:n]`` holds each joint bound's entry (`UPPER`, `LOWER` or 0), ``guess[n + k]``
    pair k's damper row's (`UPPER` or 0): last step's active set (`active_set`), empty at the
    start. It solves ``min 1/2 x'Px + f'x`` with the primary rows and the guessed ones as
    equalities (`range_space_mu`), and accepts the answer only when every other bound and row
    holds exactly, without tolerance, and every guessed one's multiplier has the sign of an
    active inequality (``P x + f = A_W' mu``: ``mu <= 0`` at an upper value, ``>= 0`` at a
    lower). Those are the QP's KKT conditions, and with the cost strictly convex they make
    the answer its one optimum, whichever the guess was; a wrong guess is refused, never
    accepted. The guess is right at most steps: constraints bind for many steps in a row."""
    n, m = P.shape[0], JR.shape[0]
    count = m
    for i in range(nb):
        count += guess[i] != 0
    for r in range(p):
        count += guess[n + row_pair[r]] != 0
    AW = np.empty((count, n))
    bW = np.empty(count)
    side = np.zeros(count, dtype=np.int64)
    AW[:m] = JR
    bW[:m] = xdot
    w = m
    for i in range(nb):
        if guess[i] != 0:
            AW[w] = 0.0
            AW[w, i] = 1.0
            bW[w] = bupper[i] if guess[i] == UPPER else blower[i]
            side[w] = guess[i]
            w += 1
    for r in range(p):
        if guess[n + row_pair[r]] != 0:
            AW[w] = A[m + r]
            bW[w] = bupper[nb + m + r]
            side[w] = UPPER
            w += 1
    x, mu, ok = range_space_mu(P, -f, AW, bW)
    if not ok or not np.isfinite(x).all():
        return x, False
    for c in range(m, count):
        if (side[c] == UPPER and mu[c] > 0.0) or (side[c] == LOWER and mu[c] < 0.0):
            return x, False
    for i in range(nb):
        if guess[i] == 0 and not blower[i] <= x[i] <= bupper[i]:
            return x, False
    for r in range(p):
        if guess[n + row_pair[r]] != 0:
            continue
        s = 0.0
        for j in range(n):
            s += A[m + r, j] * x[j]
        if not s <= bupper[nb + m + r]:
            return x, False
    return x, True


@njit
def active_set(x, A, bupper, blower, nb, m, p, row_pair, guess):
    """The constraints `x` holds at a bound or row value (to 1e-9 of the value's scale) into
    `guess` (`active_set_first`'s layout), for the next step's guess."""
    n = x.size
    guess[:] = 0
    for i in range(nb):
        if x[i] >= bupper[i] - ACTIVE_TOL * (1.0 + abs(bupper[i])):
            guess[i] = UPPER
        elif x[i] <= blower[i] + ACTIVE_TOL * (1.0 + abs(blower[i])):
            guess[i] = LOWER
    for r in range(p):
        s = 0.0
        for j in range(n):
            s += A[m + r, j] * x[j]
        h = bupper[nb + m + r]
        if s >= h - ACTIVE_TOL * (1.0 + abs(h)):
            guess[n + row_pair[r]] = UPPER


@njit
def symmetrise(H):
    """Copy the upper triangle of `H` into its lower one."""
    n = H.shape[0]
    for i in range(n):
        for j in range(i):
            H[i, j] = H[j, i]


@njit
def cholesky_inverse(M):
    """``(L^-1, ok)`` for the lower Cholesky factor ``L`` of the symmetric matrix `M`, where
    `ok` says that `M` is positive definite with a reciprocal condition number (1-norm) above
    ``RCOND_MARGIN * 1e-10`` (see `RCOND_MARGIN`), by a lower bound of it. Loops, not BLAS:
    at this size a BLAS call costs more than its arithmetic."""
    n = M.shape[0]
    L = np.zeros((n, n))
    for j in range(n):
        s = M[j, j]
        for k in range(j):
            s -= L[j, k] * L[j, k]
        if not s > 0.0:
            return L, False
        L[j, j] = math.sqrt(s)
        for i in range(j + 1, n):
            t = M[i, j]
            for k in range(j):
                t -= L[i, k] * L[j, k]
            L[i, j] = t / L[j, j]
    Li = np.zeros((n, n))
    for j in range(n):
        Li[j, j] = 1.0 / L[j, j]
        for i in range(j + 1, n):
            t = 0.0
            for k in range(j, i):
                t -= L[i, k] * Li[k, j]
            Li[i, j] = t / L[i, i]
    # ||M^-1||_1 = ||L^-T L^-1||_1 <= ||L^-1||_inf ||L^-1||_1: a lower bound of the reciprocal
    # condition number, so the test is never laxer than one on the exact value.
    norm = 0.0
    col_inv = 0.0
    row_inv = 0.0
    for j in range(n):
        col = 0.0
        c = 0.0
        r = 0.0
        for i in range(n):
            col += abs(M[i, j])
            c += abs(Li[i, j])
            r += abs(Li[j, i])
        norm = max(norm, col)
        col_inv = max(col_inv, c)
        row_inv = max(row_inv, r)
    norm_inv = col_inv * row_inv
    return Li, 1.0 / (norm * norm_inv) > RCOND_MARGIN * 1e-10


@njit
def range_space(H, g, A, b):
    """``argmin 1/2 x'Hx - g'x s.t. A x = b`` by the range-space method, and whether it may
    be used (H and ``A H^-1 A'`` well conditioned); `closed_form._range_space`'s maths:
    ``Y = L^-1 A'``, ``u = L^-1 g``, ``(Y'Y) mu = b - Y'u``, ``x = L^-T (u + Y mu)``."""
    x, _, ok = range_space_mu(H, g, A, b)
    return x, ok


@njit
def range_space_mu(H, g, A, b):
    """`range_space` with its multipliers: ``(x, mu, ok)``, ``H x - g = A' mu``."""
    n, m = H.shape[0], A.shape[0]
    Li, ok = cholesky_inverse(H)
    if not ok:
        return np.zeros(n), np.zeros(m), False
    Y = np.zeros((n, m))
    u = np.zeros(n)
    for i in range(n):
        for k in range(i + 1):
            u[i] += Li[i, k] * g[k]
            for c in range(m):
                Y[i, c] += Li[i, k] * A[c, k]
    S = np.zeros((m, m))
    r = b.copy()
    for c in range(m):
        for i in range(n):
            r[c] -= Y[i, c] * u[i]
            for d in range(c, m):
                S[c, d] += Y[i, c] * Y[i, d]
    for c in range(m):
        for d in range(c):
            S[c, d] = S[d, c]
    Lsi, ok = cholesky_inverse(S)
    if not ok:
        return np.zeros(n), np.zeros(m), False
    z = np.zeros(m)  # Ls^-1 r
    for c in range(m):
        for d in range(c + 1):
            z[c] += Lsi[c, d] * r[d]
    mu = np.zeros(m)  # Ls^-T z
    for c in range(m):
        for d in range(c, m):
            mu[c] += Lsi[d, c] * z[d]
    v = u.copy()  # u + Y mu
    for i in range(n):
        for c in range(m):
            v[i] += Y[i, c] * mu[c]
    x = np.zeros(n)  # L^-T v
    for i in range(n):
        for k in range(i, n):
            x[i] += Li[k, i] * v[k]
    return x, mu, True


@njit
def qp_cost(H, g, A, b, damping, penalty, eps, P, f):
    """`assemble_qp`'s ``P, q`` into `P`, `f` from the cost's normal equations
    ``H = J_C' Q^2 J_C``, ``g = J_C' Q^2 zdot`` and the primary rows ``A x = b``."""
    n, m = H.shape[0], A.shape[0]
    lam2 = damping * damping
    jj = 0.0
    for r in range(m):
        for j in range(n):
            jj += A[r, j] * A[r, j]
    trace = 0.0
    for i in range(n):
        trace += H[i, i]
    scale = trace / n + lam2
    if scale == 0.0:
        scale = jj / m if jj > 0.0 else 1.0
    penalty_s = penalty * scale * m / jj if jj > 0.0 else 0.0
    for i in range(n):
        atb = 0.0
        for r in range(m):
            atb += A[r, i] * b[r]
        f[i] = -g[i] - penalty_s * atb
        for j in range(n):
            ata = 0.0
            for r in range(m):
                ata += A[r, i] * A[r, j]
            P[i, j] = H[i, j] + penalty_s * ata
        P[i, i] += max(lam2, eps * scale)


FIXED = (
    "moved", "gains", "lower", "upper", "posture_ref", "posture", "limits", "obstacles", "hands",
    "times", "poses", "screws", "cap_frame", "caps", "pairs", "pair_frames", "round_obstacles",
    "boxes", "reach",
)  # fmt: skip
"""The fixed data `assemble` takes as its tuple ``fixed``, in this order (see `assemble`)."""
OUT = (
    "distance", "point_a", "point_b", "normal", "H", "g", "JR", "xdot", "error", "hand_error",
    "info",
)  # fmt: skip
"""The buffers `assemble` writes, its tuple ``out``, in this order."""


@njit
def assemble(q, J, P, t, target, twist, hand_T, hand_twist, fixed, out):
    """One step's problem into the buffers `out` (see `OUT`): the pair readings, ``J_R``,
    ``xdot_R`` and the relative error, and the normal equations ``H = J_C' Q^2 J_C``,
    ``g = J_C' Q^2 zdot`` of every secondary task; ``info`` = (obstacle rows, joint-limit rows,
    smallest pair distance).

    Per step: ``q``, the world-frame joint Jacobian ``J``, the frame poses ``P`` (hands, then
    sensor links), the time and the relative target and twist (or, with waypoint ``times``,
    the `PoseTrajectory` evaluated here at ``t`` into them), the hand-pose targets. In `fixed`
    (see `FIXED`): ``posture`` = (on, gain, weight); ``limits`` and ``obstacles`` lead with
    their weight fields, then ``*_ON`` (0: no such task); ``hands`` has one ``HAND_*`` row per
    hand-pose task; the capsule, pair and obstacle arrays of `sensor_pairs`, and ``reach`` (1):
    the distance below which its pair readings are needed.

    The primary task is the relative one when ``JR`` has 6 rows; with 12 it is independent
    operation (`independent_rows`), whose two hands are the first two rows of ``hands`` (and
    of ``hand_T``, ``hand_twist``); the secondary hand-pose tasks follow them.
    """
    (moved, gains, lower, upper, posture_ref, posture, limits, obstacles, hands, times, poses,
     screws, cap_frame, caps, pairs, pair_frames, round_obstacles, boxes,
     reach) = fixed  # fmt: skip
    distance, point_a, point_b, normal, H, g, JR, xdot, error, hand_error, info = out
    first_hand = 0  # the first hand-pose row of `hands` that is a secondary task
    if JR.shape[0] == 6:
        if times.size:
            trajectory_at(times, poses, screws, t, target, twist)
        relative_rows(J, P, moved, target, twist, gains, JR, xdot, error)
    else:
        independent_rows(J, P, moved, hands, hand_T, hand_twist, JR, xdot, error)
        first_hand = 2
    info[2] = sensor_pairs(P, cap_frame, caps, pairs, round_obstacles, boxes, reach[0], distance,
                           point_a, point_b, normal)  # fmt: skip
    H[:] = 0.0
    g[:] = 0.0
    if posture[0] != 0.0:
        posture_rows(q, posture_ref, posture[1], posture[2], H, g)
    info[0] = 0.0
    info[1] = 0.0
    if limits[JL_ON] != 0.0:
        info[1] = joint_limit_rows(q, lower, upper, limits, H, g)
    if obstacles[OBS_ON] != 0.0:
        info[0] = obstacle_rows(J, moved, pair_frames, obstacles, distance, point_a, point_b,
                                normal, H, g)  # fmt: skip
    for i in range(first_hand, hands.shape[0]):
        hand_rows(J, P, moved, hands[i], hand_T[i], hand_twist[i], H, g, hand_error)
    symmetrise(H)


@njit
def assemble_closed_form(
    q, J, P, t, target, twist, hand_T, hand_twist, fixed, out, damping, factor
):
    """`assemble` then `closed_form`, in one call: ``(qdot, ok)``; the secondary targets
    scaled by `factor` (the run's start ramp: ``g`` is linear in them)."""
    assemble(q, J, P, t, target, twist, hand_T, hand_twist, fixed, out)
    H, g, JR, xdot = out[4], out[5], out[6], out[7]
    g *= factor
    return closed_form(H, g, JR, xdot, damping)


@njit
def closed_form(H, g, A, b, damping):
    """``closed-form``'s answer from the normal equations (``H + lambda^2 I``), and whether the
    range-space path applies and gave a finite answer."""
    M = H.copy()
    for i in range(M.shape[0]):
        M[i, i] += damping * damping
    x, ok = range_space(M, g, A, b)
    return x, ok and np.isfinite(x).all()


SR_ADAPTIVE, SR_REGION, SR_ROBUST, SR_DAMPING, SR_COMPENSATION, SR_RANK_TOL = range(6)
"""Layout of `singular_closed_form`'s parameters: `ClosedForm`'s ``adaptive_damping``,
``singular_region``, ``robust`` (0 or 1), ``sr_damping``, ``sr_compensation`` (0 or 1),
``rank_tol``."""


@njit
def solve_spd(M, r):
    """``M^-1 r`` for a symmetric positive definite `M` (Cholesky; loops, no BLAS), and whether
    `M` passed `cholesky_inverse`'s conditioning test."""
    Li, ok = cholesky_inverse(M)
    n = r.size
    z = np.zeros(n)
    for i in range(n):
        for k in range(i + 1):
            z[i] += Li[i, k] * r[k]
    x = np.zeros(n)
    for i in range(n):
        for k in range(i, n):
            x[i] += Li[k, i] * z[k]
    return x, ok


@njit
def singular_closed_form(H, g, A, b, damping, params):
    """``closed-form`` with its singularity options (`ClosedForm.adaptive_damping`,
    ``robust``): ``(qdot, code, sigma_min, lambda)``, code 0 SOLVED, 1 DAMPED (the primary task
    in damped least squares near a kinematic singularity), -1 declined (the reference's path:
    a rank-deficient ``J_R``, an undamped secondary solve, or an ill-conditioned one).

    ``H = J_C' Q^2 J_C`` and ``g = J_C' Q^2 zdot`` (`assemble`). The maths of
    `ClosedForm._solve`: away from the singular region and without `robust`, the range-space
    path (`closed_form`); otherwise the SVD of ``J_R`` gives ``q0`` (``J_R^+ xdot_R``, or its
    damped form with ``lambda = adaptive_damping sqrt(1 - (sigma_min / region)^2)``) and the
    null-space basis ``Z``; the secondary least squares, damped (``mu > 0``), by its normal
    equations: robust ``x = (H + mu^2 I)^-1 (g [- H q0])``, ``qdot = q0 + Z Z' x`` with
    ``mu = max(damping, sr_damping)``; else ``y = (Z' H Z + damping^2 I)^-1 Z' (g - H q0)``,
    ``qdot = q0 + Z y``.
    """
    m, n = A.shape
    u, s, vt = np.linalg.svd(A)  # numba's svd has no compute_uv=False
    if params[SR_ROBUST] == 0.0 and (params[SR_ADAPTIVE] == 0.0 or s[m - 1] >= params[SR_REGION]):
        x, ok = closed_form(H, g, A, b, damping)
        return x, (0 if ok else -1), s[m - 1], 0.0
    tol = params[SR_RANK_TOL] * max(1.0, s[0])
    if not s[m - 1] > tol:
        return np.zeros(n), -1, s[m - 1], 0.0
    sigma_min = s[m - 1]
    lam = 0.0
    if params[SR_ADAPTIVE] != 0.0 and sigma_min < params[SR_REGION]:
        ratio = max(sigma_min, 0.0) / params[SR_REGION]
        lam = params[SR_ADAPTIVE] * math.sqrt(1.0 - ratio * ratio)
    ub = u.T @ b
    q0 = np.zeros(n)
    for c in range(m):
        f = 1.0 / s[c] if lam == 0.0 else s[c] / (s[c] * s[c] + lam * lam)
        for i in range(n):
            q0[i] += vt[c, i] * f * ub[c]
    Z = vt[m:].T.copy()
    r = g - H @ q0
    if params[SR_ROBUST] != 0.0:
        mu = max(damping, params[SR_DAMPING])
        if mu == 0.0:
            return np.zeros(n), -1, sigma_min, lam
        M = H.copy()
        for i in range(n):
            M[i, i] += mu * mu
        x, ok = solve_spd(M, r if params[SR_COMPENSATION] != 0.0 else g)
        step = Z @ (Z.T @ x)
    else:
        if damping == 0.0:
            return np.zeros(n), -1, sigma_min, lam
        M = Z.T @ H @ Z
        for i in range(n - m):
            M[i, i] += damping * damping
        y, ok = solve_spd(M, Z.T @ r)
        step = Z @ y
    if not ok:
        return np.zeros(n), -1, sigma_min, lam
    x = q0 + step
    return x, (1 if lam > 0.0 else 0), sigma_min, lam
