"""Where a sweep's runs execute: a local process pool or Ray tasks, behind one generator.

Each backend takes the plan and the run indices and yields every run's row as it finishes,
in completion order. Both keep at most two runs per worker in flight, so a sweep of any size
holds a bounded number of pending runs and results in memory; the scheduling itself is the
engine's (`concurrent.futures`, Ray), never this module's.
"""

from __future__ import annotations

import logging
import multiprocessing
import signal
from collections.abc import Callable, Iterable, Iterator
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool
from itertools import islice
from typing import Any

from ..defaults import BACKENDS
from .execute import execute, one_blas_thread
from .plan import SweepError, SweepPlan

IN_FLIGHT_PER_WORKER = 2

_worker_plan: SweepPlan | None = None


class WorkerLostError(RuntimeError):
    """A worker process (or a Ray node) died under a run: the sweep stops, resumable."""


def _init_worker(plan: SweepPlan) -> None:
    """A pool worker's start: keep the plan, one BLAS thread, and leave Ctrl-C to the parent
    (which commits the finished runs and stops the pool)."""
    global _worker_plan
    _worker_plan = plan
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    one_blas_thread()


def _run_in_worker(index: int) -> dict[str, Any]:
    assert _worker_plan is not None, "the pool initializer did not run"
    return execute(_worker_plan, index)


def _windowed(
    indices: Iterable[int], window: int, submit: Callable[[int], Any], finished: Callable
) -> Iterator[Any]:
    """Submit `indices` keeping `window` in flight; yield each finished handle.

    `finished(handles)` blocks until at least one is done and returns ``(done, pending)``.
    """
    todo = iter(indices)
    pending = {submit(i) for i in islice(todo, window)}
    while pending:
        done, pending = finished(pending)
        for handle in done:
            yield handle
            pending |= {submit(i) for i in islice(todo, 1)}


def local_rows(plan: SweepPlan, indices: Iterable[int], workers: int) -> Iterator[dict[str, Any]]:
    """Rows from a pool of `workers` processes (spawned: no fork of a threaded parent)."""
    pool = ProcessPoolExecutor(
        workers,
        mp_context=multiprocessing.get_context("spawn"),
        initializer=_init_worker,
        initargs=(plan,),
    )
    try:
        yield from (
            future.result()
            for future in _windowed(
                indices,
                IN_FLIGHT_PER_WORKER * workers,
                lambda i: pool.submit(_run_in_worker, i),
                lambda pending: wait(pending, return_when=FIRST_COMPLETED),
            )
        )
    except BrokenProcessPool as exc:  # from a result or from submitting to the broken pool
        raise WorkerLostError(f"a worker process died ({exc})") from exc
    finally:
        pool.shutdown(wait=True, cancel_futures=True)


def ray_rows(
    plan: SweepPlan, indices: Iterable[int], workers: int, address: str | None
) -> Iterator[dict[str, Any]]:
    """Rows from Ray tasks: on the cluster at `address`, else on a local instance of
    `workers` CPUs (an instance already initialised in this process is used as it is).

    A task whose worker or node is lost is retried by Ray (``max_retries``); a run's own
    errors are rows, never task failures.
    """
    try:
        import ray
        import ray.exceptions
    except ImportError as exc:
        raise SweepError("the ray backend needs Ray: pip install -e '.[cluster]'") from exc
    started = not ray.is_initialized()
    if started:
        ray.init(
            address=address,
            num_cpus=None if address else workers,
            include_dashboard=False,
            log_to_driver=False,
            logging_level=logging.WARNING,
        )
    try:
        task = ray.remote(num_cpus=1, max_retries=3)(execute)
        plan_ref = ray.put(plan)
        cpus = max(1, int(ray.cluster_resources().get("CPU", 1)))
        pending: set = set()

        def submit(index: int) -> Any:
            ref = task.remote(plan_ref, index)
            pending.add(ref)
            return ref

        def finished(handles: set) -> tuple[set, set]:
            done, rest = ray.wait(list(handles), num_returns=1)
            pending.difference_update(done)
            return set(done), set(rest)

        for ref in _windowed(indices, IN_FLIGHT_PER_WORKER * cpus, submit, finished):
            try:
                row = ray.get(ref)
            except ray.exceptions.RayError as exc:  # its retries spent: workers or nodes lost
                raise WorkerLostError(f"a Ray task failed ({type(exc).__name__}: {exc})") from exc
            yield row
    finally:
        for ref in pending:
            ray.cancel(ref)
        if started:
            ray.shutdown()


def backend_rows(
    backend: str,
    plan: SweepPlan,
    indices: Iterable[int],
    workers: int,
    address: str | None = None,
) -> Iterator[dict[str, Any]]:
    """The rows of `indices` from `backend` (``local`` or ``ray``)."""
    if backend == "local":
        if address is not None:
            raise SweepError("--address is for the ray backend")
        return local_rows(plan, indices, workers)
    if backend == "ray":
        return ray_rows(plan, indices, workers, address)
    raise SweepError(f"unknown backend {backend!r}; backends: {list(BACKENDS)}")
