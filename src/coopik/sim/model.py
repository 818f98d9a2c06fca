"""The MuJoCo model of a case, built with `mujoco.MjSpec` from the URDFs coopik used.

What goes in, and why:

- Each arm's URDF, read by MuJoCo's own URDF parser with its fixed links kept (the hand frames
  are bodies then), attached to the world at the case's base placement. Two copies of one robot
  get coopik's ``arm{k}_`` prefix, so every body and joint has coopik's name. Joints coopik
  locks (a single-URDF system) are removed: those bodies stay at the joint's zero, coopik's
  neutral. Inertias come from the URDF; gravity is on.
- Collision geometry: coopik's capsules (``DualArm.capsules``) in place of the URDF's geoms:
  the URDF's cylinders as capsules of the same segment and radius, its meshes (STL, DAE, any)
  as the capsules coopik fitted to them, so MuJoCo's collision engine judges the very shapes
  coopik's distances are computed on, and no mesh file is read. Contacts are generated only
  between arm 1 and arm 2 and between an arm and a world obstacle (contype/conaffinity
  bits), not within one arm: a run's self pairs (``proximity.self_collision``) are not
  checked here.
- Actuators: one per coopik joint, inverse-dynamics feed-forward plus joint PD, written as a
  MuJoCo affine actuator ``tau = kp (ctrl - q) - kv qdot`` with
  ``ctrl = q_ref + (tau_ff + kv qdot_ref) / kp``, so that ``tau = tau_ff + kp (q_ref - q)
  + kv (qdot_ref - qdot)``. Why not plain position servos: under gravity a servo tracks only
  with a lag that grows with the load, which would blur the tracking error this check reports,
  while the feed-forward (MuJoCo's own inverse dynamics of the same model) carries the load and
  leaves the PD only the residual. Written as an actuator, the velocity term is integrated
  implicitly (``implicitfast``), which keeps light wrist links stable at stiff gains. The joint
  torque is clamped at the URDF's effort limit, as MuJoCo's URDF parser sets it.
- The held object (``object:``): a box on a free joint, welded to both hands (equality
  constraints at the grasp poses), with no contacts of its own (it is held, not resting).
"""

from __future__ import annotations

import logging
from dataclasses import dataclass, field

import mujoco
import numpy as np
import pinocchio as pin
from numpy.typing import NDArray

from ..held import HeldObject
from ..model import DualArm, _names_in, _prefixed, _urdf_text
from ..scenario import Case, pose_matrix
from ..trajectory import pose_from
from .repairs import Repair, repair_spec

Array = NDArray[np.float64]

_log = logging.getLogger("coopik.sim")


def _mujoco_warning(message: str) -> None:
    """MuJoCo's warnings go to coopik's log (``coopik.sim``): by default MuJoCo appends them to
    ``MUJOCO_LOG.TXT`` in the working folder."""
    _log.warning("MuJoCo: %s", message)


mujoco.set_mju_user_warning(_mujoco_warning)

TIMESTEP = 1e-3
"""The largest simulation step (s); a run's ``dt`` is split into equal sub-steps up to this."""
FULL_TORQUE_ERROR = 0.05
"""The PD stiffness of joint i is ``effort_i / FULL_TORQUE_ERROR``: full torque at 0.05 rad."""
WELD_TIMECONST = 0.005
"""The weld constraints' time constant (s): stiffer than MuJoCo's default 0.02 s."""
WELD_SOLIMP = [0.9999, 0.9999, 0.001, 0.5, 2.0]
"""The welds' impedance: close to 1, so a weld is nearly rigid and the internal force is set by
the arms' compliance, not by the constraint's softness (which MuJoCo scales with each hand's
effective inertia, so two soft welds would share a load unequally)."""

WORLD, ARM1, ARM2, OBJECT, SHARED = 0, 1, 2, 3, 4
"""Geom classes: a world obstacle, arm 1, arm 2, the held object, a link of both arms (torso)."""
# contype / conaffinity bits: arm 1 touches arm 2 and the world, arm 2 arm 1 and the world,
# the world both arms; nothing touches itself; the object and a shared torso touch nothing
# (coopik pairs only arm 1 with arm 2).
_CONTACT_BITS = {WORLD: (4, 3), ARM1: (1, 6), ARM2: (2, 5), OBJECT: (0, 0), SHARED: (0, 0)}
OBJECT_BODY = "held_object"
SPHERE_LENGTH = 1e-6
"""m: a capsule segment shorter than this (a fitted capsule can be a sphere) is a sphere."""


@dataclass(eq=False)
class SimModel:
    """A compiled MuJoCo model of a case and the indices that tie it to coopik's ``q``.

    Attributes:
        model: the full model (arms, obstacles, held object, actuators).
        arms: the arms alone, no contacts: the model inverse dynamics is computed on.
        qpos: per coopik joint, its index in ``model.qpos`` (and ``arms.qpos``).
        dof: per coopik joint, its index in ``model.qvel``.
        arms_dof: per coopik joint, its index in ``arms.qvel``.
        geom_class: per geom of `model`, `WORLD`, `ARM1`, `ARM2`, `OBJECT` or `SHARED`.
        effort: per coopik joint, the URDF's torque limit (N m, or N).
        kp: per coopik joint, the PD stiffness (N m/rad).
        kv: per coopik joint, the PD damping (N m s/rad).
        hand_bodies: the two hands' body ids in `model`.
        held: the held object, or None.
        welds: the two weld equality ids (hand 1's, hand 2's), with an object.
        object_dof: the first of the object's six free-joint velocities in ``model.qvel``.
        repairs: what the URDFs needed to compile (`coopik.sim.repairs`), for ``sim.json``.
    """

    model: mujoco.MjModel
    arms: mujoco.MjModel
    qpos: NDArray[np.int64]
    dof: NDArray[np.int64]
    arms_dof: NDArray[np.int64]
    geom_class: NDArray[np.int64]
    effort: Array
    kp: Array
    kv: Array
    hand_bodies: tuple[int, int]
    held: HeldObject | None = None
    welds: tuple[int, int] = (-1, -1)
    object_dof: int = -1
    repairs: list[Repair] = field(default_factory=list)

    def body_name(self, geom: int) -> str:
        """The name of the body (coopik's link) a geom of `model` belongs to."""
        return self.model.body(int(self.model.geom_bodyid[geom])).name


def _pos_quat(T: Array) -> tuple[list[float], list[float]]:
    """Position and MuJoCo quaternion ``[w, x, y, z]`` of a 4x4 pose."""
    x, y, z, w = pin.Quaternion(T[:3, :3]).coeffs()
    return T[:3, 3].tolist(), [w, x, y, z]


def _arm_texts(case: Case) -> list[tuple[str, Array]]:
    """The URDF text and base pose of each attached model, named as coopik names them."""
    spec = case.spec
    if spec.robots is None:
        assert spec.system is not None  # the schema requires one of the two
        return [(_urdf_text(case._resolve(spec.system.urdf))[0], np.eye(4))]
    texts = [_urdf_text(case._resolve(r.urdf))[0] for r in spec.robots]
    if _names_in(texts[0]) & _names_in(texts[1]):  # as DualArm.from_arms does
        texts = [_prefixed(text, f"arm{k}_") for k, text in enumerate(texts, start=1)]
    return [(text, pose_matrix(r.base)) for text, r in zip(texts, spec.robots, strict=True)]


def coopik_name(name: str) -> str:
    """A MuJoCo element name without the ``k/`` prefix `_spec` attaches arm k with."""
    return name.split("/", 1)[-1]


def _spec(case: Case, timestep: float, contacts: bool) -> tuple[mujoco.MjSpec, list[Repair]]:
    """The arms (and, with `contacts`, the obstacles) as one spec, geoms classified, and the
    repairs (`coopik.sim.repairs`) it took."""
    world = mujoco.MjSpec()
    world.option.timestep = timestep
    world.option.integrator = mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    world.option.jacobian = mujoco.mjtJacobian.mjJAC_DENSE
    if not contacts:
        world.option.disableflags |= mujoco.mjtDisableBit.mjDSBL_CONTACT
    for k, (text, base) in enumerate(_arm_texts(case), start=1):
        arm = mujoco.MjSpec.from_string(text)
        arm.compiler.fusestatic = False  # keep the hand frames as bodies
        pos, quat = _pos_quat(base)
        world.attach(arm, frame=world.worldbody.add_frame(pos=pos, quat=quat), prefix=f"{k}/")
    for element in [*world.bodies[1:], *world.joints]:
        # MuJoCo's prefix off: coopik's names (the URDF's geoms keep theirs: two copies of one
        # URDF name their collision elements alike, and `_add_capsules` replaces them all)
        element.name = coopik_name(element.name)
    system = case.system
    kept = set(system.joint_names)
    repairs = repair_spec(world, coopik_name, kept)
    for joint in list(world.joints):
        if joint.name not in kept:  # locked by coopik: fixed at zero, coopik's neutral
            world.delete(joint)
    _add_capsules(world, system)
    if contacts:
        _add_obstacles(world, case)
    return world, repairs


def _add_capsules(world: mujoco.MjSpec, system: DualArm) -> None:
    """The URDF's own geoms and meshes out, coopik's capsules (``system.capsules``) in.

    For cylinders these are the same shapes; for meshes (any format: STL, DAE, ...) they are the
    capsules coopik fitted to them, so both engines judge the same geometry and no mesh file is
    read (a URDF's ``package://`` paths mean nothing to MuJoCo)."""
    for geom in list(world.geoms):
        world.delete(geom)
    for mesh in list(world.meshes):
        world.delete(mesh)
    for capsule in system.capsules:
        body = world.body(capsule.link)
        kind = {1: ARM1, 2: ARM2}.get(system.arm_of(capsule.link), SHARED)
        contype, conaffinity = _CONTACT_BITS[kind]
        geom = body.add_geom(
            name=f"{capsule.link}_capsule{len(body.geoms)}",
            contype=contype,
            conaffinity=conaffinity,
            size=[capsule.radius, 0.0, 0.0],
            mass=0,
        )
        if np.linalg.norm(capsule.b - capsule.a) < SPHERE_LENGTH:  # MuJoCo refuses the fromto
            geom.type, geom.pos = mujoco.mjtGeom.mjGEOM_SPHERE, 0.5 * (capsule.a + capsule.b)
        else:
            geom.type, geom.fromto = mujoco.mjtGeom.mjGEOM_CAPSULE, [*capsule.a, *capsule.b]


def _add_obstacles(world: mujoco.MjSpec, case: Case) -> None:
    """The case's obstacles as world geoms."""
    contype, conaffinity = _CONTACT_BITS[WORLD]
    for name, o in case.spec.obstacles.items():
        geom = world.worldbody.add_geom(name=name, contype=contype, conaffinity=conaffinity)
        if o.type == "sphere":
            geom.type = mujoco.mjtGeom.mjGEOM_SPHERE
            geom.pos, geom.size = o.center, [o.radius, 0.0, 0.0]
        elif o.type == "capsule":
            geom.type = mujoco.mjtGeom.mjGEOM_CAPSULE
            geom.fromto, geom.size = [*o.a, *o.b], [o.radius, 0.0, 0.0]
        else:
            geom.type = mujoco.mjtGeom.mjGEOM_BOX
            geom.pos, geom.size = o.center, o.half_extents
            geom.quat = _pos_quat(pose_from([0.0, 0.0, 0.0], rpy=o.rpy))[1]


def _add_object(world: mujoco.MjSpec, case: Case, held: HeldObject, timestep: float) -> None:
    """The held box at its start pose, on a free joint, welded to both hands."""
    system = case.system
    T_hand1 = system.hand_poses(case.q0)[0]
    pos, quat = _pos_quat(T_hand1 @ held.grasp1)
    body = world.worldbody.add_body(name=OBJECT_BODY, pos=pos, quat=quat)
    body.mass, body.inertia = held.mass, held.inertia
    body.ipos, body.iquat = [0.0, 0.0, 0.0], [1.0, 0.0, 0.0, 0.0]  # the box's centre
    body.explicitinertial = True
    body.add_freejoint()
    body.add_geom(
        type=mujoco.mjtGeom.mjGEOM_BOX, size=0.5 * held.size, contype=0, conaffinity=0, mass=0
    )
    for hand, grasp in zip(system.hands, (held.grasp1, held.grasp2), strict=True):
        relpos, relquat = _pos_quat(np.linalg.inv(grasp))  # the hand in the object's frame
        world.add_equality(
            type=mujoco.mjtEq.mjEQ_WELD,
            objtype=mujoco.mjtObj.mjOBJ_BODY,
            name1=OBJECT_BODY,
            name2=hand,
            data=[0, 0, 0, *relpos, *relquat, 1.0, 0],
            solref=[max(WELD_TIMECONST, 2 * timestep), 1.0],
            solimp=WELD_SOLIMP,
        )


def build_sim(case: Case, timestep: float = TIMESTEP) -> SimModel:
    """The MuJoCo model of `case` (see the module docstring), gains set at its ``q0``."""
    system = case.system
    names = system.joint_names
    arms_spec, repairs = _spec(case, timestep, contacts=False)
    arms = arms_spec.compile()
    effort = system.model.effortLimit.copy()
    kp = effort / FULL_TORQUE_ERROR
    data = mujoco.MjData(arms)
    arms_qpos = np.array([arms.joint(n).qposadr[0] for n in names])
    arms_dof = np.array([arms.joint(n).dofadr[0] for n in names])
    data.qpos[arms_qpos] = case.q0
    mujoco.mj_forward(arms, data)
    M = np.zeros((arms.nv, arms.nv))
    mujoco.mj_fullM(arms, data, M)
    kv = 2.0 * np.sqrt(kp * np.diag(M)[arms_dof])  # critically damped about q0

    world, _ = _spec(case, timestep, contacts=True)
    for name, p, d in zip(names, kp, kv, strict=True):
        world.add_actuator(
            name=name,
            target=name,
            trntype=mujoco.mjtTrn.mjTRN_JOINT,
            gaintype=mujoco.mjtGain.mjGAIN_FIXED,
            biastype=mujoco.mjtBias.mjBIAS_AFFINE,
            gainprm=[p] + [0.0] * 9,
            biasprm=[0.0, -p, -d] + [0.0] * 7,
        )
    held = case.held_object()
    if held is not None:
        _add_object(world, case, held, timestep)
    model = world.compile()
    geom_class = np.array(
        [_geom_class(model, g, system) for g in range(model.ngeom)], dtype=np.int64
    )
    out = SimModel(
        model=model,
        arms=arms,
        qpos=np.array([model.joint(n).qposadr[0] for n in names]),
        dof=np.array([model.joint(n).dofadr[0] for n in names]),
        arms_dof=arms_dof,
        geom_class=geom_class,
        effort=effort,
        kp=kp,
        kv=kv,
        hand_bodies=(model.body(system.hands[0]).id, model.body(system.hands[1]).id),
        held=held,
        repairs=repairs,
    )
    if held is not None:
        out.welds = (0, 1)
        out.object_dof = int(model.joint(model.body(OBJECT_BODY).jntadr[0]).dofadr[0])
    return out


def _geom_class(model: mujoco.MjModel, geom: int, system: DualArm) -> int:
    """`WORLD`, `ARM1`, `ARM2`, `OBJECT` or `SHARED`: what a compiled geom belongs to."""
    body = model.body(int(model.geom_bodyid[geom]))
    if body.name == OBJECT_BODY:
        return OBJECT
    if body.id == 0:
        return WORLD
    return {1: ARM1, 2: ARM2}.get(system.arm_of(body.name), SHARED)
