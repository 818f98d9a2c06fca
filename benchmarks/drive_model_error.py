"""A base placement error on the MuJoCo backend: open loop against closed loop (issue 20, item 6).

    PYTHONPATH=src python benchmarks/drive_model_error.py [--seconds 3.5]

``carry.yaml``'s ``cooperative`` case (the box welded to both hands) driven on `MujocoArms`,
without and with arm 2's base off by 5 mm along x and 0.5 degrees about z, open loop (the
commands of coopik's own integrated state, as ``coopik run --sim`` plays them) and closed loop
(solved from the measured state). Prints per row the measured relative error (coopik's model
at the measured joints against the relative target, the largest over the run) and the largest
internal force on the box (`coopik.sim.play.internal_wrench`). Then, for what the measured
joints do see, ``paper.yaml``'s ``obstacle+limits`` (no object) with the commands reaching the
joints 3 periods late, open and closed loop. Deterministic: the backend is lock-step.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from coopik.drive.loop import LoopOptions, drive
from coopik.drive.mujoco import MujocoArms
from coopik.drive.report import summary
from coopik.scenario import load_scenario

SCENARIOS = Path(__file__).resolve().parent.parent / "configs" / "scenarios"
BASE_ERROR = [0.005, 0.0, 0.0, 0.0, 0.0, float(np.deg2rad(0.5))]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=3.5, help="robot time per row (s)")
    args = parser.parse_args()
    case = load_scenario(SCENARIOS / "carry.yaml").case("cooperative")
    controller = case.controller()
    print("| base error | loop | relative error (mm) | (mrad) | internal force (N) |")
    print("|---|---|---:|---:|---:|")
    for error in (None, BASE_ERROR):
        for feedback in (False, True):
            arms = MujocoArms(case, controller.dt, base_error=error)
            options = LoopOptions(args.seconds, late_steps=10**9, feedback=feedback)
            s = summary(drive(controller, arms, options), case, "mujoco")
            print(
                f"| {'5 mm, 0.5 deg' if error else 'none'} | {'closed' if feedback else 'open'} "
                f"| {s['max_relative_error_m'] * 1e3:.3f} "
                f"| {s['max_relative_error_rad'] * 1e3:.3f} | {max(arms.internal_force):.1f} |"
            )
    paper = load_scenario(SCENARIOS / "paper.yaml").case("obstacle+limits")
    controller = paper.controller()
    print("\n| command delay | loop | relative error (mm) | (mrad) |")
    print("|---|---|---:|---:|")
    for feedback in (False, True):
        arms = MujocoArms(paper, controller.dt, delay=3)
        options = LoopOptions(args.seconds, late_steps=10**9, feedback=feedback)
        s = summary(drive(controller, arms, options), paper, "mujoco")
        print(
            f"| 3 periods | {'closed' if feedback else 'open'} "
            f"| {s['max_relative_error_m'] * 1e3:.3f} | {s['max_relative_error_rad'] * 1e3:.3f} |"
        )


if __name__ == "__main__":
    main()
