"""Robots coopik does not ship: capsule fitting time, cached loading, fit slack, step time.

    python benchmarks/fit.py [--repeat 300]

For each example-robot-data arm coopik is tested on (`coopik.packages.EXAMPLE_ROBOTS`): the
time to build a two-arm `DualArm` with an empty fit cache (every mesh fitted) and again with
the cache filled, the number of collision shapes and capsules, and the fit slack of the
fitted shapes (`coopik.fitting.fit_slack`, median of medians and worst). Then the median time
of one control step (`coopik.timing.step_breakdown`) at the closest approach of
configs/scenarios/ur5_pair.yaml (fitted capsules) against paper.yaml (the shipped robots'
URDF capsules), with the capsule kernels and with ``geometry="mesh"`` (coal, exact), and
ur5_pair.yaml's avoidance with its self-collision pairs added (`coopik.selfcollision`, SRDF
filter). For each arm, the self-collision candidates (one arm, at least two joints apart) and
how many of them its SRDF and the automatic collision matrix each remove, with the matrix's
time (computed, then read from its cache).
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
from coopik.packages import EXAMPLE_ROBOT_PREFIX, EXAMPLE_ROBOTS, example_robot_urdf
from coopik.runner import run_case
from coopik.selfcollision import WATCHED, candidate_pairs, self_collision_pairs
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


def self_pair_table() -> None:
    print(
        f"\n{'robot':<8}{'candidates':>12}{'SRDF removes':>14}{'matrix removes':>16}"
        f"{'matrix (s)':>12}{'cached (s)':>12}"
    )
    for name in EXAMPLE_ROBOTS:
        system = load_pair(name)
        urdf = example_robot_urdf(name)
        candidates = sum(r == WATCHED for r in candidate_pairs(system, system.capsules).values())
        srdf = self_collision_pairs(system, urdfs=[urdf])
        by_srdf = candidates - len(srdf.watched) if srdf.source.startswith("srdf") else None
        with tempfile.TemporaryDirectory() as cache:
            start = time.perf_counter()
            matrix = self_collision_pairs(system, srdf=[], cache=Path(cache))
            cold = time.perf_counter() - start
            start = time.perf_counter()
            self_collision_pairs(system, srdf=[], cache=Path(cache))
            warm = time.perf_counter() - start
        srdf_cell = "no SRDF" if by_srdf is None else str(by_srdf)
        print(
            f"{name:<8}{candidates:>12}{srdf_cell:>14}{candidates - len(matrix.watched):>16}"
            f"{cold:>12.2f}{warm:>12.3f}"
        )


def step_table(repeat: int) -> None:
    print(
        f"\n{'scenario / case':<38}{'pairs':>7}{'distances (us)':>16}{'step (us)':>11}"
        f"{'fast (us)':>11}"
    )
    rows = (("paper.yaml", "obstacle"), ("ur5_pair.yaml", "avoidance"))
    for scenario, case_name in rows:
        case = coopik.load_scenario(SCENARIOS / scenario).case(case_name)
        record = run_case(case).record
        k = int(np.argmin(record.min_distance))
        with_self = ("capsule+self",) if scenario == "ur5_pair.yaml" else ()
        for geometry in ("capsule", "mesh", *with_self):
            controller = case.controller()
            self_pairs = case.self_pairs() if geometry == "capsule+self" else ()
            controller.proximity = coopik.Proximity(
                case.system,
                case.sensors(),
                case.obstacles(),
                case.spec.proximity.arm_pairs,
                "capsule" if self_pairs else geometry,
                self_pairs,
            )
            times = step_breakdown(controller, record.q[k], float(record.t[k]), repeat)
            label = f"{scenario}/{case_name} {geometry}"
            print(
                f"{label:<38}{len(controller.proximity):>7}{times['distances'] * 1e6:>16.1f}"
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
    self_pair_table()
    step_table(args.repeat)


if __name__ == "__main__":
    main()
