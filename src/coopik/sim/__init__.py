"""Physics check: play a run's ``q(t)`` in MuJoCo (the ``sim`` extra: ``pip install -e ".[sim]"``).

`build_sim` makes the MuJoCo model of a case with `mujoco.MjSpec`, from the same URDFs and base
placements coopik used (plus the case's obstacles and held object); `play` drives it along a
run's joint trajectory and records tracking, torques, contacts and the held object's internal
wrench; `coopik.sim.verdict` says whether the simulated arms follow the plan (the primary task's
error at the simulated joints, actuator saturation); `write_sim` saves ``sim.json``, ``sim.npz``
and the figures of one case.
"""

from __future__ import annotations

SIM_JSON = "sim.json"
SIM_NPZ = "sim.npz"
TRACKING_PNG = "sim_tracking_error.png"
CONTACTS_PNG = "sim_contacts.png"
INTERNAL_FORCE_PNG = "sim_internal_force.png"
SIM_FILES = (SIM_JSON, SIM_NPZ, TRACKING_PNG, CONTACTS_PNG, INTERNAL_FORCE_PNG)
"""Every file a playback may write into a case's folder (the last only with a held object)."""

INSTALL_HINT = 'pip install -e ".[sim]"  (or: pip install mujoco)'
"""What to run when MuJoCo is missing."""


def require_mujoco() -> None:
    """Raise ImportError with the install command when `mujoco` cannot be imported."""
    try:
        import mujoco  # noqa: F401
    except ImportError as exc:
        raise ImportError(f"the physics check needs MuJoCo: {INSTALL_HINT}") from exc
