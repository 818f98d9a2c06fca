"""The sweep file schema (pydantic): a base scenario and case, the parameters, the metrics.

A sweep's runs are the grid of every ``values``/``linspace`` parameter (the first parameter
varies slowest) times ``samples`` draws of every ``uniform``/``normal`` parameter. Random
draws come from each run's own seed, derived from ``seed`` and the run's index.
"""

from __future__ import annotations

from typing import Annotated, Any

import numpy as np
from pydantic import Field, PositiveFloat, model_validator

from ..schema import Strict

Scalar = float | int | bool | str

SUCCESS = "success"
"""The column every table has: the run completed with no collision and no limit violated."""
RESERVED = ("index", "seed", "status", "error", SUCCESS, "wall_time")
"""The columns of every runs table besides the parameters and the metrics."""


class Linspace(Strict):
    """``num`` evenly spaced values from ``start`` to ``stop`` (both included)."""

    start: float
    stop: float
    num: Annotated[int, Field(ge=1)]


class Uniform(Strict):
    """Uniform samples on ``[low, high)``."""

    low: float
    high: float

    @model_validator(mode="after")
    def _ordered(self) -> Uniform:
        if not self.low < self.high:
            raise ValueError(f"low ({self.low}) must be below high ({self.high})")
        return self


class Normal(Strict):
    """Normal samples of mean ``mean`` and standard deviation ``std``."""

    mean: float
    std: PositiveFloat


class ParameterSpec(Strict):
    """One swept value: a `path` into the scenario and exactly one way to vary it.

    ``name`` is the table column (default: the path).
    """

    path: str
    name: str | None = None
    values: Annotated[list[Scalar], Field(min_length=1)] | None = None
    linspace: Linspace | None = None
    uniform: Uniform | None = None
    normal: Normal | None = None

    @model_validator(mode="after")
    def _one_kind(self) -> ParameterSpec:
        given = [k for k in ("values", "linspace", "uniform", "normal") if getattr(self, k)]
        if len(given) != 1:
            raise ValueError(
                f"give exactly one of values, linspace, uniform, normal; got {given or 'none'}"
            )
        return self

    @property
    def column(self) -> str:
        """The parameter's column in the runs table."""
        return self.name or self.path

    @property
    def random(self) -> bool:
        """Whether the parameter is drawn per run (uniform, normal) rather than a grid axis."""
        return self.uniform is not None or self.normal is not None

    def grid(self) -> list[Scalar]:
        """The grid values of a ``values`` or ``linspace`` parameter."""
        if self.values is not None:
            return list(self.values)
        assert self.linspace is not None
        s = self.linspace
        return np.linspace(s.start, s.stop, s.num).tolist()


class SummarySpec(Strict):
    """What ``summary.png`` shows: one kept metric (or ``success``) over some parameters
    (default: every parameter, by column name)."""

    metric: str = "success"
    parameters: list[str] | None = None


class SweepSpec(Strict):
    """A whole sweep file."""

    description: str = ""
    scenario: str
    """The base scenario file, relative to the sweep file."""
    case: str | None = None
    """The scenario's case to vary (None: its first)."""
    seed: int = Field(0, ge=0)
    samples: Annotated[int, Field(ge=1)] = 1
    """Random draws per grid point (must stay 1 without a uniform or normal parameter)."""
    fixed: dict[str, Any] = Field(default_factory=dict)
    """Paths set to one value in every run (e.g. ``duration: 1.0``), not columns."""
    parameters: Annotated[list[ParameterSpec], Field(min_length=1)]
    metrics: Annotated[list[str], Field(min_length=1)]
    """Metrics of ``coopik run``'s metrics.json to keep; nested ones dotted
    (``step_time_us.median``)."""
    summary: SummarySpec = Field(default_factory=SummarySpec)

    @model_validator(mode="after")
    def _consistent(self) -> SweepSpec:
        columns = [p.column for p in self.parameters]
        twice = sorted({c for c in columns if columns.count(c) > 1})
        if twice:
            raise ValueError(f"parameter columns given twice: {twice}")
        taken = sorted(set(RESERVED) & {*columns, *self.metrics})
        if taken:
            raise ValueError(f"names taken by the table's own columns {list(RESERVED)}: {taken}")
        if self.samples > 1 and not any(p.random for p in self.parameters):
            raise ValueError("samples > 1 needs a uniform or normal parameter")
        clash = set(self.fixed) & {p.path for p in self.parameters}
        if clash:
            raise ValueError(f"paths both fixed and swept: {sorted(clash)}")
        self.summary_metric(self.summary.metric)
        for name in self.summary.parameters or []:
            if name not in columns:
                raise ValueError(f"summary.parameters: no parameter {name!r}; have {columns}")
        return self

    def summary_metric(self, metric: str | None = None) -> str:
        """The summary's metric: `metric` (None: ``summary.metric``), checked to be a column."""
        metric = metric or self.summary.metric
        columns = [SUCCESS, *self.metrics]
        if metric not in columns:
            raise ValueError(f"summary: no column {metric!r}; columns: {columns}")
        return metric
