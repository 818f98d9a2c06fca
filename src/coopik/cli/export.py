"""``coopik export``: write saved runs for other tools (``--mcap``: ``run.mcap``), and the
``--mcap`` flag of ``coopik run``."""

from __future__ import annotations

import argparse
import zipfile
from pathlib import Path
from typing import TYPE_CHECKING

from ..export import MCAP_FILE, require_mcap
from ._common import add_extra_flag, fail
from ._saved import add_saved_arguments, saved_cases

if TYPE_CHECKING:  # the library is imported when the command runs, not to build the parser
    import numpy as np

    from ..scenario import Case


def add_mcap_flag(parser: argparse.ArgumentParser, text: str) -> None:
    """Add ``--mcap`` to a subcommand (``coopik run``, ``coopik export``), checked as the
    command line is read."""
    add_extra_flag(parser, "--mcap", require_mcap, text)


def saved_motion(folder: Path, case: Case) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``t``, ``q`` and ``qdot`` of the ``trajectory.npz`` in a case folder; a ValueError
    naming the file when it is unreadable or the run is not of `case`'s system."""
    import numpy as np

    from ..results import TRAJECTORY_NPZ

    path = folder / TRAJECTORY_NPZ
    try:
        with np.load(path, allow_pickle=False) as npz:
            t, q, qdot = (npz[key].astype(float) for key in ("t", "q", "qdot"))
            names = tuple(str(name) for name in npz["joint_names"])
    except (OSError, ValueError, KeyError, zipfile.BadZipFile) as exc:
        raise ValueError(f"{path}: not a readable {TRAJECTORY_NPZ} ({exc})") from exc
    if names != case.system.joint_names:
        raise ValueError(
            f"{path}: its joints {list(names)} are not those of case {case.name!r} "
            f"{list(case.system.joint_names)}: the run does not belong to this scenario"
        )
    return t, q, qdot


def cmd_export(args: argparse.Namespace) -> int:
    """``coopik export``: write ``run.mcap`` for the cases saved in a ``coopik run`` folder;
    every case is read and checked before the first file is written."""
    if not args.mcap:
        return fail("choose what to write: --mcap (DIR/<case>/run.mcap)")
    from ..export.mcap_log import write_mcaps
    from ..outputs import record_written
    from ..results import TRAJECTORY_NPZ

    folder = Path(args.dir)
    saved = saved_cases(folder, TRAJECTORY_NPZ, args.case, args.scenario)
    try:
        runs = [(case, *saved_motion(path, case), path) for path, case in saved]
        written = write_mcaps(runs)
    except (ValueError, OSError) as exc:
        return fail(str(exc))
    record_written(folder, written)
    for path in written:
        print(path)
    return 0


def register(sub: argparse._SubParsersAction) -> None:
    """Add ``coopik export`` to the subcommands."""
    export = sub.add_parser(
        "export",
        help="write runs saved by coopik run for other tools (--mcap: Foxglove, PlotJuggler)",
        description=f"Write DIR/<case>/{MCAP_FILE} for every case saved in DIR: an MCAP log "
        "with ROS 2 message types (joint states per arm, /tf of the hands and the target, the "
        "capsules as markers), for Foxglove, PlotJuggler or rosbag2. Needs the mcap extra: "
        'pip install -e ".[mcap]".',
        epilog="example: coopik export out/paper --mcap",
    )
    add_saved_arguments(export)
    add_mcap_flag(export, f"write DIR/<case>/{MCAP_FILE}")
    export.set_defaults(func=cmd_export)
