"""Where a control step's time goes: each phase of `Controller.step`, timed on its own.

The phases are the ones of the step pipeline: kinematics (`DualArm.update`), distances
(`Proximity.read`), task and constraint rows, assembly into a `TaskProblem`, and the solve;
``step`` is the whole `Controller.step` timed as one call, ``fast`` the whole compiled step
(`coopik.fast.FastStep.step`; NaN when the controller is not one the fast step compiles).
Medians over repeats, in seconds: this machine is shared, so compare phases and solvers within
one run, not against numbers from another.
"""

from __future__ import annotations

import time
from collections.abc import Callable

import numpy as np

from .assemble import stack_rows
from .controller import Controller
from .fast import FastStep
from .state import StepState

PHASES = ("kinematics", "distances", "rows", "assembly", "solve", "step", "fast")


def step_breakdown(
    controller: Controller,
    q: np.ndarray,
    t: float = 0.0,
    repeat: int = 200,
    qdot_prev: np.ndarray | None = None,
) -> dict[str, float]:
    """Median time (s) of each phase of one step at ``(q, t)`` over `repeat` repeats, after
    the command `qdot_prev` (None: from rest; acceleration limits bound the change from it)."""
    system, proximity = controller.system, controller.proximity
    clock = time.perf_counter
    samples: dict[str, list[float]] = {phase: [] for phase in PHASES}
    for _ in range(repeat):
        t0 = clock()
        system.update(q)
        t1 = clock()
        pairs = proximity.read() if proximity is not None else None
        t2 = clock()
        state = StepState(t, system, pairs, qdot_prev)
        main = controller.primary.rows(state)
        rows = [task.rows(state) for task in controller.secondary]
        limits = [constraint.rows(state) for constraint in controller.constraints]
        t3 = clock()
        problem = stack_rows(main, rows, controller.damping, limits)
        t4 = clock()
        controller.solver.solve(problem)
        t5 = clock()
        for phase, seconds in zip(
            PHASES, (t1 - t0, t2 - t1, t3 - t2, t4 - t3, t5 - t4), strict=False
        ):
            samples[phase].append(seconds)
        samples["step"].append(_timed(lambda: controller.step(q, t, qdot_prev)))
    fast = _fast_step(controller)
    if fast is not None:
        fast.step(q, t, qdot_prev)  # compiles, or loads the kernels from numba's cache, untimed
        samples["fast"] = [_timed(lambda: fast.step(q, t, qdot_prev)) for _ in range(repeat)]
    return {
        phase: float(np.median(samples[phase])) if samples[phase] else float("nan")
        for phase in PHASES
    }


def _fast_step(controller: Controller):
    """The controller's `coopik.fast.FastStep` (its own, or a new one for a controller built
    with ``fast=False``), or None when the controller has a part the fast step does not
    compile."""
    own = controller.compiled_step()
    if own is not None:
        return own
    try:
        return FastStep(controller)
    except ValueError:
        return None


def _timed(call: Callable[[], object]) -> float:
    start = time.perf_counter()
    call()
    return time.perf_counter() - start
