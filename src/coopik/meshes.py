"""Visual meshes of a case's URDFs, found and loaded locally, for the replay page.

Each arm's ``<visual>`` meshes are resolved on this machine only (``package://``, ``file://``,
relative and absolute paths; nothing is ever fetched), loaded through coal's mesh loader, tied
to their frame in the `DualArm` model, quantised and size-capped. A mesh that is missing or
unreadable is reported in the returned warnings, never raised.
"""

from __future__ import annotations

import json
import xml.etree.ElementTree as ET
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray
from scipy.spatial.transform import Rotation

from .model import _names_in, _urdf_text
from .scenario import Case
from .shapes import mesh_arrays

Array = NDArray[np.float64]

MAX_MESH_TRIANGLES = 20_000
"""Meshes with more triangles are decimated (vertex clustering) to at most about this many."""
MAX_MESH_BYTES = 6_000_000
"""Budget for the embedded meshes' JSON; meshes past it are skipped (and listed on the page)."""
MESH_UNIT = 10000.0  # mesh vertices go into the page as integers of 0.1 mm


@dataclass(frozen=True)
class Visual:
    """One ``<visual><mesh>`` of a URDF: the frame it moves with and where the file is."""

    frame: str
    arm: int
    placement: Array  # 4x4, the mesh in its frame
    filename: str
    path: Path | None  # None: not found locally
    scale: tuple[float, float, float]


def _origin(element: ET.Element | None) -> Array:
    """A URDF ``<origin xyz rpy>`` as a 4x4 matrix (identity when absent)."""
    T = np.eye(4)
    if element is None:
        return T
    xyz = [float(v) for v in element.get("xyz", "0 0 0").split()]
    rpy = [float(v) for v in element.get("rpy", "0 0 0").split()]
    T[:3, :3] = Rotation.from_euler("xyz", rpy).as_matrix()  # URDF: Rz(yaw) Ry(pitch) Rx(roll)
    T[:3, 3] = xyz
    return T


def _find_mesh(filename: str, urdf_dir: Path, package_dirs: Sequence[str] = ()) -> Path | None:
    """The local file a URDF mesh reference names, or None (nothing is ever fetched).

    ``package://pkg/rest`` is looked for as ``<d>/pkg/rest`` (or ``<d>/rest`` when ``d`` is
    itself named ``pkg``) for the robot's `package_dirs`, then the URDF's folder and each of
    its parents; ``file://`` and plain absolute paths are taken as they are; relative paths
    are read from the URDF's folder.
    """
    if filename.startswith("package://"):
        package, _, rest = filename[len("package://") :].partition("/")
        for d in (*map(Path, package_dirs), urdf_dir, *urdf_dir.parents):
            for candidate in (d / package / rest, d / rest if d.name == package else None):
                if candidate is not None and candidate.is_file():
                    return candidate
        return None
    if filename.startswith("file://"):
        filename = filename[len("file://") :]
    elif "://" in filename:
        return None  # http:// and the like: never fetched
    path = Path(filename)
    path = path if path.is_absolute() else urdf_dir / path
    return path if path.is_file() else None


def _urdf_visuals(
    urdf: Path, prefix: str, arm_of: Callable[[str], int], package_dirs: Sequence[str] = ()
) -> list[Visual]:
    """Every ``<visual>`` mesh of the URDF at `urdf`, its link named with `prefix`."""
    root = ET.fromstring(urdf.read_text())
    out = []
    for link in root.iter("link"):
        for visual in link.findall("visual"):
            mesh = visual.find("geometry/mesh")
            if mesh is None or not mesh.get("filename"):
                continue
            filename = mesh.get("filename", "")
            scale = [float(v) for v in mesh.get("scale", "1 1 1").split()]
            scale = scale * 3 if len(scale) == 1 else scale
            frame = prefix + link.get("name", "")
            sx, sy, sz = ([*scale, 1.0, 1.0, 1.0])[:3]
            out.append(
                Visual(
                    frame,
                    arm_of(frame),
                    _origin(visual.find("origin")),
                    filename,
                    _find_mesh(filename, urdf.parent, package_dirs),
                    (sx, sy, sz),
                )
            )
    return out


def _case_visuals(case: Case) -> list[Visual]:
    """The visual meshes of the case's robots, named as in `case.system`'s model.

    `DualArm.from_arms` prefixes every name with ``arm1_``/``arm2_`` when the two URDFs share
    names; the same rule is applied here.
    """
    spec = case.spec
    system = case.system
    arm_of = system.arm_of
    if spec.robots is None:
        assert spec.system is not None
        path = _urdf_text(case._resolve(spec.system.urdf))[1]
        return _urdf_visuals(path, "", arm_of, case._dirs(spec.system))
    read = [_urdf_text(case._resolve(r.urdf)) for r in spec.robots]
    shared = bool(_names_in(read[0][0]) & _names_in(read[1][0]))
    out = []
    for k, ((_, path), robot) in enumerate(zip(read, spec.robots, strict=True), start=1):
        out += _urdf_visuals(path, f"arm{k}_" if shared else "", arm_of, case._dirs(robot))
    return out


def _cluster(V: Array, T: NDArray[np.int64], cell: float) -> tuple[Array, NDArray[np.int64]]:
    """Vertex clustering: vertices in one `cell`-sized cube merge; flat triangles go."""
    _, first, inverse = np.unique(
        np.floor(V / cell).astype(np.int64), axis=0, return_index=True, return_inverse=True
    )
    inverse = inverse.ravel()
    sums = np.zeros((len(first), 3))
    np.add.at(sums, inverse, V)
    V = sums / np.bincount(inverse, minlength=len(first))[:, None]
    T = inverse[T]
    T = T[(T[:, 0] != T[:, 1]) & (T[:, 1] != T[:, 2]) & (T[:, 0] != T[:, 2])]
    _, keep = np.unique(np.sort(T, axis=1), axis=0, return_index=True)
    return V, T[np.sort(keep)]


def _load_mesh(path: Path, scale: tuple[float, float, float]) -> tuple[Array, NDArray[np.int64]]:
    """Vertices (m, scaled) and triangles of a mesh file, read by coal (assimp)."""
    import coal  # pinocchio's collision library; imported here, only pages with meshes need it

    V, T = mesh_arrays(coal.MeshLoader().load(str(path), np.array(scale, dtype=float)))
    if len(T) > MAX_MESH_TRIANGLES:
        cell = float(np.linalg.norm(V.max(axis=0) - V.min(axis=0))) / 1000 or 1e-3
        while len(T) > MAX_MESH_TRIANGLES:
            V, T = _cluster(V, T, cell)
            cell *= 1.5
    return V, T


def case_meshes(case: Case) -> tuple[list[dict[str, Any]], list[Visual], list[dict], list[str]]:
    """The meshes to embed, the visuals drawing them, their records for the page, warnings."""
    meshes: list[dict[str, Any]] = []
    index: dict[tuple[Path, tuple[float, float, float]], int] = {}
    drawn: list[Visual] = []
    records: list[dict] = []
    warnings: list[str] = []
    spent = 0
    for visual in _case_visuals(case):
        where = f"{visual.frame}: {visual.filename}"
        if not case.system.model.existFrame(visual.frame):
            warnings.append(f"{where}: no frame {visual.frame!r} in the model, not drawn")
            continue
        if visual.path is None:
            warnings.append(f"{where}: not found locally, not drawn")
            continue
        key = (visual.path.resolve(), visual.scale)
        if key not in index:
            try:
                V, T = _load_mesh(visual.path, visual.scale)
            except (ImportError, ValueError, RuntimeError) as exc:
                message = str(exc).strip().splitlines()
                warnings.append(f"{where}: could not be read ({message[-1] if message else exc})")
                continue
            if len(T) == 0:
                warnings.append(f"{where}: holds no triangle, not drawn")
                continue
            vertices = np.rint(V * MESH_UNIT).astype(np.int64).ravel().tolist()
            faces = T.ravel().tolist()
            size = len(json.dumps(vertices)) + len(json.dumps(faces))
            if spent + size > MAX_MESH_BYTES:
                warnings.append(
                    f"{where}: skipped, the page's mesh budget ({MAX_MESH_BYTES // 1_000_000} MB)"
                    " is spent"
                )
                continue
            spent += size
            index[key] = len(meshes)
            meshes.append({"file": visual.path.name, "vertices": vertices, "faces": faces})
        drawn.append(visual)
        records.append({"link": visual.frame, "arm": visual.arm, "mesh": index[key]})
    return meshes, drawn, records, warnings
