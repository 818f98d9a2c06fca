"""Time one whole control step and its phases, per solver, on the shipped paper scenario.

    python benchmarks/step.py [--case obstacle+limits] [--repeat 300]

Prints the median of every phase (kinematics, distances, task rows, assembly, solve) and of the
whole `Controller.step`, in microseconds, at the configuration where the case comes closest to
collision (most rows active); ``fast`` is the whole compiled step (`coopik.fast.FastStep.step`),
``nan`` for the solvers it does not compile. A case with ``priority`` adds a last row for
its own hierarchy solver (the others solve it flat).
"""

from __future__ import annotations

import argparse
import platform
from pathlib import Path

import numpy as np

import coopik
from coopik.runner import run_case
from coopik.threads import one_blas_thread
from coopik.timing import PHASES, step_breakdown

PAPER = Path(__file__).resolve().parent.parent / "configs" / "scenarios" / "paper.yaml"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scenario", default=str(PAPER))
    parser.add_argument("--case", default="obstacle+limits")
    parser.add_argument("--repeat", type=int, default=300)
    args = parser.parse_args()
    case = coopik.load_scenario(args.scenario).case(args.case)
    record = run_case(case).record
    k = int(np.argmin(record.min_distance))
    q, t = record.q[k], float(record.t[k])
    print(f"{platform.processor() or platform.machine()}, python {platform.python_version()}")
    print(f"{case.name} at t = {t:.3f} s (closest approach, {record.min_distance[k]:.3f} m)")
    print(f"{'solver':<21}" + "".join(f"{phase:>12}" for phase in PHASES) + "   (us, medians)")
    previous = record.qdot[k - 1] if k else None  # the acceleration limits' reference
    controllers = [(solver, case.controller(solver)) for solver in coopik.available_solvers()]
    if case.spec.priority is not None:  # the case's own hierarchy, after the flat solvers
        own = case.controller()
        controllers.append((own.solver.name, own))
    for name, controller in controllers:
        with one_blas_thread():  # as in Controller.run
            times = step_breakdown(controller, q, t, args.repeat, previous)
        print(f"{name:<21}" + "".join(f"{times[p] * 1e6:>12.1f}" for p in PHASES))
    compiled = case.controller()
    fast = compiled.compiled_step()
    if fast is not None:
        fast.step(q, t, previous)
        pairs = len(compiled.proximity.labels) if compiled.proximity is not None else 0
        print(f"compiled step: {fast.pairs_read} of {pairs} pairs read here")
        if compiled.solver.name == "daqp-direct":  # how often daqp was not needed
            fast.active_set_steps = 0
            steps = compiled.run(case.q0, case.spec.duration).steps
            print(f"whole run: {fast.active_set_steps} of {steps} steps without a daqp call")


if __name__ == "__main__":
    main()
