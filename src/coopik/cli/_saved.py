"""The cases saved in a ``coopik run`` folder, for the subcommands that read them back
(``coopik replay``, ``coopik sim``)."""

from __future__ import annotations

import argparse
import json
from pathlib import Path
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from ..scenario import Case


def recorded_scenario(metrics: Path) -> str | None:
    """The scenario file `metrics` (a saved ``metrics.json``) names, None when it names none
    or is missing; a `ScenarioError` when the file is not readable JSON."""
    from ..documents import ScenarioError

    if not metrics.is_file():
        return None
    try:
        document = json.loads(metrics.read_text(encoding="utf-8"))
    except (OSError, ValueError) as exc:  # UnicodeDecodeError and JSONDecodeError included
        raise ScenarioError(f"{metrics}: not a readable metrics file ({exc})") from exc
    source = document.get("scenario") if isinstance(document, dict) else None
    return source if isinstance(source, str) and source else None


def saved_cases(
    folder: Path, marker: str, case: str | None, scenario: str | None
) -> list[tuple[Path, Case]]:
    """Each case folder of `folder` holding the file `marker` (only `case`, when given), with
    its `Case` rebuilt from `scenario` or else the scenario its ``metrics.json`` records.

    A `ScenarioError` (the command line's exit 2) when there is none, or a folder names no
    scenario."""
    from ..documents import ScenarioError
    from ..results import METRICS_JSON

    saved = sorted(p.parent for p in folder.glob(f"*/{marker}"))
    if case:
        saved = [p for p in saved if p.name == case]
    if not saved:
        what = f"case {case!r}" if case else "any case"
        raise ScenarioError(f"no saved results of {what} in {folder}/ (run coopik run first)")
    from ..scenario import load_scenario  # the robots, once there is something to rebuild

    out = []
    for path in saved:
        source = scenario or recorded_scenario(path / METRICS_JSON)
        if not source:
            raise ScenarioError(f"{path}/{METRICS_JSON} names no scenario: pass --scenario")
        out.append((path, load_scenario(source).case(path.name)))
    return out


def add_saved_arguments(parser: argparse.ArgumentParser) -> None:
    """The arguments of a subcommand that reads a ``coopik run`` folder back: ``dir``,
    ``--case`` and ``--scenario`` (the inputs of `saved_cases`)."""
    parser.add_argument("dir", help="the --out folder of a coopik run")
    parser.add_argument("--case", help="only this case")
    parser.add_argument(
        "--scenario", help="the scenario file (default: the one recorded in metrics.json)"
    )
