"""``coopik run``: run a scenario's cases, save per-case results and the figures."""

from __future__ import annotations

import argparse
import time
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from .. import plots
from ..replay import write_replays
from ..results import CaseResult, watched_line
from ..runner import run_case
from ..scenario import load_scenario
from ._common import positive, progress_bar


def _number(value: float | None) -> str:
    """A distance or margin for the table; None (no pair watched, or every joint continuous)
    as ``none``."""
    return "none" if value is None else f"{value:.4f}"


def summary_table(results: Sequence[CaseResult]) -> str:
    """A short table of the metrics that tell the cases apart."""
    head = (
        f"{'case':<18}{'steps':>6}{'min dist (m)':>14}{'collided':>10}"
        f"{'min margin (rad)':>18}{'limit viol.':>12}{'pos err (m)':>13}{'rot err (rad)':>14}"
        f"{'step (us)':>11}"
    )
    lines = [head, "-" * len(head)]
    for r in results:
        m = r.metrics
        lines.append(
            f"{r.case:<18}{m['steps']:>6}{_number(m['min_obstacle_distance']):>14}"
            f"{'yes' if m['collided'] else 'no':>10}{_number(m['min_joint_limit_margin']):>18}"
            f"{'yes' if m['joint_limits_violated'] else 'no':>12}"
            f"{m['max_position_error']:>13.2e}{m['max_orientation_error']:>14.2e}"
            f"{m['step_time_us']['median']:>11.0f}"
        )
    return "\n".join(lines)


def cmd_run(args: argparse.Namespace) -> int:
    """``coopik run``: run a scenario's cases, save per-case results and the figures."""
    started = time.perf_counter()
    scenario = load_scenario(args.scenario)
    names = [args.case] if args.case else list(scenario.cases)
    cases = [scenario.case(name) for name in names]
    if args.solver:
        for case in cases:
            case.controller(args.solver)  # an unknown solver fails here, before any run
    out = Path(args.out)
    results = []
    for case in cases:
        result = run_case(
            case, solver=args.solver, duration=args.duration, on_step=progress_bar(case.name)
        )
        result.save(out)
        results.append(result)
    proximities = [case.proximity() for case in cases]
    plots.plot_obstacle_distance(results, out / "distance_to_obstacles.png")
    plots.plot_joint_limit_distance(results, out / "distance_to_joint_limits.png")
    plots.plot_snapshots(results, proximities, out / "snapshots.png")
    limits = np.max([case.system.velocity_limit for case in cases], axis=0)
    plots.plot_joint_speed(results, out / "joint_speed.png", velocity_limit=limits)
    if args.html:  # after save(), which replaces each case folder whole
        write_replays(zip(results, cases, strict=True), out)
    print(summary_table(results))
    print("\n".join(watched_line(r) for r in results))
    print(f"results in {out}/ ({time.perf_counter() - started:.1f} s)")
    return 0


def register(sub: argparse._SubParsersAction) -> None:
    """Add ``coopik run`` to the subcommands."""
    run = sub.add_parser(
        "run",
        help="run a YAML scenario and save trajectories, metrics and figures",
        description="Run every case of a scenario file (or one with --case); write "
        "DIR/<case>/{trajectory.csv,trajectory.npz,metrics.json} and the figures "
        "distance_to_obstacles.png, distance_to_joint_limits.png, snapshots.png, joint_speed.png.",
        epilog="example: coopik run configs/scenarios/paper.yaml --case obstacle+limits",
    )
    run.add_argument("scenario", help="scenario YAML file")
    run.add_argument("--case", help="run only this case")
    run.add_argument(
        "--solver", help="override the scenario's solver (see coopik.available_solvers)"
    )
    run.add_argument("--out", default="out", help="output folder (default: out)")
    run.add_argument("--duration", type=positive(float), help="override the run's duration (s)")
    run.add_argument(
        "--html",
        action="store_true",
        help="also write DIR/<case>/replay.html, an offline 3D replay (open it in a browser)",
    )
    run.set_defaults(func=cmd_run)
