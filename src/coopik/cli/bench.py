"""``coopik bench``: time and cross-check every solver on the same recorded problems."""

from __future__ import annotations

import argparse
import sys

from .. import defaults
from ._common import EXIT_BAD_INPUT, positive


def cmd_bench(args: argparse.Namespace) -> int:
    """``coopik bench``: time and cross-check every solver on the same recorded problems.

    Exit status 0, 1 when ``--check`` finds a solver that disagrees with the reference, 2 for
    bad input (a scenario that does not load, an unknown solver).
    """
    from .. import bench
    from ..solvers import available_solvers
    from ._progress import labelled_progress

    listed = [n.strip() for n in (args.solvers or "").split(",") if n.strip()]
    try:
        names = bench.check_solvers(list(dict.fromkeys(listed)) or available_solvers())
    except ValueError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    paths = args.scenarios or ([] if args.random else [bench.default_scenario()])
    if args.step and not paths:
        print(
            "error: --step times the control steps of scenario cases: name a scenario",
            file=sys.stderr,
        )
        return EXIT_BAD_INPUT
    progress = labelled_progress()
    if args.latency:
        return _latency(args, paths, progress)
    runs = bench.record_runs(paths, args.case, duration=args.duration, on_progress=progress)
    problems = [p for run in runs for p in run.problems()]
    if args.random:
        nq, m, k = args.size
        problems += bench.random_problems(args.random, nq, m, k, args.seed)
    result = bench.replay(problems, names, args.repeat, on_progress=progress)
    print(bench.format_table(result))
    document = result.to_json()
    passed = True
    if args.check:
        report, passed = bench.format_check(result, args.tolerance)
        document["check"] = {
            "tolerance": args.tolerance,
            "passed": passed,
            "disagreements": [
                {"solver": d.solver, "problem": d.index, "deviation": d.deviation}
                for d in result.disagreements(args.tolerance)
            ],
        }
        print()
        print(report)
    if args.step:
        timings = bench.time_steps(runs, names, args.step_repeat, on_progress=progress)
        document["step_breakdown"] = [t.to_json() for t in timings]
        print()
        print(f"one control step by phase (us, medians of {args.step_repeat}):")
        print(bench.format_steps(timings))
    if args.json:
        print(f"raw numbers in {bench.write_json(document, args.json)}")
    if args.plot:
        print(f"time distributions in {bench.plot_times(result, args.plot)}")
    return 0 if passed else 1


def _latency(args: argparse.Namespace, paths: list, progress) -> int:
    """``coopik bench --latency``: every case at its control period, alone and under load."""
    from .. import bench

    if not paths:
        print("error: --latency runs scenario cases: name a scenario", file=sys.stderr)
        return EXIT_BAD_INPUT
    try:
        runs = bench.measure_latency(
            paths,
            args.case,
            duration=args.duration,
            fast=True if args.fast else False if args.reference else None,
            on_progress=progress,
        )
    except ValueError as exc:  # too short to pace, or not compiled (ScenarioError: main's exit 2)
        print(f"error: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    print(bench.format_latency(runs))
    if args.json:
        document = {"machine": bench.machine_info(), "latency": [r.summary() for r in runs]}
        print(f"raw numbers in {bench.write_json(document, args.json)}")
    return 0


def _size(text: str) -> tuple[int, int, int]:
    """An argparse type: ``NQ:M:K`` with ``1 <= M <= NQ`` and ``K >= 0``."""
    try:
        nq, m, k = (int(part) for part in text.split(":"))
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected NQ:M:K (e.g. 14:6:30), got {text!r}") from None
    if not (1 <= m <= nq and k >= 0):
        raise argparse.ArgumentTypeError(f"need 1 <= M <= NQ and K >= 0, got {text!r}")
    return nq, m, k


def register(sub: argparse._SubParsersAction) -> None:
    """Add ``coopik bench`` to the subcommands."""
    b = sub.add_parser(
        "bench",
        help="time and cross-check every solver on recorded (or random) step problems",
        description="Record the step problem of every step of the scenario runs (default: "
        f"{defaults.DEFAULT_SCENARIO} from the current directory) and/or draw random ones, replay "
        "them to every solver (one object per solver, problems in order, so warm starts carry "
        "over) and print a table by shifted geometric mean of time. A problem's time is the "
        f"minimum over --repeat passes; deviations are against {defaults.REFERENCE}.",
        epilog="example: coopik bench configs/scenarios/paper.yaml --repeat 3 --json bench.json "
        "--plot bench.png --check",
    )
    b.add_argument(
        "scenarios",
        nargs="*",
        metavar="SCENARIO.yaml",
        help=f"scenario files (default: {defaults.DEFAULT_SCENARIO}, unless --random alone)",
    )
    b.add_argument("--case", help="record only this case")
    b.add_argument("--duration", type=positive(float), help="override the runs' duration (s)")
    b.add_argument("--solvers", help="comma-separated solver names (default: all installed)")
    b.add_argument(
        "--repeat", type=positive(int), default=3, help="passes over the problems (default: 3)"
    )
    b.add_argument("--json", metavar="FILE", help="write every raw number to this JSON file")
    b.add_argument("--plot", metavar="FILE", help="write the time distributions to this PNG")
    b.add_argument("--random", type=positive(int), metavar="N", help="add N random problems")
    b.add_argument(
        "--size",
        type=_size,
        default=(14, 6, 30),
        metavar="NQ:M:K",
        help="random problems: joints, primary rows, secondary rows (default: 14:6:30)",
    )
    b.add_argument("--seed", type=int, default=0, help="random problems' seed (default: 0)")
    b.add_argument(
        "--check",
        action="store_true",
        help="exit 1 if a solver differs from the reference by more than --tolerance",
    )
    b.add_argument(
        "--tolerance",
        type=positive(float),
        default=1e-6,
        help="--check's absolute tolerance on qdot (rad/s, default: 1e-6)",
    )
    b.add_argument(
        "--step",
        action="store_true",
        help="also time one whole control step by phase at each case's closest approach",
    )
    b.add_argument(
        "--step-repeat",
        type=positive(int),
        default=defaults.STEP_REPEAT,
        help=f"repeats of each --step timing (default: {defaults.STEP_REPEAT})",
    )
    b.add_argument(
        "--latency",
        action="store_true",
        help="instead: run each case at its control period, alone and beside a CPU-bound "
        "process, and report step-time p50, p99, p99.9, worst and deadline misses",
    )
    step_kind = b.add_mutually_exclusive_group()
    step_kind.add_argument(
        "--fast",
        action="store_true",
        help="--latency: insist on the compiled step (coopik.fast) for every case, an error "
        "for one it does not compile (by default each case compiles where it can)",
    )
    step_kind.add_argument(
        "--reference",
        action="store_true",
        help="--latency: take every step with the reference numpy step (solver.fast: false)",
    )
    b.set_defaults(func=cmd_bench)
