"""What the scenario searches (search_*_pair.py) share: a hands-facing target and the loop
that samples candidates and prints the accepted ones as YAML to paste into the scenario."""

from __future__ import annotations

import argparse
import math
from collections.abc import Callable

import numpy as np
import yaml


def face_hand_1(doc: dict, rng: np.random.Generator, height: tuple[float, float]) -> None:
    """Set `doc`'s second waypoint to a random pose of hand 2 facing hand 1: up to 0.1 m off
    along x and y, `height` (m) apart along z, turned about z at random."""
    target = doc["task"]["waypoints"][1]
    target["position"] = [
        round(rng.uniform(-0.1, 0.1), 3),
        round(rng.uniform(-0.1, 0.1), 3),
        round(rng.uniform(*height), 3),
    ]
    target["rpy"] = [math.pi, 0.0, round(rng.uniform(-math.pi, math.pi), 3)]


def search(
    description: str,
    base: dict,
    candidate: Callable[[dict, np.random.Generator], dict],
    accepted: Callable[[dict], str | None],
    samples: int,
) -> None:
    """Parse ``--samples`` and ``--seed``, then for each sample print the candidate scenario's
    ``robots`` and ``task`` as YAML when `accepted` describes it (None: rejected)."""
    parser = argparse.ArgumentParser(description=description)
    parser.add_argument("--samples", type=int, default=samples)
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    rng = np.random.default_rng(args.seed)
    for k in range(args.samples):
        doc = candidate(base, rng)
        verdict = accepted(doc)
        if verdict is not None:
            print(f"# sample {k}: {verdict}")
            print(yaml.safe_dump({"robots": doc["robots"], "task": doc["task"]}), flush=True)
