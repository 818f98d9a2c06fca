"""The on-line loop: at each step build the problem, solve it, integrate ``q``, record."""

from __future__ import annotations

import time
import warnings
from collections import Counter
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .assemble import stack_rows
from .constraints import Constraint
from .fast import SUPPORTED, FastStep, UnsupportedStepError
from .fast.step import ILL_CONDITIONED
from .model import DualArm
from .outcome import StepOutcome
from .pauses import no_gc_pauses
from .problem import DEFAULT_DAMPING, Solution, SolveStatus, TaskProblem
from .proximity import Proximity
from .solvers import Solver, make_solver
from .solvers.budget import solve_within
from .solvers.infeasibility import RELAX_WEIGHT, describe, diagnose, relax
from .state import StepState
from .stream import Stream
from .tasks.base import PrimaryTask, SecondaryTask, scaled, start_ramp
from .threads import one_blas_thread

Array = NDArray[np.float64]


class FastPathWarning(UserWarning):
    """A run's compiled step (`coopik.fast`) declined steps: the reference step, several times
    slower, answered them. The message says how many, why, and the setting that fixes it."""


@dataclass(frozen=True, eq=False)
class Step:
    """One control step: the state it started from, the problem posed and the answer."""

    state: StepState
    problem: TaskProblem
    solution: Solution
    error: Array
    """The primary task's tracking error at the start of the step."""
    seconds: float
    """Wall time of the whole step (kinematics, distances, rows, assembly, solve)."""

    @property
    def qdot(self) -> Array:
        """The step's command (rad/s or m/s): ``solution.qdot``."""
        return self.solution.qdot


@dataclass(eq=False)
class Record:
    """What a run recorded.

    ``t``, ``q``, ``qdot``, ``error`` and ``min_distance`` have one row per visited state: the
    start of every step, then the final state (whose ``qdot`` is zero). ``status`` and
    ``step_seconds`` have one entry per step.
    """

    t: Array
    q: Array
    qdot: Array
    error: Array
    min_distance: Array
    status: list[SolveStatus]
    step_seconds: Array
    active_rows: dict[str, Array] = field(default_factory=dict)
    """Per secondary task name, the number of its rows in each step's problem."""
    problems: list[TaskProblem] = field(default_factory=list)
    relaxation: Array = field(default_factory=lambda: np.zeros(0))
    """Per step, ``||J_R qdot - xdot_R||`` of a RELAXED step (0 for the others)."""
    stopped_because: str | None = None
    """Why the run ended early (the step, its time and the solver's message), or None."""
    dt: float = 0.0
    """The control period (s)."""
    fast_steps: int = 0
    """How many steps the compiled kernel answered (`coopik.fast`; the rest: the reference)."""
    over_budget_steps: int = 0
    """How many steps went over the controller's ``step_budget``: those that ended
    OVER_BUDGET and those answered late (longer than the budget, the answer kept)."""
    fast_declined: str | None = None
    """Why the other steps were the reference's (None when the kernel answered every step):
    the whole run's reason (``fast=False``, `keep_problems`, or the part the compiled step does
    not compile), or per reason the number of steps the kernel declined."""
    fast_path_note: str | None = None
    """When the compiled kernel declined steps: how many, why, and what setting fixes it
    (the run's `FastPathWarning`); None when it declined none."""

    @property
    def steps(self) -> int:
        """Number of control steps taken."""
        return len(self.status)

    @property
    def joint_acceleration(self) -> Array:
        """(steps, nq) change of the command per second at each step, from rest:
        ``(qdot_k - qdot_{k-1}) / span_k`` with ``qdot_{-1} = 0`` (`spans`)."""
        commands = self.qdot[: self.steps]
        previous = np.vstack([np.zeros((1, commands.shape[1])), commands[:-1]])
        return (commands - previous) / self.spans()[:, None]

    def spans(self) -> Array:
        """(steps,) the time (s) each step's command change is spread over: ``dt`` (a drive's
        record counts the robot time between its rows: `coopik.drive.report.DriveRecord`)."""
        return np.full(self.steps, self.dt)


class Controller:
    """Generates joint trajectories on-line for a `DualArm` from a primary and secondary tasks.

    Each step: one kinematics pass and distance read (`StepState.at`), the problem from the
    tasks (`build_problem`), one solve, then ``q <- q + qdot dt`` (explicit Euler; the primary
    task's feedback on the pose error keeps integration drift from accumulating).
    """

    def __init__(
        self,
        system: DualArm,
        primary: PrimaryTask,
        secondary: Sequence[SecondaryTask] = (),
        *,
        dt: float,
        solver: str | Solver = "closed-form",
        solver_options: dict | None = None,
        damping: float = DEFAULT_DAMPING,
        proximity: Proximity | None = None,
        constraints: Sequence[Constraint] = (),
        on_infeasible: str = "stop",
        relax_weight: float = RELAX_WEIGHT,
        fast: bool | None = None,
        ramp_in: float = 0.0,
        step_budget: float | None = None,
    ) -> None:
        """Set up the loop; `solver` is any name from `coopik.available_solvers()` (built with
        `solver_options`) or a solver object (e.g. a `coopik.solvers.hierarchy.HierarchySolver`).

        `damping` (``lambda``) weighs ``||qdot||`` against the secondary rows, in their units
        per unit of joint rate. The default (`coopik.problem.DEFAULT_DAMPING`, 0.01) bounds
        what a secondary row may ask for near an algorithmic singularity and makes the cost
        strictly convex, so the compiled step solves steps whose secondary rows leave a joint
        direction free (undamped, it declines them); 0 is the paper's undamped eq. 15.

        `constraints` are hard (`coopik.constraints`): only the QP solvers honour them. When
        they and the primary task cannot all hold (the solver says INFEASIBLE, or FAILED and
        `coopik.solvers.diagnose` finds conflicting rows), the step's message names the
        conflicting rows (joints by name, primary rows by label) and `on_infeasible` decides:
        ``"stop"`` ends the run at that step (`Record.stopped_because`); ``"relax"`` keeps the
        hard constraints, makes the primary task a soft task of weight `relax_weight`
        (`coopik.solvers.relax`) and carries on with a RELAXED step (`Record.relaxation`).

        `run` takes each step with the compiled `coopik.fast.FastStep` (numba): the same
        answer, to round-off, in a fraction of the time. `fast` None (the default) compiles
        when the fast step can and otherwise runs the reference step, `fast_declined` saying
        why; True insists (`coopik.fast.UnsupportedStepError` for a controller the fast step
        does not compile); False always takes the reference step (for debugging).

        `ramp_in` (s): every secondary target is scaled by `coopik.tasks.base.start_ramp` over
        the first `ramp_in` seconds, so a run from rest starts without a jump where secondary
        rows are already active at t = 0 (0: no ramp).

        `step_budget` (s, None: none): the wall time one whole step may take. The solve gets
        what is left of it once the problem is built (`coopik.solvers.budget.solve_within`:
        osqp's time limit, proxqp's iteration budget); a step with nothing left for the solve
        is OVER_BUDGET (zero ``qdot``, the message says how long the rest took), and a step
        whose answer came late is kept and counted (`Record.over_budget_steps`). The compiled
        step (`fast`) is not cut; its steps over the budget are counted alike.
        """
        if not dt > 0:
            raise ValueError(f"dt must be > 0, got {dt}")
        if on_infeasible not in ("stop", "relax"):
            raise ValueError(f"on_infeasible must be 'stop' or 'relax', got {on_infeasible!r}")
        if not relax_weight > 0:
            raise ValueError(f"relax_weight must be > 0, got {relax_weight}")
        if not ramp_in >= 0:
            raise ValueError(f"ramp_in must be >= 0, got {ramp_in}")
        if step_budget is not None and not 0 < step_budget < np.inf:
            raise ValueError(f"step_budget must be > 0 and finite (s), got {step_budget}")
        self.step_budget = step_budget
        self.ramp_in = float(ramp_in)
        self.on_infeasible = on_infeasible
        self.relax_weight = float(relax_weight)
        self.system = system
        self.primary = primary
        self.secondary = list(secondary)
        self.dt = float(dt)
        if isinstance(solver, str):
            self.solver = make_solver(solver, **(solver_options or {}))
        else:
            self.solver = solver
        self.damping = damping
        self.proximity = proximity
        self.constraints = list(constraints)
        #: the compiled step `run` uses, or None for the reference step
        self.fast_step: FastStep | None = None
        #: why `fast_step` is None (None when there is one)
        self.fast_declined: str | None = None
        self._fast = fast
        self._compile()

    def _parts(self) -> tuple:
        """What `FastStep` copies when it is built: any change needs a new one."""
        return (
            self.system, self.primary, *self.secondary, len(self.secondary), self.solver,
            self.damping, self.proximity, *self.constraints, self.ramp_in, self.dt,
        )  # fmt: skip

    def _compile(self) -> None:
        """Build `fast_step` as `fast` asks (None: when the fast step compiles the parts)."""
        self.fast_step, self.fast_declined = None, "fast=False: the reference step, as asked"
        self._fast_parts = self._parts()
        if self._fast is False:
            return
        try:
            self.fast_step, self.fast_declined = FastStep(self), None
        except UnsupportedStepError as exc:  # bad input (other ValueErrors) is not a decline
            if self._fast:
                raise
            self.fast_declined = f"not compiled: {str(exc).removesuffix(f': {SUPPORTED}')}"

    def compiled_step(self) -> FastStep | None:
        """`fast_step`, built again first when a part changed since it was built (a task
        appended, another solver or proximity; `run` calls this before its loop)."""
        now = self._parts()
        if len(now) != len(self._fast_parts) or any(
            a is not b for a, b in zip(now, self._fast_parts, strict=True)
        ):
            self._compile()
        return self.fast_step

    def step(self, q: ArrayLike, t: float, qdot_prev: ArrayLike | None = None) -> Step:
        """Solve one step at ``(q, t)``, the previous command `qdot_prev` (None: from rest);
        does not integrate."""
        start = time.perf_counter()
        prev = None if qdot_prev is None else np.asarray(qdot_prev, dtype=float)
        state = StepState.at(self.system, np.asarray(q, dtype=float), t, self.proximity, prev)
        main = self.primary.rows(state)
        factor = start_ramp(t, self.ramp_in)
        problem = stack_rows(
            main,
            [scaled(task.rows(state), factor) for task in self.secondary],
            self.damping,
            [constraint.rows(state) for constraint in self.constraints],
        )
        solution = self._solve(problem, start)
        if solution.status in (SolveStatus.INFEASIBLE, SolveStatus.FAILED):
            solution = self._infeasible(problem, solution, main.labels)
        seconds = time.perf_counter() - start
        return Step(state, problem, solution, main.error, seconds)

    def _solve(self, problem: TaskProblem, start: float) -> Solution:
        """The solver's answer, within what remains of `step_budget` since `start`."""
        if self.step_budget is None:
            return self.solver.solve(problem)
        remaining = self.step_budget - (time.perf_counter() - start)
        if remaining <= 0:
            spent = self.step_budget - remaining
            message = (
                f"step budget of {self.step_budget * 1e3:.3g} ms spent before the solve "
                f"({spent * 1e3:.3g} ms in kinematics, rows and assembly)"
            )
            name = getattr(self.solver, "name", type(self.solver).__name__)
            qdot = np.zeros(problem.nq)
            return Solution.of(problem, qdot, SolveStatus.OVER_BUDGET, message, name)
        return solve_within(self.solver, problem, remaining)

    def outcome(self, q: ArrayLike, t: float, qdot_prev: ArrayLike | None = None) -> StepOutcome:
        """`step` at ``(q, t, qdot_prev)``, reduced to what a run records (`StepOutcome`)."""
        step = self.step(q, t, qdot_prev)
        solution = step.solution
        task_of_row = Counter(label.split(":", 1)[0] for label in step.problem.labels or ())
        relaxed = solution.status is SolveStatus.RELAXED
        return StepOutcome(
            qdot=solution.qdot,
            status=solution.status,
            message=solution.message,
            error=step.error,
            min_distance=_min_distance(step.state),
            rows=tuple(task_of_row[task.name] for task in self.secondary),
            relaxation=solution.primary_residual if relaxed else 0.0,
            seconds=step.seconds,
            problem=step.problem,
        )

    def _infeasible(
        self, problem: TaskProblem, solution: Solution, labels: Sequence[str]
    ) -> Solution:
        """An INFEASIBLE (or RELAXED, by the policy) answer naming the conflicting rows, or
        `solution` itself when it failed for another reason."""
        if not problem.has_inequalities:
            return solution
        try:
            conflicts = diagnose(problem, self.system.joint_names, labels)
        except (RuntimeError, ValueError):
            return solution
        if solution.status is SolveStatus.FAILED and not conflicts:
            return solution
        message = describe(problem, conflicts, labels)
        if self.on_infeasible == "relax":
            return relax(problem, self.relax_weight, message, solution.solver)
        return Solution.of(problem, solution.qdot, SolveStatus.INFEASIBLE, message, solution.solver)

    def stream(
        self,
        q0: ArrayLike,
        until: float | None = None,
        *,
        compiled: bool = True,
        stop_on_failure: bool = True,
    ) -> Stream:
        """The on-line loop from `q0` at rest, one step per iteration, over `until` seconds
        (``round(until / dt)`` steps; None: until the caller stops): a `Stream`, which `run`
        also records. Each step carries the previous command and integrates
        ``q <- q + qdot dt``; `Stream.send` (or `Stream.measure`) starts the next step from a
        measured state instead::

            stream = controller.stream(q0, until=2.0)
            for step in stream:            # a StreamStep: k, t, q, qdot, status, outcome
                arms.command(step.qdot)
                stream.measure(arms.read_q())  # optional: a measured q for the next step

        `compiled` takes the compiled step when there is one (False: the reference step,
        whose outcomes keep their `TaskProblem`); `stop_on_failure` as in `run`. In a
        ``with stream:`` block the loop runs with one BLAS thread and no garbage-collector
        pauses, as `run`'s does.
        """
        steps = None
        if until is not None:
            steps = round(until / self.dt)
            if steps < 1:
                raise ValueError(f"duration {until} s is shorter than one step of {self.dt} s")
        return Stream(self, q0, steps, compiled=compiled, stop_on_failure=stop_on_failure)

    def run(
        self,
        q0: ArrayLike,
        duration: float,
        *,
        keep_problems: bool = False,
        on_step: Callable[[int, int], None] | None = None,
        stop_on_failure: bool = True,
    ) -> Record:
        """Integrate from `q0` over `duration` seconds; `on_step(k, total)` reports progress.
        A `stream` over `duration`, recorded (`Record`).

        The run starts from rest: each step's state carries the previous step's command
        (`StepState.qdot_prev`, zeros for the first), which acceleration limits bound. A failed
        solve stops the run when `stop_on_failure`, an INFEASIBLE one always (the
        ``stop`` policy; ``relax`` never gives one): its state and status are the last ones
        recorded and `Record.stopped_because` says why. With `fast_step` set every step goes
        through it (the reference answers the steps its kernel declines), except with
        `keep_problems`, whose problems only the reference step builds;
        `Record.fast_declined` says why steps were the reference's. The loop runs with one
        BLAS thread (`coopik.threads`) and without garbage-collector pauses
        (`coopik.pauses`), after one untimed step of each kind at `q0` (`_warm_up`), so that
        loading compiled code does not fall on a step. A run whose compiled step declined
        steps says so once, with a `FastPathWarning` (`Record.fast_path_note`).
        """
        with one_blas_thread(), no_gc_pauses():
            record = self._run(q0, duration, keep_problems, on_step, stop_on_failure)
        if record.fast_path_note is not None:
            warnings.warn(record.fast_path_note, FastPathWarning, stacklevel=2)
        return record

    def _warm_up(self, fast: FastStep | None, q: Array, qdot_prev: Array) -> None:
        """One untimed step of each kind the run may take at its start, discarded: the compiled
        one, and the reference one for the steps the kernel declines. numba loads compiled code
        at a function's first call with new argument types; without this it takes 38 ms at step
        0 and 9 ms at the first step of `infeasible.yaml`'s ``relax`` that needs daqp, on the
        loop's clock (`benchmarks/pauses.py --no-warm-up`; `FastStep.warm_up`). (A task of
        your own sees more calls of its `rows`.)"""
        if fast is not None:
            fast.warm_up(q, qdot_prev)
        self.outcome(q, 0.0, qdot_prev)

    def _run(
        self,
        q0: ArrayLike,
        duration: float,
        keep_problems: bool,
        on_step: Callable[[int, int], None] | None,
        stop_on_failure: bool,
    ) -> Record:
        """`run`'s loop: a `Stream` over `duration`, recorded."""
        stream = self.stream(
            q0, duration, compiled=not keep_problems, stop_on_failure=stop_on_failure
        )
        steps = stream.steps
        ts, qs, qdots, errors, dmin, statuses, secs = [], [], [], [], [], [], []
        relaxation: list[float] = []
        problems: list[TaskProblem] = []
        names = [task.name for task in self.secondary]
        active: dict[str, list[int]] = {name: [] for name in names}
        for k, t, q, step in stream:
            ts.append(t)
            qs.append(q)
            qdots.append(step.qdot)
            errors.append(step.error)
            dmin.append(step.min_distance)
            statuses.append(step.status)
            relaxation.append(step.relaxation)
            secs.append(step.seconds)
            for name, count in zip(names, step.rows, strict=True):
                active[name].append(count)
            if keep_problems and step.problem is not None:
                problems.append(step.problem)
            if on_step is not None:
                on_step(k + 1, steps)
        if stream.stopped_because is None:
            final = StepState.at(self.system, stream.q, stream.t, self.proximity)
            ts.append(stream.t)
            qs.append(stream.q)
            qdots.append(np.zeros(self.system.nq))
            errors.append(self.primary.error(final))
            dmin.append(_min_distance(final))
        return Record(
            t=np.array(ts),
            q=np.array(qs),
            qdot=np.array(qdots),
            error=np.array(errors),
            min_distance=np.array(dmin),
            status=statuses,
            step_seconds=np.array(secs),
            active_rows={name: np.array(counts) for name, counts in active.items()},
            problems=problems,
            relaxation=np.array(relaxation),
            stopped_because=stream.stopped_because,
            dt=self.dt,
            fast_steps=stream.fast_steps,
            over_budget_steps=stream.over_budget_steps,
            fast_declined=_declined(
                stream.fast, keep_problems, self.fast_declined, stream.declined
            ),
            fast_path_note=self._fast_path_note(stream),
        )

    def _fast_path_note(self, stream: Stream) -> str | None:
        """`Record.fast_path_note` of `stream` (None when its kernel declined no step)."""
        declined = stream.declined
        if not declined:
            return None
        if ILL_CONDITIONED not in declined:
            fix = "no setting compiles these; fast=False takes the reference step throughout"
        elif self.damping == 0:
            fix = (
                f"set a damping > 0 (solver.damping in a scenario, Controller(damping=...); "
                f"the default is {DEFAULT_DAMPING:g})"
            )
        else:
            fix = (
                f"raise the damping (solver.damping, Controller(damping=...); now {self.damping:g})"
            )
        reasons = _declined(stream.fast, False, None, declined)
        return (
            f"the compiled step declined {declined.total()} of {stream.k} steps, which took "
            f"the slower reference step ({reasons}): {fix}"
        )


def _min_distance(state: StepState) -> float:
    """The smallest watched pair distance at `state` (inf when nothing is watched)."""
    return state.pairs.min_distance if state.pairs is not None else float("inf")


def _declined(
    fast: FastStep | None, keep_problems: bool, reason: str | None, steps: Counter[str]
) -> str | None:
    """`Record.fast_declined`: the whole run's reason, or the kernel's declined steps by
    reason (most frequent first), or None when the kernel answered every step."""
    if keep_problems:
        return "keep_problems: only the reference step builds each step's TaskProblem"
    if fast is None:
        return reason
    if not steps:
        return None
    return "; ".join(f"{n} step{'s' * (n > 1)}: {why}" for why, n in steps.most_common())
