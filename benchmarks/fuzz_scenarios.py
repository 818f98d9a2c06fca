"""Scenario-file fuzz campaign: seeded random mutants of the shipped scenarios through
``coopik run``, counted by outcome (the long run behind ``tests/test_fuzz_scenarios.py``).

Each mutant is a shipped scenario with one to three changes: a value replaced by a hostile
one, a key deleted, a key added, or a case renamed. It runs in-process as
``coopik run <mutant> --out <tmp>/out --duration 0.05`` under a wall-time budget. Counted:
exit 0, 2 and 3; tracebacks (an exception escaping the command); over budget; an error that is
not one short line; a JSON file that is not strict JSON; a file written outside ``--out``.
The goal is zero of the last five.

    PYTHONPATH=src python benchmarks/fuzz_scenarios.py --mutants 200 --seed 0
"""

from __future__ import annotations

import argparse
import contextlib
import copy
import io
import json
import random
import signal
import sys
import tempfile
import time
from collections import Counter
from pathlib import Path
from typing import Any

import yaml

from coopik.cli import main

SCENARIOS = Path(__file__).resolve().parents[1] / "configs" / "scenarios"
HOSTILE: list[Any] = [
    float("inf"),
    float("nan"),
    -1.0,
    0.0,
    1e-300,
    1e300,
    -1e300,
    10**40,
    "",
    "/",
    "..",
    "x" * 5000,
    "panda",
    None,
    True,
    [],
    {},
    [1.0, 2.0],
    {"bogus": 1},
]
NAMES = ["/tmp/coopik-fuzz-victim", ".", "..", "a/b", "", ".hidden", "ok-name"]
BAD = ("traceback", "over budget", "long or multi-line error", "invalid JSON", "outside --out")


class OverBudget(Exception):  # noqa: N818 (a signal, not an error)
    """The mutant's run took longer than its budget."""


def value_paths(node: Any, prefix: tuple = ()) -> list[tuple]:
    """Every path to a value in `node` (mappings by key, lists by index)."""
    out = [prefix] if prefix else []
    if isinstance(node, dict):
        for key, value in node.items():
            out += value_paths(value, (*prefix, key))
    elif isinstance(node, list):
        for i, value in enumerate(node):
            out += value_paths(value, (*prefix, i))
    return out


def mutate(document: dict, rng: random.Random) -> tuple[dict, list[str]]:
    """`document` with one to three random changes, and what they were."""
    out = copy.deepcopy(document)
    done = []
    for _ in range(rng.randint(1, 3)):
        paths = value_paths(out)
        path = rng.choice(paths)
        parent = out
        for part in path[:-1]:
            parent = parent[part]
        kind = rng.choice(["replace", "replace", "delete", "add", "rename"])
        if kind == "rename" and isinstance(out.get("cases"), dict) and out["cases"]:
            old = rng.choice(list(out["cases"]))
            new = rng.choice(NAMES)
            out["cases"][new] = out["cases"].pop(old)
            done.append(f"case {old!r} renamed {new!r}")
        elif kind == "delete" and isinstance(parent, dict):
            del parent[path[-1]]
            done.append(f"deleted {'.'.join(map(str, path))}")
        elif kind == "add" and isinstance(parent, dict):
            parent["fuzz_key"] = rng.choice(HOSTILE)
            done.append(f"added {'.'.join(map(str, path[:-1]))}.fuzz_key")
        else:
            value = rng.choice(HOSTILE)
            parent[path[-1]] = value
            done.append(f"{'.'.join(map(str, path))} = {str(value)[:30]}")
    return out, done


def _strict_json(path: Path) -> bool:
    def refuse(constant: str) -> None:
        raise ValueError(constant)

    try:
        json.loads(path.read_text(), parse_constant=refuse)
    except ValueError:
        return False
    return True


def run_mutant(document: dict, budget: float) -> tuple[list[str], float]:
    """The outcome labels of one mutant's ``coopik run`` and its wall time."""
    with tempfile.TemporaryDirectory() as tmp:
        root = Path(tmp)
        scenario = root / "mutant.yaml"
        scenario.write_text(yaml.safe_dump(document, allow_unicode=True))
        out = root / "out"
        err = io.StringIO()
        labels = []

        def over(_signum: int, _frame: Any) -> None:
            raise OverBudget

        previous = signal.signal(signal.SIGALRM, over)
        signal.setitimer(signal.ITIMER_REAL, budget)
        started = time.perf_counter()
        try:
            with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
                status = main(["run", str(scenario), "--out", str(out), "--duration", "0.05"])
            labels.append(f"exit {status}")
        except OverBudget:
            labels.append("over budget")
        except SystemExit as exc:  # argparse
            labels.append(f"exit {exc.code}")
        except Exception as exc:
            labels.append("traceback")
            labels.append(f"({type(exc).__name__}: {str(exc)[:80]})")
        finally:
            signal.setitimer(signal.ITIMER_REAL, 0)
            signal.signal(signal.SIGALRM, previous)
        seconds = time.perf_counter() - started
        message = err.getvalue().strip().splitlines()
        errors = [line for line in message if line.startswith("error:")]
        if errors and (len(errors) != 1 or len(errors[0]) > 1000):
            labels.append("long or multi-line error")
        if any(not _strict_json(p) for p in root.rglob("*.json")):
            labels.append("invalid JSON")
        if any(p != scenario and p != out and out not in p.parents for p in root.rglob("*")):
            labels.append("outside --out")
        victim = Path(NAMES[0])
        if victim.exists():
            labels.append("outside --out")
    return labels, seconds


def main_fuzz(argv: list[str] | None = None) -> int:
    """Run the campaign; exit 1 when any mutant lands in a `BAD` class."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--mutants", type=int, default=200)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--budget", type=float, default=60.0, help="seconds per mutant")
    args = parser.parse_args(argv)
    rng = random.Random(args.seed)
    sources = sorted(SCENARIOS.glob("*.yaml"))
    counts: Counter[str] = Counter()
    examples: dict[str, str] = {}
    slowest = 0.0
    started = time.perf_counter()
    for i in range(args.mutants):
        source = rng.choice(sources)
        document, changes = mutate(yaml.safe_load(source.read_text()), rng)
        labels, seconds = run_mutant(document, args.budget)
        slowest = max(slowest, seconds)
        for label in labels:
            if label.startswith("("):
                continue
            counts[label] += 1
            examples.setdefault(label, f"#{i} {source.name}: {'; '.join(changes)} {labels}")
    total = time.perf_counter() - started
    print(
        f"{args.mutants} mutants (seed {args.seed}) in {total:.0f} s, the slowest "
        f"{slowest:.1f} s (budget {args.budget:g} s)"
    )
    for label in sorted(set(counts) | set(BAD)):
        print(f"  {label:<26} {counts[label]:>5}")
    for label in BAD:
        if label in examples:
            print(f"first {label}: {examples[label]}")
    return 1 if any(counts[label] for label in BAD) else 0


if __name__ == "__main__":
    sys.exit(main_fuzz())
