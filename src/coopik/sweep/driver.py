"""Run a sweep into ``DIR/runs.parquet``: resume, execute on a backend, commit in batches."""

from __future__ import annotations

import contextlib
import os
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from .backends import backend_rows
from .execute import OK
from .plan import SweepPlan
from .table import RunTable

BATCH_ROWS = 64
BATCH_SECONDS = 10.0


@dataclass
class SweepProgress:
    """Where a sweep stands: runs in the table (`done`, of them `failed`) out of `total`;
    `resumed` of them were there before this call."""

    total: int
    done: int = 0
    failed: int = 0
    resumed: int = 0
    started: float = field(default_factory=time.monotonic)

    @property
    def rate(self) -> float:
        """Runs finished per second by this call."""
        elapsed = time.monotonic() - self.started
        return (self.done - self.resumed) / elapsed if elapsed > 0 else 0.0


def run_sweep(
    plan: SweepPlan,
    out: str | Path,
    *,
    backend: str = "local",
    workers: int | None = None,
    address: str | None = None,
    limit: int | None = None,
    batch: int = BATCH_ROWS,
    on_progress: Callable[[SweepProgress], None] | None = None,
) -> SweepProgress:
    """Run the first `limit` runs of `plan` (None: all) that ``out/runs.parquet`` lacks.

    Rows are committed every `batch` runs or `BATCH_SECONDS`, and once more when the loop
    ends for any reason (Ctrl-C, a lost worker): calling this again with the same arguments
    runs exactly the runs still missing. `workers` defaults to the machine's cores.
    """
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    table = RunTable(out, plan)
    total = len(plan) if limit is None else min(limit, len(plan))
    finished, failed = table.finished()
    missing = [i for i in range(total) if i not in finished]
    resumed = total - len(missing)
    progress = SweepProgress(total, resumed, sum(i < total for i in failed), resumed)
    if on_progress is not None:
        on_progress(progress)
    if not missing:
        return progress
    rows: list[dict[str, Any]] = []
    committed = time.monotonic()
    workers = min(workers or os.cpu_count() or 1, len(missing))
    try:
        with contextlib.closing(backend_rows(backend, plan, missing, workers, address)) as runs:
            for row in runs:
                rows.append(row)
                progress.done += 1
                progress.failed += row["status"] != OK
                if len(rows) >= batch or time.monotonic() - committed > BATCH_SECONDS:
                    table.commit(rows)
                    rows, committed = [], time.monotonic()
                if on_progress is not None:
                    on_progress(progress)
    finally:
        table.commit(rows)
    return progress
