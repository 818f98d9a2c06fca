"""`FastStep`: a `Controller`'s step in one compiled kernel, falling back to the reference.

The reference step (`Controller.step`) builds `TaskRows`, a validated `TaskProblem` and a
`Solution` out of dozens of small numpy calls; at 14 joints their overhead, not their
arithmetic, is the step's time. `FastStep` reads the same pinocchio pass and evaluates the same
targets, then hands everything to one numba kernel (`coopik.fast._kernels`) that computes the
pair distances, every task's rows, their normal equations and the solve. Whenever the kernel's
preconditions fail it says so and the step is the reference's own, so the answer is always the
reference's: to round-off (1e-9 rad/s is what the tests ask along whole runs).
"""

from __future__ import annotations

import time

import numpy as np

from ..controller import Controller, StepOutcome
from ..geometry import Box, Sphere
from ..problem import SolveStatus
from ..solvers._common import QP_PRIMARY_TOL
from ..solvers.closed_form import ClosedForm
from ..solvers.direct import DAQPDirect
from ..tasks.avoidance import JointLimitAvoidance, ObstacleAvoidance
from ..tasks.base import Ramp, Weight
from ..tasks.pose import HandPose, RelativeTask
from ..tasks.posture import Posture
from ..trajectory import PoseTrajectory
from . import _kernels as k

Array = np.ndarray

SUPPORTED = (
    "primary task RelativeTask; secondary tasks Posture, JointLimitAvoidance and "
    "ObstacleAvoidance (at most one of each) and HandPose; no hard constraints; solver "
    "closed-form (without adaptive_damping or robust) or daqp-direct"
)
"""What `FastStep` compiles; anything else is refused with `UnsupportedStepError`."""


class UnsupportedStepError(ValueError):
    """The controller has a part the fast step does not compile (see `SUPPORTED`)."""


def _weight(weight: Weight) -> list[float]:
    """The kernel's weight fields (`_kernels.WEIGHT` .. `IS_RAMP`)."""
    if isinstance(weight, Ramp):
        return [weight.weight, weight.start, weight.full, 1.0]
    return [float(weight), 0.0, 0.0, 0.0]


class FastStep:
    """`Controller.step`'s answer at ``(q, t)`` from one compiled kernel (numba).

    Built once from a controller (see `SUPPORTED`; anything else raises `UnsupportedStepError`).
    With ``closed-form`` the kernel solves eq. 15 by the range-space method, and only when
    ``H = J_C' Q^2 J_C + lambda^2 I`` and ``J_R H^-1 J_R'`` are well conditioned by a test
    never laxer than the reference's (so the reference takes that path too); with
    ``daqp-direct`` it assembles `assemble_qp`'s QP and daqp solves it. A step the kernel
    declines, or whose QP is not optimal, is the reference `Controller.step`.

    It copies the controller's tasks, weights, gains, damping and pairs when it is built:
    after changing any of them, build a new one.
    """

    def __init__(self, controller: Controller) -> None:
        self.controller = controller
        system = self._system = controller.system
        self._data = system.data
        self._check(controller)
        primary: RelativeTask = controller.primary  # type: ignore[assignment]
        self._target = primary.target
        # A PoseTrajectory is evaluated in the kernel; any other target here, every step.
        self._T, self._twist = np.eye(4), np.zeros(6)
        if type(primary.target) is PoseTrajectory:
            trajectory = primary.target
            self._times = np.array(trajectory._times)
            self._poses_T = np.array([pose.homogeneous for pose in trajectory.poses])
            self._screws = np.array(trajectory._xi).reshape(-1, 6)
        else:
            self._times, self._poses_T = np.zeros(0), np.zeros((0, 4, 4))
            self._screws = np.zeros((0, 6))
        self._gains = np.array([primary.position_gain, primary.orientation_gain], dtype=float)
        if min(self._gains) < 0:
            raise ValueError(f"gains must be >= 0, got {self._gains.tolist()}")
        self._damping = float(controller.damping)
        n = system.nq
        proximity = controller.proximity
        link_frames = list(proximity._links) if proximity is not None else []
        self._frames = [int(f) for f in (*system.hand_ids, *link_frames)]
        self._moved = np.ascontiguousarray(system._moved_by[self._frames])
        self._P = np.zeros((len(self._frames), 4, 4))
        # References into data.oMf, kept: reading a held one costs a third of indexing anew.
        self._poses = [self._data.oMf[f] for f in self._frames]
        self._lower, self._upper = system.lower.copy(), system.upper.copy()
        self._secondary = list(controller.secondary)
        self._posture_ref, self._posture = np.zeros(n), np.zeros(3)
        self._limits = np.zeros(8)
        self._obstacles = np.zeros(9)
        hands: list[list[float]] = []
        self._hand_targets = []
        for task in self._secondary:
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
        # Per secondary task: (slot of `_info` holding its row count, or -1, and the fixed count)
        self._row_counts = [
            (0, 0)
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
        self._JR, self._xdot, self._error = np.zeros((6, n)), np.zeros(6), np.zeros(6)
        self._H, self._g = np.zeros((n, n)), np.zeros(n)
        self._info = np.zeros(2)  # rows of the obstacle and joint-limit tasks
        self._daqp = controller.solver if isinstance(controller.solver, DAQPDirect) else None
        # The kernel's fixed data and output buffers (`_kernels.FIXED`, `_kernels.OUT`).
        self._fixed = (
            self._moved, self._gains, self._lower, self._upper, self._posture_ref, self._posture,
            self._limits, self._obstacles, self._hands, self._times, self._poses_T, self._screws,
            self._cap_frame, self._caps, self._pairs, self._pair_frames, self._round,
            self._boxes,
        )  # fmt: skip
        self._out = (
            self._distance, self._point_a, self._point_b, self._normal, self._H, self._g,
            self._JR, self._xdot, self._error, self._hand_error, self._info,
        )  # fmt: skip

    @staticmethod
    def _check(controller: Controller) -> None:
        """Raise `UnsupportedStepError` naming the first part outside `SUPPORTED`."""
        if type(controller.primary) is not RelativeTask:
            raise UnsupportedStepError(
                f"primary task {type(controller.primary).__name__}: {SUPPORTED}"
            )
        kinds = [type(task) for task in controller.secondary]
        for kind in kinds:
            if kind not in (Posture, JointLimitAvoidance, ObstacleAvoidance, HandPose):
                raise UnsupportedStepError(f"secondary task {kind.__name__}: {SUPPORTED}")
            if kind is not HandPose and kinds.count(kind) > 1:
                raise UnsupportedStepError(f"two {kind.__name__} tasks: {SUPPORTED}")
        if ObstacleAvoidance in kinds and controller.proximity is None:
            raise ValueError("ObstacleAvoidance needs the step's pair readings (a Proximity)")
        if controller.proximity is not None and controller.proximity.geometry != "capsule":
            raise UnsupportedStepError(f"proximity geometry 'mesh': {SUPPORTED}")
        if controller.constraints:
            raise UnsupportedStepError(f"hard constraints: {SUPPORTED}")
        solver = controller.solver
        plain = isinstance(solver, ClosedForm) and not (
            solver.robust or solver.adaptive_damping or solver.ignore_inequalities
        )
        if not (plain or isinstance(solver, DAQPDirect)):
            raise UnsupportedStepError(f"solver {getattr(solver, 'name', solver)!r}: {SUPPORTED}")

    def _pairs_setup(self, proximity, link_frames: list[int]) -> None:
        """The kernel's capsule, pair and obstacle arrays, in `Proximity.read`'s pair order."""
        self._caps = np.zeros((0, 7))
        self._cap_frame = np.zeros(0, dtype=np.int64)
        self._pairs = np.zeros((0, 3), dtype=np.int64)
        self._pair_frames = np.zeros((0, 2), dtype=np.int64)
        self._round = np.zeros((0, 7))
        self._boxes = np.zeros((0, 5, 3))
        if proximity is None:
            self._buffers(0)
            return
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
            (k.PAIR_ARMS, i, j) for i, j in zip(proximity._arm_i, proximity._arm_j, strict=True)
        ]
        S = len(sensors)
        pairs += [(k.PAIR_ROUND, s, o) for s in range(S) for o in range(len(round_))]
        pairs += [(k.PAIR_BOX, s, o) for s in range(S) for o in range(len(boxes))]
        self._pairs = np.array(pairs, dtype=np.int64).reshape(-1, 3)
        other = np.where(self._pairs[:, 0] == k.PAIR_ARMS, self._cap_frame[self._pairs[:, 2]], -1)
        self._pair_frames = np.stack([self._cap_frame[self._pairs[:, 1]], other], axis=1)
        self._buffers(len(pairs))

    def _buffers(self, pairs: int) -> None:
        self._distance = np.zeros(pairs)
        self._point_a, self._point_b = np.zeros((pairs, 3)), np.zeros((pairs, 3))
        self._normal = np.zeros((pairs, 3))

    def _inputs(self, q: Array, t: float) -> tuple:
        """The kernel's per-step arguments: the kinematics pass at `q` and the targets at `t`."""
        self._system.update(q)
        P = self._P
        for slot, pose in enumerate(self._poses):
            P[slot] = pose.homogeneous
        T, twist = self._T, self._twist
        if not self._times.size:
            T, twist = self._target(t)
            T, twist = np.asarray(T, dtype=float), np.asarray(twist, dtype=float)
        for i, target in enumerate(self._hand_targets):
            self._hand_T[i], self._hand_twist[i] = target(t)
        return q, self._data.J, P, float(t), T, twist, self._hand_T, self._hand_twist

    def _kernel_solve(self, q: Array, t: float) -> tuple[Array, bool]:
        """``(qdot, ok)`` from the kernel (and daqp); not ok: the kernel declines the step."""
        inputs = self._inputs(q, t)
        if self._daqp is None:
            return k.assemble_closed_form(*inputs, self._fixed, self._out, self._damping)
        k.assemble(*inputs, self._fixed, self._out)
        solver = self._daqp
        P, f = k.qp_data(
            self._H, self._g, self._JR, self._xdot, self._damping, solver.penalty, solver.eps
        )
        x, exitflag = solver.solve_equality(P, f, self._JR, self._xdot)
        return x, exitflag > 0 and k.meets_primary(self._JR, x, self._xdot, QP_PRIMARY_TOL)

    def solve(self, q: Array, t: float) -> tuple[Array, bool]:
        """``(qdot, usable)`` at ``(q, t)``: the lean step, for loops that need no record
        (the reference's answer and its `Solution.ok` when the kernel declines)."""
        q = np.asarray(q, dtype=float)
        qdot, ok = self._kernel_solve(q, t)
        if ok:
            return qdot, True
        solution = self.controller.step(q, t).solution
        return solution.qdot, solution.ok

    def qdot(self, q: Array, t: float) -> Array:
        """The step's joint velocities at ``(q, t)`` (the reference's when the kernel declines)."""
        return self.solve(q, t)[0]

    def step(self, q: Array, t: float) -> StepOutcome:
        """One step at ``(q, t)``, as a run records it; the reference's own outcome (with its
        `TaskProblem`) when the kernel declines. Does not integrate."""
        start = time.perf_counter()
        q = np.asarray(q, dtype=float)
        qdot, ok = self._kernel_solve(q, t)
        if not ok:
            outcome = self.controller.outcome(q, t)
            return outcome._replace(seconds=time.perf_counter() - start)
        min_distance = float(self._distance.min()) if self._distance.size else np.inf
        return StepOutcome(
            qdot=qdot,
            status=SolveStatus.SOLVED,
            message="",
            error=self._error.copy(),
            min_distance=min_distance,
            rows=self._rows(),
            relaxation=0.0,
            seconds=time.perf_counter() - start,
        )

    def _rows(self) -> tuple[int, ...]:
        """Each secondary task's number of rows at the last assembly (as `Record.active_rows`)."""
        info = self._info.tolist()
        return tuple(count if slot < 0 else int(info[slot]) for slot, count in self._row_counts)
