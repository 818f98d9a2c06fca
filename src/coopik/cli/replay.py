"""``coopik replay``: write ``replay.html`` for results saved by ``coopik run``."""

from __future__ import annotations

import argparse
from pathlib import Path

from ._common import fail
from ._saved import add_saved_arguments, saved_cases


def cmd_replay(args: argparse.Namespace) -> int:
    """``coopik replay``: write ``replay.html`` for saved cases (from ``coopik run``)."""
    from ..results import METRICS_JSON

    folder = Path(args.dir)
    runs = saved_cases(folder, METRICS_JSON, args.case, args.scenario)
    from ..outputs import record_written
    from ..replay import write_replays  # the page writer (scipy, meshes) once there are cases

    try:
        pages = write_replays(runs, folder)
        record_written(folder, pages)
    except (ValueError, OSError) as exc:
        return fail(str(exc))
    for page in pages:
        print(page)
    return 0


def register(sub: argparse._SubParsersAction) -> None:
    """Add ``coopik replay`` to the subcommands."""
    replay = sub.add_parser(
        "replay",
        help="write an interactive 3D replay.html for results saved by coopik run",
        description="Write DIR/<case>/replay.html for every case saved in DIR: one self-contained "
        "page (no network) animating the arms, obstacles, hand frames and relative target, with "
        "the distance and joint-margin curves.",
        epilog="example: coopik replay out/paper",
    )
    add_saved_arguments(replay)
    replay.set_defaults(func=cmd_replay)
