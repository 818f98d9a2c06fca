"""coopik against pink (pin-pink) on one two-Panda relative-pose problem, timed step by step.

    pip install -e ".[peers]"     # pin-pink, an optional dependency of this benchmark only
    python benchmarks/peers.py [--rounds 10] [--profile] [--velocity-limit] [--pink-equality]
                               [--coopik-gain 10]

The problem, as close as the two libraries let it be:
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
      trajectory too) with ``RelativeTask`` + ``Posture`` + ``JointLimitAvoidance``, solvers
      ``closed-form`` (the paper's weighted eq. 15) and ``daqp-direct`` (a daqp model kept and
      warm-started across steps);
    - coopik fast (``closed-form/fast``, ``daqp-direct/fast``): the same controllers through
      `coopik.fast.FastStep.solve` (``qdot`` and whether it is usable, like the runners
      above): the kinematics pass, then one numba kernel for the trajectory, the rows, the
      normal equations and the closed-form solve (or daqp's after it), the reference step only
      for a step the kernel declines (none here). Its kernels are
      compiled (or loaded from numba's cache) before the timed runs.
The six runs (eight with ``--pink-equality``) advance together, one step of each in turn, the
order rotated every step, so the machine's noise falls on all of them alike. The trajectory is
run `--rounds` times (fresh runners each round) to gather samples; medians are printed.

What differs between the two problems (the libraries pose them differently; none of this changes
which model, start, target or step they run):
    - main task: pink minimises it as a weighted cost ``||J dq + alpha e||^2`` next to the
      posture cost; coopik holds it exactly, as an equality (``J_R qdot = xdot_R``), the posture
      and joint-limit rows living in its null space. With ``--pink-equality`` pink is also run
      with the relative task passed as ``constraints=[...]`` (a hard equality in its QP).
    - joint limits: pink's ``ConfigurationLimit`` is a hard QP inequality (per step
      ``dq <= 0.5 (q_max - q)`` and likewise below); coopik's ``JointLimitAvoidance`` is a
      soft weighted task (rows only for joints within 0.3 rad of a limit, paper eq. 11), which
      can let a joint pass its limit if the main task demands it. pink's ``VelocityLimit`` is
      left out by default, as coopik has none (``--velocity-limit`` adds it).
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
target at ``t`` against the relative pose at the state reached at ``t``.
"""

from __future__ import annotations

import argparse
import cProfile
import io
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
from coopik.tasks import pose_error
from coopik.threads import one_blas_thread
from coopik.timing import PHASES, step_breakdown

try:
    import pink
    from pink.limits import ConfigurationLimit, VelocityLimit
    from pink.tasks import PostureTask, RelativeFrameTask
except ImportError as exc:  # pragma: no cover - the optional dependency is missing
    raise SystemExit('benchmarks/peers.py needs pin-pink: pip install -e ".[peers]"') from exc

DT = 0.01
READY = np.array([0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785])
SHIFT = coopik.pose_from([0.03, -0.02, 0.04], axis_angle=[0.1, 0.1, 0.26])  # 0.296 rad
RELATIVE_GAIN = 10.0  # coopik's K on the relative pose error (1/s)
POSTURE_WEIGHT = 1e-2
POSTURE_GAIN = 1.0  # 1/s
PINK_SOLVERS = ("daqp", "proxqp")
COOPIK_SOLVERS = ("closed-form", "daqp-direct")
COOPIK_RUNNERS = ("closed-form", "daqp-direct", "closed-form/fast", "daqp-direct/fast")
"""coopik's runners: each solver through the reference step and through the compiled one."""

Target = Callable[[float], tuple[np.ndarray, np.ndarray]]


def two_pandas() -> coopik.DualArm:
    """Two Pandas 1 m apart, arm 2 turned by pi about z to face arm 1."""
    base = np.eye(4)
    base[:3, :3] = np.diag([-1.0, -1.0, 1.0])
    base[:3, 3] = [1.0, 0.0, 0.0]
    return coopik.DualArm.from_arms(coopik.Arm("panda"), coopik.Arm("panda", base=base))


def start_configuration() -> np.ndarray:
    """Both arms in the ready pose, arm 1's wrist 0.25 rad from its upper limit."""
    q = np.concatenate([READY, READY])
    q[6] = 2.65
    return q


def moving_target(T0: np.ndarray) -> coopik.PoseTrajectory:
    """Start pose -> shifted pose (2 s) -> start pose (2 s); held after 4 s."""
    return coopik.PoseTrajectory([T0, T0 @ SHIFT, T0], [0.0, 2.0, 4.0])


class PinkRunner:
    """pink's step: update the configuration, set the relative target, solve_ik."""

    def __init__(
        self,
        system: coopik.DualArm,
        target: Target,
        q0: np.ndarray,
        solver: str,
        *,
        velocity_limit: bool = False,
        equality: bool = False,
    ) -> None:
        model = system.model
        self.name = f"pink{'-eq' if equality else ''}:{solver}"
        self.solver = solver
        self.target = target
        self.configuration = pink.Configuration(model, model.createData(), q0)
        self.relative = RelativeFrameTask(
            system.hands[1], system.hands[0], position_cost=1.0, orientation_cost=1.0, gain=1.0
        )
        self.posture = PostureTask(cost=POSTURE_WEIGHT, gain=POSTURE_GAIN * DT)
        self.posture.set_target(q0)
        self.limits = [ConfigurationLimit(model)]
        if velocity_limit:
            self.limits.append(VelocityLimit(model))
        if equality:
            self.tasks, self.constraints = [self.posture], [self.relative]
        else:
            self.tasks, self.constraints = [self.relative, self.posture], None

    def step(self, q: np.ndarray, t: float) -> tuple[np.ndarray, bool]:
        """qdot at ``(q, t)``, and whether the solve succeeded."""
        self.configuration.update(q)
        self.relative.set_target(pin.SE3(self.target(t + DT)[0]))
        try:
            qdot = pink.solve_ik(
                self.configuration,
                self.tasks,
                DT,
                solver=self.solver,
                limits=self.limits,
                constraints=self.constraints,
            )
        except pink.exceptions.NoSolutionFound:
            return np.zeros(q.size), False
        return qdot, True


class CoopikRunner:
    """coopik's step with RelativeTask + Posture + JointLimitAvoidance: ``Controller.step``, or
    for a runner named ``solver/fast`` the compiled `coopik.fast.FastStep` (same answer)."""

    def __init__(
        self,
        system: coopik.DualArm,
        target: Target,
        q0: np.ndarray,
        runner: str,
        gain: float = RELATIVE_GAIN,
    ) -> None:
        self.name = f"coopik:{runner}"
        solver, _, fast = runner.partition("/")
        self.controller = coopik.Controller(
            system,
            coopik.RelativeTask(target, gain, gain),
            [
                coopik.Posture(q0, gain=POSTURE_GAIN, weight=POSTURE_WEIGHT),
                coopik.JointLimitAvoidance(),
            ],
            dt=DT,
            solver=solver,
            fast=bool(fast),
        )
        self.fast = self.controller.fast_step
        if self.fast is not None:
            self.fast.qdot(q0, 0.0)  # compiles (or loads) the kernels before any timing

    def step(self, q: np.ndarray, t: float) -> tuple[np.ndarray, bool]:
        """qdot at ``(q, t)``, and whether the solve succeeded."""
        if self.fast is not None:
            return self.fast.solve(q, t)
        solution = self.controller.step(q, t).solution
        return solution.qdot, solution.ok


Runner = PinkRunner | CoopikRunner


@dataclass
class Track:
    """One runner's run: its state, step times and errors along the way."""

    q: np.ndarray
    seconds: list[float] = field(default_factory=list)
    position_error: list[float] = field(default_factory=list)
    rotation_error: list[float] = field(default_factory=list)
    min_margin: float = np.inf
    failures: int = 0
    q_mid: np.ndarray | None = None


def make_runners(
    system: coopik.DualArm, target: Target, q0: np.ndarray, args: argparse.Namespace
) -> list[Runner]:
    """Every runner of the comparison, pink's first."""
    runners: list[Runner] = [
        PinkRunner(system, target, q0, s, velocity_limit=args.velocity_limit) for s in PINK_SOLVERS
    ]
    if args.pink_equality:
        runners += [
            PinkRunner(system, target, q0, s, velocity_limit=args.velocity_limit, equality=True)
            for s in PINK_SOLVERS
        ]
    runners += [CoopikRunner(system, target, q0, r, args.coopik_gain) for r in COOPIK_RUNNERS]
    return runners


def run_interleaved(
    runners: list[Runner],
    tracks: dict[str, Track],
    probe: coopik.DualArm,
    target: Target,
    steps: int,
) -> None:
    """All runners from their own state over `steps` steps, one step each in rotating order."""
    clock = time.perf_counter
    for k in range(steps + 1):
        t = k * DT
        T_desired = target(t)[0]
        shift = k % len(runners)
        for runner in runners[shift:] + runners[:shift]:
            track = tracks[runner.name]
            e = pose_error(T_desired, probe.relative_pose(track.q))
            track.position_error.append(float(np.linalg.norm(e[:3])))
            track.rotation_error.append(float(np.linalg.norm(e[3:])))
            track.min_margin = min(track.min_margin, float(probe.joint_limit_margin(track.q).min()))
            if k == steps // 2:
                track.q_mid = track.q.copy()
            if k == steps:
                continue
            start = clock()
            qdot, ok = runner.step(track.q, t)
            track.seconds.append(clock() - start)
            track.failures += not ok
            track.q = track.q + qdot * DT


def static_check(
    system: coopik.DualArm, probe: coopik.DualArm, q0: np.ndarray, args: argparse.Namespace
) -> dict[str, Track]:
    """Every runner's run on the shifted pose, held from t = 0 for 3 s."""
    T_goal = probe.relative_pose(q0) @ SHIFT
    target = coopik.tasks.constant_target(T_goal)
    runners = make_runners(system, target, q0, args)
    tracks = {r.name: Track(q0.copy()) for r in runners}
    run_interleaved(runners, tracks, probe, target, round(3.0 / DT))
    return tracks


def profile(runner: Runner, q0: np.ndarray, steps: int) -> None:
    """cProfile of one runner alone over `steps` steps: the top functions by own and total time."""
    q = q0.copy()
    profiler = cProfile.Profile()
    profiler.enable()
    for k in range(steps):
        qdot, _ = runner.step(q, k * DT)
        q = q + qdot * DT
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


def main() -> None:
    """Both libraries run with one BLAS thread, as `coopik.Controller.run` does: OpenBLAS's
    thread per core stalls 14 x 14 solves on a shared machine (`coopik.threads`)."""
    with one_blas_thread():
        _main()


def _main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rounds", type=int, default=10, help="passes over the trajectory")
    parser.add_argument("--duration", type=float, default=4.5, help="seconds per pass")
    parser.add_argument(
        "--profile", action="store_true", help="cProfile pink:daqp and coopik:daqp-direct"
    )
    parser.add_argument(
        "--velocity-limit", action="store_true", help="add pink's VelocityLimit (coopik has none)"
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
        help="coopik's K on the relative error (1/s); 1/dt = 100 is dead-beat like pink's",
    )
    args = parser.parse_args()

    system = two_pandas()  # the model both libraries run on
    probe = two_pandas()  # measures errors, outside the timed calls
    q0 = start_configuration()
    target = moving_target(probe.relative_pose(q0))
    steps = round(args.duration / DT)

    print(
        f"{cpu_model()}, {os.cpu_count()} cores; python {platform.python_version()}, "
        f"numpy {np.__version__}, pinocchio {pin.__version__}, pink {pink.__version__}, "
        f"qpsolvers {version('qpsolvers')}, daqp {version('daqp')}, "
        f"proxsuite {version('proxsuite')}"
    )
    print(
        f"two Pandas, nq = {system.nq}, dt = {DT}, {steps} steps x {args.rounds} rounds, "
        f"pink velocity limit: {'on' if args.velocity_limit else 'off'}, "
        f"coopik K = {args.coopik_gain:g} /s"
    )

    print("\nstatic target (shifted pose held 3 s), final errors:")
    worst = 0.0
    for name, track in static_check(system, probe, q0, args).items():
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

    names = [r.name for r in make_runners(system, target, q0, args)]
    tracks_all: dict[str, list[Track]] = {name: [] for name in names}
    for _ in range(args.rounds):
        runners = make_runners(system, target, q0, args)
        tracks = {r.name: Track(q0.copy()) for r in runners}
        run_interleaved(runners, tracks, probe, target, steps)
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

    print("\ncoopik.timing.step_breakdown at the mid-run state (us, medians of 300):")
    print(f"{'solver':<14}" + "".join(f"{phase:>12}" for phase in PHASES))
    for solver in COOPIK_SOLVERS:
        runner = CoopikRunner(system, target, q0, solver, args.coopik_gain)
        q_mid = tracks_all[runner.name][-1].q_mid
        times = step_breakdown(runner.controller, q_mid, steps // 2 * DT, repeat=300)
        print(f"{solver:<14}" + "".join(f"{times[p] * 1e6:>12.1f}" for p in PHASES))

    if args.profile:
        profile(
            PinkRunner(system, target, q0, "daqp", velocity_limit=args.velocity_limit), q0, steps
        )
        profile(CoopikRunner(system, target, q0, "daqp-direct", args.coopik_gain), q0, steps)


if __name__ == "__main__":
    main()
