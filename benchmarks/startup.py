"""How fast coopik starts and refuses bad input: medians over fresh processes, against targets.

    PYTHONPATH=src python benchmarks/startup.py [--repeat N] [--only TEXT ...]

Each command runs `--repeat` times in a fresh process (the ``coopik`` script next to this
Python when there is one, else ``python -m coopik``), timed from the launch to the exit: its
version and help (each subcommand's), ``import coopik``, and refusals of bad input (an ``--out``
that is a file, an unknown flag, a missing scenario file, one that breaks the schema, an
800 kB file whose YAML aliases expand past the limit). Each run's exit status is checked
against the expected one. Last, the same alias bomb is refused in one process that has already
imported everything (`coopik.load_scenario`, timed in that process). Prints a table with the
median wall time, the fastest run, the median CPU time (user + system: on a busy machine the
wall time is mostly waiting for a core) and issue 21's target (wall, quiet machine) of each.
"""

from __future__ import annotations

import argparse
import platform
import resource
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass
from importlib import metadata
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
PAPER = ROOT / "configs" / "scenarios" / "paper.yaml"
SUBCOMMANDS = ("run", "replay", "export", "bench", "sim", "sweep", "inspect", "solvers")
HELP_TARGET, REFUSAL_TARGET, IMPORT_TARGET = 0.3, 1.0, 1.0
"""Issue 21's targets on a quiet machine (s)."""
BOMB_BYTES = 800_000


def alias_bomb(path: Path, size: int = BOMB_BYTES) -> Path:
    """Write a scenario file of about `size` bytes that is mostly YAML aliases: a list of
    ten values, then lists of aliases to it, which expand to over ten values per alias."""
    lines = ["dt: 0.01", "a: &a [x, x, x, x, x, x, x, x, x, x]"]
    row = "- [" + ", ".join(["*a"] * 50) + "]"
    lines.append("b:")
    lines += [row] * max(1, (size - 60) // (len(row) + 1))
    path.write_text("\n".join(lines) + "\n")
    return path


@dataclass(frozen=True)
class Command:
    """One measured command: what it is, its argument list, its target and exit status."""

    label: str
    argv: list[str]
    target: float
    status: int


def coopik_command() -> list[str]:
    """How to run ``coopik``: the installed script beside this Python, else ``-m coopik``."""
    script = Path(sys.executable).parent / "coopik"
    return [str(script)] if script.is_file() else [sys.executable, "-m", "coopik"]


def commands(folder: Path) -> list[Command]:
    """Every measured command; its input files are written in `folder`."""
    coopik = coopik_command()
    a_file = folder / "a_file"
    a_file.write_text("not a folder\n")
    invalid = folder / "invalid.yaml"
    invalid.write_text(PAPER.read_text() + "dt: -1\n")
    bomb = alias_bomb(folder / "bomb.yaml")
    out = str(folder / "out")
    return [
        Command("coopik --version", [*coopik, "--version"], HELP_TARGET, 0),
        Command("coopik --help", [*coopik, "--help"], HELP_TARGET, 0),
        *(
            Command(f"coopik {c} --help", [*coopik, c, "--help"], HELP_TARGET, 0)
            for c in SUBCOMMANDS
        ),
        Command("import coopik", [sys.executable, "-c", "import coopik"], IMPORT_TARGET, 0),
        Command(
            "refused: --out is a file",
            [*coopik, "run", str(PAPER), "--out", str(a_file)],
            REFUSAL_TARGET,
            2,
        ),
        Command(
            "refused: unknown flag", [*coopik, "run", str(PAPER), "--bogus"], REFUSAL_TARGET, 2
        ),
        Command(
            "refused: no such scenario",
            [*coopik, "run", str(folder / "missing.yaml"), "--out", out],
            REFUSAL_TARGET,
            2,
        ),
        Command(
            "refused: schema (dt: -1)",
            [*coopik, "run", str(invalid), "--out", out],
            REFUSAL_TARGET,
            2,
        ),
        Command(
            f"refused: {bomb.stat().st_size // 1000} kB alias bomb",
            [*coopik, "run", str(bomb), "--out", out],
            REFUSAL_TARGET,
            2,
        ),
    ]


def children_cpu() -> float:
    """The CPU time (s, user + system) of this process's finished children so far."""
    usage = resource.getrusage(resource.RUSAGE_CHILDREN)
    return usage.ru_utime + usage.ru_stime


def times_of(command: Command, repeat: int) -> tuple[list[float], list[float]]:
    """`repeat` wall and CPU times (s) of `command` in a fresh process, its exit status
    checked."""
    wall, cpu = [], []
    for _ in range(repeat):
        started, cpu_before = time.perf_counter(), children_cpu()
        done = subprocess.run(command.argv, capture_output=True, text=True, cwd=ROOT)
        wall.append(time.perf_counter() - started)
        cpu.append(children_cpu() - cpu_before)
        if done.returncode != command.status:
            raise SystemExit(
                f"{command.label}: exit {done.returncode}, expected {command.status}:\n"
                + done.stderr[-2000:]
            )
    return wall, cpu


WARM_BOMB = """
import sys, time
import coopik, coopik.cli.run, coopik.fast, coopik.plots, coopik.replay, coopik.runner
from coopik import ScenarioError, load_scenario
load_scenario(sys.argv[1])  # everything a run loads, loaded
started, cpu = time.perf_counter(), time.process_time()
try:
    load_scenario(sys.argv[2])
except ScenarioError as exc:
    assert "more than" in str(exc), exc
    print(time.perf_counter() - started, time.process_time() - cpu)
else:
    raise SystemExit("the alias bomb was not refused")
"""
"""Time, in a process that has loaded a scenario (so imported all a run needs), the refusal
of the alias bomb by `coopik.load_scenario`."""


def warm_bomb_times(bomb: Path, repeat: int) -> tuple[list[float], list[float]]:
    """`repeat` in-process wall and CPU times (s) of the alias bomb's refusal by a warm
    process."""
    wall, cpu = [], []
    for _ in range(repeat):
        done = subprocess.run(
            [sys.executable, "-c", WARM_BOMB, str(PAPER), str(bomb)],
            capture_output=True,
            text=True,
            cwd=ROOT,
            check=True,
        )
        seconds, cpu_seconds = done.stdout.split()[-2:]
        wall.append(float(seconds))
        cpu.append(float(cpu_seconds))
    return wall, cpu


def cpu_model() -> str:
    """The CPU's model name (``lscpu``'s), else what `platform` knows."""
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine()


def versions() -> str:
    """The versions of Python and of the packages whose import the times include."""
    names = ("numpy", "scipy", "pydantic", "PyYAML", "rich", "pin", "numba", "matplotlib")
    found = []
    for name in names:
        try:
            found.append(f"{name} {metadata.version(name)}")
        except metadata.PackageNotFoundError:
            continue
    return f"Python {platform.python_version()}, " + ", ".join(found)


def row(label: str, times: tuple[list[float], list[float]], target: float) -> str:
    """One line of the table: median wall time, fastest, median CPU time, target and whether
    the median wall time meets it."""
    wall, cpu = times
    median = statistics.median(wall)
    verdict = "ok" if median <= target else "OVER"
    return (
        f"{label:<36}{median:>8.3f}{min(wall):>9.3f}{statistics.median(cpu):>8.3f}"
        f"{target:>8.1f}  {verdict}"
    )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=10, help="runs per command (default: 10)")
    parser.add_argument(
        "--only", nargs="+", metavar="TEXT", help="only the commands whose label holds a TEXT"
    )
    args = parser.parse_args()
    import yaml

    print(f"{cpu_model()}; {versions()}; libyaml: {yaml.__with_libyaml__}")
    print(f"coopik: {' '.join(coopik_command())}; medians of {args.repeat} fresh processes (s)")
    print(f"{'command':<36}{'median':>8}{'fastest':>9}{'cpu':>8}{'target':>8}")
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        for command in commands(folder):
            if args.only and not any(text in command.label for text in args.only):
                continue
            print(row(command.label, times_of(command, args.repeat), command.target), flush=True)
            shutil.rmtree(folder / "out", ignore_errors=True)
        label = "alias bomb refused, all imported"
        if not args.only or any(text in label for text in args.only):
            warm = warm_bomb_times(folder / "bomb.yaml", args.repeat)
            print(row(label, warm, REFUSAL_TARGET))


if __name__ == "__main__":
    main()
