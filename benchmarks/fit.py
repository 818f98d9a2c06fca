"""Robots coopik does not ship: capsule fitting time, cached loading, fit slack, step time.

    python benchmarks/fit.py [--repeat 300]

For each example-robot-data arm coopik is tested on (`coopik.packages.EXAMPLE_ROBOTS`): the
time to build a two-arm `DualArm` with an empty fit cache (every mesh fitted) and again with
the cache filled, the number of collision shapes and capsules, and the fit slack of the
fitted shapes (`coopik.fitting.fit_slack`, median of medians and worst). Then the median time
of one control step (`coopik.timing.step_breakdown`) at the closest approach of
configs/scenarios/ur5_pair.yaml (fitted capsules) against paper.yaml (the shipped robots'
URDF capsules), with the capsule kernels and with ``geometry="mesh"`` (coal, exact).
"""

from __future__ import annotations

import argparse
import os
import platform
import tempfile
import time
from pathlib import Path

import numpy as np

import coopik
from coopik.packages import EXAMPLE_ROBOT_PREFIX, EXAMPLE_ROBOTS
from coopik.runner import run_case
from coopik.timing import step_breakdown

SCENARIOS = Path(__file__).resolve().parent.parent / "configs" / "scenarios"


def load_pair(name: str) -> coopik.DualArm:
    """Two copies of an example-robot-data arm, the second facing the first 0.9 m away."""
    urdf, hand = EXAMPLE_ROBOTS[name]
    base = np.eye(4)
    base[:3, :3] = np.diag([-1.0, -1.0, 1.0])
    base[:3, 3] = [0.9, 0.0, 0.0]
    arm = EXAMPLE_ROBOT_PREFIX + urdf
    return coopik.DualArm.from_arms(coopik.Arm(arm, hand), coopik.Arm(arm, hand, base=base))


def fit_table() -> None:
    print(
        f"{'robot':<8}{'fit (s)':>9}{'cached (s)':>12}{'shapes':>8}{'capsules':>10}"
        f"{'slack median (mm)':>19}{'worst (mm)':>12}"
    )
    for name in EXAMPLE_ROBOTS:
        with tempfile.TemporaryDirectory() as cache:
            os.environ["COOPIK_CACHE_DIR"] = cache
            start = time.perf_counter()
            system = load_pair(name)
            cold = time.perf_counter() - start
            start = time.perf_counter()
            load_pair(name)
            warm = time.perf_counter() - start
        del os.environ["COOPIK_CACHE_DIR"]
        fitted = [s for s in system.shapes if s.kind in ("mesh", "box")]
        median = 1e3 * float(np.median([s.slack_median for s in fitted]))
        worst = 1e3 * max(s.slack_worst for s in fitted)
        print(
            f"{name:<8}{cold:>9.2f}{warm:>12.2f}{len(system.shapes):>8}"
            f"{len(system.capsules):>10}{median:>19.1f}{worst:>12.1f}"
        )


def step_table(repeat: int) -> None:
    print(
        f"\n{'scenario / case':<30}{'pairs':>7}{'distances (us)':>16}{'step (us)':>11}"
        f"{'fast (us)':>11}"
    )
    for scenario, case_name in (("paper.yaml", "obstacle"), ("ur5_pair.yaml", "avoidance")):
        case = coopik.load_scenario(SCENARIOS / scenario).case(case_name)
        record = run_case(case).record
        k = int(np.argmin(record.min_distance))
        for geometry in ("capsule", "mesh"):
            controller = case.controller()
            controller.proximity = coopik.Proximity(
                case.system,
                case.sensors(),
                case.obstacles(),
                case.spec.proximity.arm_pairs,
                geometry,
            )
            times = step_breakdown(controller, record.q[k], float(record.t[k]), repeat)
            label = f"{scenario}/{case_name} {geometry}"
            print(
                f"{label:<30}{len(controller.proximity):>7}{times['distances'] * 1e6:>16.1f}"
                f"{times['step'] * 1e6:>11.1f}{times['fast'] * 1e6:>11.1f}"
            )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=300)
    args = parser.parse_args()
    print(
        f"{platform.processor() or platform.machine()}, python {platform.python_version()}, "
        f"{os.cpu_count()} cores"
    )
    fit_table()
    step_table(args.repeat)


if __name__ == "__main__":
    main()
