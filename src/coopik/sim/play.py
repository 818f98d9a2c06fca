"""Drive a `SimModel` along a run's ``q(t)`` and record what MuJoCo makes of it.

The reference is the cubic spline through the run's recorded states, so ``q_ref``, its rate and
acceleration are defined at every simulation sub-step; at each recorded time it equals the run's
``q`` exactly. Every sub-step: MuJoCo's inverse dynamics of the arms (no contacts) at the
reference gives the feed-forward torque; with a held object, each hand also carries half of the
force that moves the object along its reference (its weight included), through the hand's
Jacobian; the actuators add the joint PD (`coopik.sim.model`).

The internal wrench of a held object is read from the weld constraints' forces: with ``f_k``
the force hand k's weld exerts on the object and ``mu_k`` its torque about hand k's origin, the
internal force is ``(f_1 - f_2) / 2`` (squeeze or pull: the part of the two forces that cancels)
and the internal torque ``(mu_1 - mu_2) / 2`` (twist and bending). A hand pair that only
carries the object, each with half its load, has neither.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import mujoco
import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.interpolate import CubicSpline

from ..held import HeldObject
from ..model import DualArm
from ..scenario import Case
from ..tasks.base import error_at
from .model import ARM1, ARM2, TIMESTEP, WORLD, SimModel, build_sim

Array = NDArray[np.float64]
GRAVITY = np.array([0.0, 0.0, -9.81])


@dataclass(eq=False)
class SimRun:
    """What a playback recorded, one row per recorded state of the run (``t``).

    Contacts, torques and the internal wrench of a row are the worst over the sub-steps of the
    control step that starts at that state (the last row: that state alone).

    Attributes:
        t: (N,) the run's times (s).
        q: (N, nq) simulated joint positions at those times.
        tracking_error: (N,) ``max_i |q_sim,i - q_run,i|`` (rad).
        task_error: (N, 6 per pose) the case's primary-task error at the simulated joints,
            against the target the run tracked at that time (`coopik.tasks.base.error_at`):
            ``[position (m); rotation vector (rad)]`` of the relative pose (hand 1's axes), or
            of each hand (world) with ``task.mode: independent``.
        torque_ratio: (N,) ``max_i |tau_i| / tau_max,i`` of the demanded torque (before the
            clamp at the URDF limit).
        arm_contact: (N,) a contact between a geom of arm 1 and one of arm 2.
        world_contact: (N,) a contact between an arm and a world obstacle.
        arm_contact_depth: (N,) the deepest arm-arm penetration (m, >= 0; 0 without contact).
        at_joint_limit: (N,) a joint against its URDF limit (MuJoCo's joint-limit constraint).
        internal_force: (N,) ``|f_int|`` (N); zeros without an object.
        internal_torque: (N,) ``|tau_int|`` (N m); zeros without an object.
        contact_pairs: per contact kind (``arm`` / ``world``), the ``link|link`` pairs seen, and
            under ``joint_limit`` the joints that reached a limit.
        substeps: simulation sub-steps per control step.
    """

    t: Array
    q: Array
    tracking_error: Array
    task_error: Array
    torque_ratio: Array
    arm_contact: NDArray[np.bool_]
    world_contact: NDArray[np.bool_]
    arm_contact_depth: Array
    at_joint_limit: NDArray[np.bool_]
    internal_force: Array
    internal_torque: Array
    contact_pairs: dict[str, list[str]]
    substeps: int


def substeps_for(dt: float, timestep: float = TIMESTEP) -> int:
    """Sub-steps per control step: `dt` split into equal steps no longer than `timestep`."""
    return max(1, math.ceil(dt / timestep - 1e-9))


def sim_for(case: Case, dt: float) -> SimModel:
    """`build_sim` of `case` with a run step `dt` split into `substeps_for` equal sub-steps."""
    return build_sim(case, dt / substeps_for(dt))


def play(
    case: Case,
    t: ArrayLike,
    q: ArrayLike,
    sim: SimModel | None = None,
    on_step: Callable[[int, int], None] | None = None,
) -> SimRun:
    """Play the joint trajectory ``q(t)`` (a run of `case`) in MuJoCo.

    Args:
        case: the case the run came from (its model, obstacles and held object).
        t: (N,) equally spaced times (s).
        q: (N, nq) joint positions, coopik's order.
        sim: the model to play on (default: `sim_for` the run's step).
        on_step: called with ``(done, total)`` control steps.
    """
    t = np.asarray(t, dtype=float)
    q = np.asarray(q, dtype=float)
    nq = case.system.nq
    if t.ndim != 1 or t.size < 2 or q.shape != (t.size, nq):
        raise ValueError(f"need t (N,) and q (N, {nq}) with N >= 2, got {t.shape}, {q.shape}")
    dt = float(t[1] - t[0])
    if not np.allclose(np.diff(t), dt, rtol=1e-6, atol=1e-9):
        raise ValueError("the run's times must be equally spaced")
    n = substeps_for(dt)
    sim = sim or sim_for(case, dt)
    if not math.isclose(sim.model.opt.timestep * n, dt, rel_tol=1e-9):
        raise ValueError(f"the model's timestep {sim.model.opt.timestep} does not divide dt {dt}")
    return _Player(case, sim, t, q, n).run(on_step)


def inverse_dynamics(sim: SimModel, data: mujoco.MjData, q: Array, qd: Array, qdd: Array) -> Array:
    """The joint torques (coopik's order) that move the arms alone (``sim.arms``, no contacts,
    gravity on) at ``(q, qd, qdd)``: MuJoCo's inverse dynamics, on `data` (of ``sim.arms``)."""
    data.qpos[sim.qpos] = q
    data.qvel[sim.arms_dof] = qd
    data.qacc[sim.arms_dof] = qdd
    mujoco.mj_inverse(sim.arms, data)
    return data.qfrc_inverse[sim.arms_dof].copy()


def object_share(system: DualArm, held: HeldObject, q: Array, accel: Array) -> Array:
    """Joint torques (coopik's order) for each hand's half of the wrench that moves the held
    object with the acceleration `accel` (m/s^2, world) at the joints `q`.

    Each hand pushes with half the force ``F = m (a - g)`` at its own origin and adds half
    the couple ``(c - p_mid) x F`` that the force needs when the object's centre ``c`` is
    off the hands' midpoint: two equal halves, so no internal wrench by this module's
    definition (the object's own rotational inertia is left to the PD).
    """
    force = held.mass * (np.asarray(accel, dtype=float) - GRAVITY)
    system.update(q)
    T1, T2 = system.hand_poses()
    centre = (T1 @ held.grasp1)[:3, 3]
    middle = 0.5 * (T1[:3, 3] + T2[:3, 3])
    half = 0.5 * np.concatenate([force, np.cross(centre - middle, force)])
    return (system.hand_jacobian(1) + system.hand_jacobian(2)).T @ half


class _Player:
    """One playback: the reference, the data, the per-sub-step records."""

    def __init__(self, case: Case, sim: SimModel, t: Array, q: Array, n: int) -> None:
        self.case, self.sim, self.t, self.q, self.n = case, sim, t, q, n
        total = n * (len(t) - 1)
        ts = t[0] + (t[-1] - t[0]) * np.arange(total + 1) / total
        spline = CubicSpline(t, q, axis=0)
        self.q_ref, self.qd_ref, self.qdd_ref = spline(ts), spline(ts, 1), spline(ts, 2)
        self.data = mujoco.MjData(sim.model)
        self.arms_data = mujoco.MjData(sim.arms)
        self.object_accel = self._object_acceleration(ts) if sim.held is not None else None

    def _object_acceleration(self, ts: Array) -> Array:
        """The held object's reference acceleration (world) at each sub-step."""
        system, held = self.case.system, self.sim.held
        assert held is not None
        centre = np.array([(system.hand_poses(x)[0] @ held.grasp1)[:3, 3] for x in self.q])
        return CubicSpline(self.t, centre, axis=0)(ts, 2)

    def feed_forward(self, j: int) -> Array:
        """Feed-forward joint torques (coopik's order) at sub-step `j`'s reference."""
        tau = inverse_dynamics(
            self.sim, self.arms_data, self.q_ref[j], self.qd_ref[j], self.qdd_ref[j]
        )
        if self.object_accel is not None:
            tau += self._object_share(j)
        return tau

    def _object_share(self, j: int) -> Array:
        """Joint torques for each hand's half of the wrench that moves the object along its
        reference at sub-step `j` (`object_share`)."""
        assert self.sim.held is not None and self.object_accel is not None
        return object_share(self.case.system, self.sim.held, self.q_ref[j], self.object_accel[j])

    def run(self, on_step: Callable[[int, int], None] | None) -> SimRun:
        sim, d, n = self.sim, self.data, self.n
        m = sim.model
        d.qpos[sim.qpos] = self.q[0]
        d.qvel[sim.dof] = self.qd_ref[0]
        mujoco.mj_forward(m, d)
        total = len(self.qd_ref) - 1
        ratio = np.zeros(total + 1)
        arm = np.zeros(total + 1, dtype=bool)
        world = np.zeros(total + 1, dtype=bool)
        depth = np.zeros(total + 1)
        limit = np.zeros(total + 1, dtype=bool)
        force = np.zeros(total + 1)
        torque = np.zeros(total + 1)
        q_sim = np.empty_like(self.q)
        pairs: dict[str, set[str]] = {"arm": set(), "world": set(), "joint_limit": set()}
        for j in range(total + 1):
            if j % n == 0:
                q_sim[j // n] = d.qpos[sim.qpos]
                if on_step is not None and j:
                    on_step(j // n, len(self.t) - 1)
            tau_ff = self.feed_forward(j)
            tau = (
                tau_ff
                + sim.kp * (self.q_ref[j] - d.qpos[sim.qpos])
                + sim.kv * (self.qd_ref[j] - d.qvel[sim.dof])
            )
            ratio[j] = np.max(np.abs(tau) / sim.effort)
            d.ctrl[:] = self.q_ref[j] + (tau_ff + sim.kv * self.qd_ref[j]) / sim.kp
            if j < total:
                mujoco.mj_step(m, d)  # contacts and constraint forces: of the state at j
            else:  # the last state: its contacts and forces, no step
                mujoco.mj_forward(m, d)
            arm[j], world[j], depth[j] = self._contacts(pairs)
            limit[j] = self._at_limit(pairs["joint_limit"])
            if sim.held is not None:
                force[j], torque[j] = internal_wrench(sim, d)

        def worst(x: Array, reduce: Callable) -> Array:
            return np.append(reduce(x[:-1].reshape(-1, n), axis=1), x[-1])

        return SimRun(
            t=self.t,
            q=q_sim,
            tracking_error=np.abs(q_sim - self.q).max(axis=1),
            task_error=self._task_error(q_sim),
            torque_ratio=worst(ratio, np.max),
            arm_contact=worst(arm, np.any),
            world_contact=worst(world, np.any),
            arm_contact_depth=worst(depth, np.max),
            at_joint_limit=worst(limit, np.any),
            internal_force=worst(force, np.max),
            internal_torque=worst(torque, np.max),
            contact_pairs={k: sorted(v) for k, v in pairs.items()},
            substeps=n,
        )

    def _task_error(self, q_sim: Array) -> Array:
        """The primary task's error at each simulated state (`SimRun.task_error`)."""
        primary, system = self.case.primary(), self.case.system
        states = zip(q_sim, self.t, strict=True)
        return np.array([error_at(primary, system, q, t)[0] for q, t in states])

    def _at_limit(self, joints: set[str]) -> bool:
        """Whether a joint is against its limit now (its name joins `joints`)."""
        d = self.data
        rows = d.efc_type[: d.nefc] == mujoco.mjtConstraint.mjCNSTR_LIMIT_JOINT
        for joint in d.efc_id[: d.nefc][rows]:
            joints.add(self.sim.model.joint(int(joint)).name)
        return bool(rows.any())

    def _contacts(self, pairs: dict[str, set[str]]) -> tuple[bool, bool, float]:
        """Arm-arm contact, arm-world contact and the deepest arm-arm penetration now."""
        d, sim = self.data, self.sim
        if d.ncon == 0:
            return False, False, 0.0
        geoms = d.contact.geom[: d.ncon]
        kinds = sim.geom_class[geoms]
        arm_arm = ((kinds == ARM1) | (kinds == ARM2)).all(axis=1) & (kinds[:, 0] != kinds[:, 1])
        arm_world = (kinds == WORLD).any(axis=1) & ((kinds == ARM1) | (kinds == ARM2)).any(axis=1)
        for kind, mask in (("arm", arm_arm), ("world", arm_world)):
            for a, b in geoms[mask]:
                pairs[kind].add(f"{sim.body_name(a)}|{sim.body_name(b)}")
        dist = d.contact.dist[: d.ncon]
        deepest = float(max(0.0, -dist[arm_arm].min())) if arm_arm.any() else 0.0
        return bool(arm_arm.any()), bool(arm_world.any()), deepest


def weld_wrenches(sim: SimModel, data: mujoco.MjData) -> list[tuple[Array, Array]]:
    """Per hand, the force (N) its weld exerts on the object and the torque (N m) about the
    hand's origin, both in world axes, from MuJoCo's constraint forces of the last step."""
    m = sim.model
    nefc = data.nefc
    J = np.asarray(data.efc_J).reshape(-1)[: nefc * m.nv].reshape(nefc, m.nv)
    equality = data.efc_type[:nefc] == mujoco.mjtConstraint.mjCNSTR_EQUALITY
    body = int(m.dof_bodyid[sim.object_dof])
    R = data.xmat[body].reshape(3, 3)
    centre = data.xpos[body]
    out = []
    for weld, hand in zip(sim.welds, sim.hand_bodies, strict=True):
        rows = equality & (data.efc_id[:nefc] == weld)
        generalized = J[rows].T @ data.efc_force[:nefc][rows]
        f = generalized[sim.object_dof : sim.object_dof + 3]
        moment = R @ generalized[sim.object_dof + 3 : sim.object_dof + 6]  # about the centre
        out.append((f, moment - np.cross(data.xpos[hand] - centre, f)))
    return out


def internal_wrench(sim: SimModel, data: mujoco.MjData) -> tuple[float, float]:
    """``|(f_1 - f_2) / 2|`` (N) and ``|(mu_1 - mu_2) / 2|`` (N m): see the module docstring."""
    (f1, mu1), (f2, mu2) = weld_wrenches(sim, data)
    return float(np.linalg.norm(f1 - f2) / 2), float(np.linalg.norm(mu1 - mu2) / 2)
