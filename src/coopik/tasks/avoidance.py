"""Secondary tasks that keep the arms away: obstacles and the other arm (paper eq. 4, 10), and
joint limits (paper eq. 5, 11, 12)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Literal

import numpy as np

from .base import Array, TaskRows, Weight, prefixed, weights_at

if TYPE_CHECKING:
    from ..state import StepState


@dataclass
class ObstacleAvoidance:
    """Push every sensor point closer than `activation_distance` away (paper eq. 4, 10).

    For a link-obstacle pair the rows are the closest point's Jacobian ``J_O`` (3 x nq) with
    target ``alpha(d) n``; for a pair between the two arms they are the relative velocity of the
    two closest points, ``J_a - J_b``, with the same target. ``rows_kind="normal"`` keeps only the
    component along ``n`` (1 row per pair: ``n^T J``, target ``alpha(d)``), which leaves the
    tangential motion free. ``alpha(d) = gain (d_act / max(d, d_floor) - 1)``: zero at the
    activation distance, growing inversely with the distance (m/s).

    Attributes:
        activation_distance: pairs closer than this (m) get rows.
        gain: scale of ``alpha`` (m/s).
        weight: the rows' weight in ``Q``: a constant, or a `Ramp` of the distance.
        rows_kind: ``"point"`` (the paper's 3 rows per sensor point) or ``"normal"`` (1 row).
        floor: ``d_floor`` (m), the distance below which ``alpha`` stops growing.
    """

    activation_distance: float = 0.15
    gain: float = 0.05
    weight: Weight = 1.0
    rows_kind: Literal["point", "normal"] = "point"
    floor: float = 0.005
    name: str = "obstacles"

    def __post_init__(self) -> None:
        if not self.activation_distance > self.floor > 0:
            raise ValueError(
                "ObstacleAvoidance needs activation_distance > floor > 0, got "
                f"{self.activation_distance} and {self.floor}"
            )
        if self.rows_kind not in ("point", "normal"):
            raise ValueError(f"rows_kind must be 'point' or 'normal', got {self.rows_kind!r}")

    def alpha(self, distance: Array) -> Array:
        """The push speed (m/s) at each distance (zero at and beyond the activation distance)."""
        d = np.maximum(np.asarray(distance, dtype=float), self.floor)
        return np.maximum(self.gain * (self.activation_distance / d - 1.0), 0.0)

    def rows(self, state: StepState) -> TaskRows:
        """Rows for every pair inside the activation distance."""
        pairs = state.pairs
        system = state.system
        if pairs is None:
            raise ValueError("ObstacleAvoidance needs the step's pair readings (a Proximity)")
        active = np.flatnonzero(pairs.distance < self.activation_distance)
        if active.size == 0:
            return TaskRows.empty(system.nq)
        distance = pairs.distance[active]
        n = pairs.normal[active]
        alpha = self.alpha(distance)
        weight = weights_at(self.weight, distance)
        fa, fb = pairs.frame_a[active], pairs.frame_b[active]
        pa, pb = pairs.point_a[active], pairs.point_b[active]
        labels = prefixed(self.name, pairs.labels)
        if self.rows_kind == "normal":
            J = system.normal_rows(fa, pa, n) - system.normal_rows(fb, pb, n)
            return TaskRows(J, alpha, weight, tuple(labels[i] for i in active))
        J = system.point_jacobians(fa, pa) - system.point_jacobians(fb, pb)
        return TaskRows(
            J.reshape(-1, system.nq),
            (alpha[:, None] * n).ravel(),
            np.repeat(weight, 3),
            tuple(f"{labels[i]}:{c}" for i in active for c in "xyz"),
        )


@dataclass
class JointLimitAvoidance:
    """Drive joints near a limit back towards mid-range (paper eq. 5, 11, 12).

    A joint whose margin ``d_L = min(theta_max - theta, theta - theta_min)`` is below `margin`
    gets the unit row ``e_i`` with target ``gain sgn(theta_mid - theta) / max(d_L, floor)``
    (eq. 11; the floor keeps the target finite and its sign right past a limit).

    Attributes:
        margin: joints closer than this to a limit (rad, or m for prismatic joints) get a row.
        gain: scale of the target (rad^2/s).
        weight: the rows' weight: a constant, or a `Ramp` of the margin ``d_L``.
        floor: the margin below which the target stops growing.
    """

    margin: float = 0.3
    gain: float = 0.1
    weight: Weight = 1.0
    floor: float = 0.01
    name: str = "joint_limits"

    def __post_init__(self) -> None:
        if not self.margin > self.floor > 0:
            raise ValueError(
                f"JointLimitAvoidance needs margin > floor > 0, got {self.margin} and {self.floor}"
            )

    def rows(self, state: StepState) -> TaskRows:
        """One unit row per joint inside the margin."""
        system = state.system
        d_L = system.joint_limit_margin()
        active = np.flatnonzero(d_L < self.margin)
        if active.size == 0:
            return TaskRows.empty(system.nq)
        J = np.zeros((active.size, system.nq))
        J[np.arange(active.size), active] = 1.0
        q = system.q[active]
        mid = 0.5 * (system.lower[active] + system.upper[active])
        target = self.gain * np.sign(mid - q) / np.maximum(d_L[active], self.floor)
        weights = weights_at(self.weight, d_L[active])
        names = prefixed(self.name, system.joint_names)
        labels = tuple(names[i] for i in active)
        return TaskRows(J, target, weights, labels)
