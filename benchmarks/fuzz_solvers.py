"""Fuzz every solver with hostile step problems and count what goes wrong.

Draws ``--problems`` problems with `coopik.bench.fuzz.fuzz_problem` (seeds ``--seed`` on),
answers each with every installed solver (a fresh object per solve, after one warm-up solve per
solver so that imports and compilation are not timed) and classes each answer
(`coopik.bench.fuzz.OUTCOMES`): crashed, NaN, wrong (marked usable but missing a row or costing
more than the best answer), false infeasible (INFEASIBLE where a linear program finds a
feasible point), over budget (status over_budget, or longer than the solvers' time limit).
Prints one row per solver, the totals, the machine, and up to ``--show`` examples of each bad
outcome (seed, solver, message) so that each can be reproduced.

Usage: ``PYTHONPATH=src python benchmarks/fuzz_solvers.py [--problems N] [--seed S]
[--cost-decades D] [--show K]``
"""

from __future__ import annotations

import argparse
import collections
import time
import warnings

import numpy as np

from coopik.bench.fuzz import COST_DECADES, OUTCOMES, classify, fuzz_problem
from coopik.bench.measure import machine_info
from coopik.solvers import available_solvers, make_solver

BAD = ("crashed", "nan", "wrong", "false_infeasible", "over_budget")


def weight_spread(weights: np.ndarray) -> float:
    """The largest positive weight over the smallest (1 for fewer than one)."""
    positive = weights[weights > 0]
    return float(positive.max() / positive.min()) if positive.size else 1.0


def main() -> None:
    """Parse the arguments, run the campaign, print the counts."""
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--problems", type=int, default=2000)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--cost-decades", type=float, default=COST_DECADES)
    parser.add_argument("--show", type=int, default=3)
    args = parser.parse_args()
    warnings.simplefilter("ignore")  # backends' warnings end up in the messages
    solvers = available_solvers()
    warm = fuzz_problem(np.random.default_rng(2**32 - 1), 1.0)
    for name in solvers:
        make_solver(name).solve(warm)
    counts: dict[str, collections.Counter[str]] = {name: collections.Counter() for name in solvers}
    examples: dict[str, list[str]] = collections.defaultdict(list)
    worst = dict.fromkeys(solvers, 0.0)
    wrong: dict[int, tuple[float, float]] = {}  # seed: (damping, weight spread)
    start = time.perf_counter()
    for seed in range(args.seed, args.seed + args.problems):
        problem = fuzz_problem(np.random.default_rng(seed), args.cost_decades)
        for verdict in classify(problem, solvers):
            counts[verdict.solver][verdict.outcome] += 1
            worst[verdict.solver] = max(worst[verdict.solver], verdict.seconds)
            if verdict.outcome == "wrong":
                wrong[seed] = (problem.damping, weight_spread(problem.weights))
            if verdict.outcome in BAD and len(examples[verdict.outcome]) < args.show:
                examples[verdict.outcome].append(
                    f"seed {seed} {verdict.solver} ({verdict.status}, {verdict.seconds:.3f} s): "
                    f"{verdict.message[:100]}"
                )
    elapsed = time.perf_counter() - start
    width = max(len(name) for name in solvers)
    print(
        f"{args.problems} problems (seeds {args.seed}..{args.seed + args.problems - 1}, weights "
        f"10^+-{args.cost_decades:g}), {len(solvers)} solvers, {elapsed:.0f} s"
    )
    print(f"{'solver':<{width}}" + "".join(f"{o[:10]:>11}" for o in OUTCOMES) + f"{'max s':>8}")
    total: collections.Counter[str] = collections.Counter()
    for name in solvers:
        total.update(counts[name])
        row = "".join(f"{counts[name][o]:>11d}" for o in OUTCOMES)
        print(f"{name:<{width}}{row}{worst[name]:>8.3f}")
    print(f"{'all':<{width}}" + "".join(f"{total[o]:>11d}" for o in OUTCOMES))
    print(f"tried {sum(total.values())} solves; " + ", ".join(f"{o} {total[o]}" for o in BAD))
    if wrong:
        damping, spread = np.array(list(wrong.values())).T
        print(
            f"wrong answers on {len(wrong)} problems: damping {damping.min():.1e}.."
            f"{damping.max():.1e}, positive weights spanning {spread.min():.1e}.."
            f"{spread.max():.1e} (largest / smallest)"
        )
    for outcome in BAD:
        for line in examples[outcome]:
            print(f"  {outcome}: {line}")
    print("machine:", machine_info())


if __name__ == "__main__":
    main()
