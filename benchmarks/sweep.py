"""Sweep throughput per backend, per-run overhead, and a 1000-run sweep's memory.

    PYTHONPATH=src python benchmarks/sweep.py [--runs 60] [--duration 1.0] [--repeat 3]
        [--memory-runs 1000]

The sweep: the paper's ``obstacle+limits`` case, arm 2's base x over ``--runs`` values from
0.75 to 0.85 m, each run ``--duration`` s long (dt 0.005). It runs on the local backend with 1
and 2 worker processes and on a local Ray instance of 2 CPUs, each time into a fresh folder
with `coopik.sweep.run_sweep` (``--repeat`` times; medians are shown: the machine is shared).

From each sweep: the driver's arrival time of every row, and each run's own time in its
worker (the table's ``wall_time``). Then

- start-up: from the call to the first row, less that run's own time (spawning the pool and
  importing coopik, or starting Ray);
- steady rate: the rows after the first ``2 * workers``, over the time since that one arrived;
- per-run overhead: ``workers / rate - mean run time``: what the backend adds to each run
  (pickling the plan and rows, scheduling, the table commits) beyond the run itself.

Then ``--memory-runs`` runs of 2 steps on 2 local workers, the driver's resident memory
(VmRSS) read every 100 runs: flat when rows go to disk instead of piling up.
"""

from __future__ import annotations

import argparse
import os
import platform
import tempfile
import time
from pathlib import Path

import numpy as np
import pyarrow.parquet as pq
import yaml

from coopik.sweep import RUNS, SweepProgress, load_sweep, run_sweep

PAPER = Path(__file__).resolve().parent.parent / "configs" / "scenarios" / "paper.yaml"


def sweep_file(folder: Path, runs: int, duration: float) -> Path:
    """A sweep of `runs` base positions of the paper case, each `duration` s long."""
    path = folder / f"bench-{runs}-{duration}.yaml"
    content = {
        "scenario": str(PAPER),
        "case": "obstacle+limits",
        "fixed": {"duration": duration},
        "parameters": [
            {
                "path": "robots[1].base.position[0]",
                "name": "x",
                "linspace": {"start": 0.75, "stop": 0.85, "num": runs},
            }
        ],
        "metrics": ["completed", "min_obstacle_distance"],
    }
    path.write_text(yaml.safe_dump(content))
    return path


def rss_mib() -> float:
    """This process's resident memory (MiB)."""
    for line in Path("/proc/self/status").read_text().splitlines():
        if line.startswith("VmRSS:"):
            return int(line.split()[1]) / 1024
    raise RuntimeError("no VmRSS in /proc/self/status")


def measure(plan, out: Path, backend: str, workers: int) -> dict[str, float]:
    """Run `plan` into the new folder `out`: start-up, steady rate, mean run time, overhead."""
    arrivals: list[float] = []

    def note(progress: SweepProgress) -> None:
        if progress.done > progress.resumed:
            arrivals.append(time.perf_counter())

    started = time.perf_counter()
    run_sweep(plan, out, backend=backend, workers=workers, on_progress=note)
    table = pq.read_table(out / RUNS, columns=["index", "wall_time"]).to_pylist()
    runs = np.array([row["wall_time"] for row in table])
    first = 2 * workers
    rate = (len(arrivals) - 1 - first) / (arrivals[-1] - arrivals[first])
    return {
        "startup": arrivals[0] - started - float(runs.min()),
        "rate": rate,
        "run": float(runs.mean()),
        "overhead": workers / rate - float(runs.mean()),
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=60)
    parser.add_argument("--duration", type=float, default=1.0)
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--memory-runs", type=int, default=1000)
    args = parser.parse_args()
    print(f"{platform.machine()}, {os.cpu_count()} cores, load average (1 min) at the start "
          f"{os.getloadavg()[0]:.1f}")  # fmt: skip
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        plan = load_sweep(sweep_file(folder, args.runs, args.duration))
        print(f"\n{len(plan)} runs of {args.duration} s, medians of {args.repeat} sweeps")
        print(f"\n{'backend':<10}{'workers':>8}{'start-up (s)':>14}{'runs/s':>8}"
              f"{'per worker':>12}{'run (s)':>9}{'overhead/run (ms)':>19}")  # fmt: skip
        for backend, workers in (("local", 1), ("local", 2), ("ray", 2)):
            sweeps = [
                measure(plan, folder / f"{backend}{workers}-{k}", backend, workers)
                for k in range(args.repeat)
            ]
            m = {key: float(np.median([s[key] for s in sweeps])) for key in sweeps[0]}
            print(f"{backend:<10}{workers:>8}{m['startup']:>14.1f}{m['rate']:>8.2f}"
                  f"{m['rate'] / workers:>12.2f}{m['run']:>9.3f}"
                  f"{1e3 * m['overhead']:>19.0f}")  # fmt: skip

        memory = load_sweep(sweep_file(folder, args.memory_runs, 0.01))
        out = folder / "memory"
        samples: list[tuple[int, float]] = [(0, rss_mib())]

        def sample(progress: SweepProgress) -> None:
            if progress.done and progress.done % 100 == 0:
                samples.append((progress.done, rss_mib()))

        started = time.perf_counter()
        run_sweep(memory, out, workers=2, on_progress=sample)
        wall = time.perf_counter() - started
        size = (out / RUNS).stat().st_size / 1024
        print(f"\n{len(memory)} runs of 2 steps on 2 local workers: {wall:.1f} s, "
              f"{len(memory) / wall:.1f} runs/s, runs.parquet {size:.0f} KiB")  # fmt: skip
        print("driver RSS (MiB) after N runs: "
              + ", ".join(f"{n}: {mib:.0f}" for n, mib in samples))  # fmt: skip
    print(f"load average (1 min) at the end {os.getloadavg()[0]:.1f}")


if __name__ == "__main__":
    main()
