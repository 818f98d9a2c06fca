"""What every ``coopik`` subcommand shares: exit statuses, the error line, argument types
(progress bars: `coopik.cli._progress`, which imports rich, only when a command runs)."""

from __future__ import annotations

import argparse
import math
import sys
from collections.abc import Callable

EXIT_BAD_INPUT = 2
EXIT_INCOMPLETE = 3
"""The run went through, but a case stopped before its end (see the summary)."""
EXIT_SIM_FAILED = 4
"""The run went through and its results are saved, but the physics check (``--sim``) failed
on a case (its ``sim.json`` holds the one-line error)."""
EXIT_ARM_FAULT = 5
"""``coopik drive``: a robot fault or a lost connection ended the drive (after the controlled
stop; ``drive.json`` names the fault)."""
EXIT_SIGINT = 130
EXIT_SIGTERM = 143


def fail(message: str) -> int:
    """Print ``error: message`` (one line) on stderr; returns `EXIT_BAD_INPUT`."""
    print(f"error: {' '.join(str(message).split())}", file=sys.stderr)
    return EXIT_BAD_INPUT


def positive(kind: type) -> Callable[[str], float]:
    """An argparse type: a number of `kind` that must be > 0."""

    def parse(text: str) -> float:
        try:
            value = kind(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"not a valid {kind.__name__}: {text!r}") from None
        if not (value > 0 and math.isfinite(value)):
            raise argparse.ArgumentTypeError(f"must be finite and > 0, got {text}")
        return value

    return parse


def require_or_exit(require: Callable[[], None]) -> None:
    """Run `require` (an extra's import check); on ImportError print its message (the install
    command) and exit with status 2."""
    try:
        require()
    except ImportError as exc:
        print(f"error: {exc}", file=sys.stderr)
        raise SystemExit(EXIT_BAD_INPUT) from None


def add_extra_flag(
    parser: argparse.ArgumentParser, flag: str, require: Callable[[], None], help: str
) -> None:
    """Add the boolean `flag` (``--sim``, ``--mcap``), which checks with `require` that its
    extra is installed as the command line is read, before anything runs."""

    class _Checked(argparse.Action):
        def __call__(self, parser, namespace, values, option_string=None) -> None:
            require_or_exit(require)
            setattr(namespace, self.dest, True)

    parser.add_argument(flag, nargs=0, action=_Checked, default=False, help=help)
