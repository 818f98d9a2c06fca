"""Robots coopik does not ship: capsule fits (time, capsules, slack, links measured exactly),
self pairs, and the step time.

    python benchmarks/fit.py [--repeat 300] [--robots ur5 panda ...] [--tables fits steps ...]

For each robot of the tests (the example-robot-data arms `coopik.packages.EXAMPLE_ROBOTS` as a
facing pair, and the zoo's robots of tests/test_zoo.py), with an empty fit cache: the time to
build the `DualArm` (every mesh fitted; wall and this process's CPU, the steadier figure on a
shared machine), the collision shapes and capsules, and per link the
slack measured here by brute force (`measured_slack`: points drawn on the surface of the
capsules' union, coal's distance to the element), its median and worst over the links, the
worst bound the fit reports (`coopik.fitting`) and the links it leaves to be measured exactly
(`coopik.shapes.LinkShape.loose`; none before the fit had that choice). Run with
``PYTHONPATH`` at an older checkout's ``src`` for the fit before. Then, per arm, the
self-collision candidates and how many of them its SRDF and the automatic collision matrix
remove, and the median time of one control step (`coopik.timing.step_breakdown`) at the
closest approach of configs/scenarios/ur5_pair.yaml (fitted capsules) against paper.yaml (the
shipped robots' URDF capsules), with the capsule kernels, with ``geometry="mesh"`` (coal,
exact), with ur5_pair.yaml's self-collision pairs added (`coopik.selfcollision`), and with the
loose links' pairs measured exactly as a scenario does by default.
"""

from __future__ import annotations

import argparse
import os
import platform
import tempfile
import time
from pathlib import Path

import coal
import numpy as np

import coopik
from coopik.packages import EXAMPLE_ROBOT_PREFIX, EXAMPLE_ROBOTS, example_robot_urdf
from coopik.runner import run_case
from coopik.selfcollision import WATCHED, candidate_pairs, self_collision_pairs
from coopik.timing import step_breakdown

SCENARIOS = Path(__file__).resolve().parent.parent / "configs" / "scenarios"


ZOO = {  # tests/test_zoo.py's robots: one URDF with both hands, or one arm as a facing pair
    "pr2": ("pr2_description/urdf/pr2.urdf", ("l_gripper_tool_frame", "r_gripper_tool_frame")),
    "baxter": ("baxter_description/urdf/baxter.urdf", ("left_hand_link", "right_hand_link")),
    "tiago-dual": (
        "tiago_description/robots/tiago_dual.urdf",
        ("arm_left_tool_link", "arm_right_tool_link"),
    ),
    "z1": ("z1_description/urdf/z1.urdf", "gripperStator"),
    "so101": ("so_arm_description/urdf/so101.urdf", "gripper_frame_link"),
}
ROBOTS = {**EXAMPLE_ROBOTS, **ZOO}


def load_pair(name: str) -> coopik.DualArm:
    """A two-armed robot of `ROBOTS`, or two copies of an arm, the second facing the first
    0.9 m away."""
    urdf, hand = ROBOTS[name]
    arm = EXAMPLE_ROBOT_PREFIX + urdf
    if isinstance(hand, tuple):
        return coopik.DualArm.from_urdf(arm, hand)
    base = np.eye(4)
    base[:3, :3] = np.diag([-1.0, -1.0, 1.0])
    base[:3, 3] = [0.9, 0.0, 0.0]
    return coopik.DualArm.from_arms(coopik.Arm(arm, hand), coopik.Arm(arm, hand, base=base))


def _union_surface(a: np.ndarray, b: np.ndarray, r: np.ndarray, spacing: float, rng) -> np.ndarray:
    """Points drawn uniformly on each capsule's surface (about one per `spacing` squared),
    those inside another capsule dropped: points of the union's surface."""
    out = []
    for k in range(len(r)):
        d = b[k] - a[k]
        length = float(np.linalg.norm(d))
        u = d / length if length > 1e-12 else np.array([0.0, 0.0, 1.0])
        n = int(np.ceil((4 * np.pi * r[k] ** 2 + 2 * np.pi * r[k] * length) / spacing**2))
        e1 = np.cross(u, [1.0, 0.0, 0.0] if abs(u[0]) < 0.9 else [0.0, 1.0, 0.0])
        e1 /= np.linalg.norm(e1)
        e2 = np.cross(u, e1)
        g = rng.normal(size=(n, 3))
        g /= np.linalg.norm(g, axis=1, keepdims=True)  # a direction, uniform on the sphere
        along = rng.uniform(0.0, length + 4.0 * r[k] / 3.0, n)  # cylinder : sphere areas
        on_cyl = along < length
        radial = g[:, :1] * e1 + g[:, 1:2] * e2
        radial /= np.maximum(np.linalg.norm(radial, axis=1, keepdims=True), 1e-12)
        cyl = a[k] + along[:, None] * u + r[k] * radial
        w = g @ u
        sph = np.where((w >= 0)[:, None], b[k], a[k]) + r[k] * g
        out.append(np.where(on_cyl[:, None], cyl, sph))
    points = np.vstack(out)
    inside = np.zeros(len(points), dtype=bool)
    for k in range(len(r)):
        d = b[k] - a[k]
        s = np.clip((points - a[k]) @ d / max(float(d @ d), 1e-24), 0.0, 1.0)
        inside |= np.linalg.norm(points - a[k] - s[:, None] * d, axis=1) < r[k] - 1e-9
    return points[~inside]


def measured_slack(shape, spacing: float = 0.004, seed: int = 0) -> float:
    """Brute force, independent of `coopik.fitting`: the largest distance (coal, to the
    element's own triangles or primitive) of points drawn on the surface of the union of
    `shape`'s capsules (a `coopik.shapes.LinkShape`). A lower estimate of the slack (the
    points miss the exact worst place by up to about `spacing`)."""
    a = np.array([c.a for c in shape.capsules])
    b = np.array([c.b for c in shape.capsules])
    r = np.array([c.radius for c in shape.capsules])
    points = _union_surface(a, b, r, spacing, np.random.default_rng(seed))
    M = shape.placement
    element = coal.Transform3s(M.rotation, M.translation)
    dot = coal.Sphere(1e-9)
    request, result = coal.DistanceRequest(), coal.DistanceResult()
    worst = 0.0
    for p in points:
        result.clear()
        d = coal.distance(
            dot, coal.Transform3s(np.eye(3), p), shape.geometry, element, request, result
        )
        worst = max(worst, d)
    return worst


def _base_name(link: str) -> str:
    return link.removeprefix("arm1_").removeprefix("arm2_")


def fit_table(names: list[str]) -> None:
    print(
        f"{'robot':<11}{'fit (s)':>8}{'cpu (s)':>8}{'shapes':>7}{'capsules':>9}{'links':>6}"
        f"{'slack median':>13}{'worst':>7}{'bound':>7}{'exact':>6}  (mm; exact: links)"
    )
    for name in names:
        with tempfile.TemporaryDirectory() as cache:
            os.environ["COOPIK_CACHE_DIR"] = cache
            start, cpu = time.perf_counter(), time.process_time()
            system = load_pair(name)
            cold, cpu = time.perf_counter() - start, time.process_time() - cpu
        del os.environ["COOPIK_CACHE_DIR"]
        per_link: dict[str, float] = {}
        bound, loose = 0.0, set()
        seen = set()
        for shape in system.shapes:
            if shape.kind not in ("mesh", "box", "cylinder"):
                continue
            link = _base_name(shape.link)
            if (link, shape.name.removeprefix("arm1_").removeprefix("arm2_")) in seen:
                continue  # the other arm's copy
            seen.add((link, shape.name.removeprefix("arm1_").removeprefix("arm2_")))
            per_link[link] = max(per_link.get(link, 0.0), measured_slack(shape))
            bound = max(bound, shape.slack_worst)
            if getattr(shape, "loose", False):  # the fit before FIT_VERSION 2 had no such choice
                loose.add(link)
        slacks = 1e3 * np.array(list(per_link.values()))
        print(
            f"{name:<11}{cold:>8.1f}{cpu:>8.1f}{len(system.shapes):>7}{len(system.capsules):>9}"
            f"{len(per_link):>6}{np.median(slacks):>13.1f}{slacks.max():>7.1f}"
            f"{1e3 * bound:>7.1f}{len(loose):>6}  {', '.join(sorted(loose))}",
            flush=True,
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
        f"\n{'scenario / case':<44}{'pairs':>7}{'distances (us)':>16}{'step (us)':>11}"
        f"{'fast (us)':>11}"
    )
    rows = (("paper.yaml", "obstacle"), ("ur5_pair.yaml", "avoidance"))
    for scenario, case_name in rows:
        case = coopik.load_scenario(SCENARIOS / scenario).case(case_name)
        record = run_case(case).record
        k = int(np.argmin(record.min_distance))
        more = ("capsule+self", "capsule+exact-loose") if scenario == "ur5_pair.yaml" else ()
        sensors = case.sensors()
        for geometry in ("capsule", "mesh", *more):
            controller = case.controller()
            self_pairs = case.self_pairs() if geometry == "capsule+self" else ()
            kind = "mesh" if geometry == "mesh" else "capsule"
            args = (case.system, sensors, case.obstacles(), case.spec.proximity.arm_pairs, kind)
            controller.proximity = coopik.Proximity(*args, self_pairs)
            if geometry == "capsule+exact-loose":  # a scenario's default (proximity.exact_above)
                watched = {c.link for c in sensors}
                loose = {s.link for s in case.system.shapes if getattr(s, "loose", False)}
                loose &= watched
                labels = controller.proximity.labels
                exact = [label for label in labels if set(label.split("|")) & loose]
                controller.proximity = coopik.Proximity(*args, (), exact)
            times = step_breakdown(controller, record.q[k], float(record.t[k]), repeat)
            label = f"{scenario}/{case_name} {geometry}"
            print(
                f"{label:<44}{len(controller.proximity):>7}{times['distances'] * 1e6:>16.1f}"
                f"{times['step'] * 1e6:>11.1f}{times['fast'] * 1e6:>11.1f}",
                flush=True,
            )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=300)
    parser.add_argument("--robots", nargs="+", choices=list(ROBOTS), default=list(ROBOTS))
    tables = ("fits", "self-pairs", "steps")
    parser.add_argument("--tables", nargs="+", choices=tables, default=list(tables))
    args = parser.parse_args()
    print(
        f"{platform.processor() or platform.machine()}, python {platform.python_version()}, "
        f"{os.cpu_count()} cores, load average {os.getloadavg()[0]:.1f}"
    )
    if "fits" in args.tables:
        fit_table(args.robots)
    if "self-pairs" in args.tables:
        self_pair_table()
    if "steps" in args.tables:
        step_table(args.repeat)


if __name__ == "__main__":
    main()
