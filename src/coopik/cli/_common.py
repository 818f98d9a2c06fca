"""What every ``coopik`` subcommand shares: exit statuses, progress bars, argument types."""

from __future__ import annotations

import argparse
import sys
from collections.abc import Callable
from typing import TextIO

EXIT_BAD_INPUT = 2


def progress_bar(
    label: str, stream: TextIO = sys.stderr, width: int = 30
) -> Callable[[int, int], None]:
    """A callback ``(done, total)`` drawing a one-line progress bar on `stream`.

    On a terminal the bar redraws in place; elsewhere (a CI log) only the finished bar is written.
    """
    state = {"last": -1}
    live = stream.isatty()

    def update(done: int, total: int) -> None:
        filled = width * done // total
        if (filled == state["last"] or not live) and done != total:
            return
        state["last"] = filled
        bar = "#" * filled + "-" * (width - filled)
        end = "\n" if done == total else ""
        stream.write(f"\r{label:<20} [{bar}] {done}/{total} steps{end}")
        stream.flush()

    return update


def labelled_progress(stream: TextIO = sys.stderr) -> Callable[[str, int, int], None]:
    """A callback ``(label, done, total)`` drawing one `progress_bar` per label."""
    bars: dict[str, Callable[[int, int], None]] = {}

    def update(label: str, done: int, total: int) -> None:
        if label not in bars:
            bars[label] = progress_bar(label, stream)
        bars[label](done, total)

    return update


def positive(kind: type) -> Callable[[str], float]:
    """An argparse type: a number of `kind` that must be > 0."""

    def parse(text: str) -> float:
        try:
            value = kind(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"not a valid {kind.__name__}: {text!r}") from None
        if not value > 0:
            raise argparse.ArgumentTypeError(f"must be > 0, got {text}")
        return value

    return parse
