"""What ``coopik run``'s figures cost: CPU time per figure, for paper.yaml's four cases and for
one short case (the tests' typical run).

    PYTHONPATH=src OPENBLAS_NUM_THREADS=1 python benchmarks/figures.py [--repeat 3]

Runs the cases once (the figures' input), then draws each of `coopik.cli.run.FIGURES` into a
temporary folder `--repeat` times and prints the median CPU time (``time.process_time``: the
drawing is single-threaded, so this is its cost whatever else the machine runs) per figure and
the sum. The first drawing of a process also loads fonts and parses mathtext: it is left out
of the median when `--repeat` is above 1.
"""

from __future__ import annotations

import argparse
import os
import platform
import statistics
import tempfile
import time
from pathlib import Path

import coopik
from coopik.cli.run import FIGURES, figure_drawers
from coopik.runner import run_case

PAPER = Path(__file__).resolve().parent.parent / "configs" / "scenarios" / "paper.yaml"


def figure_times(results: list, cases: list, repeat: int) -> dict[str, float]:
    """Median CPU seconds of each figure of `results` over `repeat` drawings (after one more,
    untimed, when `repeat` > 1)."""
    timed: dict[str, list[float]] = {name: [] for name in FIGURES}
    drawers = figure_drawers(results, cases)
    with tempfile.TemporaryDirectory() as folder:
        for k in range(repeat + (repeat > 1)):
            for name, draw in drawers.items():
                start = time.process_time()
                draw(Path(folder) / name)
                if k or repeat == 1:
                    timed[name].append(time.process_time() - start)
    return {name: statistics.median(times) for name, times in timed.items()}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=3)
    args = parser.parse_args()
    scenario = coopik.load_scenario(PAPER)
    every = [scenario.case(name) for name in scenario.cases]
    short = [scenario.case("qp-hard")]
    runs = {
        "paper.yaml, 4 cases": (every, [run_case(c) for c in every]),
        "qp-hard, 0.02 s": (short, [run_case(c, duration=0.02) for c in short]),
    }
    print(
        f"{platform.processor() or platform.machine()}, {os.cpu_count()} cores, python "
        f"{platform.python_version()}, median CPU s of {args.repeat}"
    )
    print(
        f"{'run':<22}" + "".join(f"{name.removesuffix('.png'):>26}" for name in FIGURES) + "  sum"
    )
    for label, (cases, results) in runs.items():
        times = figure_times(results, cases, args.repeat)
        cells = "".join(f"{times[name]:>26.2f}" for name in FIGURES)
        print(f"{label:<22}{cells}  {sum(times.values()):.2f}")


if __name__ == "__main__":
    main()
