"""``summary.png``: one metric of a sweep's table over its parameters.

Two grid parameters give a heat map of the metric's mean per cell (a success rate for
``success``), one grid parameter a curve of the mean; random parameters, or more than two,
give the metric against each parameter, one point per run. Failed runs count as missing
values of a metric (and as no success).
"""

from __future__ import annotations

from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np
import pyarrow.parquet as pq

from ..plots import _save  # the atomic PNG write every figure of coopik uses
from .plan import SweepError
from .schema import SweepSpec
from .table import RUNS, read_spec

SUMMARY = "summary.png"
ANNOTATED_CELLS = 150
"""A heat map with at most this many cells shows each cell's value."""


def _numeric(values: list, name: str) -> np.ndarray:
    try:
        return np.array([np.nan if v is None else float(v) for v in values])
    except (TypeError, ValueError):
        raise SweepError(f"summary: metric {name!r} is not numeric") from None


def _tick(value: object) -> str:
    return f"{value:.3g}" if isinstance(value, float) else str(value)


def _cell_means(x: np.ndarray, y: np.ndarray, value: np.ndarray, xs, ys) -> np.ndarray:
    grid = np.full((len(ys), len(xs)), np.nan)
    for r, yv in enumerate(ys):
        for c, xv in enumerate(xs):
            cell = value[(x == xv) & (y == yv)]
            if np.isfinite(cell).any():
                grid[r, c] = np.nanmean(cell)
    return grid


def write_summary(
    directory: str | Path, metric: str | None = None, spec: SweepSpec | None = None
) -> Path:
    """Draw ``directory/summary.png`` from ``directory/runs.parquet``; returns its path.

    `spec` is the sweep (None: the one recorded in the table); `metric` overrides its
    ``summary.metric``.
    """
    directory = Path(directory)
    spec = spec or SweepSpec.model_validate(read_spec(directory))
    try:
        metric = spec.summary_metric(metric)
    except ValueError as exc:
        raise SweepError(str(exc)) from exc
    chosen = spec.summary.parameters or [p.column for p in spec.parameters]
    params = [p for p in spec.parameters if p.column in chosen]
    table = pq.read_table(directory / RUNS, columns=[*(p.column for p in params), metric])
    value = _numeric(table.column(metric).to_pylist(), metric)
    columns = {p.column: np.array(table.column(p.column).to_pylist()) for p in params}
    label = f"{metric} (mean)" if len(params) <= 2 else metric
    if len(params) == 2 and not any(p.random for p in params):
        fig, ax = plt.subplots(figsize=(6.4, 5.0))
        (px, py) = params
        xs, ys = px.grid(), py.grid()
        grid = _cell_means(columns[px.column], columns[py.column], value, xs, ys)
        image = ax.imshow(grid, origin="lower", aspect="auto", cmap="viridis")
        if grid.size <= ANNOTATED_CELLS:
            for (r, c), v in np.ndenumerate(grid):
                ax.text(c, r, "-" if np.isnan(v) else f"{v:.2g}", ha="center", va="center",
                        color="white" if np.isnan(v) or v < np.nanmean(grid) else "black",
                        fontsize=8)  # fmt: skip
        ax.set_xticks(range(len(xs)), [_tick(v) for v in xs], rotation=45)
        ax.set_yticks(range(len(ys)), [_tick(v) for v in ys])
        ax.set_xlabel(px.column)
        ax.set_ylabel(py.column)
        fig.colorbar(image, ax=ax, label=label)
        axes = [ax]
    else:
        fig, grid_axes = plt.subplots(1, len(params), figsize=(4.2 * len(params), 3.6))
        axes = list(np.atleast_1d(grid_axes))
        for ax, p in zip(axes, params, strict=True):
            x = columns[p.column]
            ax.scatter(x, value, s=10, alpha=0.6)
            if not p.random and len(params) == 1:
                points = p.grid()
                means = _cell_means(x, np.zeros_like(x), value, points, [0])[0]
                ax.plot(points, means, "-", color="C1", label="mean")
                ax.legend()
            ax.set_xlabel(p.column)
            ax.set_ylabel(metric)
    runs = len(value)
    fig.suptitle(f"{spec.description or 'sweep'}: {metric} over {runs} runs", fontsize=9)
    fig.tight_layout()
    return _save(fig, directory / SUMMARY)
