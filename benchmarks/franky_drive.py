"""franky-sim and FrankyArms on this machine: the simulation's real-time factor with two FR3s,
the wall time of one period's `read` + `command` (both arms), and the time from killing the
server to the `ArmFault`.

For each server scheduling (``SCHED_FIFO`` priority 5, as `FrankySim` starts it when allowed,
then plain), the loop commands a slow joint velocity (0.1 rad/s on every joint of both arms,
sign alternating every 0.2 s of robot time) every `--period` wall seconds for `--seconds`, then
kills the server and keeps reading and commanding until the fault.

With ``--loop-priority N`` the measuring loop itself runs under ``SCHED_FIFO`` N (franky's
control threads inherit it), as ``coopik drive --realtime`` runs (priority 10).

    python benchmarks/franky_drive.py --seconds 10 --period 0.001 [--loop-priority 10]
"""

from __future__ import annotations

import argparse
import os
import time
import warnings

import numpy as np

from coopik.drive import ArmFault
from coopik.drive.franky import FrankyArms
from coopik.drive.franky_sim import FrankySim

POSITIONS = [[0.0, 0.0, 0.0], [0.0, 0.6, 0.0]]


def measure(priority: int | None, seconds: float, period: float) -> dict[str, float | str]:
    """One server's figures (see the module's docstring)."""
    with FrankySim(POSITIONS, realtime_priority=priority) as sim:
        arms = FrankyArms(sim.hosts)
        first = arms.open()
        wall0 = time.monotonic()
        steps = []
        state = first
        while time.monotonic() - wall0 < seconds:
            start = time.perf_counter()
            state = arms.read()
            sign = 1.0 if int((state.t - first.t) / 0.2) % 2 == 0 else -1.0
            arms.command(np.full(14, 0.1 * sign), 0.05)
            steps.append(time.perf_counter() - start)
            time.sleep(max(0.0, period - (time.perf_counter() - start)))
        factor = (state.t - first.t) / (time.monotonic() - wall0)
        sim.kill()
        killed = time.monotonic()
        kind = "none"
        try:
            while time.monotonic() - killed < 30.0:
                arms.read()
                arms.command(np.zeros(14), 0.05)
                time.sleep(period)
        except ArmFault as fault:
            kind = fault.kind
        to_fault = time.monotonic() - killed
        arms.close()
        us = np.array(steps) * 1e6
        return {
            "server": f"SCHED_FIFO {priority}" if sim.realtime else "plain",
            "real_time_factor": factor,
            "read_command_p50_us": float(np.percentile(us, 50)),
            "read_command_p99_us": float(np.percentile(us, 99)),
            "read_command_max_us": float(us.max()),
            "kill_to_fault_s": to_fault,
            "fault": kind,
        }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=5.0, help="wall seconds of driving")
    parser.add_argument("--period", type=float, default=0.005, help="the loop's period (s)")
    parser.add_argument("--loop-priority", type=int, default=None, help="SCHED_FIFO loop")
    args = parser.parse_args()
    if args.loop_priority is not None:
        os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(args.loop_priority))
    warnings.simplefilter("ignore", RuntimeWarning)  # no PREEMPT_RT kernel here
    for priority in (5, None):
        row = measure(priority, args.seconds, args.period)
        print(
            f"loop {'SCHED_FIFO ' + str(args.loop_priority) if args.loop_priority else 'plain'}, "
            f"server {row['server']:>12}: real-time factor {row['real_time_factor']:.2f}, "
            f"read+command p50 {row['read_command_p50_us']:.0f} us, p99 "
            f"{row['read_command_p99_us']:.0f} us, max {row['read_command_max_us']:.0f} us; "
            f"killed -> {row['fault']} fault in {row['kill_to_fault_s']:.3f} s",
            flush=True,
        )


if __name__ == "__main__":
    main()
