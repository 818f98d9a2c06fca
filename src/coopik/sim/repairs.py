"""What a URDF needs before MuJoCo compiles it, and the note of each change for ``sim.json``.

Real URDFs carry inertias MuJoCo refuses (pinocchio and coopik's kinematics never read them):
a principal moment that is zero or negative, moments that break the triangle inequality
``A + B >= C``, links without mass; and mimic joints, which MuJoCo's URDF parser turns into
joint equalities that still name the joints as they were before the arms were attached and
renamed. Each repair below is the smallest change that makes the model compile, and each is
listed (link or joint, what, why) as ``sim.json``'s ``model_repairs``:

- a link whose mass is not positive gets `MIN_MASS` and the inertia of a solid sphere of
  radius `MIN_RADIUS` (a frame-only link: it carries no load a real arm would feel);
- a principal moment below `MIN_INERTIA` is raised to it (``"positive eigenvalues"``);
- moments that break ``A + B >= C`` are all set to their mean, as MuJoCo's own
  ``balanceinertia`` does (done here so that each link is reported);
- a mimic equality between two joints coopik moves gets the joints' coopik names; one whose
  joint coopik locks (removed from the model, fixed at zero) is dropped: the locked joint
  stays fixed.
"""

from __future__ import annotations

from typing import Any

import mujoco
import numpy as np

MIN_MASS = 1e-3
"""kg: the mass given to a link the URDF leaves massless."""
MIN_RADIUS = 0.01
"""m: the radius of the sphere whose inertia a massless link gets."""
MIN_INERTIA = 1e-9
"""kg m^2: the smallest principal moment of inertia kept."""

Repair = dict[str, str]


def _note(kind: str, name: str, what: str, why: str) -> Repair:
    return {kind: name, "what": what, "why": why}


def _matrix(body: mujoco.MjsBody) -> tuple[np.ndarray, bool]:
    """The body's inertia matrix in its inertial frame, and whether it was given in full."""
    full = np.asarray(body.fullinertia, dtype=float)
    if not np.isnan(full[0]):
        xx, yy, zz, xy, xz, yz = full
        return np.array([[xx, xy, xz], [xy, yy, yz], [xz, yz, zz]]), True
    return np.diag(np.asarray(body.inertia, dtype=float)), False


def _write(body: mujoco.MjsBody, matrix: np.ndarray, full: bool) -> None:
    if full:
        m = matrix
        body.fullinertia = [m[0, 0], m[1, 1], m[2, 2], m[0, 1], m[0, 2], m[1, 2]]
    else:
        body.inertia = np.diag(matrix).tolist()


def _fmt(values: np.ndarray) -> str:
    return "(" + ", ".join(f"{v:.3g}" for v in values) + ")"


def repair_inertia(body: mujoco.MjsBody) -> list[Repair]:
    """Make `body`'s mass and inertia ones MuJoCo accepts; the notes of what changed."""
    notes: list[Repair] = []
    if not body.explicitinertial or not body.mass > 0:
        body.explicitinertial = True
        body.mass = MIN_MASS
        body.inertia = [0.4 * MIN_MASS * MIN_RADIUS**2] * 3
        body.fullinertia = [np.nan] * 6
        body.ipos = [0.0, 0.0, 0.0]
        notes.append(
            _note(
                "link",
                body.name,
                f"mass {MIN_MASS} kg, inertia of a {MIN_RADIUS} m sphere",
                "massless in the URDF",
            )
        )
        return notes
    matrix, full = _matrix(body)
    values, vectors = np.linalg.eigh(0.5 * (matrix + matrix.T))
    if values.min() < MIN_INERTIA:
        fixed = np.maximum(values, MIN_INERTIA)
        notes.append(
            _note(
                "link",
                body.name,
                f"principal moments {_fmt(values)} -> {_fmt(fixed)} kg m^2",
                f"MuJoCo needs positive moments (raised to at least {MIN_INERTIA:g})",
            )
        )
        values = fixed
    a, b, c = np.sort(values)
    if a + b < c:
        fixed = np.full(3, values.mean())
        notes.append(
            _note(
                "link",
                body.name,
                f"principal moments {_fmt(values)} -> {_fmt(fixed)} kg m^2",
                "they break A + B >= C; set to their mean, as MuJoCo's balanceinertia does",
            )
        )
        values = fixed
    if notes:
        _write(body, vectors @ np.diag(values) @ vectors.T, full)
    return notes


def repair_mimics(world: mujoco.MjSpec, rename, kept: set[str]) -> list[Repair]:
    """Joint equalities (URDF mimic joints) named by coopik's names, or dropped when they tie
    a joint coopik locks; `rename` maps MuJoCo's attached name to coopik's."""
    notes: list[Repair] = []
    for eq in list(world.equalities):
        if eq.type != mujoco.mjtEq.mjEQ_JOINT:
            continue
        follower, leader = rename(eq.name1), rename(eq.name2)
        if follower in kept and (not leader or leader in kept):
            eq.name1, eq.name2 = follower, leader
            notes.append(
                _note(
                    "joint",
                    follower,
                    f"mimics {leader} (MuJoCo joint equality)",
                    "a URDF mimic joint",
                )
            )
        else:
            world.delete(eq)
            notes.append(
                _note(
                    "joint",
                    follower,
                    f"mimic of {leader or 'nothing'} dropped",
                    "coopik locks one of the two joints: it stays fixed at zero",
                )
            )
    return notes


def repair_spec(world: mujoco.MjSpec, rename, kept: set[str]) -> list[dict[str, Any]]:
    """Every repair of the attached arms of `world` (bodies after the world body)."""
    notes: list[dict[str, Any]] = repair_mimics(world, rename, kept)
    for body in world.bodies[1:]:
        notes += repair_inertia(body)
    return notes
