"""The ``coopik`` command line: one module per subcommand, each with a ``register(sub)``.

Building the parser imports no more than argparse and the subcommands' defaults
(`coopik.defaults`): each subcommand imports the library it needs when it runs, so that
``coopik --version``, ``--help`` and a refused command line answer at once."""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence

from .. import __version__
from . import bench, drive, export, inspect, replay, run, sim, solvers, sweep
from ._common import EXIT_SIGINT, fail

SUBCOMMANDS = (run, drive, replay, export, bench, sim, sweep, inspect, solvers)


def build_parser() -> argparse.ArgumentParser:
    """The argument parser for ``coopik`` and its subcommands."""
    parser = argparse.ArgumentParser(
        prog="coopik",
        description="On-line joint trajectories for two cooperating robot arms.",
        epilog="example: coopik run configs/scenarios/paper.yaml --out out/paper",
    )
    parser.add_argument("--version", action="version", version=f"coopik {__version__}")
    sub = parser.add_subparsers(dest="command", required=True)
    for command in SUBCOMMANDS:
        command.register(sub)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``coopik`` command; returns the exit status."""
    args = build_parser().parse_args(argv)
    from ..documents import ScenarioError  # after the parse: --help and --version need none

    try:
        return args.func(args)
    except ScenarioError as exc:
        return fail(str(exc))
    except KeyboardInterrupt:
        print("interrupted", file=sys.stderr)
        return EXIT_SIGINT
