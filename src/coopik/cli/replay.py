"""``coopik replay``: write ``replay.html`` for results saved by ``coopik run``."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from ..replay import write_replays
from ..results import METRICS_JSON
from ..scenario import load_scenario
from ._common import EXIT_BAD_INPUT


def cmd_replay(args: argparse.Namespace) -> int:
    """``coopik replay``: write ``replay.html`` for saved cases (from ``coopik run``)."""
    folder = Path(args.dir)
    saved = sorted(p.parent for p in folder.glob(f"*/{METRICS_JSON}"))
    if args.case:
        saved = [p for p in saved if p.name == args.case]
    if not saved:
        what = f"case {args.case!r}" if args.case else "any case"
        print(
            f"error: no saved results of {what} in {folder}/ (run coopik run first)",
            file=sys.stderr,
        )
        return EXIT_BAD_INPUT
    runs = []
    for path in saved:
        source = args.scenario or json.loads((path / METRICS_JSON).read_text()).get("scenario")
        if not source:
            print(
                f"error: {path}/{METRICS_JSON} names no scenario: pass --scenario", file=sys.stderr
            )
            return EXIT_BAD_INPUT
        runs.append((path, load_scenario(source).case(path.name)))
    try:
        pages = write_replays(runs, folder)
    except (ValueError, FileNotFoundError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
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
    replay.add_argument("dir", help="the --out folder of a coopik run")
    replay.add_argument("--case", help="only this case")
    replay.add_argument(
        "--scenario", help="the scenario file (default: the one recorded in metrics.json)"
    )
    replay.set_defaults(func=cmd_replay)
