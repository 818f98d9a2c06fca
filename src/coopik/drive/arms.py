"""The interface between coopik's on-line loop and a cell's two arms.

A backend (`coopik.drive.mujoco`, `coopik.drive.franky`) presents both arms as the one
system coopik solves for: joint vectors are stacked in the system's order (arm 1's joints,
then arm 2's: `coopik.DualArm`), positions in rad or m, velocities in rad/s or m/s, times
in seconds of the **robot's** clock (a simulator's clock may run slower than the wall).
"""

from __future__ import annotations

from typing import NamedTuple, Protocol, runtime_checkable

import numpy as np
from numpy.typing import NDArray

Array = NDArray[np.float64]


class Measured(NamedTuple):
    """Both arms' measured state at robot time `t` (s)."""

    q: Array
    """Joint positions (rad or m), both arms stacked in the system's order."""
    qdot: Array
    """Joint velocities (rad/s or m/s), same order."""
    t: float
    """The robot's time of the reading (s), from the backend's own clock."""


class ArmFault(RuntimeError):  # noqa: N818 (a fault the robot reports, not a coding error)
    """A fault a backend reports: the arm (0 or 1, None for both or the cell), its kind and the
    robot's own message. Kinds: ``"reflex"`` (the robot stopped itself: a collision or limit
    reflex), ``"control"`` (a rejected command), ``"connection"`` (the robot stopped
    answering), ``"backend"`` (anything else the backend raised)."""

    def __init__(self, arm: int | None, kind: str, message: str) -> None:
        self.arm = arm
        self.kind = kind
        self.message = message
        where = "both arms" if arm is None else f"arm {arm + 1}"
        super().__init__(f"{kind} fault on {where}: {message}")


class JointLimits(NamedTuple):
    """Per joint limits, both arms stacked in the system's order; ``inf`` where there is none."""

    velocity: Array
    """rad/s (m/s)."""
    acceleration: Array
    """rad/s^2 (m/s^2)."""
    jerk: Array
    """rad/s^3 (m/s^3)."""


def own_limits(arms: object) -> JointLimits | None:
    """The joint limits `arms` apply themselves (their optional ``limits()``, see `Arms`), or
    None (no such method, or it says none)."""
    method = getattr(arms, "limits", None)
    return method() if callable(method) else None


def lowered(velocity: Array, acceleration: Array, own: JointLimits | None) -> JointLimits:
    """The system's `velocity` and `acceleration` limits (no jerk limit of its own), lowered
    joint by joint to `own` (an `Arms`' own limits; None: as they are)."""
    velocity = np.asarray(velocity, dtype=float)
    acceleration = np.asarray(acceleration, dtype=float)
    jerk = np.full(velocity.shape, np.inf)
    if own is None:
        return JointLimits(velocity, acceleration, jerk)
    return JointLimits(
        np.minimum(velocity, own.velocity),
        np.minimum(acceleration, own.acceleration),
        np.minimum(jerk, own.jerk),
    )


def joint_limits(arms: object, velocity: Array, acceleration: Array) -> JointLimits:
    """The system's `velocity` and `acceleration` limits lowered to those `arms` apply
    themselves (`own_limits`, `lowered`): what the commands must keep within for the arms to
    follow them as sent."""
    return lowered(velocity, acceleration, own_limits(arms))


@runtime_checkable
class Arms(Protocol):
    """Two arms driven as one system.

    The loop calls `open` once, then every period `read` then `command`, and `close` at the
    end whatever happened. Any method may raise `ArmFault`; nothing else is raised for a fault
    of the robot. A backend whose time passes only inside `command` (a lock-step simulation)
    sets a class attribute ``lockstep = True``: the loop then does not pace itself by the wall
    clock (`coopik.drive.loop`); without it, the loop is paced.

    Arms that shape or refuse commands under joint limits of their own (franky's) give them
    with an optional method ``limits() -> JointLimits | None``, called after `open` (right
    after it, and again when the controlled stop begins), so it must not fail (read the limits
    in `open`): the controller a `coopik.drive.planning.ControllerFactory` builds plans within
    (its hard constraints'), the stop brakes within, and ``drive.json`` judges the commands by,
    the lower of the system's limits and these, joint by joint (`joint_limits`). A backend
    without the method (`coopik.drive.mujoco`) applies none of its own.
    """

    nq: int
    """Joints of both arms together."""

    def open(self) -> Measured:
        """Connect (or build the simulation), check the arms answer, return the first state."""
        ...

    def read(self) -> Measured:
        """The latest measured state of both arms."""
        ...

    def command(self, qdot: Array, hold_s: float) -> None:
        """Command joint velocities `qdot` to both arms at once, to be held for at most `hold_s`
        seconds of robot time (a watchdog: past it, the backend brings the arms to rest on its
        own)."""
        ...

    def close(self) -> None:
        """Leave the arms at rest and release them; safe to call twice or after a fault."""
        ...
