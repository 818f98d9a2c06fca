"""Random search for ur5_pair.yaml's start and target (how that file was found).

Two UR5s (example-robot-data) face each other; hand 2 is commanded to a pose facing hand 1.
The search samples starts (arm 1 reaching over arm 2) and targets, runs the minimum-norm case
and the obstacle-avoidance case, and prints the candidates where the first brings two links
into contact and the second keeps them apart, while both track the relative task, as YAML
to paste into ur5_pair.yaml.

    python configs/scenarios/search_ur5_pair.py --samples 60 --seed 0
"""

from __future__ import annotations

import copy
from pathlib import Path

import numpy as np
import yaml
from _search import face_hand_1, search

from coopik.runner import run_case
from coopik.scenario import ScenarioError, scenario_from_document

HERE = Path(__file__).parent


def candidate(base: dict, rng: np.random.Generator) -> dict:
    """The scenario with a random start (arm 1 leaning over arm 2) and hands-facing target."""
    doc = copy.deepcopy(base)
    q1 = [
        rng.uniform(-0.6, 0.6),
        rng.uniform(-1.6, -0.6),
        rng.uniform(0.3, 1.8),
        rng.uniform(-2.5, 0.0),
        rng.uniform(-2.0, 2.0),
        rng.uniform(-2.0, 2.0),
    ]
    q2 = [
        rng.uniform(-0.6, 0.6),
        rng.uniform(-2.4, -1.2),
        rng.uniform(0.3, 2.2),
        rng.uniform(-2.5, 0.0),
        rng.uniform(-2.0, 2.0),
        rng.uniform(-2.0, 2.0),
    ]
    doc["robots"][0]["q0"] = [round(x, 3) for x in q1]
    doc["robots"][1]["q0"] = [round(x, 3) for x in q2]
    face_hand_1(doc, rng, (0.1, 0.25))
    return doc


def outcome(doc: dict) -> tuple[float, float, float] | None:
    """(min-norm distance, avoidance distance, worst tracking error) or None."""
    try:
        scenario = scenario_from_document(doc, HERE / "ur5_pair.yaml")
    except ScenarioError:
        return None
    metrics = [run_case(scenario.case(name)).metrics for name in ("min-norm", "avoidance")]
    if not all(m["completed"] for m in metrics):
        return None
    error = max(m["max_position_error"] for m in metrics)
    return metrics[0]["min_obstacle_distance"], metrics[1]["min_obstacle_distance"], error


def accepted(doc: dict) -> str | None:
    """Minimum norm in contact, avoidance 1 cm clear, both tracking: the distances, else None."""
    result = outcome(doc)
    if result is None:
        return None
    d_min_norm, d_avoid, error = result
    if d_min_norm < -0.005 and d_avoid > 0.01 and error < 1e-3:
        return f"min-norm {d_min_norm:.4f} m, avoidance {d_avoid:.4f} m"
    return None


def main() -> None:
    base = yaml.safe_load((HERE / "ur5_pair.yaml").read_text())
    search(__doc__.splitlines()[0], base, candidate, accepted, samples=60)


if __name__ == "__main__":
    main()
