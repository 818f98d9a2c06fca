"""`FastStep`: a `coopik.Controller`'s step in one compiled kernel, falling back to the reference.

The reference step (`coopik.Controller.step`) builds `TaskRows`, a validated `TaskProblem` and a
`Solution` out of dozens of small numpy calls; at 14 joints their overhead, not their
arithmetic, is the step's time. `FastStep` reads the same pinocchio pass and evaluates the same
targets, then hands everything to one numba kernel (`coopik.fast._kernels`) that computes the
pair distances, every task's rows, their normal equations and the solve. Whenever the kernel's
preconditions fail it says so and the step is the reference's own, so the answer is always the
reference's: to round-off (1e-9 rad/s is what the tests ask along whole runs).
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from typing import Protocol

import numpy as np
import pinocchio as pin

from ..constraints import (
    CollisionDampers,
    Constraint,
    JointAccelerationLimits,
    JointPositionLimits,
    JointVelocityLimits,
)
from ..geometry import Box, Sphere
from ..model import DualArm
from ..outcome import StepOutcome
from ..problem import SolveStatus
from ..proximity import PairReadings, Proximity
from ..solvers.closed_form import RCOND, ClosedForm
from ..solvers.direct import _DAQP_EXITFLAGS, DAQPDirect, daqp_sense, daqp_shape
from ..solvers.hierarchy import HierarchySolver
from ..solvers.verdict import ROW_TOL, inequalities_met, rows_met
from ..state import StepState
from ..tasks.avoidance import JointLimitAvoidance, ObstacleAvoidance
from ..tasks.base import PrimaryTask, Ramp, SecondaryTask, TaskRows, Weight, start_ramp
from ..tasks.pose import HandPose, IndependentTask, RelativeTask
from ..tasks.posture import Posture
from ..trajectory import PoseTrajectory
from . import _kernels as k
from . import _levels

Array = np.ndarray

SUPPORTED = (
    "primary task RelativeTask, or IndependentTask of two full hand poses; secondary tasks "
    "Posture, JointLimitAvoidance and ObstacleAvoidance (at most one of each) and HandPose, "
    "and any other secondary task as Python rows that join the compiled ones; "
    "solver closed-form (adaptive_damping and robust included), daqp-direct, or "
    "hierarchy:null-space (those tasks at their levels) with no hard constraint; with "
    "daqp-direct, the hard constraints JointPositionLimits, JointVelocityLimits, "
    "JointAccelerationLimits and CollisionDampers (at most one of each; the position limits' "
    "braking at the acceleration limits' acceleration when both are on)"
)
"""What `FastStep` compiles; anything else is refused with `UnsupportedStepError`."""


COMPILED_TASKS = (Posture, JointLimitAvoidance, ObstacleAvoidance, HandPose)
"""The secondary tasks the kernel writes; any other task (a user's own, subclasses included)
is a Python task: its `rows` run every step and join the compiled rows' normal equations."""

COMPILED_CONSTRAINTS = (
    JointPositionLimits,
    JointVelocityLimits,
    JointAccelerationLimits,
    CollisionDampers,
)
"""The hard constraints the kernel writes (`_kernels.joint_bounds`, `_kernels.damper_rows`)."""


ILL_CONDITIONED = "ill-conditioned normal equations (the closed form's range-space test)"
"""Why the kernel declines a closed-form step: `_kernels.closed_form`'s conditioning test."""


class UnsupportedStepError(ValueError):
    """The controller has a part the fast step does not compile (see `SUPPORTED`)."""


class ReferenceController(Protocol):
    """What `FastStep` reads of a controller (`coopik.Controller` is one): its parts and
    settings, and its reference step for the steps the kernel declines.

    A protocol, so that `coopik.fast` imports nothing from `coopik.controller`, which imports
    it: the arrow runs one way.
    """

    system: DualArm
    primary: PrimaryTask
    secondary: Sequence[SecondaryTask]
    proximity: Proximity | None
    constraints: Sequence[Constraint]
    solver: object
    damping: float
    ramp_in: float

    def outcome(self, q: Array, t: float, qdot_prev: Array | None = None) -> StepOutcome:
        """The reference step at ``(q, t)``, as a run records it."""
        ...


def _weight(weight: Weight) -> list[float]:
    """The kernel's weight fields (`_kernels.WEIGHT` .. `IS_RAMP`)."""
    if isinstance(weight, Ramp):
        return [weight.weight, weight.start, weight.full, 1.0]
    return [float(weight), 0.0, 0.0, 0.0]


def _acceleration_limit(constraints: Sequence[Constraint], system: DualArm) -> Array:
    """The one acceleration limit the kernel reads (`_kernels.joint_bounds`: the braking of
    `JointPositionLimits` and `JointAccelerationLimits` alike): theirs, the system's when
    neither reads one; `UnsupportedStepError` when the two read different ones."""
    used = [
        c.acceleration(system)
        for c in constraints
        if isinstance(c, JointAccelerationLimits)
        or (isinstance(c, JointPositionLimits) and c.braking > 0)
    ]
    if len(used) > 1 and not np.array_equal(used[0], used[1]):
        raise UnsupportedStepError(
            f"JointPositionLimits braking at another acceleration limit than "
            f"JointAccelerationLimits': {SUPPORTED}"
        )
    return used[0] if used else system.acceleration_limit


def _placements(system: DualArm) -> Array | None:
    """A read-only view of pinocchio's frame placements in place, ``(frames, 12)``: per frame
    its rotation (column-major) then its translation, as `_kernels.gather_poses` reads them.

    ``data.oMf`` is a contiguous vector of SE3s, and eigenpy hands out each one's rotation as
    a view: reading them all through one strided view costs nothing per step, where
    converting 16 placements to numpy costs 5 us. The layout is pinocchio's, so it is first
    checked on a data of its own, posed away from zero, against every frame's
    ``homogeneous``; None when it does not hold, and the step copies the placements instead.
    """
    probe = system.model.createData()
    q = np.clip(np.full(system.nq, 0.3), system.lower, system.upper)
    pin.framesForwardKinematics(system.model, probe, system.pinocchio_q(q))
    view = _placements_view(probe)
    if view is None:
        return None
    gathered = np.zeros((view.shape[0], 4, 4))
    k.gather_poses(view, np.arange(view.shape[0], dtype=np.int64), gathered)
    if not np.array_equal(gathered, np.array([pose.homogeneous for pose in probe.oMf])):
        return None
    return _placements_view(system.data)


def _placements_view(data: pin.Data) -> Array | None:
    """`_placements`' strided view over ``data.oMf`` (None if its stride is not a whole,
    large enough number of doubles)."""
    frames = len(data.oMf)
    first = data.oMf[0].rotation
    if frames < 2 or first.dtype != np.float64:
        return None
    stride = data.oMf[1].rotation.ctypes.data - first.ctypes.data
    if stride < 12 * 8 or stride % 8:
        return None
    return np.lib.stride_tricks.as_strided(
        first.T.reshape(-1), shape=(frames, 12), strides=(stride, 8), writeable=False
    )


class FastStep:
    """`coopik.Controller.step`'s answer at ``(q, t)`` from one compiled kernel (numba).

    Built once from a controller (see `SUPPORTED`; anything else raises `UnsupportedStepError`).
    With ``closed-form`` the kernel solves eq. 15 by the range-space method, and only when
    ``H = J_C' Q^2 J_C + lambda^2 I`` and ``J_R H^-1 J_R'`` are well conditioned by a test
    never laxer than the reference's (so the reference takes that path too), and with its
    singularity options from the SVD of ``J_R`` (`_kernels.singular_closed_form`); with
    ``daqp-direct`` it assembles `assemble_qp`'s QP, with the compiled constraints' bounds and
    damper rows, in daqp's layout (`_kernels.daqp_problem`), tries last step's active set
    (`_kernels.active_set_first`, kept only on the QP's KKT conditions) and otherwise has daqp
    solve it; with ``hierarchy:null-space`` it writes each level's
    weighted rows (`_levels.secondary_levels`) and projects level by level
    (`_kernels.null_space`). A step the kernel declines, or whose QP is not optimal or
    violates a constraint, is the reference `coopik.Controller.step`.

    It copies the controller's tasks, weights, gains, damping and pairs when it is built:
    after changing any of them, build a new one.
    """

    def __init__(self, controller: ReferenceController) -> None:
        self.controller = controller
        system = self._system = controller.system
        self._data = system.data
        self._check(controller)
        self._independent = isinstance(controller.primary, IndependentTask)
        primary = controller.primary
        self._target = getattr(primary, "target", None)  # the relative task's
        # A PoseTrajectory is evaluated in the kernel; any other target here, every step.
        self._T, self._twist = np.eye(4), np.zeros(6)
        if type(self._target) is PoseTrajectory:
            trajectory = primary.target
            self._times = np.array(trajectory._times)
            self._poses_T = np.array([pose.homogeneous for pose in trajectory.poses])
            self._screws = np.array(trajectory._xi).reshape(-1, 6)
        else:
            self._times, self._poses_T = np.zeros(0), np.zeros((0, 4, 4))
            self._screws = np.zeros((0, 6))
        # Independent operation: both hands are hand-pose rows (the first two of `hands`).
        primary_hands = [primary.hand1, primary.hand2] if self._independent else []
        gains = [] if self._independent else [primary.position_gain, primary.orientation_gain]
        self._gains = np.array(gains, dtype=float)
        if self._gains.size and min(self._gains) < 0:
            raise ValueError(f"gains must be >= 0, got {self._gains.tolist()}")
        self._damping = float(controller.damping)
        self._ramp_in = controller.ramp_in
        n = system.nq
        proximity = controller.proximity
        link_frames = list(proximity._links) if proximity is not None else []
        self._frames = [int(f) for f in (*system.hand_ids, *link_frames)]
        self._moved = np.ascontiguousarray(system._moved_by[self._frames])
        self._P = np.zeros((len(self._frames), 4, 4))
        # pinocchio's frame placements read in place (`_placements`), or else copied from
        # held references into held views of P's rows (a third and a sixth cheaper than anew).
        self._frame_ids = np.array(self._frames, dtype=np.int64)
        self._placements = _placements(system)
        self._poses = (
            [(self._P[slot], self._data.oMf[f]) for slot, f in enumerate(self._frames)]
            if self._placements is None
            else []
        )
        self._lower, self._upper = system.lower.copy(), system.upper.copy()
        self._secondary = list(controller.secondary)
        self._posture_ref, self._posture = np.zeros(n), np.zeros(3)
        self._limits = np.zeros(8)
        self._obstacles = np.zeros(9)
        hands: list[list[float]] = []
        self._hand_targets = []
        self._python_tasks = [t for t in self._secondary if type(t) not in COMPILED_TASKS]
        self._python_rows = [0] * len(self._python_tasks)  # their row counts at the last step
        for task in primary_hands + self._secondary:
            if type(task) not in COMPILED_TASKS and task not in primary_hands:
                continue  # a Python task
            if isinstance(task, Posture):
                self._posture_ref = task._reference.copy()
                if self._posture_ref.shape != (n,):
                    raise ValueError(f"Posture reference has shape {self._posture_ref.shape}")
                self._posture[:] = [1.0, task.gain, task.weight]
            elif isinstance(task, JointLimitAvoidance):
                self._limits[:] = [*_weight(task.weight), 1.0, task.margin, task.gain, task.floor]
            elif isinstance(task, ObstacleAvoidance):
                self._obstacles[:] = [
                    *_weight(task.weight),
                    1.0,
                    task.activation_distance,
                    task.gain,
                    task.floor,
                    float(task.rows_kind == "point"),
                ]
            else:  # HandPose, by _check
                mask = [float(m) for m in task._mask]
                gains = [task.position_gain, task.orientation_gain]
                hands.append([task.weight, 0.0, 0.0, 0.0, task.hand - 1, *gains, *mask])
                self._hand_targets.append(task.target)
        self._hands = np.array(hands, dtype=float).reshape(-1, 13)
        # Per secondary task: (slot of `_info` holding its row count, or -1 with the fixed
        # count, or -2 with its index in `_python_tasks`)
        self._row_counts = [
            (-2, self._python_tasks.index(task))
            if type(task) not in COMPILED_TASKS
            else (0, 0)
            if isinstance(task, ObstacleAvoidance)
            else (1, 0)
            if isinstance(task, JointLimitAvoidance)
            else (-1, n if isinstance(task, Posture) else int(task._mask.sum()))
            for task in self._secondary
        ]
        self._hand_T = np.zeros((len(hands), 4, 4))
        self._hand_twist = np.zeros((len(hands), 6))
        self._hand_error = np.zeros(6)
        self._pairs_setup(proximity, link_frames)
        self._constraints_setup(controller.constraints)
        m = 12 if self._independent else 6  # the primary rows (`_kernels.assemble`)
        self._JR, self._xdot, self._error = np.zeros((m, n)), np.zeros(m), np.zeros(m)
        self._H, self._g = np.zeros((n, n)), np.zeros(n)
        # daqp's QP (`_kernels.daqp_problem`): its cost, and its rows (A, bupper, blower) in
        # daqp's layout: the bounds, the primary rows, a row per pair.
        self._daqp_P, self._daqp_f = np.zeros((n, n)), np.zeros(n)
        pairs = self._distance.size
        rows = n + m + pairs
        self._daqp_rows = (np.zeros((m + pairs, n)), np.full(rows, np.inf), np.full(rows, -np.inf))
        bounds = (self._daqp_rows[2][:n], self._daqp_rows[1][:n])  # daqp_problem writes them
        self._bounds_view = bounds if self._bounded else (np.full(n, -np.inf), np.full(n, np.inf))
        self._senses: dict[int, np.ndarray] = {}  # daqp's sense flags, by damper rows
        self._row_pair = np.zeros(pairs, dtype=np.int64)  # each damper row's pair
        # The working-set guess (`_kernels.active_set_first`): per bound, then per pair.
        self._guess = np.zeros(n + pairs, dtype=np.int64)
        self._info = np.zeros(3)  # rows of the obstacle and joint-limit tasks, closest pair
        self._reach = np.array([self._pair_reach(controller.constraints)])
        self._daqp = controller.solver if isinstance(controller.solver, DAQPDirect) else None
        if self._daqp is not None:  # `_kernels.DAQP_FIXED`
            self._daqp_fixed = (
                self._lower, self._upper, self._a_max, self._v_max, self._bound_params,
                self._bounded, self._moved, self._pair_frames, self._damper_params,
                np.array([self._daqp.penalty, self._daqp.eps]), self._daqp_P, self._daqp_f,
                *self._daqp_rows, self._row_pair, self._guess, *self._bounds_view,
            )  # fmt: skip
        self._singular = self._singular_params(controller.solver)
        self._hierarchy_setup(controller.solver, len(hands) - len(primary_hands))
        # The plain closed form, or daqp-direct: assembly and solve (or its first try) in one
        # kernel call.
        plain = self._singular is None and self._hierarchy is None and not self._python_tasks
        self._fused = plain and self._daqp is None
        self._fused_daqp = plain and self._daqp is not None
        self.active_set_steps = 0
        """Steps daqp-direct answered without calling daqp, on the last step's active set
        (`_kernels.active_set_first`)."""
        self._status, self._message = SolveStatus.SOLVED, ""  # of the kernel's last answer
        self._declined = ""  # why the kernel declined its last step
        # The kernel's fixed data and output buffers (`_kernels.FIXED`, `_kernels.OUT`).
        self._fixed = (
            self._moved, self._gains, self._lower, self._upper, self._posture_ref, self._posture,
            self._limits, self._obstacles, self._hands, self._times, self._poses_T, self._screws,
            self._cap_frame, self._caps, self._pairs, self._pair_frames, self._round,
            self._boxes, self._reach,
        )  # fmt: skip
        self._out = (
            self._distance, self._point_a, self._point_b, self._normal, self._H, self._g,
            self._JR, self._xdot, self._error, self._hand_error, self._info,
        )  # fmt: skip

    @staticmethod
    def _check(controller: ReferenceController) -> None:
        """Raise `UnsupportedStepError` naming the first part outside `SUPPORTED`."""
        primary = controller.primary
        full = isinstance(primary, IndependentTask) and all(
            type(h) is HandPose and h.position and h.orientation
            for h in (primary.hand1, primary.hand2)
        )
        if type(primary) is not RelativeTask and not full:
            raise UnsupportedStepError(f"primary task {type(primary).__name__}: {SUPPORTED}")
        kinds = [type(task) for task in controller.secondary]
        for kind in kinds:
            if kind in COMPILED_TASKS and kind is not HandPose and kinds.count(kind) > 1:
                raise UnsupportedStepError(f"two {kind.__name__} tasks: {SUPPORTED}")
        if ObstacleAvoidance in kinds and controller.proximity is None:
            raise ValueError("ObstacleAvoidance needs the step's pair readings (a Proximity)")
        if controller.proximity is not None and controller.proximity.geometry != "capsule":
            raise UnsupportedStepError(f"proximity geometry 'mesh': {SUPPORTED}")
        if controller.proximity is not None and controller.proximity.measured_exactly:
            exact = controller.proximity.measured_exactly
            raise UnsupportedStepError(f"pairs measured exactly ({', '.join(exact)}): {SUPPORTED}")
        solver = controller.solver
        constraints = [type(c) for c in controller.constraints]
        for kind in constraints:
            if kind not in COMPILED_CONSTRAINTS or constraints.count(kind) > 1:
                raise UnsupportedStepError(f"hard constraint {kind.__name__}: {SUPPORTED}")
        if CollisionDampers in constraints and controller.proximity is None:
            raise ValueError("CollisionDampers needs the step's pair readings (a Proximity)")
        _acceleration_limit(controller.constraints, controller.system)
        if isinstance(solver, HierarchySolver) and solver.method == "null-space":
            if constraints:  # the reference answers UNSUPPORTED once one of their rows is finite
                raise UnsupportedStepError(
                    f"hard constraint {constraints[0].__name__} with hierarchy:null-space, which "
                    f"ignores inequalities: {SUPPORTED}"
                )
            return
        if constraints and not isinstance(solver, DAQPDirect):
            raise UnsupportedStepError(f"hard constraints with a closed form: {SUPPORTED}")
        closed = isinstance(solver, ClosedForm) and not solver.ignore_inequalities
        if not (closed or isinstance(solver, DAQPDirect)):
            raise UnsupportedStepError(f"solver {getattr(solver, 'name', solver)!r}: {SUPPORTED}")

    def _pair_reach(self, constraints: Sequence[Constraint]) -> float:
        """The distance below which the step reads its pairs (`_kernels.sensor_pairs`): the
        obstacle task's activation distance and the dampers' influence distance; all pairs
        (inf) when a Python task may read them."""
        if self._python_tasks:
            return np.inf
        reach = -np.inf
        if self._obstacles[k.OBS_ON] != 0.0:
            reach = self._obstacles[k.OBS_ACTIVATION]
        for c in constraints:
            if isinstance(c, CollisionDampers):
                reach = max(reach, c.influence_distance)
        return float(reach)

    @staticmethod
    def _singular_params(solver: object) -> Array | None:
        """`_kernels.singular_closed_form`'s parameters for a ``closed-form`` with adaptive
        damping or the robust variant, else None."""
        if not isinstance(solver, ClosedForm) or not (solver.robust or solver.adaptive_damping):
            return None
        params = np.zeros(6)
        params[k.SR_ADAPTIVE], params[k.SR_REGION] = solver.adaptive_damping, solver.singular_region
        params[k.SR_ROBUST], params[k.SR_DAMPING] = float(solver.robust), solver.sr_damping
        params[k.SR_COMPENSATION] = float(solver.sr_compensation)
        params[k.SR_RANK_TOL] = solver.rank_tol
        return params

    def _hierarchy_setup(self, solver: object, hand_tasks: int) -> None:
        """For a ``hierarchy:null-space`` solver: each secondary task's kind, index and level
        (`_levels.secondary_levels`' task table; a level is 1 + the task's place in
        ``priority``, the level after them if unlisted), the rank cutoff and the buffers of
        `_levels.secondary_levels` and `_kernels.null_space`, sized for the compiled tasks'
        most rows (`hand_tasks` secondary hand poses of 6, the posture's and joint limits'
        one per joint, the obstacles' 3 or 1 per pair)."""
        self._hierarchy = solver if isinstance(solver, HierarchySolver) else None
        if self._hierarchy is None:
            return
        priority = self._hierarchy.priority
        self._level_of = {name: i + 1 for i, name in enumerate(priority)}
        self._levels = len(priority) + 1
        self._rcond = float(self._hierarchy.options.get("rcond", RCOND))
        n = self._system.nq
        kinds = {
            Posture: _levels.TASK_POSTURE,
            JointLimitAvoidance: _levels.TASK_LIMITS,
            ObstacleAvoidance: _levels.TASK_OBSTACLES,
        }
        hand, python, table = 2 if self._independent else 0, 0, []
        for task in self._secondary:
            level = self._level(task.name)
            if type(task) is HandPose:
                table.append((_levels.TASK_HAND, hand, level))
                hand += 1
            elif type(task) in kinds:
                table.append((kinds[type(task)], 0, level))
            else:  # a Python task: its rows' levels come with them, from their labels
                table.append((_levels.TASK_PYTHON, python, -1))
                python += 1
        self._tasks = np.array(table, dtype=np.int64).reshape(-1, 3)
        per_pair = 3 if self._obstacles[k.OBS_POINT] != 0.0 else 1
        self._compiled_rows = (
            6 * hand_tasks
            + n * int(self._posture[0] != 0.0)
            + n * int(self._limits[k.JL_ON] != 0.0)
            + per_pair * self._distance.size * int(self._obstacles[k.OBS_ON] != 0.0)
        )
        self._level_buffers(self._compiled_rows)
        self._level_fixed = (  # `_levels.FIXED`
            self._moved, self._lower, self._upper, self._posture_ref, self._posture,
            self._limits, self._obstacles, self._hands, self._pair_frames,
        )  # fmt: skip
        self._level_pairs = (self._distance, self._point_a, self._point_b, self._normal)
        self._no_python_rows = self._stack_python_rows([])
        self._dropped = np.zeros(self._levels + 1, dtype=np.int64)
        self._cutoffs = np.zeros(self._levels + 1)

    def _level(self, task: str) -> int:
        """The hierarchy level of the rows of task `task` (the part of a label before ``:``)."""
        return self._level_of.get(task, self._levels)

    def _level_buffers(self, rows: int) -> None:
        """The level rows' buffers ``A, b`` and their levels, for `rows` rows."""
        n = self._system.nq
        self._A, self._b = np.zeros((rows, n)), np.zeros(rows)
        self._row_level = np.zeros(rows, dtype=np.int64)

    def _stack_python_rows(self, rows: list[TaskRows]) -> tuple:
        """The Python tasks' `rows` as `_levels.secondary_levels` takes them (``python``):
        stacked, each row's level from its label, each task's first row."""
        n = self._system.nq
        J = np.vstack([np.zeros((0, n)), *(r.J for r in rows)])
        target = np.concatenate([np.zeros(0), *(r.target for r in rows)])
        weights = np.concatenate([np.zeros(0), *(r.weights for r in rows)])
        labels = [label.split(":", 1)[0] for r in rows for label in r.labels]
        levels = np.array([self._level(task) for task in labels], dtype=np.int64)
        start = np.cumsum([0, *(len(r.labels) for r in rows)], dtype=np.int64)
        as_float = (np.ascontiguousarray(a, dtype=float) for a in (J, target, weights))
        return (*as_float, levels, start)

    def _hierarchy_solve(
        self, inputs: tuple, factor: float, qdot_prev: Array | None
    ) -> tuple[Array, bool]:
        """The null-space hierarchy's answer (after `_kernels.assemble`, for ``J_R`` and the
        pair readings), at the previous command `qdot_prev` (for the Python tasks), its
        message naming the dropped directions as `coopik.solvers.hierarchy` does; declined
        when not finite or missing a primary row (the reference's verdict fails it)."""
        q, J, P, t, _T, _twist, hand_T, hand_twist = inputs
        python = self._no_python_rows
        if self._python_tasks:
            python = self._stack_python_rows(self._python_task_rows(t, qdot_prev))
            if self._A.shape[0] < self._compiled_rows + python[0].shape[0]:
                self._level_buffers(self._compiled_rows + python[0].shape[0])
        rows = _levels.secondary_levels(
            q, J, P, hand_T, hand_twist, self._level_fixed, self._level_pairs, self._tasks,
            python, factor, self._A, self._b, self._row_level,
        )  # fmt: skip
        x = k.null_space(
            self._JR, self._xdot, self._A[:rows], self._b[:rows], self._row_level[:rows],
            self._levels, self._damping, self._rcond, self._dropped, self._cutoffs,
        )  # fmt: skip
        self._message = "; ".join(
            f"level {level}: {count} directions with gain <= {self._cutoffs[level]:.1e} dropped"
            for level, count in enumerate(self._dropped.tolist())
            if count
        )
        self._declined = "the null-space hierarchy's answer is not finite or misses a primary row"
        ok = bool(np.isfinite(x).all()) and rows_met(self._JR, x, self._xdot, ROW_TOL)
        return x, ok

    def _constraints_setup(self, constraints: Sequence[Constraint]) -> None:
        """The kernel's bound parameters (`_kernels.joint_bounds`) and damper parameters, and
        the buffers they write."""
        system, n = self._system, self._system.nq
        self._bound_params = np.zeros(8)
        self._damper_params = np.zeros(4)
        for c in constraints:
            if isinstance(c, JointPositionLimits):
                rate = c.gain / c.dt
                self._bound_params[k.POS_ON : k.POS_BRAKING + 1] = [1.0, c.margin, rate, c.braking]
            elif isinstance(c, JointVelocityLimits):
                self._bound_params[k.VEL_ON : k.VEL_SCALE + 1] = [1.0, c.scale]
            elif isinstance(c, JointAccelerationLimits):
                self._bound_params[k.ACC_ON : k.ACC_STEP + 1] = [1.0, c.step_factor]
            else:  # CollisionDampers, by _check
                self._damper_params[:] = [1.0, c.influence_distance, c.safety_distance, c.xi]
        self._constrained = bool(constraints)
        self._bounded = any(self._bound_params[[k.POS_ON, k.VEL_ON, k.ACC_ON]] != 0.0)
        self._a_max = _acceleration_limit(constraints, system).copy()
        velocity = [c.velocity(system) for c in constraints if isinstance(c, JointVelocityLimits)]
        self._v_max = (velocity[0] if velocity else system.velocity_limit).copy()
        self._at_rest = np.zeros(n)

    def _pairs_setup(self, proximity, link_frames: list[int]) -> None:
        """The kernel's capsule, pair and obstacle arrays, in `Proximity.read`'s pair order."""
        self._caps = np.zeros((0, 7))
        self._cap_frame = np.zeros(0, dtype=np.int64)
        self._pairs = np.zeros((0, 3), dtype=np.int64)
        self._pair_frames = np.zeros((0, 2), dtype=np.int64)
        self._round = np.zeros((0, 7))
        self._boxes = np.zeros((0, 5, 3))
        self._pair_labels: tuple[str, ...] | None = None
        self._frame_a = self._frame_b = np.zeros(0, dtype=np.int64)
        if proximity is None:
            self._buffers(0)
            return
        self._pair_labels = proximity.labels
        sensors = proximity.sensors
        slot = {f: 2 + i for i, f in enumerate(link_frames)}
        self._cap_frame = np.array([slot[int(f)] for f in proximity._frames], dtype=np.int64)
        self._caps = np.array([[*s.a, *s.b, s.radius] for s in sensors], dtype=float).reshape(-1, 7)
        round_ = [o for o in proximity.obstacles.values() if not isinstance(o, Box)]
        boxes = [o for o in proximity.obstacles.values() if isinstance(o, Box)]
        self._round = np.array(
            [
                [*o.center, *o.center, o.radius]
                if isinstance(o, Sphere)
                else [*o.a, *o.b, o.radius]
                for o in round_
            ],
            dtype=float,
        ).reshape(-1, 7)
        self._boxes = np.array(
            [[*b.rotation, b.center, b.half_extents] for b in boxes], dtype=float
        ).reshape(-1, 5, 3)
        pairs = [
            (k.PAIR_ARMS, i, j) for i, j in zip(proximity._pair_i, proximity._pair_j, strict=True)
        ]
        S = len(sensors)
        pairs += [(k.PAIR_ROUND, s, o) for s in range(S) for o in range(len(round_))]
        pairs += [(k.PAIR_BOX, s, o) for s in range(S) for o in range(len(boxes))]
        self._pairs = np.array(pairs, dtype=np.int64).reshape(-1, 3)
        arm = self._pairs[:, 0] == k.PAIR_ARMS
        other = np.full(len(pairs), -1, dtype=np.int64)  # an obstacle's index is no sensor's
        other[arm] = self._cap_frame[self._pairs[arm, 2]]
        self._pair_frames = np.stack([self._cap_frame[self._pairs[:, 1]], other], axis=1)
        # Each pair's pinocchio frames, as `PairReadings` has them (for the Python tasks).
        frames = np.asarray(proximity._frames, dtype=np.int64)
        self._frame_a = frames[self._pairs[:, 1]]
        self._frame_b = np.full(len(pairs), -1, dtype=np.int64)
        self._frame_b[arm] = frames[self._pairs[arm, 2]]
        self._buffers(len(pairs))

    def _buffers(self, pairs: int) -> None:
        self._distance = np.zeros(pairs)
        self._point_a, self._point_b = np.zeros((pairs, 3)), np.zeros((pairs, 3))
        self._normal = np.zeros((pairs, 3))

    def _inputs(self, q: Array, t: float) -> tuple:
        """The kernel's per-step arguments: the kinematics pass at `q` and the targets at `t`."""
        self._system.update(q)
        if self._placements is not None:
            k.gather_poses(self._placements, self._frame_ids, self._P)
        else:
            for view, pose in self._poses:
                view[...] = pose.homogeneous
        T, twist = self._T, self._twist
        if self._target is not None and not self._times.size:
            T, twist = self._target(t)
            T, twist = np.asarray(T, dtype=float), np.asarray(twist, dtype=float)
        for i, target in enumerate(self._hand_targets):
            self._hand_T[i], self._hand_twist[i] = target(t)
        return q, self._data.J, self._P, float(t), T, twist, self._hand_T, self._hand_twist

    def _kernel_solve(
        self, q: Array, t: float, qdot_prev: Array | None = None
    ) -> tuple[Array, bool]:
        """``(qdot, ok)`` from the kernel (and daqp), the previous command `qdot_prev` (None:
        from rest); not ok: the kernel declines the step (`_declined` says why)."""
        inputs = self._inputs(q, t)
        factor = start_ramp(t, self._ramp_in)
        self._status, self._message = SolveStatus.SOLVED, ""
        if self._fused:
            self._declined = ILL_CONDITIONED
            return k.assemble_closed_form(*inputs, self._fixed, self._out, self._damping, factor)
        previous = self._at_rest if qdot_prev is None else qdot_prev  # the bounds' reference
        if self._fused_daqp:
            found = k.assemble_daqp(
                *inputs, self._fixed, self._out, factor, previous, self._damping, self._daqp_fixed
            )
            return self._daqp_solve(*found)
        k.assemble(*inputs, self._fixed, self._out)
        if self._hierarchy is not None:
            return self._hierarchy_solve(inputs, factor, qdot_prev)
        self._g *= factor  # g = J_C' Q^2 zdot is linear in the secondary targets
        if self._python_tasks:
            self._add_python_rows(t, factor, qdot_prev)
        if self._singular is not None:
            self._declined = "the singular closed form failed or gave a non-finite answer"
            return self._singular_solve()
        if self._daqp is None:
            self._declined = ILL_CONDITIONED
            return k.closed_form(self._H, self._g, self._JR, self._xdot, self._damping)
        found = k.daqp_problem(
            self._H, self._g, self._data.J, q, previous, self._damping, self._distance,
            self._point_a, self._point_b, self._normal, self._JR, self._xdot, self._daqp_fixed,
        )  # fmt: skip
        return self._daqp_solve(*found)

    def _daqp_solve(self, p: int, x: Array, free: bool) -> tuple[Array, bool]:
        """``daqp-direct``'s answer and its verdict, after `_kernels.daqp_problem` wrote the QP
        in daqp's layout (`p` damper rows) and tried last step's active set (`free`: its answer
        `x` is the QP's and passed the verdict)."""
        if free:
            self.active_set_steps += 1
            return x, True
        n, m = self._system.nq, self._JR.shape[0]
        P, f, A, bupper, blower = self._daqp_P, self._daqp_f, *self._daqp_rows
        nb = n if self._bounded else 0
        end = nb + m + p
        sense = self._senses.get(p)
        if sense is None:
            sense = self._senses[p] = daqp_sense(nb, m, p)
        rows = (A[: m + p], bupper[:end], blower[:end], sense)
        x, exitflag = self._daqp.solve_rows(P, f, rows, daqp_shape(m, n, p, self._bounded))
        ok = self._qp_verdict(x, exitflag, A[m : m + p], bupper[nb + m : end])
        if ok:  # the next step's guess
            k.active_set(x, A, bupper, blower, nb, m, p, self._row_pair, self._guess)
        return x, ok

    def _qp_verdict(self, x: Array, exitflag: int, G: Array, h: Array) -> bool:
        """Whether daqp's answer `x` is the step's (solved, the primary rows, the rows
        ``G x <= h`` and the joint bounds met); `_declined` says why not."""
        if exitflag <= 0:
            meaning = _DAQP_EXITFLAGS.get(exitflag, "unknown")
            self._declined = f"daqp exit flag {exitflag} ({meaning})"
        elif not rows_met(self._JR, x, self._xdot, ROW_TOL):
            self._declined = "daqp's answer misses the primary rows"
        elif self._constrained and not inequalities_met(x, G, h, *self._bounds_view, ROW_TOL):
            self._declined = "daqp's answer violates a hard constraint"
        else:
            return True
        return False

    def _python_task_rows(self, t: float, qdot_prev: Array | None) -> list[TaskRows]:
        """The Python tasks' rows at this step (the system already updated, the pair readings
        from the kernel's); their row counts into `_python_rows`."""
        pairs = None
        if self._pair_labels is not None:
            pairs = PairReadings(
                self._pair_labels, self._distance.copy(), self._point_a.copy(),
                self._point_b.copy(), self._normal.copy(), self._frame_a, self._frame_b,
            )  # fmt: skip
        state = StepState(t, self._system, pairs, qdot_prev)
        rows = [task.rows(state) for task in self._python_tasks]
        self._python_rows = [len(r.labels) for r in rows]
        return rows

    def _add_python_rows(self, t: float, factor: float, qdot_prev: Array | None) -> None:
        """The Python tasks' rows at this step, scaled by the start ramp, into
        ``H += (W J)' W J`` and ``g += (W J)' W z``."""
        for rows in self._python_task_rows(t, qdot_prev):
            WJ = rows.weights[:, None] * rows.J
            self._H += WJ.T @ WJ
            self._g += WJ.T @ (rows.weights * rows.target * factor)

    def _singular_solve(self) -> tuple[Array, bool]:
        """``closed-form`` with adaptive damping or the robust variant, from the assembled
        normal equations (`_kernels.singular_closed_form`); a DAMPED answer says why, as the
        reference does (without its note on the secondary gains)."""
        x, code, sigma_min, lam = k.singular_closed_form(
            self._H, self._g, self._JR, self._xdot, self._damping, self._singular
        )
        if code == 1:
            region = self._singular[k.SR_REGION]
            self._status = SolveStatus.DAMPED
            self._message = (
                f"J_R near a kinematic singularity: sigma_min = {sigma_min:.3e} < "
                f"singular_region {region:.1e}; primary task in damped least squares "
                f"(lambda = {lam:.3e})"
            )
        return x, code >= 0 and bool(np.isfinite(x).all())

    def warm_up(self, q: Array, qdot_prev: Array | None = None) -> None:
        """One step at ``(q, 0)``, then each kernel that only a daqp call leads to (the
        verdict, `_kernels.active_set`) on the step's own buffers, all discarded: numba loads
        compiled code at a function's first call with new argument types (about 3 ms each
        here), which would otherwise fall on the first step that needs daqp."""
        self.step(q, 0.0, qdot_prev)
        if self._daqp is None:
            return
        n, m = self._system.nq, self._JR.shape[0]
        A, bupper, blower = self._daqp_rows
        x = np.zeros(n)
        self._qp_verdict(x, 1, A[m:m], bupper[n:n])
        k.active_set(x, A, bupper, blower, 0, m, 0, self._row_pair, self._guess.copy())
        self._declined = ""

    def solve(self, q: Array, t: float, qdot_prev: Array | None = None) -> tuple[Array, bool]:
        """``(qdot, usable)`` at ``(q, t, qdot_prev)``: the lean step, for loops that need no
        record (the reference's answer and its `Solution.ok` when the kernel declines)."""
        q = np.asarray(q, dtype=float)
        qdot, ok = self._kernel_solve(q, t, qdot_prev)
        if ok:
            return qdot, True
        outcome = self.controller.outcome(q, t, qdot_prev)
        return outcome.qdot, outcome.ok

    def qdot(self, q: Array, t: float, qdot_prev: Array | None = None) -> Array:
        """The step's joint velocities at ``(q, t, qdot_prev)`` (the reference's when the
        kernel declines)."""
        return self.solve(q, t, qdot_prev)[0]

    def step(self, q: Array, t: float, qdot_prev: Array | None = None) -> StepOutcome:
        """One step at ``(q, t)``, as a run records it; the reference's own outcome (with its
        `TaskProblem`, at the previous command `qdot_prev`) when the kernel declines. Does not
        integrate."""
        start = time.perf_counter()
        q = np.asarray(q, dtype=float)
        qdot, ok = self._kernel_solve(q, t, qdot_prev)
        if not ok:
            outcome = self.controller.outcome(q, t, qdot_prev)
            return outcome._replace(seconds=time.perf_counter() - start, declined=self._declined)
        return StepOutcome(
            qdot=qdot,
            status=self._status,
            message=self._message,
            error=self._error.copy(),
            min_distance=float(self._info[2]),
            rows=self._rows(),
            relaxation=0.0,
            seconds=time.perf_counter() - start,
            compiled=True,
        )

    @property
    def pairs_read(self) -> int:
        """How many pairs the last step read exactly (`_kernels.sensor_pairs`: the others were
        out of every row's reach)."""
        return int(np.count_nonzero(~np.isnan(self._normal[:, 0])))

    def _rows(self) -> tuple[int, ...]:
        """Each secondary task's number of rows at the last assembly (as `Record.active_rows`)."""
        info = self._info.tolist()
        return tuple(
            self._python_rows[count] if slot == -2 else count if slot < 0 else int(info[slot])
            for slot, count in self._row_counts
        )
