"""The pauses `Controller.run` keeps off its steps: a garbage collection, and numba loading code.

    PYTHONPATH=src OPENBLAS_NUM_THREADS=1 python benchmarks/pauses.py [--no-warm-up]

Prints, in this process: the objects the collector tracks with coopik loaded and a scenario
run, the time of a full collection (five, their range), and the cyclic garbage of runs of
``paper.yaml``'s ``obstacle+limits`` of two lengths (what keeping the collector off in the
loop lets pile up). Then the largest step times of ``infeasible.yaml``'s ``relax`` and of
``paper.yaml``'s ``qp-hard``, with the step each falls on: run first in this process, so numba
loads their code here; with ``--no-warm-up`` the run's warm-up (`Controller._warm_up`) is
skipped, and the loading falls on the steps. Run each mode in a fresh process.
"""

from __future__ import annotations

import argparse
import gc
import platform
import time
from pathlib import Path

import numpy as np

import coopik

SCENARIOS = Path(__file__).resolve().parent.parent / "configs" / "scenarios"


def largest_steps(scenario: str, case: str, count: int = 3) -> str:
    """The `count` largest step times of one run of the case (ms, at their steps)."""
    chosen = coopik.load_scenario(SCENARIOS / scenario).case(case)
    record = chosen.controller().run(chosen.q0, chosen.spec.duration)
    order = np.argsort(record.step_seconds)[::-1][:count]
    return ", ".join(f"{record.step_seconds[k] * 1e3:.2f} ms at step {k}" for k in order)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--no-warm-up", action="store_true", help="skip the run's warm-up")
    args = parser.parse_args()
    if args.no_warm_up:
        coopik.Controller._warm_up = lambda self, fast, q, qdot_prev: None
    print(f"{platform.processor() or platform.machine()}, python {platform.python_version()}")
    print(f"largest steps, relax:   {largest_steps('infeasible.yaml', 'relax')}")
    print(f"largest steps, qp-hard: {largest_steps('paper.yaml', 'qp-hard')}")
    case = coopik.load_scenario(SCENARIOS / "paper.yaml").case("obstacle+limits")
    controller = case.controller()
    controller.run(case.q0, 0.5)
    times = []
    for _ in range(5):
        start = time.perf_counter()
        gc.collect()
        times.append(time.perf_counter() - start)
    print(
        f"{len(gc.get_objects())} tracked objects; a full collection "
        f"{min(times) * 1e3:.1f}-{max(times) * 1e3:.1f} ms"
    )
    for duration in (0.5, 1.0, 2.0):
        while gc.collect():
            pass
        gc.disable()
        steps = controller.run(case.q0, duration).steps
        gc.enable()
        print(f"{steps} steps: {gc.collect()} objects of cyclic garbage")


if __name__ == "__main__":
    main()
