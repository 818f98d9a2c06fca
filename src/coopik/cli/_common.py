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
