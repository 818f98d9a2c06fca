"""Sweeps: many independent runs of one scenario with some of its values varied.

A sweep file names a base scenario and case, the parameters to vary (paths into the scenario
document: a grid or random samples) and the metrics to keep. `load_sweep` validates it,
`run_sweep` runs it on a local process pool or on Ray into ``DIR/runs.parquet`` (one row per
run, committed in atomic batches, resumable) and `write_summary` draws ``DIR/summary.png``.
"""

from .backends import BACKENDS, WorkerLostError
from .driver import SweepProgress, run_sweep
from .execute import execute
from .paths import get_path, parse_path, set_path
from .plan import SweepError, SweepPlan, load_sweep
from .schema import SUCCESS, SweepSpec
from .summary import SUMMARY, write_summary
from .table import RUNS, RunTable

__all__ = [
    "BACKENDS",
    "RUNS",
    "SUCCESS",
    "SUMMARY",
    "RunTable",
    "SweepError",
    "SweepPlan",
    "SweepProgress",
    "SweepSpec",
    "WorkerLostError",
    "execute",
    "get_path",
    "load_sweep",
    "parse_path",
    "run_sweep",
    "set_path",
    "write_summary",
]
