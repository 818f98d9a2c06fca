"""A loaded sweep: which runs it has, each run's parameters, seed and scenario document.

`load_sweep` validates the file, loads its base scenario once and checks every path and
metric before any run starts; a `SweepPlan` is then a small picklable value that any worker
(a local process or a Ray task) turns into run `index`'s document without reading a file.
"""

from __future__ import annotations

import copy
import hashlib
import json
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from pydantic import ValidationError

from ..documents import read_document
from ..runner import run_case
from ..scenario import Case, ScenarioError, load_scenario, scenario_from_document
from .paths import check_leaf, set_path
from .schema import Scalar, SweepSpec


class SweepError(ScenarioError):
    """A sweep file that cannot run: the message names the file and the item."""


@dataclass(frozen=True)
class SweepPlan:
    """A validated sweep: its spec and the full document of the case it varies.

    Attributes:
        spec: the sweep file's content.
        source: the sweep file.
        scenario: the base scenario file (relative URDF paths resolve against it).
        document: the case's full scenario document, defaults and ``fixed`` values filled in.
    """

    spec: SweepSpec
    source: Path
    scenario: Path
    document: dict[str, Any]

    @property
    def grid_shape(self) -> tuple[int, ...]:
        """The number of values of each grid (``values``/``linspace``) parameter."""
        return tuple(len(p.grid()) for p in self.spec.parameters if not p.random)

    def __len__(self) -> int:
        """The number of runs: the grid's size times ``samples``."""
        return math.prod(self.grid_shape) * self.spec.samples

    @property
    def columns(self) -> list[str]:
        """The parameter columns, in file order."""
        return [p.column for p in self.spec.parameters]

    def seed(self, index: int) -> int:
        """Run `index`'s seed: a function of the sweep seed and the index only."""
        return int(self._sequence(index).generate_state(1, np.uint32)[0])

    def _sequence(self, index: int) -> np.random.SeedSequence:
        return np.random.SeedSequence([self.spec.seed, index])

    def parameters(self, index: int) -> dict[str, Scalar]:
        """Run `index`'s parameter values by column."""
        if not 0 <= index < len(self):
            raise IndexError(f"run {index} out of range: the sweep has {len(self)} runs")
        shape = self.grid_shape
        cell = np.unravel_index(index // self.spec.samples, shape) if shape else ()
        rng = np.random.default_rng(self._sequence(index))
        axes = iter(cell)
        out: dict[str, Scalar] = {}
        for p in self.spec.parameters:
            if p.uniform is not None:
                out[p.column] = float(rng.uniform(p.uniform.low, p.uniform.high))
            elif p.normal is not None:
                out[p.column] = float(rng.normal(p.normal.mean, p.normal.std))
            else:
                out[p.column] = p.grid()[int(next(axes))]
        return out

    def document_for(self, index: int) -> dict[str, Any]:
        """Run `index`'s scenario document: the case's with the run's parameters set."""
        document = copy.deepcopy(self.document)
        values = self.parameters(index)
        for p in self.spec.parameters:
            set_path(document, p.path, values[p.column])
        return document

    def fingerprint(self) -> str:
        """A digest of everything that decides the runs' results (not ``summary``), so a
        resumed table is known to come from the same sweep."""
        content = {
            "spec": self.spec.model_dump(mode="json", exclude={"summary", "description"}),
            "document": self.document,
        }
        return hashlib.sha256(json.dumps(content, sort_keys=True).encode()).hexdigest()


_MISSING = object()


def _lookup(metrics: dict[str, Any], name: str) -> Any:
    value: Any = metrics
    for key in name.split("."):
        if not isinstance(value, dict) or key not in value:
            return _MISSING
        value = value[key]
    return value


def metric_value(metrics: dict[str, Any], name: str) -> Any:
    """The metric `name` (dotted for nested ones) of a run's metrics, None if absent."""
    value = _lookup(metrics, name)
    return None if value is _MISSING else value


def _check_metrics(plan: SweepPlan) -> None:
    """Every kept metric must be a single value of a run's metrics (probed with one step)."""
    case = case_for(plan)
    metrics = run_case(case, duration=case.spec.dt).metrics
    for i, name in enumerate(plan.spec.metrics):
        value = _lookup(metrics, name)
        where = f"{plan.source}: metrics.{i}"
        if value is _MISSING:
            raise SweepError(f"{where}: no metric {name!r}; metrics: {sorted(metrics)}")
        if isinstance(value, dict):
            choices = [f"{name}.{key}" for key in value]
            raise SweepError(f"{where}: {name!r} is a mapping; pick one of {choices}")
        if isinstance(value, list):
            raise SweepError(f"{where}: {name!r} is a list, not a single value")


def case_for(plan: SweepPlan, index: int | None = None) -> Case:
    """The validated `coopik.scenario.Case` of run `index` (None: the unswept case)."""
    document = plan.document if index is None else plan.document_for(index)
    return scenario_from_document(document, plan.scenario).case()


def load_sweep(path: str | Path) -> SweepPlan:
    """Read and validate a sweep file, its scenario, paths and metrics; `SweepError` if not."""
    path = Path(path)
    try:
        raw = read_document(path, "sweep")  # a scenario file's limits and YAML parser
    except ScenarioError as exc:
        raise SweepError(str(exc)) from exc
    try:
        spec = SweepSpec.model_validate(raw)
    except ValidationError as exc:
        lines = [f"{path}: {exc.error_count()} problem(s) in the sweep"]
        for e in exc.errors():
            loc = ".".join(str(p) for p in e["loc"]) or "<top level>"
            lines.append(f"  {loc}: {e['msg']}")
        raise SweepError("\n".join(lines)) from exc
    scenario_path = (path.parent / spec.scenario).resolve()
    try:
        case = load_scenario(scenario_path).case(spec.case)
    except ScenarioError as exc:
        raise SweepError(f"{path}: scenario: {exc}") from exc
    document = case.spec.model_dump(mode="json")
    for key, value in spec.fixed.items():
        try:
            set_path(document, key, value)
        except ValueError as exc:
            raise SweepError(f"{path}: fixed.{key}: {exc}") from exc
    for i, p in enumerate(spec.parameters):
        try:
            check_leaf(document, p.path)
        except ValueError as exc:
            raise SweepError(f"{path}: parameters.{i}.path: {exc}") from exc
    plan = SweepPlan(spec, path, scenario_path, document)
    try:
        _check_metrics(plan)
    except ScenarioError as exc:
        if isinstance(exc, SweepError):
            raise
        raise SweepError(f"{path}: fixed: the scenario with these values fails: {exc}") from exc
    return plan
