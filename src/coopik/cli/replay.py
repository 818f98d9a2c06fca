"""``coopik replay``: write ``replay.html`` for results saved by ``coopik run``."""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from ..outputs import record_written
from ..replay import write_replays
from ..results import METRICS_JSON
from ..scenario import ScenarioError, load_scenario
from ._common import fail


def _recorded_scenario(metrics: Path) -> str | None:
    """The scenario file `metrics` (a saved ``metrics.json``) names; a `ScenarioError` when the
    file is not readable JSON."""
    try:
        document = json.loads(metrics.read_text(encoding="utf-8"))
    except (OSError, ValueError) as exc:  # UnicodeDecodeError and JSONDecodeError included
        raise ScenarioError(f"{metrics}: not a readable metrics file ({exc})") from exc
    source = document.get("scenario") if isinstance(document, dict) else None
    return source if isinstance(source, str) and source else None


def cmd_replay(args: argparse.Namespace) -> int:
    """``coopik replay``: write ``replay.html`` for saved cases (from ``coopik run``)."""
    folder = Path(args.dir)
    saved = sorted(p.parent for p in folder.glob(f"*/{METRICS_JSON}"))
    if args.case:
        saved = [p for p in saved if p.name == args.case]
    if not saved:
        what = f"case {args.case!r}" if args.case else "any case"
        return fail(f"no saved results of {what} in {folder}/ (run coopik run first)")
    runs = []
    for path in saved:
        source = args.scenario or _recorded_scenario(path / METRICS_JSON)
        if not source:
            return fail(f"{path}/{METRICS_JSON} names no scenario: pass --scenario")
        runs.append((path, load_scenario(source).case(path.name)))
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
    replay.add_argument("dir", help="the --out folder of a coopik run")
    replay.add_argument("--case", help="only this case")
    replay.add_argument(
        "--scenario", help="the scenario file (default: the one recorded in metrics.json)"
    )
    replay.set_defaults(func=cmd_replay)
