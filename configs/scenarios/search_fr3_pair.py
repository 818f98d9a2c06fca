"""Random search for fr3_pair.yaml's start and target (how that file was found).

Two FR3s (franky-sim's URDF) stand side by side, 0.6 m apart along y, both facing +x, as
franky-sim places them (a translation only). Each arm leans towards the other; hand 2 is
commanded to a pose facing hand 1. The search runs the avoidance and minimum-norm cases and
prints the candidates where minimum norm brings two links into contact and avoidance keeps
them apart, while both track the relative task and avoidance's commands stay inside what
franky lets through to an FR3 (below 0.8 of the URDF velocity limits, franky's Panda figures
of 2.175 rad/s on joints 1-4 being 0.83 of the FR3's 2.62; below 0.7 of the acceleration
limits, the Panda's 7.5 rad/s^2 on joint 2 being 0.75 of the FR3's 10), and where every
moving link of both robots, hands and fingers included, stays 5 cm above the floor over both
trajectories (franky-sim has a ground plane at z = 0, the bases' plane, which coopik's model
does not know: the lowest point of each capsule along the recorded q) and every joint stays
0.1 rad inside its range (neither case has a joint-limit task), as YAML to paste into
fr3_pair.yaml.

    python configs/scenarios/search_fr3_pair.py --samples 150 --seed 1
"""

from __future__ import annotations

import copy
import math
from pathlib import Path

import numpy as np
import yaml
from _search import face_hand_1, search

from coopik.runner import run_case
from coopik.scenario import Case, ScenarioError, scenario_from_document

HERE = Path(__file__).parent
FLOOR_CLEARANCE = 0.05
"""m: how far above franky-sim's ground plane (z = 0) every moving link must stay."""


def candidate(base: dict, rng: np.random.Generator) -> dict:
    """The scenario with a random start (each arm leaning towards the other) and target."""
    doc = copy.deepcopy(base)
    for k, side in ((0, 1.0), (1, -1.0)):
        q = [
            side * rng.uniform(0.2, 1.2),
            rng.uniform(-0.2, 1.0),
            rng.uniform(-1.0, 1.0),
            rng.uniform(-2.6, -1.0),
            rng.uniform(-1.5, 1.5),
            rng.uniform(1.0, 3.0),
            rng.uniform(-1.5, 1.5),
        ]
        doc["robots"][k]["q0"] = [round(x, 3) for x in q]
    face_hand_1(doc, rng, (0.12, 0.25))
    return doc


def floor_clearance(case: Case, q: np.ndarray) -> float:
    """The lowest point (m, world z) any moving capsule of `case`'s system reaches along the
    joint configurations `q` (one a row): franky-sim's ground plane is z = 0, which coopik's
    model does not know. The bases (``link0``) stand on it and are left out."""
    system = case.system
    moving = [c for c in system.capsules if not c.link.endswith("link0")]
    lowest = math.inf
    for row in q:
        system.update(row)
        for capsule in moving:
            pose = system.frame_pose(capsule.link)
            ends = pose[:3, :3] @ np.stack([capsule.a, capsule.b]).T + pose[:3, 3:4]
            lowest = min(lowest, float(ends[2].min()) - capsule.radius)
    return lowest


def outcome(doc: dict) -> tuple[float, ...] | None:
    """(min-norm distance, avoidance distance, worst tracking error, avoidance's velocity and
    acceleration ratios, lowest capsule point and smallest joint margin over both cases) or
    None."""
    try:
        scenario = scenario_from_document(doc, HERE / "fr3_pair.yaml")
        cases = [scenario.case(name) for name in ("min-norm", "avoidance")]
        runs = [run_case(case) for case in cases]
    except ScenarioError:
        return None
    metrics = [run.metrics for run in runs]
    if not all(m["completed"] for m in metrics):
        return None
    error = max(m["max_position_error"] for m in metrics)
    avoid = metrics[1]
    floor = min(floor_clearance(c, r.record.q) for c, r in zip(cases, runs, strict=True))
    return (
        metrics[0]["min_obstacle_distance"],
        avoid["min_obstacle_distance"],
        error,
        avoid["max_velocity_ratio"],
        avoid["max_acceleration_ratio"],
        floor,
        min(float(r.joint_margin.min()) for r in runs),
    )


def accepted(doc: dict) -> str | None:
    """The candidate's figures when it meets every condition of the module docstring."""
    result = outcome(doc)
    if result is None:
        return None
    d_min_norm, d_avoid, error, speed, accel, floor, margin = result
    if (
        d_min_norm < -0.005
        and d_avoid > 0.01
        and error < 1e-3
        and speed < 0.8
        and accel < 0.7
        and floor > FLOOR_CLEARANCE
        and margin > 0.1
    ):
        return (
            f"min-norm {d_min_norm:.4f} m, avoidance {d_avoid:.4f} m, "
            f"speed {speed:.2f}, acceleration {accel:.2f} of the limits, "
            f"lowest link {floor:.3f} m above the floor, joints {margin:.2f} rad inside"
        )
    return None


def main() -> None:
    base = yaml.safe_load((HERE / "fr3_pair.yaml").read_text())
    search(__doc__.splitlines()[0], base, candidate, accepted, samples=200)


if __name__ == "__main__":
    main()
