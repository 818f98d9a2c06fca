"""A fuzz suite over scenario files (hypothesis, bounded in time): a mutated file is either
refused with a short `ScenarioError` or runs to valid, finite results inside ``--out``; never
another exception. The campaign's findings are fixed cases in `test_hostile_scenarios`."""

from __future__ import annotations

import copy
import json
import os
from pathlib import Path
from typing import Any

import numpy as np
import yaml
from conftest import SCENARIOS, load_benchmark
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import coopik
from coopik.runner import run_case

_BASE = yaml.safe_load((SCENARIOS / "paper.yaml").read_text())
BASE = {k: v for k, v in _BASE.items() if k != "cases"}  # one case: the base document
BASE["constraints"] = _BASE["cases"]["qp-hard"]["constraints"]  # hard rows exercised too
BASE["solver"] = {**_BASE["solver"], "name": "daqp-direct"}
BASE["obstacles"] = {"ball": {"type": "sphere", "center": [0.4, 0.0, 1.2], "radius": 0.05}}

EXAMPLES = int(os.environ.get("COOPIK_FUZZ_EXAMPLES", "50"))
"""Examples per test: 50 keeps the suite to seconds; set COOPIK_FUZZ_EXAMPLES for a campaign
(e.g. 800: about 30 s here), which also draws fresh examples instead of the fixed ones."""
DERANDOMIZE = "COOPIK_FUZZ_EXAMPLES" not in os.environ

HOSTILE = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True),
    st.sampled_from([0.0, -1.0, 1e-300, 1e300, -1e300, 1e6]),
    st.integers(min_value=-(10**40), max_value=10**40),
    st.booleans(),
    st.none(),
    st.text(max_size=20),
    st.sampled_from(["/", "..", ".", "x" * 3000, "panda", "iiwa14", "closed-form"]),
    st.lists(st.floats(min_value=-10, max_value=10), max_size=8),
    st.dictionaries(st.text(max_size=8), st.integers(), max_size=3),
)


PATHS = load_benchmark("fuzz_scenarios").value_paths(BASE)


def _mutate(document: dict, path: tuple, value: Any) -> dict:
    out = copy.deepcopy(document)
    node = out
    for part in path[:-1]:
        node = node[part]
    node[path[-1]] = value
    return out


def _check(document: dict, tmp_path: Path) -> None:
    """Load `document`; a refusal must be a short ScenarioError, a success must run."""
    path = tmp_path / "fuzz.yaml"
    path.write_text(yaml.safe_dump(document, allow_unicode=True))
    try:
        scenario = coopik.load_scenario(path)
    except coopik.ScenarioError as error:
        assert len(str(error)) < 2000
        return
    out = tmp_path / "out"
    for case in scenario.cases.values():
        try:
            result = run_case(case, duration=3 * case.spec.dt, max_steps=10)
        except coopik.ScenarioError as error:
            assert "more than the limit" in str(error)
            continue
        assert np.all(np.isfinite(result.record.q))
        folder = result.save(out)
        assert folder.parent == out

        def refuse(constant: str) -> None:
            raise AssertionError(f"metrics.json holds {constant}")

        metrics = json.loads((folder / "metrics.json").read_text(), parse_constant=refuse)
        assert isinstance(metrics["steps"], int)


@settings(
    max_examples=int(os.environ.get("COOPIK_FUZZ_EXAMPLES", 60)),
    deadline=None,
    suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow],
)
@given(path=st.sampled_from(PATHS), value=HOSTILE)
def test_a_mutated_value_is_refused_or_runs(path, value, tmp_path_factory):
    _check(_mutate(BASE, path, value), tmp_path_factory.mktemp("fuzz"))


@settings(
    max_examples=EXAMPLES,
    deadline=None,
    derandomize=DERANDOMIZE,
    suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow],
)
@given(names=st.lists(st.text(max_size=12), min_size=1, max_size=2, unique=True))
def test_case_names_never_write_outside_out(names, tmp_path_factory):
    tmp_path = tmp_path_factory.mktemp("names")
    document = {**BASE, "cases": {name: {} for name in names}}
    _check(document, tmp_path)
    written = {p.relative_to(tmp_path).parts[0] for p in tmp_path.rglob("*")}
    assert written <= {"fuzz.yaml", "out"}
