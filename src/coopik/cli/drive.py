"""``coopik drive``: run a case on two arms on-line, from their measured state
(`coopik.drive.loop`), and write a run folder of what the arms did."""

from __future__ import annotations

import argparse
import contextlib
import signal
import sys
import time
from pathlib import Path
from typing import TYPE_CHECKING, Any

from .. import __version__
from ._common import (
    EXIT_ARM_FAULT,
    EXIT_INCOMPLETE,
    EXIT_SIGINT,
    EXIT_SIGTERM,
    fail,
    positive,
    require_or_exit,
)
from .run import add_figures_flag

if TYPE_CHECKING:
    from ..drive.arms import Arms
    from ..drive.realtime import Granted
    from ..scenario import Case
    from ..schema import DriveSpec

BACKENDS = ("mujoco", "franky", "franky-sim")

EXIT_FOR = {
    None: 0,
    "late_step": EXIT_INCOMPLETE,
    "over_budget": EXIT_INCOMPLETE,
    "infeasible": EXIT_INCOMPLETE,
    "solver_failed": EXIT_INCOMPLETE,
    "fault": EXIT_ARM_FAULT,
    "connection": EXIT_ARM_FAULT,
    "SIGINT": EXIT_SIGINT,
    "SIGTERM": EXIT_SIGTERM,
}
"""The exit status for each way the loop ends (`coopik.drive.loop`; docs/drive.md)."""


def exit_status(stopped_because: str | None, within_limits: bool = True) -> int:
    """``coopik drive``'s exit status: a stop's own (`EXIT_FOR`, `stopped_because`); for a
    trajectory that ended, `EXIT_INCOMPLETE` when the run went over a limit beyond its margin
    (`within_limits` False: ``metrics.json``'s, as ``coopik run`` judges a case), else 0."""
    if stopped_because is None and not within_limits:
        return EXIT_INCOMPLETE
    return EXIT_FOR[stopped_because]


def _require(args: argparse.Namespace) -> None:
    """Exit 2 with the install command when the chosen backend's extra is missing."""
    from ..drive.stop import require_ruckig
    from ..sim import require_mujoco

    require_or_exit(require_ruckig)
    if args.backend == "mujoco":
        require_or_exit(require_mujoco)
        return
    from ..drive.franky import require_franky
    from ..drive.franky_sim import require_franky_sim

    require_or_exit(require_franky if args.backend == "franky" else require_franky_sim)


def _arms(args: argparse.Namespace, case: Case, stack: contextlib.ExitStack) -> Arms:
    """The backend `args` chose, for `case` (a franky-sim server lives as long as `stack`)."""
    if args.backend == "mujoco":
        from ..drive.mujoco import MujocoArms

        return MujocoArms(
            case,
            case.spec.dt,
            base_error=args.base_error,
            joint_offset=args.joint_offset,
            noise=args.noise,
            delay=args.delay,
            seed=args.seed,
        )
    from ..drive.franky import FrankyArms

    if args.backend == "franky":
        return FrankyArms(args.hosts)
    from ..drive.franky_sim import FrankySim, placement

    positions, starts = placement(case)  # the case's bases and start configurations
    server = stack.enter_context(FrankySim(positions, initial_q=starts))
    return FrankyArms(server.hosts, realtime=False)  # a simulator needs no real-time kernel


def _late_steps(args: argparse.Namespace, spec: DriveSpec, arms: Arms) -> int:
    """The deadline misses let pass: ``--late-steps``, else ``drive.late_steps`` when the file
    sets it, else none, except on a simulator with no real deadline: a lock-step backend run
    unpaced, whose robot time waits for a late step, and franky-sim, whose server shares the
    machine and runs slower than real time. There a miss is counted in drive.json and stops
    nothing unless asked."""
    if args.late_steps is not None:
        return args.late_steps
    lockstep = getattr(arms, "lockstep", False) and args.pace != "wall"
    if (lockstep or args.backend == "franky-sim") and "late_steps" not in spec.model_fields_set:
        return sys.maxsize
    return spec.late_steps


def _check(args: argparse.Namespace, case: Case) -> str | None:
    """What is wrong with the command line for `case` (None: nothing)."""
    if args.backend == "franky" and not args.hosts:
        return "--backend franky needs --hosts H1 H2 (one address per arm)"
    if args.backend != "franky" and args.hosts:
        return f"--hosts names the arms of --backend franky, not {args.backend}"
    if args.pace == "none" and args.backend != "mujoco":
        return f"--pace none is for the lock-step mujoco backend: {args.backend}'s arms keep time"
    if args.late_steps is not None and args.late_steps < 0:
        return f"--late-steps must be >= 0, got {args.late_steps}"
    if args.solver:
        from ..solvers import available_solvers

        if args.solver not in available_solvers():
            return f"--solver {args.solver!r} is not a solver; available: " + ", ".join(
                available_solvers()
            )
    if args.backend != "mujoco":
        injected = [f for f in ("base_error", "joint_offset") if getattr(args, f) is not None]
        injected += [f for f in ("noise", "delay") if getattr(args, f)]
        if injected:
            return f"--{injected[0].replace('_', '-')} injects errors in --backend mujoco only"
    if args.joint_offset is not None and len(args.joint_offset) not in (1, case.system.nq):
        return f"--joint-offset takes 1 or {case.system.nq} values, got {len(args.joint_offset)}"
    if args.noise < 0 or args.delay < 0:
        return "--noise and --delay must be >= 0"
    if args.base_error is not None and case.spec.robots is None:
        return "--base-error moves arm 2's base: the case has one system URDF, not two robots"
    return None


def cmd_drive(args: argparse.Namespace) -> int:
    """``coopik drive``: the loop on the chosen backend, then the run folder.

    Exit status 0 when the trajectory ended within the limits; 2 bad input; 3 coopik's loop
    stopped the arms (a late step, the solver over its budget, an infeasible or failed step),
    or the trajectory ended but the run went over a limit beyond its margin (``metrics.json``'s
    ``within_limits``, as ``coopik run``); 5 a robot fault or a lost connection; 130 / 143
    SIGINT / SIGTERM (a stop's own status wins over the limits). In every case but 2 the arms
    were brought to rest by the controlled stop and the log up to its end is written.
    """
    from ..outputs import OutputError, OutputFolder
    from .run import _check_early

    started = time.perf_counter()
    try:
        _check_early(args)
    except OutputError as exc:
        return fail(str(exc))
    _require(args)
    from ..drive.loop import LoopOptions, drive
    from ..drive.planning import CaseController
    from ..drive.realtime import RealtimeSettings
    from ..drive.report import DRIVE_JSON, result, summary
    from ..results import dumps_json
    from ..scenario import load_scenario
    from .run import FIGURES, _write_figures, exceeded_lines, handling_signals, interrupts

    figures = FIGURES if args.figures else []

    scenario = load_scenario(args.scenario)
    case = scenario.case(args.case) if args.case else scenario.case(next(iter(scenario.cases)))
    problem = _check(args, case)
    if problem is not None:
        return fail(problem)
    planner = CaseController(case, args.solver)  # built once the arms are open: their limits
    spec = case.spec.drive
    wanted = spec.realtime
    if args.realtime and wanted is None:
        from ..schema import RealtimeSpec

        wanted = RealtimeSpec()  # the defaults
    settings = None if wanted is None else RealtimeSettings(**wanted.model_dump())
    from ..replay import REPLAY_HTML
    from ..results import METRICS_JSON, TRAJECTORY_CSV, TRAJECTORY_NPZ

    per_case = [TRAJECTORY_CSV, TRAJECTORY_NPZ, METRICS_JSON, DRIVE_JSON]
    per_case += [REPLAY_HTML] if args.html else []
    folder = OutputFolder(Path(args.out), force=args.force)
    try:
        folder.check([*figures, *(f"{case.name}/{name}" for name in per_case)])
        staging = folder.begin()
    except OutputError as exc:
        return fail(str(exc))
    duration = args.duration if args.duration is not None else case.spec.duration
    print(
        f"driving {case.name} on {args.backend}: {duration:g} s at dt = {case.spec.dt:g} s",
        file=sys.stderr,
    )
    try:
        with contextlib.ExitStack() as stack, interrupts() as signals:
            try:
                arms = _arms(args, case, stack)
            except ValueError as exc:
                folder.abort(f"error: {exc}")
                return fail(str(exc))
            except RuntimeError as exc:  # franky-sim did not come up (FrankySimError)
                folder.abort(f"error: {exc}")
                print(f"error: {exc}", file=sys.stderr)
                return EXIT_ARM_FAULT
            options = LoopOptions(
                duration=duration,
                late_steps=_late_steps(args, spec, arms),
                pace=args.pace,
                spin=spec.spin,
                rehearse=spec.rehearse,
                feedback=not args.open_loop,
                realtime=settings,
                interrupted=lambda: signals.signum,
                on_start=_on_start,
            )
            log = drive(planner, arms, options)
        with handling_signals(signal.SIG_IGN):  # the log is written whatever arrives now
            document = summary(log, case, args.backend)
            force = getattr(arms, "internal_force", None)
            if force:
                document["max_internal_force_n"] = max(force)
            if args.backend == "mujoco":
                document["injected"] = _injected(args)
            if log.t:  # a drive that never started (the arms did not open) has no rows
                assert log.controller is not None  # built once the arms opened
                run = result(log, case, log.controller)
                run.save(staging)
                for line in _write_figures([run], [case], staging) if figures else []:
                    print(f"warning: {' '.join(line.split())}", file=sys.stderr)
                if args.html:
                    from ..replay import write_replays

                    write_replays([(run, case)], staging)
            (staging / case.name).mkdir(exist_ok=True)
            (staging / case.name / DRIVE_JSON).write_text(dumps_json(document))
            folder.publish(
                {
                    "coopik": __version__,
                    "scenario": str(scenario.path.resolve()),
                    "cases": {case.name: log.stopped_because or "trajectory ended"},
                }
            )
    except BaseException as exc:
        folder.abort(f"error: {type(exc).__name__}")
        raise
    exceeded = exceeded_lines([run]) if log.t else []
    within = bool(run.metrics["within_limits"]) if log.t else True  # no rows: nothing judged
    _print_end(document, exceeded, args.out, time.perf_counter() - started)
    return exit_status(log.stopped_because, within)


def _on_start(granted: Granted) -> None:
    """Say once, before the first step, which real-time settings were refused, and that the
    loop runs."""
    warning = granted.warning()
    if warning:
        print(f"warning: {warning}", file=sys.stderr)
    print("running (Ctrl-C or SIGTERM brings both arms to rest)", file=sys.stderr, flush=True)


def _injected(args: argparse.Namespace) -> dict[str, Any]:
    """The errors the mujoco backend was given, for ``drive.json``."""
    return {
        "base_error": args.base_error,
        "joint_offset": args.joint_offset,
        "noise": args.noise,
        "delay": args.delay,
        "seed": args.seed,
        "feedback": not args.open_loop,
    }


def _print_end(document: dict[str, Any], exceeded: list[str], out: str, seconds: float) -> None:
    """The drive's outcome in a few lines: why it ended, tracking, the limits it went over
    (`exceeded`, from `exceeded_lines`: which, and by how much) and timing."""
    reason = document["stopped_because"]
    head = (
        "trajectory ended" if reason is None else f"stopped ({reason}): {document['stop_message']}"
    )
    print(head)
    for fault in document["faults"]:
        again = f" (and {fault['repeats']} more times)" if fault["repeats"] else ""
        print(f"  fault at t = {fault['t']:.3f} s: {fault['kind']}: {fault['message']}{again}")
    err_m, err_rad = document["max_relative_error_m"], document["max_relative_error_rad"]
    if err_m is not None:
        print(f"measured relative error: max {err_m:.2e} m, {err_rad:.2e} rad")
    if exceeded:
        print("exceeded:", *(f"  {line}" for line in exceeded), sep="\n")
    print(
        f"{document['tracking_steps']} steps then {document['stop_steps']} to rest; loop "
        f"p50 {document['loop_p50_us'] or 0:.0f} us, p99 {document['loop_p99_us'] or 0:.0f} us, "
        f"max {document['loop_max_us'] or 0:.0f} us; {document['deadline_misses']} deadline "
        "miss(es)"
    )
    print(f"results in {out}/ ({seconds:.1f} s)")


def register(sub: argparse._SubParsersAction) -> None:
    """Add ``coopik drive`` to the subcommands."""
    p = sub.add_parser(
        "drive",
        help="drive two arms on-line from their measured state (MuJoCo, franky, franky-sim)",
        description="Run one case of a scenario on two arms: every period read both arms, solve "
        "the step from the measured state at the robot's time, command both; any end (the "
        "trajectory's, a late step, the solver, a fault, SIGINT / SIGTERM) goes through a "
        "controlled stop within the acceleration and jerk limits. Writes DIR/<case>/"
        "{trajectory.csv,trajectory.npz,metrics.json,drive.json} and the figures. The solver "
        "plans within the lower of the case's and the arms' own joint limits (franky's). Exit "
        "status: 0 the trajectory ended within the limits; 2 bad input; 3 coopik stopped the "
        "arms (late step, over budget, infeasible) or the trajectory ended over a limit beyond "
        "its margin (as coopik run); 5 a robot fault or lost connection; 130/143 "
        "SIGINT/SIGTERM.",
        epilog="example: coopik drive configs/scenarios/paper.yaml --case obstacle+limits "
        "--backend mujoco --base-error 0.005 0 0 0 0 0.0087 --out out/drive",
    )
    p.add_argument("scenario", help="scenario YAML file")
    p.add_argument("--case", help="the case to drive (default: the first)")
    p.add_argument("--solver", help="override the scenario's solver (see: coopik solvers)")
    p.add_argument("--backend", choices=BACKENDS, default="mujoco", help="default: mujoco")
    p.add_argument("--hosts", nargs=2, metavar=("H1", "H2"), help="the arms' addresses (franky)")
    p.add_argument("--out", default="out", help="output folder (default: out)")
    p.add_argument("--duration", type=positive(float), help="override the duration (s)")
    p.add_argument(
        "--base-error",
        nargs=6,
        type=float,
        metavar=("X", "Y", "Z", "ROLL", "PITCH", "YAW"),
        help="mujoco: arm 2's true base is its nominal one moved by this (m, rad; base frame)",
    )
    p.add_argument(
        "--joint-offset",
        nargs="+",
        type=float,
        metavar="RAD",
        help="mujoco: measured q = true q + this (one value for every joint, or one per joint)",
    )
    p.add_argument("--noise", type=float, default=0.0, help="mujoco: std of the q noise (rad)")
    p.add_argument("--delay", type=int, default=0, help="mujoco: command delay (periods)")
    p.add_argument("--seed", type=int, default=0, help="mujoco: the noise's seed")
    p.add_argument(
        "--open-loop",
        action="store_true",
        help="solve from coopik's integrated state, not the measured one (to compare)",
    )
    p.add_argument(
        "--late-steps", type=int, help="deadline misses let pass (default: drive.late_steps)"
    )
    p.add_argument(
        "--pace",
        choices=("auto", "wall", "none"),
        default="auto",
        help="pace by the wall clock: auto (unless the backend is lock-step), wall, none "
        "(mujoco only)",
    )
    p.add_argument(
        "--realtime",
        action="store_true",
        help="SCHED_FIFO, a pinned core, locked memory (drive.realtime, or its defaults)",
    )
    p.add_argument("--force", action="store_true", help="as coopik run --force")
    p.add_argument("--html", action="store_true", help="also write DIR/<case>/replay.html")
    add_figures_flag(p)
    p.set_defaults(func=cmd_drive)
