"""``coopik bench --latency``: cases paced at their control period, alone and under load."""

from __future__ import annotations

import json

import numpy as np
from conftest import SCENARIOS

from coopik import bench
from coopik.cli import main

PAPER = SCENARIOS / "paper.yaml"


def test_competing_load_runs_for_the_block_only() -> None:
    with bench.competing_load() as process:
        assert process.poll() is None
    assert process.poll() is not None


def test_paced_runs_report_every_step_against_its_period() -> None:
    runs = bench.measure_latency([PAPER], "obstacle", duration=0.1)
    assert [r.load for r in runs] == [False, True]
    for run in runs:
        assert run.step_seconds.shape == run.response_seconds.shape == (19,)
        # a step starts no earlier than its period, so it ends no sooner than its own time
        assert np.all(run.response_seconds >= run.step_seconds)
        summary = run.summary()
        assert summary["p50_us"] <= summary["p99_us"] <= summary["p99.9_us"] <= summary["worst_us"]
        assert summary["worst_us"] == run.step_seconds.max() * 1e6
        late = np.count_nonzero(run.response_seconds > run.dt)
        assert summary["deadline_misses"] == late == run.misses
    table = bench.format_latency(runs)
    assert "p99.9" in table and "misses" in table and len(table.splitlines()) == 4


def test_cli_latency_prints_the_table_and_refuses_no_scenario(tmp_path, capsys) -> None:
    out = tmp_path / "latency.json"
    args = ["bench", str(PAPER), "--latency", "--case", "qp-hard", "--duration", "0.05"]
    assert main([*args, "--json", str(out)]) == 0
    assert "qp-hard" in capsys.readouterr().out and out.is_file()
    assert main(["bench", "--latency", "--random", "2"]) == 2
    assert "name a scenario" in capsys.readouterr().err


def test_fast_latency_runs_take_the_compiled_step() -> None:
    runs = bench.measure_latency([PAPER], "qp-hard", duration=0.05, loads=(False,), fast=True)
    (run,) = runs
    assert run.summary()["fast_steps"] == 10  # every step, step 0 included, by the kernel
    assert run.step_seconds.size == 9


def test_cli_latency_takes_the_compiled_step_by_default_and_the_reference_if_asked(
    tmp_path,
) -> None:
    args = ["bench", str(PAPER), "--latency", "--case", "min-norm", "--duration", "0.02"]
    steps = {}
    for flag in ("", "--reference"):
        out = tmp_path / f"latency{flag}.json"
        assert main([*args, *([flag] if flag else []), "--json", str(out)]) == 0
        runs = json.loads(out.read_text())["latency"]
        steps[flag] = {run["fast_steps"] for run in runs}
    assert steps == {"": {4}, "--reference": {0}}


def test_the_summary_percentiles_are_the_step_times_order_statistics() -> None:
    """Step times of 1..1000 us, shuffled: the p-th percentile (linear between order
    statistics) is ``1 + 999 p / 100`` us, worked out here, not by the code under test."""
    us = np.random.default_rng(3).permutation(np.arange(1.0, 1001.0))
    run = bench.LatencyRun(
        source="known", case="ramp", load=False, dt=2e-3, step_seconds=us * 1e-6,
        response_seconds=us * 1e-6, fast_steps=0,
    )  # fmt: skip
    summary = run.summary()
    for key, p in (("p50_us", 50.0), ("p99_us", 99.0), ("p99.9_us", 99.9)):
        assert np.isclose(summary[key], 1.0 + 999.0 * p / 100.0, rtol=1e-12), key
    assert summary["worst_us"] == 1000.0 and summary["steps"] == 1000
    assert summary["deadline_misses"] == 0  # every step well within its 2 ms period
