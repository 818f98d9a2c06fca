"""The controlled stop: both arms from their last command to rest, within their acceleration
and jerk limits, all joints together (ruckig, the ``drive`` extra: ``pip install -e ".[drive]"``).

ruckig's velocity interface plans, from the last command and its rate of change, a
jerk-limited profile to zero velocity and zero acceleration for every joint of both arms at
once; with phase synchronisation (which ruckig falls back from to plain time synchronisation
when the start's accelerations do not allow it) every joint keeps the direction of the last
command and all arrive at rest in the same period, so the arms stop along the motion they
were making instead of each joint on its own clock. Stepped at the loop's period, each command
differs from the one before by at most ``a_max dt``.
"""

from __future__ import annotations

import math
from collections.abc import Iterator

import numpy as np
from numpy.typing import NDArray

Array = NDArray[np.float64]

AT_REST = 1e-12
"""rad/s (m/s): a joint velocity of the profile this small is its round-off of zero, sent as
zero (ruckig's last working period lands on rest to round-off, one period before it says it
has finished)."""
INSTALL_HINT = 'pip install -e ".[drive]"  (or: pip install ruckig)'
"""What to run when ruckig is missing."""

JERK_PERIODS = 2.0
"""Without a published jerk limit, a joint may reach its full acceleration in this many
periods: ``j_max = a_max / (JERK_PERIODS dt)``. At 1 kHz and the Panda's accelerations
(15, 7.5, 10, 12.5, 15, 20, 20 rad/s^2) this gives exactly the jerks Franka publishes for its
joints (7500, 3750, 5000, 6250, 7500, 10000, 10000 rad/s^3)."""


def require_ruckig() -> None:
    """Raise ImportError with the install command when `ruckig` cannot be imported."""
    try:
        import ruckig  # noqa: F401
    except ImportError as exc:
        raise ImportError(f"coopik drive stops the arms with ruckig: {INSTALL_HINT}") from exc


def jerk_limit(acceleration_limit: Array, dt: float) -> Array:
    """Each joint's jerk limit for the stop (rad/s^3): `JERK_PERIODS`' rule."""
    return np.asarray(acceleration_limit, dtype=float) / (JERK_PERIODS * dt)


def stop_commands(
    qdot: Array,
    qdot_prev: Array,
    dt: float,
    velocity_limit: Array,
    acceleration_limit: Array,
    jerk: Array | None = None,
) -> Iterator[Array]:
    """The commands, one per period `dt`, from the last command `qdot` (the one before it:
    `qdot_prev`, which gives the current acceleration) to rest; the last one is exactly zero.

    Limits per joint: `velocity_limit` (rad/s), `acceleration_limit` (rad/s^2) and the jerk
    of `jerk_limit`'s rule, lowered to `jerk` (rad/s^3: the arms' own jerk limits, ``inf``
    where none) where that is smaller. A joint without a finite acceleration limit (a user's
    URDF without velocity limits) is given ``|qdot| / dt``'s worth: it stops in one period.
    """
    from ruckig import (
        ControlInterface,
        InputParameter,
        OutputParameter,
        Result,
        Ruckig,
        Synchronization,
    )

    qdot = np.asarray(qdot, dtype=float)
    n = qdot.size
    a_max = np.asarray(acceleration_limit, dtype=float).copy()
    unlimited = ~np.isfinite(a_max)
    a_max[unlimited] = np.maximum(np.abs(qdot[unlimited]) / dt, 1.0)
    j_max = jerk_limit(a_max, dt)
    if jerk is not None:
        j_max = np.minimum(j_max, np.asarray(jerk, dtype=float))
    v_max = np.asarray(velocity_limit, dtype=float)
    v_max = np.where(np.isfinite(v_max), np.maximum(v_max, np.abs(qdot)), 1e3)
    accel = np.clip((qdot - np.asarray(qdot_prev, dtype=float)) / dt, -a_max, a_max)
    otg = Ruckig(n, dt)
    inp, out = InputParameter(n), OutputParameter(n)
    inp.control_interface = ControlInterface.Velocity
    inp.synchronization = Synchronization.Phase
    inp.current_position = np.zeros(n)  # the velocity interface does not use positions
    inp.current_velocity = qdot
    inp.current_acceleration = accel
    inp.target_velocity = np.zeros(n)
    inp.target_acceleration = np.zeros(n)
    inp.max_velocity = v_max
    inp.max_acceleration = a_max
    inp.max_jerk = j_max
    limit = 10 * math.ceil(1.0 / dt) + 10  # far beyond any stop from within the limits
    for _ in range(limit):
        result = otg.update(inp, out)
        if result not in (Result.Working, Result.Finished):
            yield from _ramp(np.asarray(inp.current_velocity), dt, a_max)
            return
        velocity = np.array(out.new_velocity)
        if result == Result.Finished or np.all(np.abs(velocity) <= AT_REST):
            yield np.zeros(n)
            return
        yield velocity
        out.pass_to_input(inp)
    yield from _ramp(np.asarray(inp.current_velocity), dt, a_max)


def _ramp(qdot: Array, dt: float, a_max: Array) -> Iterator[Array]:
    """A linear ramp to rest, all joints in the same number of periods, each at most
    ``a_max dt`` per period: what is left if ruckig refuses its input."""
    periods = max(1, math.ceil(float(np.max(np.abs(qdot) / (a_max * dt))) - 1e-9))
    for k in range(1, periods + 1):
        yield qdot * (1.0 - k / periods)
