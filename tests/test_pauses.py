"""The control loop runs without pauses: no garbage collection (safe: a run makes no cyclic
garbage per step), and no numba code loaded on a step (`Controller._warm_up`)."""

from __future__ import annotations

import gc
import json
import subprocess
import sys

import pytest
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
            for _ in range(10):  # finalisers of collected garbage can free more of it
                if not gc.collect():
                    break
            controller.run(case.q0, duration)
            found[name, duration] = gc.collect()
        assert found[name, 1.0] <= found[name, 0.5] <= 50, found


LOADS_DURING_A_RUN = """
import json, sys
import numba.core.dispatcher
import coopik

loads = []
dispatcher = numba.core.dispatcher.Dispatcher
original = dispatcher._compile_for_args

def spy(self, *args, **kwargs):
    loads.append(self.py_func.__qualname__)
    return original(self, *args, **kwargs)

dispatcher._compile_for_args = spy
case = coopik.load_scenario(sys.argv[1]).case(sys.argv[2])
controller = case.controller()
warm_up, warmed = controller._warm_up, []

def spied_warm_up(*args):
    warm_up(*args)
    warmed.extend(loads)

controller._warm_up = spied_warm_up
record = controller.run(case.q0, case.spec.duration)
relaxed = record.status.count(coopik.SolveStatus.RELAXED)
print(json.dumps({"steps": record.steps, "relaxed": relaxed, "loads": loads, "warmed": warmed}))
"""


@pytest.mark.parametrize(
    ("scenario", "name"), [("paper.yaml", "qp-hard"), ("infeasible.yaml", "relax")]
)
def test_no_numba_code_is_loaded_on_a_step(scenario, name):
    """numba loads (or compiles) a function's code at its first call with new argument types;
    the run's warm-up makes every such call before step 0, also for the daqp path and the
    reference step that only the infeasible steps of ``relax`` (200 and 300) take. In a
    fresh process, where nothing is loaded yet."""
    path = str(SCENARIOS / scenario)
    done = subprocess.run(
        [sys.executable, "-c", LOADS_DURING_A_RUN, path, name],
        capture_output=True, text=True, check=True, timeout=600,
    )  # fmt: skip
    seen = json.loads(done.stdout.strip().splitlines()[-1])
    assert seen["warmed"], "nothing loaded in the warm-up: the check would be empty"
    if name == "relax":
        assert seen["relaxed"] >= 2
    assert seen["loads"] == seen["warmed"], sorted(set(seen["loads"]) - set(seen["warmed"]))
