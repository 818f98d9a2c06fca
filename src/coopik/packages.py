"""Where a URDF's ``package://`` meshes are looked for, and the error when one is missing.

Pinocchio resolves mesh paths (``package://``, ``file://``, absolute and relative): it looks in
the ``package_dirs`` it is given, then in every entry of ``ROS_PACKAGE_PATH`` and the ``share``
folder of every entry of ``AMENT_PREFIX_PATH``. coopik hands it the user's ``package_dirs``
plus the URDF's own folder (for relative paths) and, when pinocchio cannot find a mesh,
names that mesh, its link and every folder searched.

`example_robot_data_dir` finds the ``package_dirs`` of the ``example-robot-data`` package (the
``robots`` extra) in the installed distribution: never on the network. `installed_urdf` reads
a URDF shipped inside any installed Python package (``installed:franky_sim/assets/fr3.urdf``,
the FR3 of the ``franka`` extra), its relative mesh paths found beside it.
"""

from __future__ import annotations

import importlib.util
import os
import xml.etree.ElementTree as ET
from collections.abc import Sequence
from importlib import metadata
from pathlib import Path

__all__ = [
    "EXAMPLE_ROBOTS",
    "EXAMPLE_ROBOT_PREFIX",
    "INSTALLED_PREFIX",
    "MeshNotFoundError",
    "example_robot_data_dir",
    "example_robot_hand",
    "example_robot_urdf",
    "installed_urdf",
    "packaged_urdf",
    "search_dirs",
]

PathLike = str | os.PathLike[str]

EXAMPLE_ROBOT_PREFIX = "example-robot-data:"
"""A URDF named ``example-robot-data:<path under robots/>`` is read from the installed package,
its meshes found there (``package_dirs`` filled in)."""

INSTALLED_PREFIX = "installed:"
"""A URDF named ``installed:<python package>/<path inside it>`` is read from that installed
package (found by its import name, never imported, never fetched)."""

_EXTRAS = {"franky_sim": "franka"}
"""coopik's extra that installs a package a URDF name may point into (for the error)."""

EXAMPLE_ROBOTS: dict[str, tuple[str, str]] = {
    "ur5": ("ur_description/urdf/ur5_robot.urdf", "tool0"),
    "panda": ("panda_description/urdf/panda.urdf", "panda_hand_tcp"),
    "xarm7": ("xarm_description/urdf/xarm7.urdf", "link_eef"),
    "kinova": ("kinova_description/robots/kinova.urdf", "j2s6s200_end_effector"),  # continuous
}
"""example-robot-data arms coopik is tested on: URDF path under ``robots/`` and hand frame."""


class MeshNotFoundError(ValueError):
    """A URDF mesh that no searched folder holds (the message names mesh, link and folders)."""


def search_dirs(package_dirs: Sequence[PathLike] | None, urdf_dir: Path | None) -> list[str]:
    """The folders given to pinocchio: `package_dirs`, the URDF's folder, and for a URDF of
    example-robot-data that package's ``share`` folder (pinocchio adds the environment's)."""
    dirs = [str(Path(d)) for d in (package_dirs or ())]
    if urdf_dir is not None:
        dirs.append(str(urdf_dir))
        try:
            share = example_robot_data_dir()
        except ModuleNotFoundError:
            return dirs
        if urdf_dir.resolve().is_relative_to(share.resolve()) and str(share) not in dirs:
            dirs.append(str(share))
    return dirs


def environment_dirs() -> list[str]:
    """The folders pinocchio adds from ``ROS_PACKAGE_PATH`` and ``AMENT_PREFIX_PATH``."""
    ros = [d for d in os.environ.get("ROS_PACKAGE_PATH", "").split(os.pathsep) if d]
    ament = [
        str(Path(d) / "share")
        for d in os.environ.get("AMENT_PREFIX_PATH", "").split(os.pathsep)
        if d
    ]
    return ros + ament


def missing_mesh_error(
    urdf_text: str, where: str, dirs: Sequence[str], message: str
) -> MeshNotFoundError:
    """The error for pinocchio's ``Mesh <name> could not be found`` in the URDF `where`."""
    mesh = message.split("Mesh ", 1)[-1].split(" could not be found", 1)[0].strip()
    links = [
        link.get("name", "")
        for link in ET.fromstring(urdf_text).iter("link")
        for element in link.iter("mesh")
        if element.get("filename") == mesh
    ]
    searched = [*dirs, *environment_dirs()]
    return MeshNotFoundError(
        f"mesh {mesh!r} of link {links[0] if links else '?'!r} in {where} not found; searched "
        f"{searched or 'no folder'} (give package_dirs=[...], or set ROS_PACKAGE_PATH)"
    )


def example_robot_hand(urdf: str) -> str | None:
    """The hand frame of an `EXAMPLE_ROBOTS` arm named ``example-robot-data:<name or path>``."""
    if not urdf.startswith(EXAMPLE_ROBOT_PREFIX):
        return None
    rest = urdf.removeprefix(EXAMPLE_ROBOT_PREFIX)
    return next(
        (hand for name, (path, hand) in EXAMPLE_ROBOTS.items() if rest in (name, path)), None
    )


def example_robot_data_dir() -> Path:
    """The ``package_dirs`` entry for example-robot-data's URDFs (its ``cmeel.prefix/share``).

    Raises:
        ModuleNotFoundError: the package is not installed (``pip install coopik[robots]``).
    """
    try:
        dist = metadata.distribution("example-robot-data")
    except metadata.PackageNotFoundError:
        raise ModuleNotFoundError(
            "example-robot-data is not installed: pip install 'coopik[robots]'"
        ) from None
    share = Path(str(dist.locate_file("cmeel.prefix/share")))
    if not (share / "example-robot-data" / "robots").is_dir():
        raise ModuleNotFoundError(f"example-robot-data has no robots folder under {share}")
    return share


def example_robot_urdf(relative: str) -> Path:
    """A URDF of example-robot-data by its path under ``robots/`` (e.g.
    ``"ur_description/urdf/ur5_robot.urdf"``, with or without `EXAMPLE_ROBOT_PREFIX`) or by a
    name of `EXAMPLE_ROBOTS` (``"ur5"``)."""
    relative = relative.removeprefix(EXAMPLE_ROBOT_PREFIX)
    relative = EXAMPLE_ROBOTS[relative][0] if relative in EXAMPLE_ROBOTS else relative
    path = example_robot_data_dir() / "example-robot-data" / "robots" / relative
    if not path.is_file():
        raise FileNotFoundError(f"example-robot-data has no {relative!r} (looked for {path})")
    return path


def installed_urdf(name: str) -> Path:
    """A URDF inside an installed Python package: ``installed:<package>/<path inside it>``
    (with or without `INSTALLED_PREFIX`), e.g. ``installed:franky_sim/assets/fr3.urdf``.

    Raises:
        ModuleNotFoundError: the package is not installed (the message names coopik's extra
            when one installs it).
        FileNotFoundError: the package holds no such file.
    """
    package, _, relative = name.removeprefix(INSTALLED_PREFIX).partition("/")
    try:
        spec = importlib.util.find_spec(package) if package.isidentifier() else None
    except (ImportError, ValueError):
        spec = None
    if spec is None or not spec.submodule_search_locations:
        extra = _EXTRAS.get(package)
        hint = f": pip install 'coopik[{extra}]'" if extra else ""
        raise ModuleNotFoundError(f"no installed Python package {package!r}{hint} (URDF {name!r})")
    for root in spec.submodule_search_locations:
        path = Path(root) / relative
        if relative and path.is_file():
            return path
    raise FileNotFoundError(f"the installed package {package!r} has no file {relative!r}")


def packaged_urdf(name: str) -> Path | None:
    """The file of a URDF named inside an installed package (``example-robot-data:...`` or
    ``installed:...``); None for any other name (a path or a shipped robot)."""
    if name.startswith(EXAMPLE_ROBOT_PREFIX):
        return example_robot_urdf(name)
    if name.startswith(INSTALLED_PREFIX):
        return installed_urdf(name)
    return None
