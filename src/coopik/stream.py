"""A controller stepped on-line: each step solved at the current state, then integrated.

`Stream` is the loop `coopik.Controller.run` runs and that a caller drives step by step
(`coopik.Controller.stream`): it takes the compiled step when there is one, carries the
previous command into the next step (acceleration limits bound the change), integrates
``q <- q + qdot dt``, and takes a measured state in place of the integrated one when given
(`Stream.measure`, `Stream.send`), as an on-line driver reading the arms does.
"""

from __future__ import annotations

from collections import Counter
from contextlib import ExitStack
from typing import TYPE_CHECKING, NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .outcome import StepOutcome
from .pauses import no_gc_pauses
from .problem import SolveStatus
from .threads import one_blas_thread

if TYPE_CHECKING:
    from types import TracebackType

    from .controller import Controller
    from .fast import FastStep

Array = NDArray[np.float64]


class StreamStep(NamedTuple):
    """One step of a `Stream`: its index `k`, time `t` (s), the state `q` it started from and
    what it produced (`outcome`: the command, status, tracking error, distances, time)."""

    k: int
    t: float
    q: Array
    outcome: StepOutcome

    @property
    def qdot(self) -> Array:
        """The command (rad/s or m/s): what to send to the arms for this period."""
        return self.outcome.qdot

    @property
    def status(self) -> SolveStatus:
        """How the step's solve ended."""
        return self.outcome.status

    @property
    def ok(self) -> bool:
        """True when the command is usable (solved, damped or relaxed)."""
        return self.outcome.ok


class Stream:
    """Steps `controller` from `q0` at rest: iterate it for one `StreamStep` per period.

    After each step ``q`` becomes ``q + qdot dt`` (explicit Euler) and the command becomes the
    next step's previous command; `measure` (or `send`) replaces the integrated ``q`` by a
    measured one for the next step. The stream ends after `steps` steps (None: never), or
    after a step that must stop the run (`stopped_because` says why): an INFEASIBLE one, and a
    failed one when `stop_on_failure`; that step is yielded, and not integrated.

    `compiled` takes the controller's compiled step (`coopik.Controller.compiled_step`) when
    there is one, else the reference step, whose outcomes carry their `TaskProblem`. The
    first step is preceded by an untimed warm-up (`warm_up`). Used as a context manager, the
    block runs with one BLAS thread and without garbage-collector pauses, as
    `coopik.Controller.run` does (`coopik.threads`, `coopik.pauses`).
    """

    def __init__(
        self,
        controller: Controller,
        q0: ArrayLike,
        steps: int | None = None,
        *,
        compiled: bool = True,
        stop_on_failure: bool = True,
    ) -> None:
        if steps is not None and steps < 1:
            raise ValueError(f"a stream takes at least one step, got {steps}")
        self.controller = controller
        self.steps = steps
        self.stop_on_failure = stop_on_failure
        self.q: Array = controller.system.check_q(q0).copy()
        """The state the next step starts from (integrated, or measured: `measure`)."""
        self.qdot_prev: Array = np.zeros(controller.system.nq)
        """The last command (zeros before the first step: a stream starts from rest)."""
        self.k = 0
        """How many steps were taken."""
        self.fast: FastStep | None = controller.compiled_step() if compiled else None
        """The compiled step the stream takes (None: the reference step)."""
        self.declined = Counter[str]()
        """Per reason, how many steps the compiled step's kernel declined."""
        self.over_budget_steps = 0
        """Steps over the controller's ``step_budget`` (OVER_BUDGET, or answered late)."""
        self.stopped_because: str | None = None
        """Why the stream stopped before its end (None while it has not)."""
        self._take = self.fast.step if self.fast is not None else controller.outcome
        self._budget = controller.step_budget if controller.step_budget is not None else np.inf
        self._warm = False
        self._t_next: float | None = None
        self._exit = ExitStack()

    @property
    def t(self) -> float:
        """The time (s) of the next step: ``k dt``, or the measured time `measure` gave."""
        return self.k * self.controller.dt if self._t_next is None else self._t_next

    @property
    def done(self) -> bool:
        """True once the stream took its `steps` or stopped."""
        return self.stopped_because is not None or (self.steps is not None and self.k >= self.steps)

    @property
    def fast_steps(self) -> int:
        """How many steps the compiled kernel answered."""
        return self.k - self.declined.total() if self.fast is not None else 0

    def measure(self, q: ArrayLike, t: float | None = None) -> None:
        """Start the next step from the measured state `q` instead of the integrated one, at
        the robot's time `t` (s since the stream's start; None: ``k dt``), so the trajectory is
        read at the time the arms were measured, not at the count of steps taken."""
        self.q = self.controller.system.check_q(q).copy()
        self._t_next = t

    def warm_up(self) -> None:
        """One untimed step of each kind the stream may take, at the current state, discarded
        (`coopik.Controller._warm_up` says why); the first step does it when not done before,
        so call it before starting a clock."""
        self.controller._warm_up(self.fast, self.q, self.qdot_prev)
        self._warm = True

    def rehearse(self) -> None:
        """One step at the current state, discarded: a paced loop runs it just before a
        period starts, so the step that counts finds its code and data in the caches
        (`coopik.drive.loop`). Nothing of the stream changes (a warm-starting solver starts the
        next step from the rehearsal's answer, at nearly the same state)."""
        self._take(self.q, self.t, self.qdot_prev)

    def __iter__(self) -> Stream:
        return self

    def __next__(self) -> StreamStep:
        """Solve the step at ``(q, t)``, then integrate (unless it stops the stream)."""
        if self.done:
            raise StopIteration
        if not self._warm:
            self.warm_up()
        q, t = self.q, self.t
        outcome = self._take(q, t, self.qdot_prev)
        status = outcome.status
        late = status is SolveStatus.OVER_BUDGET or outcome.seconds > self._budget
        self.over_budget_steps += late
        if self.fast is not None and not outcome.compiled:
            self.declined[outcome.declined] += 1
        step = StreamStep(self.k, t, q, outcome)
        self.k += 1
        self._t_next = None
        if status is SolveStatus.INFEASIBLE or (self.stop_on_failure and not outcome.ok):
            message = outcome.message
            if not message.startswith(status.value):
                message = f"{status.value}: {message}"
            self.stopped_because = f"step {step.k} (t = {t:.3f} s): {message}"
            return step
        self.q = q + outcome.qdot * self.controller.dt
        self.qdot_prev = outcome.qdot
        return step

    def send(self, q: ArrayLike | None = None, t: float | None = None) -> StreamStep:
        """The next step, from the measured state `q` (None: the integrated one) at the robot's
        time `t` (None: ``k dt``; `measure`)."""
        if q is not None:
            self.measure(q, t)
        elif t is not None:
            self._t_next = t
        return next(self)

    def __enter__(self) -> Stream:
        self._exit.enter_context(one_blas_thread())
        self._exit.enter_context(no_gc_pauses())
        return self

    def __exit__(
        self,
        kind: type[BaseException] | None,
        error: BaseException | None,
        trace: TracebackType | None,
    ) -> None:
        self._exit.close()
