"""The control loop runs without garbage-collector pauses, and that is safe: a run makes no
cyclic garbage per step."""

from __future__ import annotations

import gc

from conftest import SCENARIOS

import coopik
from coopik.pauses import no_gc_pauses


def test_controller_run_keeps_the_collector_off_and_restores_it():
    case = coopik.load_scenario(SCENARIOS / "paper.yaml").case("qp-hard")
    seen: list[bool] = []
    assert gc.isenabled()
    coopik.run_case(case, duration=0.02, on_step=lambda k, total: seen.append(gc.isenabled()))
    assert seen == [False] * 4
    assert gc.isenabled()
    gc.disable()
    try:
        with no_gc_pauses():
            pass
        assert not gc.isenabled()  # it was off before: it stays off
    finally:
        gc.enable()


def test_a_run_makes_no_cyclic_garbage_per_step():
    """Twice the steps, no more cyclic garbage: with the collector off, memory does not grow
    with the length of a run."""
    found = {}
    for name in ("obstacle+limits", "qp-hard"):
        case = coopik.load_scenario(SCENARIOS / "paper.yaml").case(name)
        controller = case.controller()
        controller.run(case.q0, 0.5)  # compiled, loaded, warmed (numba's compiles make cycles)
        for duration in (0.5, 1.0):
            gc.collect()
            controller.run(case.q0, duration)
            found[name, duration] = gc.collect()
        assert found[name, 1.0] <= found[name, 0.5] <= 50, found
