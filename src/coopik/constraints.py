"""Hard constraints: inequalities every step's answer must meet, not wishes to trade off.

A secondary task (`coopik.tasks`) asks for a velocity and is weighed against the others; a
constraint bounds ``qdot`` and wins over every task but the primary one. Each constraint is a
small object with a ``name`` and ``rows(state)``, like pink's and mink's limits; its rows go into
`TaskProblem`'s ``lb <= qdot <= ub`` and ``G qdot <= h`` (`coopik.assemble.stack_rows`), which
only the QP solvers honour (the closed forms refuse such problems).

* `JointPositionLimits`: ``q + qdot dt`` stays inside the joint limits, approaching them
  gradually.
* `JointVelocityLimits`: ``|qdot| <= scale * velocity_limit``.
* `JointAccelerationLimits`: ``|qdot - qdot_prev| <= scale * acceleration_limit * dt``.
* `CollisionDampers`: velocity dampers (Faverjon and Tournassoud 1987; Kanehiro et al. 2008)
  on every watched pair closer than an influence distance.

The joint limits are the system's (`DualArm.velocity_limit`, `DualArm.acceleration_limit`)
unless a constraint is given its own, per joint: lower ones a robot's driver applies to what it
is sent (`coopik.drive.CaseController` plans within franky's that way).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Protocol

import numpy as np

from .tasks.base import Array, prefixed

if TYPE_CHECKING:
    from .model import DualArm
    from .state import StepState


def _own(limit: object, owner: str) -> Array | None:
    """A constraint's own per joint limit as a float vector, checked positive (None: none)."""
    if limit is None:
        return None
    out = np.array(limit, dtype=float)
    if out.ndim != 1 or not np.all(out > 0):
        raise ValueError(f"{owner} needs a vector of limits > 0 (one per joint), got {limit!r}")
    return out


def _or_system(own: Array | None, system: Array) -> Array:
    """`own` (a constraint's per joint limit) or, when it is None, the `system`'s."""
    if own is None:
        return system
    if own.shape != system.shape:
        raise ValueError(f"{own.size} joint limits for a system of {system.size} joints")
    return own


@dataclass(frozen=True, eq=False)
class InequalityRows:
    """What a constraint adds to the step problem: ``G qdot <= h`` and ``lb <= qdot <= ub``.

    Attributes:
        G: ``p x nq`` inequality rows (``p`` may be 0).
        h: ``p`` right-hand sides.
        labels: ``p`` row names, e.g. ``"collision_dampers:panda_link4|iiwa_link_3"``.
        lb, ub: ``nq`` bounds on ``qdot`` (``-inf`` / ``+inf``: none), or None.
    """

    G: Array
    h: Array
    labels: tuple[str, ...]
    lb: Array | None = None
    ub: Array | None = None

    @classmethod
    def bounds(cls, lb: Array, ub: Array) -> InequalityRows:
        """Bounds only, no rows."""
        return cls(np.zeros((0, lb.shape[0])), np.zeros(0), (), lb, ub)


class Constraint(Protocol):
    """A hard constraint: its rows at the current state."""

    name: str

    def rows(self, state: StepState) -> InequalityRows:
        """Bounds and/or rows at the current state (possibly none)."""
        ...


@dataclass
class JointPositionLimits:
    """Keep ``q + qdot dt`` inside ``[lower + margin, upper - margin]``, approaching gradually.

    ``lb = gain (lower + margin - q) / dt`` and ``ub = gain (upper - margin - q) / dt``: with
    ``gain < 1`` a joint covers only that fraction of its remaining distance per step, so it
    slows down smoothly as it nears the margin instead of stopping dead. ``lb`` is clipped at
    most 0 and ``ub`` at least 0, so a joint already inside the margin (a start there) is held
    from moving further towards its limit without being forced out, and ``lb <= 0 <= ub``
    always: ``qdot = 0`` meets every bound.

    With `braking` > 0 a joint also approaches no faster than it can stop at the margin while
    decelerating at ``braking`` times its acceleration limit (`DualArm.acceleration_limit`):
    ``|qdot| <= sqrt(2 braking a_max d)`` at distance ``d`` from the margin. Without it, the
    gain bound lets a joint arrive fast and then halves its speed every step, which no
    acceleration limit allows (`JointAccelerationLimits` would contradict it). Where the gain
    bound takes over again, just before the margin, the speed shrinks by ``gain`` of itself
    per step, which at the crossover asks ``2 braking a_max``: keep ``braking <= 0.5`` (0.25
    leaves room for the discrete steps).

    Attributes:
        dt: the control period (s).
        margin: the distance kept from each limit (rad, or m for prismatic joints).
        gain: the fraction of the remaining distance a joint may cover per step, in (0, 1].
        braking: the fraction of the acceleration limit used to stop at the margin, in [0, 1]
            (0: no braking bound).
        acceleration_limit: per joint, the acceleration limit the braking bound uses (rad/s^2,
            m/s^2); None: the system's.
    """

    dt: float
    margin: float = 0.02
    gain: float = 0.5
    braking: float = 0.0
    acceleration_limit: Array | None = None
    name: str = "joint_positions"

    def __post_init__(self) -> None:
        if not self.dt > 0:
            raise ValueError(f"JointPositionLimits needs dt > 0, got {self.dt}")
        if not self.margin >= 0:
            raise ValueError(f"JointPositionLimits needs margin >= 0, got {self.margin}")
        if not 0 < self.gain <= 1:
            raise ValueError(f"JointPositionLimits needs 0 < gain <= 1, got {self.gain}")
        if not 0 <= self.braking <= 1:
            raise ValueError(f"JointPositionLimits needs 0 <= braking <= 1, got {self.braking}")
        self.acceleration_limit = _own(self.acceleration_limit, "JointPositionLimits")

    def acceleration(self, system: DualArm) -> Array:
        """The acceleration limit the braking bound uses: `acceleration_limit` or the
        system's."""
        return _or_system(self.acceleration_limit, system.acceleration_limit)

    def rows(self, state: StepState) -> InequalityRows:
        """Bounds on every joint."""
        system = state.system
        q, k = system.q, self.gain / self.dt
        to_lower = np.maximum(q - system.lower - self.margin, 0.0)
        to_upper = np.maximum(system.upper - self.margin - q, 0.0)
        lb, ub = -k * to_lower, k * to_upper
        if self.braking > 0:
            stop = 2.0 * self.braking * self.acceleration(system)
            lb = np.maximum(lb, -np.sqrt(stop * to_lower))
            ub = np.minimum(ub, np.sqrt(stop * to_upper))
        return InequalityRows.bounds(lb, ub)


@dataclass
class JointVelocityLimits:
    """``|qdot| <= scale * velocity_limit``, the `DualArm`'s (URDF) joint velocity limits or
    the ones given.

    Attributes:
        scale: the fraction of the limit allowed, > 0.
        velocity_limit: per joint, the limit (rad/s, m/s); None: the system's.
    """

    scale: float = 1.0
    velocity_limit: Array | None = None
    name: str = "joint_velocities"

    def __post_init__(self) -> None:
        if not self.scale > 0:
            raise ValueError(f"JointVelocityLimits needs scale > 0, got {self.scale}")
        self.velocity_limit = _own(self.velocity_limit, "JointVelocityLimits")

    def velocity(self, system: DualArm) -> Array:
        """The limit this constraint scales: `velocity_limit` or the system's."""
        return _or_system(self.velocity_limit, system.velocity_limit)

    def rows(self, state: StepState) -> InequalityRows:
        """Bounds on every joint."""
        limit = self.scale * self.velocity(state.system)
        return InequalityRows.bounds(-limit, limit)


ACCELERATION_MARGIN = 1e-9
"""The relative margin `JointAccelerationLimits` keeps below the limit: measured without it,
``qp-hard``'s largest ``|qddot_i| / a_max_i`` was 1 + 8.7e-15, the limit plus round-off."""


@dataclass
class JointAccelerationLimits:
    """``|qdot - qdot_prev| <= scale * acceleration_limit * dt``: the command changes by at most
    what the joints' acceleration limits allow in one step.

    ``qdot_prev`` is the previous step's command, part of the step state
    (`coopik.assemble.StepState.qdot_prev`; zeros at the start of a run, so it starts from
    rest). The limits are the `DualArm`'s (`coopik.robots.acceleration`: the makers'
    published figures) or the ones given. A robot's controller rejects a command that asks for
    more (Franka's does); with these rows every command a run sends is one it accepts.

    Attributes:
        dt: the control period (s).
        scale: the fraction of the limit allowed, > 0.
        acceleration_limit: per joint, the limit (rad/s^2, m/s^2); None: the system's.
    """

    dt: float
    scale: float = 1.0
    acceleration_limit: Array | None = None
    name: str = "joint_accelerations"

    def __post_init__(self) -> None:
        if not self.dt > 0:
            raise ValueError(f"JointAccelerationLimits needs dt > 0, got {self.dt}")
        if not self.scale > 0:
            raise ValueError(f"JointAccelerationLimits needs scale > 0, got {self.scale}")
        self.acceleration_limit = _own(self.acceleration_limit, "JointAccelerationLimits")

    def acceleration(self, system: DualArm) -> Array:
        """The limit this constraint scales: `acceleration_limit` or the system's."""
        return _or_system(self.acceleration_limit, system.acceleration_limit)

    @property
    def step_factor(self) -> float:
        """The largest command change per unit of acceleration limit: ``scale * dt``, less
        `ACCELERATION_MARGIN` of it, so that the solver's and the run's round-off (``qddot``
        is a difference of commands) never carry a command past the limit."""
        return self.scale * self.dt * (1.0 - ACCELERATION_MARGIN)

    def rows(self, state: StepState) -> InequalityRows:
        """Bounds on every joint, around the previous command."""
        system = state.system
        prev = state.qdot_prev if state.qdot_prev is not None else np.zeros(system.nq)
        change = self.step_factor * self.acceleration(system)
        return InequalityRows.bounds(prev - change, prev + change)


@dataclass
class CollisionDampers:
    """Velocity dampers on every watched pair closer than `influence_distance`.

    A pair at distance ``d < d_i`` (link-obstacle or arm-arm) may approach no faster than
    ``d_dot >= -xi (d - d_s) / (d_i - d_s)``: free beyond ``d_i``, slower and slower as ``d``
    nears the safety distance ``d_s``, where it must stop (Faverjon and Tournassoud; Kanehiro
    et al.). With ``d_dot = n^T (J_a - J_b) qdot`` (``n`` from shape b towards the sensor
    capsule a) the row is ``-n^T (J_a - J_b) qdot <= xi (d - d_s) / (d_i - d_s)``. The damper
    bounds the velocity at the start of a step, so a step of Euler integration may overshoot by
    at most ``xi dt`` times the distance's curvature: keep ``d_s`` a few millimetres above 0.

    Attributes:
        influence_distance: ``d_i`` (m), pairs closer than this get a row.
        safety_distance: ``d_s`` (m), the distance no pair may go below (``< d_i``).
        xi: the approach speed (m/s) allowed at ``d_i``.
    """

    influence_distance: float = 0.15
    safety_distance: float = 0.01
    xi: float = 0.5
    name: str = "collision_dampers"

    def __post_init__(self) -> None:
        if not self.influence_distance > self.safety_distance >= 0:
            raise ValueError(
                "CollisionDampers needs influence_distance > safety_distance >= 0, got "
                f"{self.influence_distance} and {self.safety_distance}"
            )
        if not self.xi > 0:
            raise ValueError(f"CollisionDampers needs xi > 0, got {self.xi}")

    def rows(self, state: StepState) -> InequalityRows:
        """One row per pair inside the influence distance."""
        pairs, system = state.pairs, state.system
        if pairs is None:
            raise ValueError("CollisionDampers needs the step's pair readings (a Proximity)")
        active = np.flatnonzero(pairs.distance < self.influence_distance)
        n = pairs.normal[active]
        J = system.normal_rows(pairs.frame_a[active], pairs.point_a[active], n)
        J -= system.normal_rows(pairs.frame_b[active], pairs.point_b[active], n)
        d_s = self.safety_distance
        h = self.xi * (pairs.distance[active] - d_s) / (self.influence_distance - d_s)
        labels = prefixed(self.name, pairs.labels)
        return InequalityRows(-J, h, tuple(labels[i] for i in active))
