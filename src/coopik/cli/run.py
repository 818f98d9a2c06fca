"""``coopik run``: run a scenario's cases, save per-case results and the figures."""

from __future__ import annotations

import argparse
import contextlib
import signal
import sys
import time
import warnings
from collections.abc import Callable, Iterator, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

from .. import __version__
from ..defaults import MAX_STEPS
from ..sim import SIM_FILES
from ._common import (
    EXIT_INCOMPLETE,
    EXIT_SIGINT,
    EXIT_SIGTERM,
    EXIT_SIM_FAILED,
    fail,
    positive,
)
from .export import MCAP_FILE, add_mcap_flag
from .sim import add_sim_flag, sim_failed, simulate

if TYPE_CHECKING:  # the library is imported when the command runs, not to build the parser
    from rich.console import Console

    from ..results import CaseResult
    from ..scenario import Case

FIGURES = (
    "distance_to_obstacles.png",
    "distance_to_joint_limits.png",
    "snapshots.png",
    "joint_speed.png",
    "joint_acceleration.png",
)
"""The figures ``coopik run`` writes at the top of ``--out``, one curve per case run."""

COLUMNS = (
    ("case", "left"),
    ("steps", "right"),
    ("outcome", "left"),
    ("min dist (m)", "right"),
    ("collided", "right"),
    ("min margin", "right"),
    ("limit viol.", "right"),
    ("pos err (m)", "right"),
    ("rot err (rad)", "right"),
    ("step (us)", "right"),
)


class Interrupted(Exception):  # noqa: N818 (it is a signal, not an error)
    """SIGINT or SIGTERM arrived during a run."""

    def __init__(self, signum: int) -> None:
        super().__init__(signal.Signals(signum).name)
        self.signum = signum


class Signals:
    """SIGINT and SIGTERM, noted when they arrive and raised as `Interrupted` at the next
    `check`: a handler that raised at once could land inside numba's or MuJoCo's callbacks,
    which print the exception and go on, instead of in coopik's own code."""

    def __init__(self) -> None:
        self.signum: int | None = None

    def note(self, signum: int, _frame: Any) -> None:
        """The signal handler: remember the first signal."""
        if self.signum is None:
            self.signum = signum

    def check(self) -> None:
        """Raise `Interrupted` when a signal has arrived."""
        if self.signum is not None:
            raise Interrupted(self.signum)

    def checking(self, callback: Callable[[int, int], None]) -> Callable[[int, int], None]:
        """`callback` (a progress callback ``(done, total)``) that checks first."""

        def checked(done: int, total: int) -> None:
            self.check()
            callback(done, total)

        return checked


@contextlib.contextmanager
def handling_signals(handler: Callable[[int, Any], None] | signal.Handlers) -> Iterator[None]:
    """SIGINT and SIGTERM go to `handler` while the block runs (main thread only: elsewhere
    the handlers are left alone); the previous handlers come back after it."""
    previous = {}
    with contextlib.suppress(ValueError):  # not the main thread: leave the handlers alone
        for signum in (signal.SIGINT, signal.SIGTERM):
            previous[signum] = signal.signal(signum, handler)
    try:
        yield
    finally:
        for signum, handler_before in previous.items():
            signal.signal(signum, handler_before)


@contextlib.contextmanager
def interrupts() -> Iterator[Signals]:
    """Note SIGINT and SIGTERM while the block runs (main thread only), for its `Signals.check`
    calls to raise; the previous handlers come back after it."""
    signals = Signals()
    with handling_signals(signals.note):
        yield signals


def _number(value: float | None, spec: str) -> str:
    """`value` formatted by `spec`, or ``-`` for None (no pair watched, every joint
    continuous, or no step)."""
    return "-" if value is None else format(value, spec)


def _margin(metrics: dict[str, Any]) -> str:
    """The smallest joint-limit margin with its joint's unit (``rad``, ``m`` if prismatic)."""
    value = metrics["min_joint_limit_margin"]
    unit = metrics.get("min_joint_limit_margin_unit") or "rad"
    return "-" if value is None else f"{value:.4f} {unit}"


def exceeded_lines(results: Sequence[CaseResult]) -> list[str]:
    """One line per limit a case went over (`coopik.exceedance`): what, by how much, where."""
    lines = []
    for r in results:
        for e in r.metrics.get("limits_exceeded", []):
            where = f" ({e['joint']})" if "joint" in e else ""
            verdict = "over its margin" if e["fails"] else "within its margin"
            lines.append(
                f"{r.case}: {e['what']}{where} {e['value']:.4g} {e['unit']} at t = "
                f"{e['t']:.3f} s, {e['ratio']:.2f} x the limit {e['limit']:.4g} ({verdict})"
            )
    return lines


def outcome(metrics: dict[str, Any]) -> str:
    """``completed``, ``completed, over limits`` (what is in `exceeded_lines`), or when the
    run stopped (the reason is in `stop_reasons`)."""
    if metrics["completed"]:
        return "completed" if metrics.get("within_limits", True) else "completed, over limits"
    stopped = metrics.get("stopped_at")
    return f"stopped at {stopped['t']:.3f} s" if stopped else "stopped"


def summary_rows(results: Sequence[CaseResult]) -> list[list[str]]:
    """The summary table's cells, one row per case (`COLUMNS`)."""
    rows = []
    for r in results:
        m = r.metrics
        rows.append(
            [
                r.case,
                str(m["steps"]),
                outcome(m),
                _number(m["min_obstacle_distance"], ".4f"),
                "yes" if m["collided"] else "no",
                _margin(m),
                "yes" if m["joint_limits_violated"] else "no",
                _number(m["max_position_error"], ".2e"),
                _number(m["max_orientation_error"], ".2e"),
                _number(m["step_time_us"]["median"], ".0f"),
            ]
        )
    return rows


def stop_reasons(results: Sequence[CaseResult]) -> list[str]:
    """One line per case that did not complete: when and why it stopped."""
    return [
        f"{r.case}: {r.metrics['stopped_because'] or 'the last step did not solve'}"
        for r in results
        if not r.metrics["completed"]
    ]


def fast_path_lines(results: Sequence[CaseResult]) -> list[str]:
    """One line per case whose compiled step declined steps: how many, why, and the setting
    that fixes it (`coopik.Record.fast_path_note`, the Python API's `FastPathWarning`)."""
    return [f"{r.case}: {r.record.fast_path_note}" for r in results if r.record.fast_path_note]


def summary_table(results: Sequence[CaseResult]) -> str:
    """The summary as plain text: the metrics that tell the cases apart, then why any case
    stopped."""
    rows = summary_rows(results)
    widths = [max(len(c[0]), *(len(row[i]) for row in rows)) for i, c in enumerate(COLUMNS)]

    def line(cells: Sequence[str]) -> str:
        return "  ".join(
            cell.ljust(w) if align == "left" else cell.rjust(w)
            for cell, w, (_, align) in zip(cells, widths, COLUMNS, strict=True)
        ).rstrip()

    head = line([c[0] for c in COLUMNS])
    lines = [head, "-" * len(head), *(line(row) for row in rows)]
    reasons = stop_reasons(results)
    if reasons:
        lines += ["", "stopped:", *(f"  {reason}" for reason in reasons)]
    exceeded = exceeded_lines(results)
    if exceeded:
        lines += ["", "exceeded:", *(f"  {line}" for line in exceeded)]
    return "\n".join(lines)


def print_summary(results: Sequence[CaseResult], console: Console | None = None) -> None:
    """The summary on stdout: a `rich` table on a terminal wide enough for it (a collided
    case, a broken limit in red, a stopped case in yellow), `summary_table` elsewhere."""
    from rich import box
    from rich.console import Console
    from rich.table import Table

    console = console or Console()
    table = Table(*(name for name, _ in COLUMNS), box=box.SIMPLE_HEAD)
    for column, (_, align) in zip(table.columns, COLUMNS, strict=True):
        column.justify = align  # type: ignore[assignment]
        column.no_wrap = True
    for result, row in zip(results, summary_rows(results), strict=True):
        m = result.metrics
        cells = list(row)
        if not m["completed"] or not m.get("within_limits", True):
            cells[2] = f"[yellow]{cells[2]}[/]"
        if m["collided"]:
            cells[4] = f"[bold red]{cells[4]}[/]"
        if m["joint_limits_violated"]:
            cells[6] = f"[bold red]{cells[6]}[/]"
        table.add_row(*cells)
    unbounded = console.options.update(max_width=10_000)
    if not console.is_terminal or console.measure(table, options=unbounded).maximum > console.width:
        print(summary_table(results), file=console.file)  # too narrow: rich would cut numbers
        return
    console.print(table)
    for reason in stop_reasons(results):
        console.print(f"[yellow]stopped[/] {reason}", highlight=False)
    for line in exceeded_lines(results):
        console.print(f"[yellow]exceeded[/] {line}", highlight=False)


def planned_files(
    cases: Sequence[Case], html: bool, sim: bool = False, mcap: bool = False, figures: bool = True
) -> list[str]:
    """The files (relative to ``--out``) a run of `cases` writes (with ``--html``, ``--sim``,
    ``--mcap``; without ``--no-figures``, the `FIGURES`)."""
    from ..replay import REPLAY_HTML
    from ..results import METRICS_JSON, TRAJECTORY_CSV, TRAJECTORY_NPZ

    per_case = [
        TRAJECTORY_CSV,
        TRAJECTORY_NPZ,
        METRICS_JSON,
        *([REPLAY_HTML] if html else []),
        *(SIM_FILES if sim else []),
        *([MCAP_FILE] if mcap else []),
    ]
    top = FIGURES if figures else []
    return [*top, *(f"{case.name}/{name}" for case in cases for name in per_case)]


def add_figures_flag(parser: argparse.ArgumentParser) -> None:
    """``--no-figures``: the results without the `FIGURES`, which take a few seconds of a
    short run (for a batch of runs, or where nobody looks at them; a rerun with it removes the
    figures an earlier run wrote, which would no longer match the folders)."""
    parser.add_argument(
        "--no-figures",
        dest="figures",
        action="store_false",
        help="do not draw the figures (" + ", ".join(FIGURES) + "): seconds less per run",
    )


def figure_drawers(
    results: list[CaseResult], cases: list[Case]
) -> dict[str, Callable[[Path], Path]]:
    """Per figure of `FIGURES`, the function that draws it of `results` to a path."""
    from .. import plots

    drawers: list[Callable[[Path], Path]] = [
        lambda path: plots.plot_obstacle_distance(results, path),
        lambda path: plots.plot_joint_limit_distance(results, path),
        lambda path: plots.plot_snapshots(results, [c.proximity() for c in cases], path),
        lambda path: plots.plot_joint_speed(
            results, path, velocity_limit=[c.system.velocity_limit for c in cases]
        ),
        lambda path: plots.plot_joint_acceleration(results, path),
    ]
    return dict(zip(FIGURES, drawers, strict=True))


def _write_figures(results: list[CaseResult], cases: list[Case], folder: Path) -> list[str]:
    """The figures (`FIGURES`) of `results` in `folder`, one curve per case, each on its own
    joints (cases may differ in joints, robots and duration); returns one warning per figure
    that could not be drawn (the run's results do not depend on its figures)."""
    skipped = []
    for name, draw in figure_drawers(results, cases).items():
        try:
            draw(folder / name)
        except (ValueError, TypeError, IndexError, RuntimeError, MemoryError) as exc:
            skipped.append(f"figure {name} not drawn: {type(exc).__name__}: {exc}")
    return skipped


def _check_early(args: argparse.Namespace) -> None:
    """Refuse a scenario file that does not validate (YAML, schema), or an ``--out`` that
    cannot be written, before the robots and solvers are imported: a `ScenarioError` or an
    `OutputError` (what needs the robots, such as a ``q0`` outside the limits, is checked by
    `load_scenario` after this)."""
    from ..documents import case_specs, read_document
    from ..outputs import OutputFolder

    case_specs(read_document(Path(args.scenario)), Path(args.scenario))
    OutputFolder(Path(args.out), force=args.force).check([])


def cmd_run(args: argparse.Namespace) -> int:
    """``coopik run``: run a scenario's cases, save per-case results and the figures.

    Exit status 0; 2 for bad input (found before any case runs); 3 when a case stopped before
    its end or went over a limit beyond its margin (`coopik.exceedance`); 4 when the physics
    check (``--sim``) failed on a case (its playback raised, or its simulated arms do not follow
    the plan: `coopik.sim.verdict`), the results saved (3 wins over 4); 130 or 143 when
    interrupted by SIGINT or SIGTERM (nothing of the run is kept, and the output folder's
    manifest records the interruption).
    """
    from ..outputs import OutputError, OutputFolder

    started = time.perf_counter()
    try:
        _check_early(args)
    except OutputError as exc:
        return fail(str(exc))
    from ..controller import FastPathWarning
    from ..replay import write_replays
    from ..results import watched_line
    from ..runner import planned_steps, run_case
    from ..scenario import load_scenario
    from ..solvers import available_solvers
    from ._progress import progress_bar

    scenario = load_scenario(args.scenario)
    names = [args.case] if args.case else list(scenario.cases)
    cases = [scenario.case(name) for name in names]
    if args.solver:
        if args.solver not in available_solvers():
            return fail(
                f"--solver {args.solver!r} is not a solver; available: "
                + ", ".join(available_solvers())
            )
        for case in cases:
            case.controller(args.solver)  # a case the solver cannot take fails here
    steps = [planned_steps(case, args.duration, args.max_steps) for case in cases]
    folder = OutputFolder(Path(args.out), force=args.force)
    try:
        folder.check(planned_files(cases, args.html, args.sim, args.mcap, args.figures))
        staging = folder.begin()
    except OutputError as exc:
        return fail(str(exc))
    plan = ", ".join(f"{case.name} {n}" for case, n in zip(cases, steps, strict=True))
    print(f"{len(cases)} case(s), {sum(steps)} steps ({plan})", file=sys.stderr)
    results: list[CaseResult] = []
    with interrupts() as signals, warnings.catch_warnings():
        warnings.simplefilter("ignore", FastPathWarning)  # the summary says it (fast_path_lines)
        try:
            for case in cases:
                bar = progress_bar(case.name)
                try:
                    result = run_case(
                        case,
                        solver=args.solver,
                        duration=args.duration,
                        on_step=signals.checking(bar),
                        max_steps=args.max_steps,
                    )
                finally:
                    bar.close()
                result.save(staging)
                results.append(result)
                signals.check()
            for warning in _write_figures(results, cases, staging) if args.figures else []:
                print(f"warning: {' '.join(warning.split())}", file=sys.stderr)
            signals.check()
            if args.html:
                write_replays(zip(results, cases, strict=True), staging)
                signals.check()
            if args.mcap:
                from ..export.mcap_log import write_mcaps

                write_mcaps(
                    (
                        (c, r.record.t, r.record.q, r.record.qdot, staging / c.name)
                        for r, c in zip(results, cases, strict=True)
                    ),
                    signals.check,
                )
            sim_rows: list[dict[str, Any]] = []
            if args.sim:
                sim_rows = simulate(
                    (
                        (c, r.record.t, r.record.q, staging / c.name)
                        for r, c in zip(results, cases, strict=True)
                    ),
                    signals.check,
                )
                signals.check()
            folder.publish(
                {
                    "coopik": __version__,
                    "scenario": str(scenario.path.resolve()),
                    "cases": {r.case: outcome(r.metrics) for r in results},
                }
            )
        except Interrupted as exc:
            for signum in (signal.SIGINT, signal.SIGTERM):  # a second one waits for the clean-up
                with contextlib.suppress(ValueError):
                    signal.signal(signum, signal.SIG_IGN)
            done = [r.case for r in results]
            folder.abort(f"{exc} after {len(done)} of {len(cases)} case(s)")
            print(
                f"interrupted by {exc}: nothing of this run was kept ({args.out}/ is as it "
                "was; its coopik-manifest.json records the interruption)",
                file=sys.stderr,
            )
            return EXIT_SIGINT if exc.signum == signal.SIGINT else EXIT_SIGTERM
        except BaseException as exc:
            folder.abort(f"error: {type(exc).__name__}")
            raise
    print_summary(results)
    print("\n".join(watched_line(r) for r in results))
    for line in fast_path_lines(results):
        print(line)
    print(f"results in {args.out}/ ({time.perf_counter() - started:.1f} s)")
    return exit_status(results, sim_rows)


def exit_status(results: Sequence[CaseResult], sim_rows: Sequence[dict[str, Any]]) -> int:
    """0; `EXIT_INCOMPLETE` when a case stopped early or went over a limit beyond its margin;
    else `EXIT_SIM_FAILED` when the physics check failed on a case (`sim_failed`: its playback
    raised, or its simulated arms do not follow the plan)."""
    if not all(r.metrics["completed"] and r.metrics["within_limits"] for r in results):
        return EXIT_INCOMPLETE
    if any(sim_failed(row) for row in sim_rows):
        return EXIT_SIM_FAILED
    return 0


def register(sub: argparse._SubParsersAction) -> None:
    """Add ``coopik run`` to the subcommands."""
    run = sub.add_parser(
        "run",
        help="run a YAML scenario and save trajectories, metrics and figures",
        description="Run every case of a scenario file (or one with --case); write "
        "DIR/<case>/{trajectory.csv,trajectory.npz,metrics.json}, the figures "
        + ", ".join(FIGURES)
        + " and DIR/coopik-manifest.json (what coopik wrote). Everything is checked before the "
        "first step; results appear only once every case has run. A folder holding files "
        "coopik did not write is refused unless --force, and such files are never deleted. "
        "Exit status: 0; 2 bad input; 3 a case stopped early, or its primary-task error or "
        "commands went over a tolerance or limit beyond its margin (see metrics.json "
        "limits_exceeded); 4 the run's results are saved but the physics check (--sim) failed "
        "on a case (its sim.json holds the error, or failed_because: the simulated arms do "
        "not follow the plan); 130/143 interrupted.",
        epilog="example: coopik run configs/scenarios/paper.yaml --case obstacle+limits",
    )
    run.add_argument("scenario", help="scenario YAML file")
    run.add_argument("--case", help="run only this case")
    run.add_argument("--solver", help="override the scenario's solver (see: coopik solvers)")
    run.add_argument("--out", default="out", help="output folder (default: out)")
    run.add_argument("--duration", type=positive(float), help="override the run's duration (s)")
    run.add_argument(
        "--max-steps",
        type=positive(int),
        default=MAX_STEPS,
        help=f"refuse a case of more steps than this (default: {MAX_STEPS})",
    )
    run.add_argument(
        "--force",
        action="store_true",
        help="write into a folder that holds files coopik did not write (they are kept, "
        "except those this run writes)",
    )
    run.add_argument(
        "--html",
        action="store_true",
        help="also write DIR/<case>/replay.html, an offline 3D replay (open it in a browser)",
    )
    add_figures_flag(run)
    add_sim_flag(run)
    add_mcap_flag(
        run,
        "also write DIR/<case>/run.mcap, an MCAP log with ROS 2 messages for "
        'Foxglove or PlotJuggler (needs the mcap extra: pip install -e ".[mcap]")',
    )
    run.set_defaults(func=cmd_run)
