"""The control loop and the solver timings run with one BLAS thread, and restore the limits."""

from __future__ import annotations

from conftest import SCENARIOS
from threadpoolctl import threadpool_info

import coopik
from coopik.bench import measure


def blas_threads() -> list[int]:
    """The thread count of every loaded BLAS library."""
    return [info["num_threads"] for info in threadpool_info() if info["user_api"] == "blas"]


def test_controller_run_uses_one_blas_thread():
    case = coopik.load_scenario(SCENARIOS / "paper.yaml").case("obstacle+limits")
    before = blas_threads()
    seen: list[list[int]] = []
    coopik.run_case(case, duration=0.02, on_step=lambda k, total: seen.append(blas_threads()))
    assert before, "no BLAS library loaded: nothing to limit"
    assert len(seen) == 4
    assert all(counts == [1] * len(before) for counts in seen)
    assert blas_threads() == before


def test_bench_replay_times_with_one_blas_thread(monkeypatch):
    problems = coopik.bench.random_problems(2, 14, 6, 10, seed=0)
    seen: list[list[int]] = []
    timed = measure._run

    def spy(*args, **kwargs):
        seen.append(blas_threads())
        return timed(*args, **kwargs)

    monkeypatch.setattr(measure, "_run", spy)
    coopik.bench.replay(problems, ["closed-form"])
    assert seen and all(set(counts) == {1} for counts in seen)
