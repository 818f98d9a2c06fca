"""A benchmark's outputs: the summary table, the cross-check report, the JSON file, the plot."""

from __future__ import annotations

import json
import os
import tempfile
import textwrap
from collections import Counter
from pathlib import Path
from typing import Any

import numpy as np

from .measure import BenchResult
from .problems import RANDOM_SOURCE

WIDTH = 100
"""The terminal width the tables fit in."""


def _sci(value: float | None) -> str:
    """`value` in short scientific notation, ``n/a`` for None."""
    return "n/a" if value is None else f"{value:.1e}"


def format_table(result: BenchResult) -> str:
    """The summary as a table (at most 100 columns), fastest solver first, with notes."""
    rows = result.summary()
    sets = Counter((p.source, p.case) for p in result.problems)
    drawn = sum(n for (source, _), n in sets.items() if source == RANDOM_SOURCE)
    runs = sum(1 for source, _ in sets if source != RANDOM_SOURCE)
    width = max([len("solver"), *(len(r["solver"]) for r in rows)])
    head = (
        f"{'solver':<{width}}{'success':>9}{'refused':>8}{'median':>8}{'p90':>8}{'p99':>8}"
        f"{'sgm':>7}{'max dev':>10}{'max prim':>10}{'ineq':>9}"
    )
    units = (
        f"{'':<{width}}{'accepted':>9}{'':>8}{'us':>8}{'us':>8}{'us':>8}{'ratio':>7}"
        f"{'rad/s':>10}{'residual':>10}{'viol':>9}"
    )
    lines = [
        f"{len(result.problems)} problems ({runs} case run(s), {drawn} random); time per "
        f"problem = min over {result.repeat} pass(es)",
        f"max dev = max |qdot - qdot_ref| against {result.reference}, where both succeed",
        f"(against {result.inequality_reference} on problems with inequalities, which "
        f"{result.reference} refuses)",
        "success = solved / accepted; refused = problems declined as posed (unsupported)",
        "",
        head,
        units,
        "-" * len(head),
    ]
    for r in rows:
        lines.append(
            f"{r['solver']:<{width}}{r['success_rate']:>9.1%}{r['refused']:>8d}"
            f"{r['median_us']:>8.1f}{r['p90_us']:>8.1f}{r['p99_us']:>8.1f}{r['sgm_ratio']:>7.2f}"
            f"{_sci(r['max_deviation']):>10}{_sci(r['max_primary_residual']):>10}"
            f"{_sci(r['max_inequality_violation']):>9}"
        )
    for r in rows:
        if r["changed_after_return"]:
            warning = (
                f"warning: {r['solver']}: a returned Solution.qdot changed during later solves "
                f"on {r['changed_after_return']} of {r['problems']} problems (it hands out a "
                "buffer it reuses); deviations are measured on a copy taken when it returned"
            )
            lines += textwrap.wrap(warning, WIDTH, subsequent_indent="  ")
    return "\n".join(lines)


def format_check(result: BenchResult, tolerance: float, shown: int = 5) -> tuple[str, bool]:
    """The cross-check report and whether it passed: every solver within `tolerance` (rad/s)
    of the reference wherever both succeed. At most `shown` problems are listed per solver,
    the worst first."""
    found = result.disagreements(tolerance)
    if not found:
        return (
            f"check passed: every solver within {tolerance:g} rad/s of {result.reference} "
            f"on every problem both solved",
            True,
        )
    lines = [f"check FAILED: solvers that differ from {result.reference} by > {tolerance:g} rad/s"]
    by_solver: dict[str, list] = {}
    for d in found:
        by_solver.setdefault(d.solver, []).append(d)
    for solver, items in by_solver.items():
        compared = int(np.isfinite(result.runs[solver].deviation).sum())
        worst = max(items, key=lambda d: d.deviation)
        lines.append(
            f"  {solver}: {len(items)} of {compared} compared problems, worst "
            f"{worst.deviation:.3e} rad/s"
        )
        for d in sorted(items, key=lambda d: -d.deviation)[:shown]:
            lines.append(f"    {d.problem.label} (problem {d.index}): {d.deviation:.3e} rad/s")
        if len(items) > shown:
            lines.append(f"    ... and {len(items) - shown} more")
    return "\n".join(lines), False


def write_json(document: dict[str, Any], path: str | Path) -> Path:
    """Write `document` as JSON atomically (temporary file renamed into place); NaN refused."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    text = json.dumps(document, indent=1, allow_nan=False) + "\n"
    fd, tmp = tempfile.mkstemp(prefix=f".{path.stem}.", suffix=".json", dir=path.parent)
    try:
        with os.fdopen(fd, "w") as f:
            f.write(text)
        os.replace(tmp, path)
    finally:
        if os.path.exists(tmp):
            os.remove(tmp)
    return path


def plot_times(result: BenchResult, path: str | Path) -> Path:
    """Box plots of each solver's solve times (log scale, fastest on top), written atomically."""
    from matplotlib.ticker import FuncFormatter, LogLocator, NullFormatter

    from .. import plots  # matplotlib (Agg) only when a plot is asked for

    rows = result.summary()
    names = [r["solver"] for r in rows][::-1]  # barh order: the last is drawn on top
    data = [result.runs[name].times * 1e6 for name in names]
    fig, ax = plots.plt.subplots(figsize=(8, 0.45 * len(names) + 1.5))
    style = {"whis": (1, 99), "flierprops": {"markersize": 2}}
    try:
        ax.boxplot(data, orientation="horizontal", **style)  # matplotlib >= 3.10
    except TypeError:
        ax.boxplot(data, vert=False, **style)
    ax.set_yticks(range(1, len(names) + 1), names)
    ax.set_xscale("log")
    ax.xaxis.set_major_locator(LogLocator(subs=(1.0, 2.0, 5.0)))
    ax.xaxis.set_major_formatter(FuncFormatter(lambda value, _: f"{value:g}"))
    ax.xaxis.set_minor_formatter(NullFormatter())
    ax.set_xlabel("solve time per problem (us, min over passes; whiskers p1-p99)")
    ax.set_title(f"{len(result.problems)} problems, {result.repeat} pass(es)")
    ax.grid(axis="x", which="both", alpha=0.3)
    return plots._save(fig, Path(path))
