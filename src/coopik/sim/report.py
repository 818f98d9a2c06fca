"""What a playback reports: ``sim.json``, ``sim.npz`` and three figures in a case's folder.

``sim.json`` (all SI): ``engine`` and ``mujoco_version``; the actuation and step; the contacts
(``arm_contact_steps``: recorded states with a contact between a geom of arm 1 and one of arm 2,
``first_arm_contact_time`` and the link pairs; the same for ``world_contact_*``);
``joint_limit_steps`` and ``joints_at_limit`` (joints stopped by their URDF limit);
``max_tracking_error`` (rad, simulated ``q`` against the run's); ``max_relative_error_m`` and
``max_relative_error_rad`` (the primary task's position and rotation error norms at the
simulated joints, against the run's target at that time); ``max_torque_ratio`` (largest
``|tau_i| / tau_max_i`` demanded, URDF limits; above 1 the actuator saturates),
``saturated_steps`` and ``allowed_saturated_steps``; the verdict (`coopik.sim.verdict`):
``follows_plan`` and ``failed_because`` (one line per reason, empty when it follows); with a
held object, ``max_internal_force`` (N) and ``max_internal_torque``
(N m); ``model_repairs``: what the URDFs needed to compile in MuJoCo, per link or joint
(`coopik.sim.repairs`). The figures: ``sim_tracking_error.png``, ``sim_contacts.png`` and,
with an object, ``sim_internal_force.png``. A playback that raised leaves a ``sim.json`` holding
only ``error``. Non-finite numbers are written as null (strict JSON).
"""

from __future__ import annotations

import os
import tempfile
from pathlib import Path
from typing import Any

import matplotlib.pyplot as plt
import mujoco
import numpy as np

from ..exceedance import worst_pose_errors
from ..plots import _save
from ..results import dumps_json
from . import CONTACTS_PNG, INTERNAL_FORCE_PNG, SIM_JSON, SIM_NPZ, TRACKING_PNG
from .model import SimModel
from .play import SimRun
from .verdict import allowed_saturated_steps, failures, saturated

ACTUATION = "inverse-dynamics feed-forward + joint PD"


def _first_time(t: np.ndarray, flags: np.ndarray) -> float | None:
    return float(t[np.argmax(flags)]) if flags.any() else None


def summary(run: SimRun, sim: SimModel) -> dict[str, Any]:
    """The ``sim.json`` fields of a playback (JSON-ready), its verdict included."""
    position, rotation = worst_pose_errors(run.task_error)
    failed = failures(run)
    out: dict[str, Any] = {
        "engine": "mujoco",
        "mujoco_version": mujoco.__version__,
        "actuation": ACTUATION,
        "timestep": float(sim.model.opt.timestep),
        "substeps": run.substeps,
        "steps": len(run.t),
        "arm_contact_steps": int(run.arm_contact.sum()),
        "first_arm_contact_time": _first_time(run.t, run.arm_contact),
        "arm_contact_pairs": run.contact_pairs["arm"],
        "max_arm_penetration": float(run.arm_contact_depth.max()),
        "world_contact_steps": int(run.world_contact.sum()),
        "first_world_contact_time": _first_time(run.t, run.world_contact),
        "world_contact_pairs": run.contact_pairs["world"],
        "joint_limit_steps": int(run.at_joint_limit.sum()),
        "joints_at_limit": run.contact_pairs["joint_limit"],
        "max_tracking_error": float(run.tracking_error.max()),
        "max_relative_error_m": float(position.max()),
        "max_relative_error_rad": float(rotation.max()),
        "max_torque_ratio": float(run.torque_ratio.max()),
        "saturated_steps": int(np.count_nonzero(saturated(run))),
        "allowed_saturated_steps": allowed_saturated_steps(run),
        "follows_plan": not failed,
        "failed_because": failed,
        "model_repairs": sim.repairs,
    }
    if sim.held is not None:
        out["object"] = {"size": sim.held.size.tolist(), "mass": sim.held.mass}
        out["max_internal_force"] = float(run.internal_force.max())
        out["max_internal_torque"] = float(run.internal_torque.max())
    return out


def failed_summary(exc: BaseException) -> dict[str, Any]:
    """The ``sim.json`` of a case whose physics check failed: the error on one line."""
    line = " ".join(f"{type(exc).__name__}: {exc}".split())
    return {"engine": "mujoco", "mujoco_version": mujoco.__version__, "error": line}


def write_sim_error(case_dir: str | Path, document: dict[str, Any]) -> Path:
    """Write `document` (`failed_summary`) as the case's ``sim.json``; returns its path."""
    folder = Path(case_dir)
    folder.mkdir(parents=True, exist_ok=True)
    text = dumps_json(document)
    _atomic(folder / SIM_JSON, lambda f: f.write(text.encode()))
    return folder / SIM_JSON


def write_sim(case_dir: str | Path, run: SimRun, sim: SimModel) -> Path:
    """Write ``sim.json``, ``sim.npz`` and the figures into `case_dir`; returns the JSON path.

    Each file goes to a temporary name first and is renamed into place once written.
    """
    folder = Path(case_dir)
    folder.mkdir(parents=True, exist_ok=True)
    _atomic(folder / SIM_NPZ, lambda f: np.savez_compressed(f, **_arrays(run)))
    plot_tracking_error(run, folder / TRACKING_PNG)
    plot_contacts(run, folder / CONTACTS_PNG)
    if sim.held is not None:
        plot_internal_force(run, folder / INTERNAL_FORCE_PNG)
    text = dumps_json(summary(run, sim))
    _atomic(folder / SIM_JSON, lambda f: f.write(text.encode()))
    return folder / SIM_JSON


def _arrays(run: SimRun) -> dict[str, np.ndarray]:
    return {
        "t": run.t,
        "q": run.q,
        "tracking_error": run.tracking_error,
        "task_error": run.task_error,
        "torque_ratio": run.torque_ratio,
        "arm_contact": run.arm_contact,
        "world_contact": run.world_contact,
        "arm_contact_depth": run.arm_contact_depth,
        "at_joint_limit": run.at_joint_limit,
        "internal_force": run.internal_force,
        "internal_torque": run.internal_torque,
    }


def _atomic(path: Path, write) -> None:
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", dir=path.parent)
    try:
        with os.fdopen(fd, "wb") as f:
            write(f)
        os.replace(tmp, path)
    finally:
        if os.path.exists(tmp):
            os.remove(tmp)


def plot_tracking_error(run: SimRun, path: Path) -> Path:
    """``max_i |q_sim,i - q_run,i|`` against time."""
    fig, ax = plt.subplots(figsize=(7, 3))
    ax.semilogy(run.t, np.maximum(run.tracking_error, 1e-12))
    ax.set(xlabel="t (s)", ylabel="max joint error (rad)", title="MuJoCo tracking of the run")
    ax.grid(True, which="both", alpha=0.3)
    return _save(fig, path)


def plot_contacts(run: SimRun, path: Path) -> Path:
    """Arm-arm and arm-world contacts on a time axis, with the arm-arm penetration depth."""
    fig, (ax, depth) = plt.subplots(2, 1, figsize=(7, 3.5), sharex=True)
    for row, (flags, label) in enumerate(
        ((run.arm_contact, "arm 1 - arm 2"), (run.world_contact, "arm - world"))
    ):
        ax.fill_between(run.t, row - 0.4, row + 0.4, where=flags, step="mid", label=label)
    ax.set(yticks=[0, 1], yticklabels=["arm 1 - arm 2", "arm - world"], ylim=(-0.6, 1.6))
    ax.set_title("contacts seen by MuJoCo")
    depth.plot(run.t, 1e3 * run.arm_contact_depth)
    depth.set(xlabel="t (s)", ylabel="arm-arm depth (mm)")
    depth.grid(True, alpha=0.3)
    return _save(fig, path)


def plot_internal_force(run: SimRun, path: Path) -> Path:
    """The held object's internal force and torque against time."""
    fig, ax = plt.subplots(figsize=(7, 3))
    ax.plot(run.t, run.internal_force, label="internal force (N)")
    ax.plot(run.t, run.internal_torque, label="internal torque (N m)")
    ax.set(xlabel="t (s)", title="squeeze, pull and twist on the held object")
    ax.legend()
    ax.grid(True, alpha=0.3)
    return _save(fig, path)
