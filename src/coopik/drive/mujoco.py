"""A closed-loop `Arms` backend in-process: the case's MuJoCo model (`coopik.sim`), stepped in
lock-step with the loop, with the errors a real cell has.

Each arm joint is velocity-controlled as a robot's joint controller does it: the backend
integrates the commanded velocity into a joint reference (``q_ref``, ``qdot_ref``, the command
ramped linearly across the period so the reference has a finite acceleration) and the model's
actuators track it with MuJoCo's inverse dynamics as feed-forward plus the joint PD
(`coopik.sim.model`); with a held object each hand also carries half its weight, as in
`coopik.sim.play`. The simulation advances by one period inside every `MujocoArms.command`:
robot time is ``data.time``, and a run is deterministic and free of the wall clock.

Injected errors (all off by default):

- ``base_error``: arm 2's base in the simulated world is its nominal placement composed with
  ``[x, y, z, roll, pitch, yaw]`` (m, rad; in the base's own frame), while coopik's model keeps the
  nominal base. A held object is gripped where the true hands are at the start, as a real cell
  grips it, so it is not squeezed at rest.
- ``joint_offset``: per joint (rad or m), the measured ``q`` is the true ``q`` plus it (an encoder
  calibration error).
- ``noise``: the standard deviation (rad or m) of white noise on the measured ``q`` (seeded).
- ``delay``: a command reaches the joints this many periods after it is sent.
"""

from __future__ import annotations

import math
from collections import deque

import mujoco
import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..scenario import Case, pose_matrix
from ..sim.model import OBJECT_BODY, SimModel, _pos_quat
from ..sim.play import (
    internal_wrench,
    inverse_dynamics,
    object_share,
    sim_for,
    substeps_for,
)
from ..trajectory import pose_from
from .arms import ArmFault, Measured

Array = NDArray[np.float64]
_AT_REST = np.zeros(3)
"""The held object's acceleration in its feed-forward: quasi-static, its weight alone (the
shipped carry's accelerations stay under 2 % of g; the PD takes the rest)."""


class MujocoArms:
    """Both arms of `case` in MuJoCo, velocity-controlled at the period `dt` (s).

    Also records, per period, the largest internal force (N) on a held object
    (`internal_force`; empty without one).
    """

    lockstep = True
    """Robot time advances only inside `command`: the loop need not pace itself."""

    def __init__(
        self,
        case: Case,
        dt: float,
        *,
        base_error: ArrayLike | None = None,
        joint_offset: ArrayLike | None = None,
        noise: float = 0.0,
        delay: int = 0,
        seed: int = 0,
    ) -> None:
        self.case = case
        self.dt = float(dt)
        self.nq = case.system.nq
        self.substeps = substeps_for(self.dt)
        self.offset = _vector(joint_offset, self.nq, "joint_offset")
        self.base_error = _vector(base_error, 6, "base_error")
        if noise < 0 or not math.isfinite(noise):
            raise ValueError(f"noise must be finite and >= 0, got {noise}")
        if delay < 0 or int(delay) != delay:
            raise ValueError(f"delay must be a whole number of periods >= 0, got {delay}")
        self.noise = float(noise)
        self.delay = int(delay)
        self._rng = np.random.default_rng(seed)
        self.sim: SimModel | None = None
        self.internal_force: list[float] = []
        """Per period, the largest internal force (N) on the held object over its sub-steps."""

    def open(self) -> Measured:
        """Build the model at the case's ``q0``, at rest; the first measured state."""
        sim = sim_for(self.case, self.dt)
        if np.any(self.base_error):
            _move_arm2_base(sim, self.case, self.base_error)
        self.sim = sim
        self.data = mujoco.MjData(sim.model)
        self._arms_data = mujoco.MjData(sim.arms)
        q0 = self.case.q0
        self.data.qpos[sim.qpos] = q0
        mujoco.mj_forward(sim.model, self.data)
        if sim.held is not None:
            _grip_where_the_hands_are(sim, self.data)
            mujoco.mj_forward(sim.model, self.data)
        self.q_ref = q0.astype(float).copy()
        self.qdot_ref = np.zeros(self.nq)
        self._queue: deque[Array] = deque(np.zeros(self.nq) for _ in range(self.delay))
        self.internal_force = []
        return self.read()

    def read(self) -> Measured:
        """The true state plus the joint offsets and the noise, at the simulation's time."""
        sim, d = self._sim(), self.data
        q = d.qpos[sim.qpos] + self.offset
        if self.noise:
            q = q + self._rng.normal(0.0, self.noise, self.nq)
        return Measured(q, d.qvel[sim.dof].copy(), float(d.time))

    def command(self, qdot: Array, hold_s: float) -> None:
        """Apply `qdot` (after `delay` periods) and step the simulation one period. `hold_s`
        cannot run out here: time only passes in this call, one period each."""
        sim, d, n = self._sim(), self.data, self.substeps
        qdot = np.asarray(qdot, dtype=float)
        if qdot.shape != (self.nq,) or not np.all(np.isfinite(qdot)):
            raise ArmFault(None, "control", f"a command must be {self.nq} finite velocities")
        if self.delay:
            self._queue.append(qdot.copy())
            qdot = self._queue.popleft()
        start = self.qdot_ref
        qdd = (qdot - start) / self.dt
        h = self.dt / n
        force = 0.0
        unstable = d.warning[mujoco.mjtWarning.mjWARN_BADQACC]
        resets = unstable.number
        for j in range(n):
            qd = start + qdd * (j + 0.5) * h  # mid-sub-step reference velocity
            self.q_ref = self.q_ref + qd * h
            qd_end = start + qdd * (j + 1) * h
            tau_ff = inverse_dynamics(sim, self._arms_data, self.q_ref, qd_end, qdd)
            if sim.held is not None:  # each hand carries half the box's weight
                tau_ff += object_share(self.case.system, sim.held, self.q_ref, _AT_REST)
            d.ctrl[:] = self.q_ref + (tau_ff + sim.kv * qd_end) / sim.kp
            before = d.time
            mujoco.mj_step(sim.model, d)
            if unstable.number != resets:  # MuJoCo reset the state: its clock restarts at 0
                raise ArmFault(
                    None,
                    "backend",
                    f"the simulation went unstable at t = {before:.3f} s (MuJoCo reset it: "
                    "accelerations too large for its step; the model's inertias or the joint "
                    "gains cannot be simulated as they are)",
                )
            if sim.held is not None:
                force = max(force, internal_wrench(sim, d)[0])
        self.qdot_ref = qdot.copy()
        if not np.all(np.isfinite(d.qpos)):
            raise ArmFault(None, "backend", "the simulation diverged (non-finite state)")
        if sim.held is not None:
            self.internal_force.append(force)

    def close(self) -> None:
        """Nothing to release (the model stays readable)."""

    def _sim(self) -> SimModel:
        if self.sim is None:
            raise ArmFault(None, "connection", "the simulation is not open (call open first)")
        return self.sim


def _vector(value: ArrayLike | None, size: int, name: str) -> Array:
    """`value` as `size` finite floats (zeros for None), or a ValueError naming `name`."""
    if value is None:
        return np.zeros(size)
    out = np.asarray(value, dtype=float).reshape(-1)
    if out.size == 1 and size > 1:
        out = np.full(size, out[0])
    if out.shape != (size,) or not np.all(np.isfinite(out)):
        raise ValueError(f"{name} must be {size} finite numbers, got {np.asarray(value).tolist()}")
    return out


def _move_arm2_base(sim: SimModel, case: Case, error: Array) -> None:
    """Move arm 2's root bodies in both compiled models by `error` in its base frame."""
    robots = case.spec.robots
    if robots is None:
        raise ValueError("a base error needs two robots (robots:), not one system URDF")
    base = pose_matrix(robots[1].base)
    move = base @ pose_from(error[:3], rpy=error[3:]) @ np.linalg.inv(base)
    system = case.system
    for model in (sim.model, sim.arms):
        for body in range(1, model.nbody):
            name = model.body(body).name
            if model.body_parentid[body] != 0 or name == OBJECT_BODY or system.arm_of(name) != 2:
                continue
            T = np.eye(4)
            T[:3, 3] = model.body_pos[body]
            w, x, y, z = model.body_quat[body]
            T[:3, :3] = _rotation(w, x, y, z)
            pos, quat = _pos_quat(move @ T)
            model.body_pos[body], model.body_quat[body] = pos, quat


def _rotation(w: float, x: float, y: float, z: float) -> Array:
    """The rotation matrix of a MuJoCo quaternion ``[w, x, y, z]``."""
    R = np.zeros(9)
    mujoco.mju_quat2Mat(R, np.array([w, x, y, z]))
    return R.reshape(3, 3)


def _grip_where_the_hands_are(sim: SimModel, data: mujoco.MjData) -> None:
    """Set hand 2's weld to where hand 2 truly is in the object's frame (the object sits at
    hand 1's grasp), so a base error does not squeeze the object at rest."""
    model = sim.model
    obj = _pose(data, model.body(OBJECT_BODY).id)
    hand2 = _pose(data, sim.hand_bodies[1])
    pos, quat = _pos_quat(np.linalg.inv(obj) @ hand2)
    model.eq_data[sim.welds[1], 3:6] = pos
    model.eq_data[sim.welds[1], 6:10] = quat


def _pose(data: mujoco.MjData, body: int) -> Array:
    """A body's world pose (4x4) in `data`."""
    T = np.eye(4)
    T[:3, :3] = data.xmat[body].reshape(3, 3)
    T[:3, 3] = data.xpos[body]
    return T
