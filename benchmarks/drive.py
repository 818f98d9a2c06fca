"""Loop timing of ``coopik drive`` on the MuJoCo backend paced by the wall clock (issue 20).

    PYTHONPATH=src OPENBLAS_NUM_THREADS=1 python benchmarks/drive.py [--seconds 1.5]

``paper.yaml``'s ``obstacle+limits`` at 1 kHz and 200 Hz, each alone and beside two
CPU-bound processes (``while True: pass``, started here and ended here), without and with the
real-time settings (`coopik.drive.realtime`: SCHED_FIFO 10, pinned to the last core, memory
locked, CPU latency 0), each with the default spin (0.2 ms) and rehearsal
(`coopik.drive.clock`); then, with the real-time settings and under load: the same without
the CPU latency request (realtime ``idle``), without the rehearsal with the default spin,
none, the whole period, and the same loop back to back (``--pace none``: the lock-step backend
unpaced, the step's caches never cold). Prints per row the step's median,
p99 and largest time (us, from the period's scheduled start to the command: `coopik.drive.loop`)
and the steps over the period. The issue's targets with real time under load: p99 at most 3
times the median, no step over the period, the paced median within 1.5 times the back-to-back
median.
"""

from __future__ import annotations

import argparse
import dataclasses
import os
import platform
import subprocess
import sys
from pathlib import Path

import numpy as np

from coopik.drive.loop import LoopOptions, drive
from coopik.drive.mujoco import MujocoArms
from coopik.drive.realtime import RealtimeSettings
from coopik.scenario import load_scenario

SCENARIOS = Path(__file__).resolve().parent.parent / "configs" / "scenarios"


def timing(
    case, seconds: float, realtime: str, pace: str, spin: float, rehearse: bool
) -> dict[str, float]:
    """One drive of `case` over `seconds` with the real-time settings `realtime` (``off``,
    ``on``, or ``idle``: on without the CPU latency request): the step times (us) and the
    late steps."""
    controller = case.controller()
    options = LoopOptions(
        seconds,
        late_steps=10**9,
        pace=pace,
        spin=spin,
        rehearse=rehearse,
        realtime=None if realtime == "off" else RealtimeSettings(cpu_awake=realtime == "on"),
    )
    log = drive(controller, MujocoArms(case, controller.dt), options)
    track = np.array(log.phase) == "track"
    us = np.array(log.loop_ns, dtype=float)[track] / 1e3
    refused = "; ".join(log.realtime.refused)
    return {
        "p50": float(np.median(us)),
        "p99": float(np.percentile(us, 99)),
        "max": float(us.max()),
        "late": int((us > controller.dt * 1e6).sum()),
        "steps": int(track.sum()),
        "refused": refused,
        "rehearsals": log.rehearsals,
    }


def hogs(count: int) -> list[subprocess.Popen]:
    """`count` CPU-bound processes (the caller ends them)."""
    return [subprocess.Popen([sys.executable, "-c", "while True: pass"]) for _ in range(count)]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=1.5, help="robot time per row (s)")
    args = parser.parse_args()
    base = load_scenario(SCENARIOS / "paper.yaml").case("obstacle+limits")
    print(
        f"{platform.processor() or platform.machine()}, {os.cpu_count()} cores, "
        f"python {platform.python_version()}, {args.seconds:g} s of robot time per row"
    )
    print(
        f"{'rate':>7} {'load':>6} {'realtime':>8} {'pace':>5} {'spin':>6} {'rehearse':>8}"
        "   p50 us   p99 us   max us  late  rehearsed"
    )
    for rate in (1000, 200):
        case = dataclasses.replace(base, spec=base.spec.model_copy(update={"dt": 1.0 / rate}))
        rows = [(load, rt, "wall", 2e-4, True) for load in (0, 2) for rt in ("off", "on")]
        rows += [(2, "idle", "wall", 2e-4, True), (2, "on", "wall", 2e-4, False)]
        rows += [(2, "on", "wall", 0.0, False), (2, "on", "wall", 1.0 / rate, False)]
        rows += [(2, "on", "none", 0.0, False)]
        for load, rt, pace, spin, rehearse in rows:
            running = hogs(load)
            try:
                r = timing(case, args.seconds, rt, pace, spin, rehearse)
            finally:
                for process in running:
                    process.kill()
                    process.wait()
            print(
                f"{rate:>5}Hz {load:>6} {rt:>8} {pace:>5} "
                f"{spin * 1e3:>4.1f}ms {'on' if rehearse else 'off':>8} "
                f"{r['p50']:>8.0f} {r['p99']:>8.0f} {r['max']:>8.0f} "
                f"{r['late']:>5} {r['rehearsals']:>6}"
                + (f"  (refused: {r['refused']})" if r["refused"] else "")
            )


if __name__ == "__main__":
    main()
