"""coopik against pink (pin-pink) on three dual-arm relative-pose problems, timed step by step.

    pip install -e ".[peers]"     # pin-pink, an optional dependency of this benchmark only
    python benchmarks/peers.py [--problem panda-ready | ur5-hold | panda-reach] [--rounds 10]
                               [--duration S] [--profile] [--velocity-limit] [--pink-equality]
                               [--coopik-gain 10]

Each problem is one function (`panda_ready`, `ur5_hold`, `panda_reach`) returning a `Problem`:
the model, start, targets, ``dt`` and each library's tasks and limits; everything else (the
runners, the static check, the interleaved timing, the report) is shared.

The problem ``panda-ready`` (the default), as close as the two libraries let it be:
    - the model: two Pandas (`coopik.DualArm.from_arms`, names prefixed ``arm1_`` / ``arm2_``),
      arm 2's base 1 m along x, turned by pi about z, facing arm 1. pink is handed
      ``system.model``, so both libraries run pinocchio on the very same model;
    - the start: the Panda "ready" pose for both arms, with arm 1's wrist (joint 7) at 2.65 rad,
      0.25 rad from its upper limit, so the joint limits are in play from the first step;
    - the main task: hand 2's pose in hand 1's frame, ``T_{h1<-h2}`` (coopik's `relative_pose`;
      pink's ``RelativeFrameTask(frame=hand 2, root=hand 1)``, whose target is
      ``transform_target_to_root``: the same convention), following one `PoseTrajectory` from
      the start relative pose to one shifted by (3, -2, 4) cm and turned by 0.30 rad (in hand 1's
      frame) over 2 s, back over 2 s, then held for 0.5 s;
    - a small posture regularisation towards the start, and the joint position limits;
    - ``dt = 0.01``, explicit Euler ``q += qdot dt`` for both, each library integrating its own
      ``q`` with its own ``qdot``.

Timed per step, each in one call of `time.perf_counter` brackets:
    - pink: ``configuration.update(q)`` (pinocchio's `computeJointJacobians` and
      `updateFramePlacements`, the same pass as `DualArm.update`), evaluating the trajectory and
      ``set_target``, then ``pink.solve_ik(..., solver="daqp" | "proxqp")`` (qpsolvers, a new
      solver workspace every step);
    - coopik: ``Controller.step(q, t)`` (kinematics, task rows, assembly, solve; it evaluates the
      trajectory too) with ``RelativeTask`` and the problem's tasks (here ``Posture`` +
      ``JointLimitAvoidance``) and constraints (here none), solvers
      ``closed-form`` (the paper's weighted eq. 15) and ``daqp-direct`` (a daqp model kept and
      warm-started across steps);
    - coopik fast (``closed-form/fast``, ``daqp-direct/fast``): the same controllers through
      `coopik.fast.FastStep.solve` (``qdot`` and whether it is usable, like the runners
      above): the kinematics pass, then one numba kernel for the trajectory, the rows, the
      normal equations and the closed-form solve (or daqp's after it), the reference step only
      for a step the kernel declines (none in any of the three problems: the report's
      "compiled steps" lines count them in one untimed `Controller.run`). Its kernels are
      compiled (or loaded from numba's cache) before the timed runs.
The six runs (eight with ``--pink-equality``) advance together, one step of each in turn, the
order rotated every step, so the machine's noise falls on all of them alike. Each step then
starts with caches the other runners have filled, as in a loop that does other work between
steps; ``--block N`` lets each runner take N steps in turn (the order rotated every block), so
that all but the first of each block run warm, as in a loop that does nothing else. The
trajectory is run `--rounds` times (fresh runners each round) to gather samples; medians are
printed.

What differs between the two libraries' problems (they pose them differently; none of this
changes which model, start, target or step they run):
    - main task: pink minimises it as a weighted cost ``||J dq + alpha e||^2`` next to the
      posture cost; coopik holds it exactly, as an equality (``J_R qdot = xdot_R``), the posture
      and joint-limit rows living in its null space. With ``--pink-equality`` pink is also run
      with the relative task passed as ``constraints=[...]`` (a hard equality in its QP).
    - joint limits: pink's ``ConfigurationLimit`` is a hard QP inequality (per step
      ``dq <= 0.5 (q_max - q)`` and likewise below); coopik's ``JointLimitAvoidance`` is a
      soft weighted task (rows only for joints within 0.3 rad of a limit, paper eq. 11), which
      can let a joint pass its limit if the main task demands it. pink's ``VelocityLimit`` is
      left out by default, as coopik's runners have none here (``--velocity-limit`` adds it).
    - feedback: pink's task gain is per step and dead-beat (``alpha = 1``, its default): each
      step aims at the target's pose at ``t + dt``. coopik commands the target's feed-forward
      twist plus ``K e`` with ``K = 10 /s`` on the error at ``t`` (so ``K dt = 0.1``;
      ``--coopik-gain`` changes it). Both track the moving target; neither is the other's
      control law, and that, not the solvers, sets their tracking errors.
    - posture: pink ``PostureTask(cost=0.01, gain=0.01)`` (per step, i.e. ``1 /s``), relative
      costs 1 m^-1 and 1 rad^-1; coopik ``Posture(weight=0.01, gain=1 /s)``.
    - QP regularisation: pink adds ``1e-12 I`` to its Hessian (its default ``damping``);
      coopik's closed form is undamped; daqp-direct adds a floor of 1e-13 (relative) to its
      Hessian's diagonal and a penalty on the equality's residual, which is zero on the
      feasible set.
    - solver state: pink goes through ``qpsolvers.solve_problem``, which sets a new solver up
      every step (cold start); coopik's daqp-direct keeps its daqp model and warm-starts.

Both libraries first run the static target (the shifted pose held from t = 0) untimed, and both
errors must go to ~0 there: that checks that pink's relative task has the convention and target
of coopik's. Errors are measured the same way for both: ``coopik.tasks.pose_error`` of the
target at ``t`` against the relative pose at the state reached at ``t``. The report also gives
each runner's peak ``|qdot_i| / v_max_i`` (``v_max``: the URDF's velocity limits).

The problem ``ur5-hold``: hand 1 holds still while hand 2 circles it, at 500 Hz.
    - the model: two UR5s from example-robot-data (``coopik.Arm("example-robot-data:ur5")``,
      hand frame ``tool0``), arm 2's base 0.9 m along x, turned by pi about z, as in
      ``configs/scenarios/ur5_pair.yaml``; ``nq = 12``. pink is handed ``system.model``;
    - the start: that scenario's start (arm 1 leaning over arm 2);
    - the main task: the relative pose as above. Its target: hand 2's origin once round a 4 cm
      circle in hand 2's x-y plane through 8 waypoints 0.25 s apart, hand 2 tilting by up to
      0.1 rad about its x axis (`PoseTrajectory`: each segment quintic, so each waypoint is
      reached at rest), over 2 s; held for 0.5 s;
    - hand 1 holds its start (world) pose, a weighted task in both: coopik
      ``HandPose(1, weight=0.1, gains 10 /s)`` as a secondary task; pink
      ``FrameTask(hand 1, position_cost=0.1, orientation_cost=0.1, gain=1)``. With the relative
      task that is 12 rows on 12 joints, weighed against the posture task (as above): hand 1
      gives way by up to 13 mm and 8.5 mrad, alike in both libraries (the report's "hand 1 off
      the pose it holds");
    - joint velocity limits at 0.25 of the URDF's (0.79-0.80 rad/s), hard in both where they
      exist: pink ``VelocityLimit(model, 0.25 v_max)`` (rows ``|dq| <= 0.25 v_max dt``);
      coopik's daqp-direct ``JointVelocityLimits(0.25)`` (bounds on ``qdot``). coopik's
      closed form refuses hard constraints, so its runners solve this problem **without** the
      limit (their peak speed, above 0.25, says by how much they pass it); compare pink with
      coopik's daqp-direct runners for the constrained problem. Both bind: the circle asks for
      more than 0.25 of the limit. No position limits (the UR5's are +-2 pi, never near);
    - ``dt = 0.002``, a UR controller's period.
  What differs beyond panda-ready's list: hand 1's task is a cost in both, but pink's error is
  in the hand's frame and coopik's in world axes (the same cost with equal costs on all axes);
  pink's gain is dead-beat per step, coopik's 10 /s; pink's velocity limits are inequality rows
  ``G dq <= h``, coopik's bounds. The static check's goal: the start times a (2, 1, -1) cm
  shift and a 0.12 rad turn.

The problem ``panda-reach``: a longer reach with a large turn, joint limits hard.
    - the model: panda-ready's two Pandas;
    - the start: arm 1 ``[0.3, -0.3, 0.2, -1.9, 0.1, 1.9, 2.75]`` (elbow less bent than
      ready's -2.356), arm 2 ``[-0.2, 0.1, -0.3, -2.5, -0.1, 2.4, -2.75]`` (more bent); both
      wrists (joint 7) 0.15 rad from a limit, arm 1's upper, arm 2's lower;
    - the main task: the relative pose. Its target: to the start times a (5, 4, -5) cm shift
      and a 1 rad turn about hand 2's -z over 3 s, to (0, 6, 0) cm and 0.5 rad over 2 s, back
      to the start over 2 s; held for 0.5 s (1,500 steps). The turn drives both wrists into
      their limits;
    - the posture task as above; joint position limits: pink ``ConfigurationLimit`` (its
      default gain 0.5: ``dq <= 0.5 (q_max - q)`` and likewise below); coopik's daqp-direct
      ``JointPositionLimits(dt, margin=0, gain=0.5)``, the same bounds. Both hold the wrists at
      their limits (min margin 0). coopik's closed form cannot take them: its runners carry
      ``JointLimitAvoidance`` (soft, as in panda-ready; rows within 0.3 rad of a limit), which
      keeps the wrists from nearing their limits beyond where they start (min margin about
      0.15 rad) by turning the other joints more;
    - ``dt = 0.005``.
  What differs beyond panda-ready's list: pink runs ``solve_ik`` with ``safety_break=False``
  (in every problem; only this one reaches a limit). daqp meets the bounds to its tolerance, so
  a wrist held at its limit ends up to 1e-5 rad past it, which pink's default check refuses
  (``NotWithinConfigurationLimits``) though ``ConfigurationLimit`` then steers it back; its
  warning for each such joint is filtered out (the table's min margin, -0.000, shows them).
  The static check's goal: the start times a (2, -2, 2) cm shift and a 0.3 rad turn about z.
"""

from __future__ import annotations

import argparse
import cProfile
import io
import logging
import os
import platform
import pstats
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from importlib.metadata import version

import numpy as np
import pinocchio as pin

import coopik
from coopik.tasks import constant_target, pose_error
from coopik.threads import one_blas_thread
from coopik.timing import PHASES, step_breakdown

try:
    import pink
    from pink.limits import ConfigurationLimit, VelocityLimit
    from pink.tasks import FrameTask, PostureTask, RelativeFrameTask
except ImportError as exc:  # pragma: no cover - the optional dependency is missing
    raise SystemExit('benchmarks/peers.py needs pin-pink: pip install -e ".[peers]"') from exc

READY = np.array([0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785])
SHIFT = coopik.pose_from([0.03, -0.02, 0.04], axis_angle=[0.1, 0.1, 0.26])  # 0.296 rad
RELATIVE_GAIN = 10.0  # coopik's K on the relative pose error (1/s)
POSTURE_WEIGHT = 1e-2
POSTURE_GAIN = 1.0  # 1/s
HAND_WEIGHT = 0.1  # ur5-hold: hand 1's absolute pose, pink's cost and coopik's weight
HAND_GAIN = 10.0  # ur5-hold: coopik's K on hand 1's pose error (1/s)
VELOCITY_SCALE = 0.25  # ur5-hold: the fraction of the URDF's joint velocity limits allowed
UR5 = "example-robot-data:ur5"
UR5_START = np.array(
    [0.264, -1.025, 1.483, -1.245, -1.096, -1.623, 0.49, -1.494, 0.637, -0.444, -0.799, 0.543]
)  # configs/scenarios/ur5_pair.yaml's start
PANDA_REACH_START = np.array(
    [0.3, -0.3, 0.2, -1.9, 0.1, 1.9, 2.75, -0.2, 0.1, -0.3, -2.5, -0.1, 2.4, -2.75]
)
PINK_SOLVERS = ("daqp", "proxqp")
COOPIK_SOLVERS = ("closed-form", "daqp-direct")
COOPIK_RUNNERS = ("closed-form", "daqp-direct", "closed-form/fast", "daqp-direct/fast")
"""coopik's runners: each solver through the reference step and through the compiled one."""

Array = np.ndarray
Target = Callable[[float], tuple[Array, Array]]


@dataclass(frozen=True, eq=False)
class Problem:
    """One problem of the comparison: what every runner, the static check and the report read.

    Built by one function per problem (`PROBLEMS`). The callables build fresh task objects for
    each runner (pink's tasks and coopik's hold their targets).
    """

    model: str
    """The model's name in the report, e.g. ``two Pandas``."""
    make_system: Callable[[], coopik.DualArm]
    """Builds the model (once for the runners, once for the probe that measures errors)."""
    q0: Array
    dt: float
    duration: float
    """The default seconds per pass over the moving target."""
    moving: Callable[[Array], coopik.PoseTrajectory]
    """The start relative pose -> the moving relative target."""
    shift: Array
    """The static check's goal: the start relative pose times `shift`, held from t = 0."""
    pink_tasks: Callable[[coopik.DualArm], list]
    """pink's tasks besides the relative one."""
    pink_limits: Callable[[coopik.DualArm], list]
    """pink's limits (``--velocity-limit`` adds a `VelocityLimit` if none is there)."""
    coopik_parts: Callable[[coopik.DualArm, str], tuple[list, list]]
    """coopik's secondary tasks and hard constraints for a solver name."""
    held: Array | None = None
    """The world pose a task holds hand 1 at (ur5-hold), reported per runner; None: none."""


def two_pandas() -> coopik.DualArm:
    """Two Pandas 1 m apart, arm 2 turned by pi about z to face arm 1."""
    base = np.eye(4)
    base[:3, :3] = np.diag([-1.0, -1.0, 1.0])
    base[:3, 3] = [1.0, 0.0, 0.0]
    return coopik.DualArm.from_arms(coopik.Arm("panda"), coopik.Arm("panda", base=base))


def two_ur5s() -> coopik.DualArm:
    """Two UR5s (example-robot-data) 0.9 m apart, arm 2 turned by pi about z, as in
    ``configs/scenarios/ur5_pair.yaml``."""
    base = coopik.pose_from([0.9, 0.0, 0.0], rpy=[0.0, 0.0, np.pi])
    return coopik.DualArm.from_arms(coopik.Arm(UR5), coopik.Arm(UR5, base=base))


def start_configuration() -> Array:
    """Both arms in the ready pose, arm 1's wrist 0.25 rad from its upper limit."""
    q = np.concatenate([READY, READY])
    q[6] = 2.65
    return q


def moving_target(T0: Array) -> coopik.PoseTrajectory:
    """Start pose -> shifted pose (2 s) -> start pose (2 s); held after 4 s."""
    return coopik.PoseTrajectory([T0, T0 @ SHIFT, T0], [0.0, 2.0, 4.0])


def circle_target(T0: Array) -> coopik.PoseTrajectory:
    """ur5-hold: hand 2's origin once round a 4 cm circle in hand 2's x-y plane (8 waypoints,
    0.25 s apart, each reached at rest), hand 2 tilting by up to 0.1 rad about its x axis;
    held after 2 s."""
    angles = np.linspace(0.0, 2.0 * np.pi, 9)
    poses = [
        T0
        @ coopik.pose_from(
            [0.04 * (np.cos(a) - 1.0), 0.04 * np.sin(a), 0.0], axis_angle=[0.1 * np.sin(a), 0, 0]
        )
        for a in angles
    ]
    return coopik.PoseTrajectory(poses, 0.25 * np.arange(9))


def reach_target(T0: Array) -> coopik.PoseTrajectory:
    """panda-reach: 8 cm away and turned by 1 rad about hand 2's -z (3 s), to a 6 cm shift and
    a 0.5 rad turn (2 s), to the start (2 s); held after 7 s."""
    far = T0 @ coopik.pose_from([0.05, 0.04, -0.05], axis_angle=[0.0, 0.0, -1.0])
    half = T0 @ coopik.pose_from([0.0, 0.06, 0.0], axis_angle=[0.0, 0.0, -0.5])
    return coopik.PoseTrajectory([T0, far, half, T0], [0.0, 3.0, 5.0, 7.0])


def pink_posture(q0: Array, dt: float) -> PostureTask:
    """pink's posture regularisation towards `q0`, its gain per step."""
    posture = PostureTask(cost=POSTURE_WEIGHT, gain=POSTURE_GAIN * dt)
    posture.set_target(q0)
    return posture


def coopik_posture(q0: Array) -> coopik.Posture:
    """coopik's posture regularisation towards `q0`, as pink's."""
    return coopik.Posture(q0, gain=POSTURE_GAIN, weight=POSTURE_WEIGHT)


def panda_ready() -> Problem:
    """The first problem: two Pandas from the ready pose, dt 0.01, relative pose + posture +
    joint-limit avoidance (coopik's soft rows; pink's hard `ConfigurationLimit`)."""
    q0, dt = start_configuration(), 0.01
    return Problem(
        model="two Pandas",
        make_system=two_pandas,
        q0=q0,
        dt=dt,
        duration=4.5,
        moving=moving_target,
        shift=SHIFT,
        pink_tasks=lambda system: [pink_posture(q0, dt)],
        pink_limits=lambda system: [ConfigurationLimit(system.model)],
        coopik_parts=lambda system, solver: (
            [coopik_posture(q0), coopik.JointLimitAvoidance()],
            [],
        ),
    )


def ur5_hold() -> Problem:
    """Two UR5s at 500 Hz: hand 2 circles relative to hand 1 while hand 1 holds its start pose
    (a weighted absolute pose task), posture, and joint velocity limits (hard in pink and in
    coopik's daqp-direct; the closed form has none)."""
    q0, dt = UR5_START.copy(), 0.002
    hand1 = two_ur5s().hand_poses(q0)[0].copy()

    def pink_tasks(system: coopik.DualArm) -> list:
        hold = FrameTask(
            system.hands[0], position_cost=HAND_WEIGHT, orientation_cost=HAND_WEIGHT, gain=1.0
        )
        hold.set_target(pin.SE3(hand1))
        return [hold, pink_posture(q0, dt)]

    def coopik_parts(system: coopik.DualArm, solver: str) -> tuple[list, list]:
        hold = coopik.HandPose(
            1, constant_target(hand1), position_gain=HAND_GAIN, orientation_gain=HAND_GAIN,
            weight=HAND_WEIGHT,
        )  # fmt: skip
        limits = [coopik.JointVelocityLimits(VELOCITY_SCALE)] if solver != "closed-form" else []
        return [hold, coopik_posture(q0)], limits

    return Problem(
        model="two UR5s",
        make_system=two_ur5s,
        q0=q0,
        dt=dt,
        duration=2.5,
        moving=circle_target,
        shift=coopik.pose_from([0.02, 0.01, -0.01], axis_angle=[0.05, -0.05, 0.1]),
        pink_tasks=pink_tasks,
        pink_limits=lambda system: [
            VelocityLimit(system.model, VELOCITY_SCALE * system.velocity_limit)
        ],
        coopik_parts=coopik_parts,
        held=hand1,
    )


def panda_reach() -> Problem:
    """Two Pandas from bent elbows and both wrists near a limit, dt 0.005, a 7 s reach with a
    1 rad turn; posture and joint position limits (hard in pink and in coopik's daqp-direct,
    coopik's soft avoidance rows with the closed form)."""
    q0, dt = PANDA_REACH_START.copy(), 0.005

    def coopik_parts(system: coopik.DualArm, solver: str) -> tuple[list, list]:
        if solver == "closed-form":
            return [coopik_posture(q0), coopik.JointLimitAvoidance()], []
        return [coopik_posture(q0)], [coopik.JointPositionLimits(dt, margin=0.0, gain=0.5)]

    return Problem(
        model="two Pandas (reach)",
        make_system=two_pandas,
        q0=q0,
        dt=dt,
        duration=7.5,
        moving=reach_target,
        shift=coopik.pose_from([0.02, -0.02, 0.02], axis_angle=[0.0, 0.0, 0.3]),
        pink_tasks=lambda system: [pink_posture(q0, dt)],
        pink_limits=lambda system: [ConfigurationLimit(system.model)],
        coopik_parts=coopik_parts,
    )


PROBLEMS: dict[str, Callable[[], Problem]] = {
    "panda-ready": panda_ready,
    "ur5-hold": ur5_hold,
    "panda-reach": panda_reach,
}
"""The problems ``--problem`` chooses from; the first is the default."""


class PinkRunner:
    """pink's step: update the configuration, set the relative target, solve_ik."""

    def __init__(
        self,
        system: coopik.DualArm,
        problem: Problem,
        target: Target,
        solver: str,
        *,
        velocity_limit: bool = False,
        equality: bool = False,
    ) -> None:
        model = system.model
        self.name = f"pink{'-eq' if equality else ''}:{solver}"
        self.solver = solver
        self.target = target
        self.dt = problem.dt
        self.configuration = pink.Configuration(model, model.createData(), problem.q0)
        self.relative = RelativeFrameTask(
            system.hands[1], system.hands[0], position_cost=1.0, orientation_cost=1.0, gain=1.0
        )
        others = problem.pink_tasks(system)
        self.limits = problem.pink_limits(system)
        if velocity_limit and not any(isinstance(lim, VelocityLimit) for lim in self.limits):
            self.limits.append(VelocityLimit(model))
        if equality:
            self.tasks, self.constraints = others, [self.relative]
        else:
            self.tasks, self.constraints = [self.relative, *others], None

    def step(self, q: Array, t: float) -> tuple[Array, bool]:
        """qdot at ``(q, t)``, and whether the solve succeeded."""
        self.configuration.update(q)
        self.relative.set_target(pin.SE3(self.target(t + self.dt)[0]))
        try:
            qdot = pink.solve_ik(
                self.configuration,
                self.tasks,
                self.dt,
                solver=self.solver,
                limits=self.limits,
                constraints=self.constraints,
                safety_break=False,  # see the module docstring: a joint held at its limit
            )
        except pink.exceptions.NoSolutionFound:
            return np.zeros(q.size), False
        return qdot, True


class CoopikRunner:
    """coopik's step with the problem's tasks and constraints for the solver:
    ``Controller.step``, or for a runner named ``solver/fast`` the compiled
    `coopik.fast.FastStep` (same answer)."""

    def __init__(
        self,
        system: coopik.DualArm,
        problem: Problem,
        target: Target,
        runner: str,
        gain: float = RELATIVE_GAIN,
    ) -> None:
        self.name = f"coopik:{runner}"
        solver, _, fast = runner.partition("/")
        secondary, constraints = problem.coopik_parts(system, solver)
        self.controller = coopik.Controller(
            system,
            coopik.RelativeTask(target, gain, gain),
            secondary,
            constraints=constraints,
            dt=problem.dt,
            solver=solver,
            damping=0.0,  # undamped, as the comparison above states (not the default)
            fast=bool(fast),
        )
        self.fast = self.controller.fast_step
        if self.fast is not None:
            self.fast.qdot(problem.q0, 0.0)  # compiles (or loads) the kernels before any timing

    def step(self, q: Array, t: float) -> tuple[Array, bool]:
        """qdot at ``(q, t)``, and whether the solve succeeded."""
        if self.fast is not None:
            return self.fast.solve(q, t)
        solution = self.controller.step(q, t).solution
        return solution.qdot, solution.ok


Runner = PinkRunner | CoopikRunner


@dataclass
class Track:
    """One runner's run: its state, step times and errors along the way."""

    q: Array
    seconds: list[float] = field(default_factory=list)
    position_error: list[float] = field(default_factory=list)
    rotation_error: list[float] = field(default_factory=list)
    min_margin: float = np.inf
    peak_speed: float = 0.0
    """The largest ``|qdot_i| / v_max_i`` commanded (``v_max``: the URDF's limits)."""
    held_error: tuple[float, float] = (0.0, 0.0)
    """The largest position and rotation error of hand 1 from `Problem.held` (m, rad)."""
    failures: int = 0
    q_mid: Array | None = None


def make_runners(
    system: coopik.DualArm, problem: Problem, target: Target, args: argparse.Namespace
) -> list[Runner]:
    """Every runner of the comparison, pink's first."""
    pink_kinds = [False, True] if args.pink_equality else [False]
    runners: list[Runner] = [
        PinkRunner(
            system, problem, target, s, velocity_limit=args.velocity_limit, equality=equality
        )
        for equality in pink_kinds
        for s in PINK_SOLVERS
    ]
    runners += [CoopikRunner(system, problem, target, r, args.coopik_gain) for r in COOPIK_RUNNERS]
    return runners


def run_interleaved(
    runners: list[Runner],
    tracks: dict[str, Track],
    probe: coopik.DualArm,
    target: Target,
    steps: int,
    dt: float,
    held: Array | None = None,
    block: int = 1,
) -> None:
    """All runners from their own state over `steps` steps, `block` steps of each in turn, the
    order rotated every block (with `held`, hand 1's errors from that pose too)."""
    clock = time.perf_counter
    v_max = probe.velocity_limit
    for first in range(0, steps + 1, block):
        shift = (first // block) % len(runners)
        for runner, k in (
            (runner, k)
            for runner in runners[shift:] + runners[:shift]
            for k in range(first, min(first + block, steps + 1))
        ):
            t = k * dt
            T_desired = target(t)[0]
            track = tracks[runner.name]
            e = pose_error(T_desired, probe.relative_pose(track.q))
            track.position_error.append(float(np.linalg.norm(e[:3])))
            track.rotation_error.append(float(np.linalg.norm(e[3:])))
            track.min_margin = min(track.min_margin, float(probe.joint_limit_margin(track.q).min()))
            if held is not None:
                e1 = pose_error(held, probe.hand_poses(track.q)[0])
                worst = track.held_error
                track.held_error = (
                    max(worst[0], float(np.linalg.norm(e1[:3]))),
                    max(worst[1], float(np.linalg.norm(e1[3:]))),
                )
            if k == steps // 2:
                track.q_mid = track.q.copy()
            if k == steps:
                continue
            start = clock()
            qdot, ok = runner.step(track.q, t)
            track.seconds.append(clock() - start)
            track.failures += not ok
            track.peak_speed = max(track.peak_speed, float(np.max(np.abs(qdot) / v_max)))
            track.q = track.q + qdot * dt


def static_check(
    system: coopik.DualArm, probe: coopik.DualArm, problem: Problem, args: argparse.Namespace
) -> dict[str, Track]:
    """Every runner's run on the shifted pose, held from t = 0 for 3 s."""
    T_goal = probe.relative_pose(problem.q0) @ problem.shift
    target = constant_target(T_goal)
    runners = make_runners(system, problem, target, args)
    tracks = {r.name: Track(problem.q0.copy()) for r in runners}
    run_interleaved(runners, tracks, probe, target, round(3.0 / problem.dt), problem.dt)
    return tracks


def profile(runner: Runner, q0: Array, steps: int, dt: float) -> None:
    """cProfile of one runner alone over `steps` steps: the top functions by own and total time."""
    q = q0.copy()
    profiler = cProfile.Profile()
    profiler.enable()
    for k in range(steps):
        qdot, _ = runner.step(q, k * dt)
        q = q + qdot * dt
    profiler.disable()
    out = io.StringIO()
    stats = pstats.Stats(profiler, stream=out)
    stats.sort_stats("tottime").print_stats(14)
    stats.sort_stats("cumulative").print_stats(20)
    print(f"\ncProfile of {runner.name}, {steps} steps (times include cProfile's overhead):")
    print("\n".join(line for line in out.getvalue().splitlines() if line.strip()))


def cpu_model() -> str:
    """lscpu's "Model name", read from /proc/cpuinfo."""
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                if line.startswith("model name"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine()


def within_limits_warning(record: logging.LogRecord) -> bool:
    """False for pink's warning of a joint past its limit: with ``safety_break=False`` its
    configuration check logs every joint that daqp's tolerance (1e-5 rad) put past a limit it
    holds, every step (panda-reach); the table's min margin shows them."""
    return "is out of limits" not in record.getMessage()


def main() -> None:
    """Both libraries run with one BLAS thread, as `coopik.Controller.run` does: OpenBLAS's
    thread per core stalls 14 x 14 solves on a shared machine (`coopik.threads`)."""
    logging.getLogger().addFilter(within_limits_warning)
    with one_blas_thread():
        _main()


def _main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "--problem",
        choices=list(PROBLEMS),
        default=next(iter(PROBLEMS)),
        help="which problem to run (see the module docstring)",
    )
    parser.add_argument("--rounds", type=int, default=10, help="passes over the trajectory")
    parser.add_argument(
        "--block",
        type=int,
        default=1,
        help="steps each runner takes in turn (default 1: every step, caches cold for all)",
    )
    parser.add_argument(
        "--duration", type=float, help="seconds per pass (default: the problem's own)"
    )
    parser.add_argument(
        "--profile", action="store_true", help="cProfile pink:daqp and coopik:daqp-direct"
    )
    parser.add_argument(
        "--velocity-limit",
        action="store_true",
        help="add pink's VelocityLimit where the problem has none (coopik then has none)",
    )
    parser.add_argument(
        "--pink-equality",
        action="store_true",
        help="also run pink with the relative task as a hard equality (constraints=[...])",
    )
    parser.add_argument(
        "--coopik-gain",
        type=float,
        default=RELATIVE_GAIN,
        help="coopik's K on the relative error (1/s); 1/dt is dead-beat like pink's",
    )
    args = parser.parse_args()

    problem = PROBLEMS[args.problem]()
    dt, q0 = problem.dt, problem.q0
    system = problem.make_system()  # the model both libraries run on
    probe = problem.make_system()  # measures errors, outside the timed calls
    target = problem.moving(probe.relative_pose(q0))
    steps = round((args.duration or problem.duration) / dt)
    pink_velocity = args.velocity_limit or any(
        isinstance(limit, VelocityLimit) for limit in problem.pink_limits(system)
    )

    print(
        f"{cpu_model()}, {os.cpu_count()} cores; python {platform.python_version()}, "
        f"numpy {np.__version__}, pinocchio {pin.__version__}, pink {pink.__version__}, "
        f"qpsolvers {version('qpsolvers')}, daqp {version('daqp')}, "
        f"proxsuite {version('proxsuite')}"
    )
    print(
        f"{problem.model}, nq = {system.nq}, dt = {dt}, {steps} steps x {args.rounds} rounds, "
        f"pink velocity limit: {'on' if pink_velocity else 'off'}, "
        f"coopik K = {args.coopik_gain:g} /s"
    )

    print("\nstatic target (shifted pose held 3 s), final errors:")
    worst = 0.0
    for name, track in static_check(system, probe, problem, args).items():
        ep, er = track.position_error[-1], track.rotation_error[-1]
        note = ""
        if track.failures:
            # pink's hard equality cannot take the 5 cm jump in one step under VelocityLimit
            note = f"  ({track.failures} failed solves: not checked)"
        else:
            worst = max(worst, ep, er)
        print(f"  {name:<24} position {ep:.2e} m, rotation {er:.2e} rad{note}")
    if worst > 1e-5:
        raise SystemExit(f"a static-target error did not go to ~0 ({worst:.2e}): not comparable")

    names = [r.name for r in make_runners(system, problem, target, args)]
    tracks_all: dict[str, list[Track]] = {name: [] for name in names}
    for _ in range(args.rounds):
        runners = make_runners(system, problem, target, args)
        tracks = {r.name: Track(q0.copy()) for r in runners}
        run_interleaved(runners, tracks, probe, target, steps, dt, problem.held, args.block)
        for name, track in tracks.items():
            tracks_all[name].append(track)

    print(
        f"\nmoving target, {args.rounds} rounds; errors of hand 2 relative to hand 1 against "
        "the target (max over the run, final)"
    )
    header = (
        f"{'runner':<24}{'median us':>10}{'p90 us':>9}{'max |dp| mm':>13}{'final mm':>10}"
        f"{'max |dr| mrad':>15}{'final mrad':>12}{'min margin':>12}{'fails':>7}"
    )
    print(header)
    medians: dict[str, float] = {}
    for name in names:
        tracks = tracks_all[name]
        seconds = np.concatenate([tr.seconds for tr in tracks])
        medians[name] = float(np.median(seconds))
        last = tracks[-1]
        print(
            f"{name:<24}{medians[name] * 1e6:>10.1f}{np.percentile(seconds, 90) * 1e6:>9.1f}"
            f"{max(max(tr.position_error) for tr in tracks) * 1e3:>13.4f}"
            f"{last.position_error[-1] * 1e3:>10.4f}"
            f"{max(max(tr.rotation_error) for tr in tracks) * 1e3:>15.4f}"
            f"{last.rotation_error[-1] * 1e3:>12.4f}"
            f"{min(tr.min_margin for tr in tracks):>12.3f}"
            f"{sum(tr.failures for tr in tracks):>7d}"
        )
    pink_best = min(PINK_SOLVERS, key=lambda s: medians[f"pink:{s}"])
    for runner in COOPIK_RUNNERS:
        ratio = medians[f"pink:{pink_best}"] / medians[f"coopik:{runner}"]
        print(f"ratio of medians, pink:{pink_best} / coopik:{runner} = {ratio:.2f}")

    print("\npeak joint speed over the URDF's limit, max over the rounds:")
    for name in names:
        print(f"  {name:<24}{max(tr.peak_speed for tr in tracks_all[name]):.3f}")
    if problem.held is not None:
        print("hand 1 off the pose it holds, max over the rounds:")
        for name in names:
            position = max(tr.held_error[0] for tr in tracks_all[name])
            rotation = max(tr.held_error[1] for tr in tracks_all[name])
            print(f"  {name:<24}{position * 1e3:.4f} mm, {rotation * 1e3:.4f} mrad")
    print("compiled steps (one untimed Controller.run of each fast runner's controller):")
    for runner in COOPIK_RUNNERS:
        if runner.endswith("/fast"):
            controller = CoopikRunner(system, problem, target, runner, args.coopik_gain).controller
            record = controller.run(q0, steps * dt)
            why = f", declined: {record.fast_declined}" if record.fast_declined else ""
            print(f"  coopik:{runner:<17}{record.fast_steps} of {record.steps} steps{why}")

    print("\ncoopik.timing.step_breakdown at the mid-run state (us, medians of 300):")
    print(f"{'solver':<14}" + "".join(f"{phase:>12}" for phase in PHASES))
    for solver in COOPIK_SOLVERS:
        runner = CoopikRunner(system, problem, target, solver, args.coopik_gain)
        q_mid = tracks_all[runner.name][-1].q_mid
        times = step_breakdown(runner.controller, q_mid, steps // 2 * dt, repeat=300)
        print(f"{solver:<14}" + "".join(f"{times[p] * 1e6:>12.1f}" for p in PHASES))

    if args.profile:
        pink_daqp = PinkRunner(system, problem, target, "daqp", velocity_limit=args.velocity_limit)
        profile(pink_daqp, q0, steps, dt)
        coopik_daqp = CoopikRunner(system, problem, target, "daqp-direct", args.coopik_gain)
        profile(coopik_daqp, q0, steps, dt)


if __name__ == "__main__":
    main()
