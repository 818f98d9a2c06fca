"""What every ``coopik`` subcommand shares: exit statuses, progress bars, argument types."""

from __future__ import annotations

import argparse
import math
import sys
from collections.abc import Callable
from typing import TextIO

from rich.console import Console
from rich.progress import (
    BarColumn,
    MofNCompleteColumn,
    Progress,
    ProgressColumn,
    Task,
    TextColumn,
    TimeElapsedColumn,
    TimeRemainingColumn,
)
from rich.text import Text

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


class _RateColumn(ProgressColumn):
    """Steps per second, once rich has measured it."""

    def render(self, task: Task) -> Text:
        return Text(f"{task.speed:.0f}/s" if task.speed else "")


class StepBar:
    """A callback ``(done, total)`` showing one task's progress on `stream`.

    On a terminal, a live `rich` bar with the count, the rate, the elapsed and remaining time;
    elsewhere (a CI log, a pipe) one plain line once the task ends (`close`, or
    ``done == total``).
    """

    def __init__(self, label: str, stream: TextIO | None = None, width: int = 30) -> None:
        self.label = label
        self.stream = stream if stream is not None else sys.stderr
        self.console = Console(file=self.stream)
        self.live = self.console.is_terminal
        self.done, self.total = 0, 0
        self._progress: Progress | None = None
        self._task: int | None = None
        self._width = width
        self._closed = False

    def __call__(self, done: int, total: int) -> None:
        """Report `done` of `total` steps."""
        self.done, self.total = done, total
        if self.live:
            if self._progress is None:
                self._progress = Progress(
                    TextColumn(f"{self.label:<20}"),
                    BarColumn(bar_width=self._width),
                    MofNCompleteColumn(),
                    TextColumn("steps"),
                    _RateColumn(),
                    TimeElapsedColumn(),
                    TextColumn("left"),
                    TimeRemainingColumn(),
                    console=self.console,
                )
                self._progress.start()
                self._task = self._progress.add_task(self.label, total=total)
            assert self._task is not None
            self._progress.update(self._task, completed=done, total=total)
        if done >= total:
            self.close()

    def close(self) -> None:
        """End the bar (a task that stopped early ends here); idempotent."""
        if self._closed:
            return
        self._closed = True
        if self._progress is not None:
            self._progress.stop()
        elif not self.live and self.total:
            self.stream.write(f"{self.label:<20} {self.done}/{self.total} steps\n")
            self.stream.flush()


def progress_bar(label: str, stream: TextIO | None = None, width: int = 30) -> StepBar:
    """A `StepBar` for `label` (a callable ``(done, total)``)."""
    return StepBar(label, stream, width)


def labelled_progress(stream: TextIO | None = None) -> Callable[[str, int, int], None]:
    """A callback ``(label, done, total)`` drawing one `StepBar` per label (a new label ends
    the previous bar)."""
    bars: dict[str, StepBar] = {}

    def update(label: str, done: int, total: int) -> None:
        if label not in bars:
            for bar in bars.values():
                bar.close()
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
        if not (value > 0 and math.isfinite(value)):
            raise argparse.ArgumentTypeError(f"must be finite and > 0, got {text}")
        return value

    return parse
