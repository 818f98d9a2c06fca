"""``coopik sweep``: many runs of one scenario with values varied, into one parquet table."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import TYPE_CHECKING

from ..defaults import BACKENDS
from ._common import EXIT_BAD_INPUT, positive

if TYPE_CHECKING:
    from ..sweep import SweepProgress

EXIT_INTERRUPTED = 130
EXIT_WORKER_LOST = 1


def _resume_hint(out: Path, progress: SweepProgress | None) -> str:
    from ..sweep import RUNS

    done = f"{progress.done} of {progress.total} runs" if progress else "the finished runs"
    return f"{done} are in {out / RUNS}; run the same command to resume"


def cmd_sweep(args: argparse.Namespace) -> int:
    """``coopik sweep``: run a sweep file (or, with --report, redraw a sweep's summary)."""
    if args.report:
        from ..sweep import write_summary

        print(f"summary in {write_summary(args.report, args.metric)}")
        return 0
    if args.sweep is None or args.out is None:
        print("error: coopik sweep needs SWEEP and --out (or --report DIR)", file=sys.stderr)
        return EXIT_BAD_INPUT
    from ..documents import read_document

    read_document(Path(args.sweep), "sweep")  # a missing or hostile file: before the library
    from rich.console import Console
    from rich.progress import (
        BarColumn,
        MofNCompleteColumn,
        Progress,
        TextColumn,
        TimeElapsedColumn,
    )

    from ..sweep import (
        RUNS,
        SweepError,
        WorkerLostError,
        load_sweep,
        run_sweep,
        write_summary,
    )

    plan = load_sweep(args.sweep)
    try:
        plan.spec.summary_metric(args.metric)  # before the runs, not after them
    except ValueError as exc:
        raise SweepError(f"--metric: {exc}") from exc
    out = Path(args.out)
    console = Console(stderr=True)
    columns = (
        TextColumn("sweep"),
        BarColumn(),
        MofNCompleteColumn(),
        TextColumn("failed {task.fields[failed]}  {task.fields[rate]:.2f} runs/s"),
        TimeElapsedColumn(),
    )
    last: SweepProgress | None = None
    with Progress(*columns, console=console) as bar:
        task = bar.add_task("sweep", total=None, failed=0, rate=0.0)

        def show(progress: SweepProgress) -> None:
            nonlocal last
            last = progress
            bar.update(
                task,
                total=progress.total,
                completed=progress.done,
                failed=progress.failed,
                rate=progress.rate,
            )

        try:
            result = run_sweep(
                plan,
                out,
                backend=args.backend,
                workers=args.workers,
                address=args.address,
                limit=args.limit,
                on_progress=show,
            )
        except KeyboardInterrupt:
            bar.stop()
            print(f"interrupted: {_resume_hint(out, last)}", file=sys.stderr)
            return EXIT_INTERRUPTED
        except WorkerLostError as exc:
            bar.stop()
            print(f"error: {exc}; {_resume_hint(out, last)}", file=sys.stderr)
            return EXIT_WORKER_LOST
    summary = write_summary(out, args.metric, plan.spec)
    print(f"{result.done} runs ({result.failed} failed) in {out / RUNS}; summary in {summary}")
    return 0


def register(sub: argparse._SubParsersAction) -> None:
    """Add ``coopik sweep`` to the subcommands."""
    sweep = sub.add_parser(
        "sweep",
        help="run many variations of a scenario into one parquet table",
        description="Run every run of a sweep file (a base scenario, parameters varied over a "
        "grid or random samples, metrics to keep) on a local process pool or on Ray; write "
        "DIR/runs.parquet (one row per run, failures included) and DIR/summary.png. An "
        "interrupted sweep resumes with the same command.",
        epilog="example: coopik sweep configs/sweeps/base_placement.yaml --out out/bp --limit 4",
    )
    sweep.add_argument("sweep", nargs="?", help="sweep YAML file")
    sweep.add_argument("--out", help="output folder (runs.parquet, summary.png)")
    sweep.add_argument(
        "--workers",
        type=positive(int),
        help="worker processes, or the CPUs of a local Ray instance (default: cores)",
    )
    sweep.add_argument("--backend", choices=BACKENDS, default="local", help="default: local")
    sweep.add_argument("--address", help="the Ray cluster to join (default: a local instance)")
    sweep.add_argument("--limit", type=positive(int), help="run only the first N runs")
    sweep.add_argument("--report", metavar="DIR", help="only redraw DIR/summary.png")
    sweep.add_argument("--metric", help="the summary's metric (default: the sweep file's)")
    sweep.set_defaults(func=cmd_sweep)
