"""The physics check's verdict: do the simulated arms follow the plan, in the plan's own terms?

A case fails the check (``coopik run --sim`` and ``coopik sim`` exit 4) when:

- the primary task's error at the **simulated** joints (`SimRun.task_error`), against the target
  the run tracked at that time, goes over the tolerance the run judges its own tracking by
  (`coopik.exceedance.error_exceedances`: the tolerances behind ``metrics.json``'s
  ``limits_exceeded``), in position (m) or orientation (rad); or
- an actuator saturated (its demanded torque above the URDF effort limit, so MuJoCo clamped it)
  on more recorded states than `allowed_saturated_steps`: `SATURATION_SHARE` of the trajectory's
  duration (20 ms a second), at least one step. A step or two of saturation in a contact
  transient leaves the arms on their path (the error check says whether it did); saturation
  that lasts means the plan asks for more torque than the robot has, even where the clamped
  actuators still kept up; or
- the simulated joints are not finite (the simulation diverged).
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from ..exceedance import error_exceedances, pose_error_norms
from .play import SimRun

SATURATION_SHARE = 0.02
"""The share of a trajectory's duration an actuator may spend saturated (s per s)."""


def saturated(run: SimRun) -> NDArray[np.bool_]:
    """(N,) the recorded states whose control step demanded more than an effort limit."""
    return run.torque_ratio > 1.0


def allowed_saturated_steps(run: SimRun) -> int:
    """How many saturated states the check allows: `SATURATION_SHARE` of the run's duration in
    control steps (``0.02 (N - 1)``), rounded down, at least one."""
    return max(1, math.floor(SATURATION_SHARE * (len(run.t) - 1) + 1e-9))


def failures(run: SimRun) -> list[str]:
    """Why the simulated arms do not follow the plan, one line each (empty: they do)."""
    t = run.t
    broken = ~np.isfinite(run.q).all(axis=1)
    if broken.any():
        return [f"the simulation diverged: non-finite joint states from t = {t[broken][0]:.3f} s"]
    position, rotation = pose_error_norms(run.task_error)
    out = [
        f"simulated {e['what']} {e['value']:.3g} {e['unit']} over the run's tolerance of "
        f"{e['limit']:g} {e['unit']} at t = {e['t']:.3f} s"
        for e in error_exceedances((position, rotation), t)
    ]
    mask = saturated(run)
    count, allowed = int(mask.sum()), allowed_saturated_steps(run)
    if count > allowed:
        out.append(
            f"actuators saturated on {count} of {len(t)} steps from t = {t[mask][0]:.3f} s "
            f"(up to {run.torque_ratio.max():.3g} times the URDF effort limit), more than the "
            f"{allowed} allowed ({1e3 * SATURATION_SHARE:g} ms per s of trajectory)"
        )
    return out
