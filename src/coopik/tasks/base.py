"""What every task writes, and how a secondary task's weight may depend on distance."""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache
from typing import TYPE_CHECKING, Protocol

import numpy as np
from numpy.typing import NDArray

from ..state import StepState

if TYPE_CHECKING:
    from ..model import DualArm
    from ..proximity import Proximity

Array = NDArray[np.float64]


@dataclass(frozen=True, eq=False)
class TaskRows:
    """Rows a task adds to the step problem: ``J qdot ~ target`` with per-row weights.

    Attributes:
        J: ``k x nq`` Jacobian rows.
        target: ``k`` desired velocities.
        weights: ``k`` entries of the diagonal of ``Q`` (ignored for the primary task).
        labels: ``k`` row names, e.g. ``"joint_limits:panda_joint6"``.
        error: the tracking error a primary task's rows were built from (None otherwise).
    """

    J: Array
    target: Array
    weights: Array
    labels: tuple[str, ...]
    error: Array | None = None

    @classmethod
    def empty(cls, nq: int) -> TaskRows:
        """No rows (a task with nothing active this step)."""
        return cls(np.zeros((0, nq)), np.zeros(0), np.zeros(0), ())


@dataclass(frozen=True)
class Ramp:
    """A weight that rises linearly from 0 at ``start`` to ``weight`` at ``full`` and stays there.

    This is the paper's "dynamic priority": a row's weight grows as its distance (metres for
    obstacles, radians for joint limits) falls, so a row enters the problem continuously instead
    of with a jump. Requires ``full < start``.
    """

    weight: float
    start: float
    full: float

    def __post_init__(self) -> None:
        if not self.full < self.start:
            raise ValueError(f"Ramp needs full < start, got full={self.full}, start={self.start}")
        if self.weight < 0:
            raise ValueError(f"Ramp weight must be >= 0, got {self.weight}")

    def __call__(self, distance: Array) -> Array:
        """The weight at each of `distance`."""
        s = (self.start - np.asarray(distance, dtype=float)) / (self.start - self.full)
        return self.weight * np.clip(s, 0.0, 1.0)


Weight = float | Ramp
"""A secondary task's weight: a constant, or a `Ramp` of the row's distance."""


def weights_at(weight: Weight, distance: Array) -> Array:
    """Evaluate a `Weight` at each row's distance."""
    if isinstance(weight, Ramp):
        return weight(distance)
    if weight < 0:
        raise ValueError(f"a task weight must be >= 0, got {weight}")
    return np.full(np.shape(distance), float(weight))


def start_ramp(t: float, duration: float) -> float:
    """The factor on every secondary target at time `t` of a run whose secondary tasks ramp in
    over its first `duration` seconds: the smoothstep ``3 s^2 - 2 s^3`` of ``s = t / duration``
    (1 when `duration` is 0).

    From rest, with the primary task at rest too, the command then starts at zero and grows
    with zero initial slope instead of jumping to a row's full target in the first step; its
    steepest slope is ``1.5 / duration`` times the full target.
    """
    if duration <= 0.0 or t >= duration:
        return 1.0
    s = max(t, 0.0) / duration
    return s * s * (3.0 - 2.0 * s)


def scaled(rows: TaskRows, factor: float) -> TaskRows:
    """`rows` with its targets times `factor` (`start_ramp`); the rows themselves when 1."""
    if factor == 1.0:
        return rows
    return TaskRows(rows.J, rows.target * factor, rows.weights, rows.labels, rows.error)


@lru_cache(maxsize=32)
def prefixed(name: str, labels: tuple[str, ...]) -> tuple[str, ...]:
    """``name:label`` for each label (cached: the same pairs and joints come every step)."""
    return tuple(f"{name}:{label}" for label in labels)


class PrimaryTask(Protocol):
    """The task held exactly (an equality): ``J qdot = xdot``."""

    def rows(self, state: StepState) -> TaskRows:
        """Rows at the current state, with their ``error``; ``weights`` is unused."""
        ...

    def error(self, state: StepState) -> Array:
        """The tracking error (6 per hand-pose task: position then orientation)."""
        ...


def error_at(
    task: PrimaryTask,
    system: DualArm,
    q: Array,
    t: float,
    proximity: Proximity | None = None,
) -> tuple[Array, StepState]:
    """`task`'s error at the joints `q` and trajectory time `t` (its target then), and the
    step's state (`StepState.at`: one kinematics pass, `proximity` read when given). How a run's
    error is judged at states the controller did not integrate itself: measured (``coopik
    drive``) or simulated (``coopik sim``)."""
    state = StepState.at(system, q, t, proximity)
    return task.error(state), state


class SecondaryTask(Protocol):
    """A weighted wish solved in the primary task's null space.

    Its row labels start with ``name:``: that is how a run counts each task's active rows
    (`coopik.Record.active_rows`) and how a result names a row.
    """

    name: str

    def rows(self, state: StepState) -> TaskRows:
        """Rows at the current state (possibly none)."""
        ...
